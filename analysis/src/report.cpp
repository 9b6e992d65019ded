#include <imunav/analysis/report.hpp>

#include <imunav/io/csv.hpp>
#include <imunav/io/dataset_reader.hpp>
#include <imunav/io/dataset_writer.hpp>
#include <imunav/io/run_csv.hpp>
#include <imunav/base/error.hpp>
#include <imunav/analysis/svg_plot.hpp>
#include <imunav/io/trajectory_writer.hpp>
#include <imunav/earth/earth.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

namespace imunav::analysis {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = M_PI / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMaxTrackPoints = 4000;  // per series of the east-north plot

const char* const kAxisColor[3] = {"#1f77b4", "#2ca02c", "#d62728"};

std::string esc(const std::string& in) {
  std::string out;
  for (char c : in) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

std::string fmt(double v, int prec = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

// innovations.csv (io/run_csv.hpp), grouped by sensor name.
std::map<std::string, std::vector<io::Innovation>> read_innovations(const std::string& path) {
  std::map<std::string, std::vector<io::Innovation>> out;
  for (const io::Innovation& v : io::read_innovations_csv(path)) out[io::to_string(v.stream)].push_back(v);
  return out;
}

// Linear interpolation of trajectory quantity `get` at time t (rows in time order); NaN outside.
template <typename Get>
double interp(const std::vector<TrajectoryRow>& rows, double t, Get get) {
  if (rows.empty() || t < rows.front().t || t > rows.back().t) return kNaN;
  const auto it = std::lower_bound(rows.begin(), rows.end(), t, [](const TrajectoryRow& r, double v) { return r.t < v; });
  if (it == rows.begin()) return get(*it);
  const TrajectoryRow &b = *it, &a = *(it - 1);
  const double u = (t - a.t) / (b.t - a.t);
  return get(a) + u * (get(b) - get(a));
}

double wrap180(double deg) { return std::remainder(deg, 360.0); }

// Chi-square quantile at 95 % (Wilson-Hilferty): the line drawn on the NIS plots.
double chi2_95(int dof) {
  const double k = std::max(1, dof), c = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - c + 1.6449 * std::sqrt(c), 3.0);
}

std::vector<std::size_t> stride_indices(std::size_t n, std::size_t max) {
  std::vector<std::size_t> idx;
  const std::size_t every = n / std::max<std::size_t>(max, 1) + 1;
  for (std::size_t i = 0; i < n; i += every) idx.push_back(i);
  return idx;
}

std::string json_scalar(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.6g", v.get<double>());
    return buf;
  }
  return v.dump();
}

void flatten(const nlohmann::json& j, const std::string& prefix, std::vector<std::pair<std::string, std::string>>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) flatten(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
  } else if (j.is_array() && !j.empty() && !j.front().is_structured()) {
    std::string s;
    for (const auto& v : j) s += (s.empty() ? "" : ", ") + json_scalar(v);
    out.emplace_back(prefix, "[" + s + "]");
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) flatten(j[i], prefix + "[" + std::to_string(i) + "]", out);
  } else {
    out.emplace_back(prefix, json_scalar(j));
  }
}

// The summary table: the per-sensor counts as one table, everything else as key / value rows.
std::string summary_tables(const nlohmann::json& j) {
  std::string h;
  if (j.contains("counts") && j["counts"].is_object()) {
    const nlohmann::json& c = j["counts"];
    std::vector<std::string> cols = {"input", "used", "fused", "gated", "failed", "mean_nis"};
    for (auto it = c.begin(); it != c.end(); ++it)
      if (it.value().is_object())
        for (auto k = it.value().begin(); k != it.value().end(); ++k)
          if (!k.value().is_structured() && std::find(cols.begin(), cols.end(), k.key()) == cols.end())
            cols.push_back(k.key());
    // The preferred columns that some stream has, then the others in file order.
    cols.erase(std::remove_if(cols.begin(), cols.end(),
                              [&](const std::string& k) {
                                for (auto it = c.begin(); it != c.end(); ++it)
                                  if (it.value().is_object() && it.value().contains(k)) return false;
                                return true;
                              }),
               cols.end());
    h += "<table class=\"counts\"><tr><th>stream</th>";
    for (const auto& k : cols) h += "<th>" + esc(k) + "</th>";
    h += "</tr>\n";
    for (auto it = c.begin(); it != c.end(); ++it) {
      if (!it.value().is_object()) continue;
      h += "<tr><td>" + esc(it.key()) + "</td>";
      for (const auto& k : cols)
        h += "<td>" + (it.value().contains(k) && !it.value()[k].is_structured() ? esc(json_scalar(it.value()[k])) : "") + "</td>";
      h += "</tr>\n";
    }
    h += "</table>\n";
  }
  nlohmann::json rest = j;
  rest.erase("counts");
  std::vector<std::pair<std::string, std::string>> kv;
  flatten(rest, "", kv);
  h += "<table class=\"kv\">\n";
  for (const auto& [k, v] : kv) h += "<tr><td>" + esc(k) + "</td><td>" + esc(v) + "</td></tr>\n";
  h += "</table>\n";
  return h;
}

class Page {
 public:
  void section(const std::string& title) { body_ += "<h2>" + esc(title) + "</h2>\n"; }
  void note(const std::string& text, std::vector<std::string>& notes) {
    body_ += "<p class=\"note\">" + esc(text) + "</p>\n";
    notes.push_back(text);
  }
  void html(const std::string& h) { body_ += h; }
  void plot(const Plot& p) {
    body_ += "<figure>" + render_svg(p) + "</figure>\n";
    ++plots_;
  }
  std::size_t plots() const { return plots_; }
  const std::string& body() const { return body_; }

 private:
  std::string body_;
  std::size_t plots_ = 0;
};

// Estimate with a -/+ 3 sigma band, one plot per axis.
void state_plots(Page& page, const std::vector<TrajectoryRow>& rows, const std::vector<double>& t,
                 const std::string& x_label, const char* what,
                 const char* const names[3], const char* unit, double (*get)(const TrajectoryRow&, int),
                 double (*sigma)(const TrajectoryRow&, int)) {
  for (int k = 0; k < 3; ++k) {
    Plot p;
    p.title = std::string(what) + ": " + names[k] + " (" + unit + ")";
    p.x_label = x_label;
    p.y_label = std::string(names[k]) + " (" + unit + ")";
    PlotBand b{"-/+ 3 sigma", kAxisColor[k], {}, {}, {}};
    PlotSeries s{"estimate", kAxisColor[k], {}, {}, PlotSeries::Style::Line};
    const bool wraps = std::string(names[k]) == "yaw";  // -180 .. 180 deg: no line across the wrap
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const double v = get(rows[i], k), sg = sigma(rows[i], k);
      if (wraps && i > 0 && std::abs(v - get(rows[i - 1], k)) > 180) {
        s.x.push_back(t[i]);
        s.y.push_back(kNaN);
        b.x.push_back(t[i]);
        b.lo.push_back(kNaN);
        b.hi.push_back(kNaN);
      }
      s.x.push_back(t[i]);
      s.y.push_back(v);
      b.x.push_back(t[i]);
      b.lo.push_back(v - 3 * sg);
      b.hi.push_back(v + 3 * sg);
    }
    p.bands.push_back(std::move(b));
    p.series.push_back(std::move(s));
    page.plot(p);
  }
}

}  // namespace

Report build_report(const std::string& run_dir, const ReportOptions& options) {
  Report rep;
  Page page;
  const fs::path dir(run_dir);
  const std::vector<TrajectoryRow> rows = io::read_trajectory((dir / "trajectory.csv").string());
  if (rows.empty()) throw InputError((dir / "trajectory.csv").string(), 0, "", "no rows", FieldKind::none);

  nlohmann::json summary;
  const fs::path summary_path = dir / "summary.json";
  if (fs::exists(summary_path)) {
    try {
      summary = nlohmann::json::parse(read_file(summary_path.string()));
    } catch (const nlohmann::json::exception& e) {
      throw InputError(summary_path.string(), 0, "", std::string("not valid JSON: ") + e.what(), FieldKind::none);
    }
  }

  // The local frame of n, e, d: summary.json's reference, else the first row's position.
  earth::Geodetic ref{rows.front().lat, rows.front().lon, rows.front().alt};
  Eigen::Vector3d ned_offset = rows.front().p_ned;
  if (summary.contains("reference") && summary["reference"].contains("lat_deg")) {
    ref = {summary["reference"]["lat_deg"].get<double>(), summary["reference"]["lon_deg"].get<double>(),
           summary["reference"]["alt_m"].get<double>()};
    ned_offset.setZero();
  }
  if (!ned_offset.allFinite()) ned_offset.setZero();
  const earth::LocalFrame frame(ref);
  auto ned_of = [&](double lat, double lon, double alt) -> Eigen::Vector3d {
    return frame.to_ned({lat, lon, alt}) + ned_offset;
  };

  // The input dataset (GNSS fixes, truth).
  std::string dataset = options.dataset;
  if (dataset.empty() && summary.contains("dataset") && summary["dataset"].is_string()) {
    dataset = summary["dataset"].get<std::string>();
    if (!fs::exists(dataset) && fs::exists(dir / dataset)) dataset = (dir / dataset).string();
  }
  Dataset data;
  bool have_data = false;
  if (dataset.empty()) {
    page.note("summary.json names no input dataset: no errors against a reference on this page", rep.notes);
  } else if (fs::is_directory(dataset)) {
    data = io::read_dataset(dataset);
    have_data = true;
  } else if (fs::is_regular_file(dataset)) {
    page.note("the input " + dataset + " is a device log, not a dataset directory: no errors against a reference on "
              "this page (decode it with 'imunav decode --dataset DIR' and pass --dataset DIR)", rep.notes);
  } else {
    page.note("the input dataset " + dataset + " was not found: no errors against a reference on this page", rep.notes);
  }

  // What the track plot draws: the dataset's fixes and truth, else those of trajectory.geojson
  // (written by imunav fuse, also for a device log).
  std::vector<GnssSample> track_fixes = data.gnss;
  std::vector<TruthSample> track_ref = data.truth;
  const fs::path geojson_path = dir / "trajectory.geojson";
  if (!have_data && fs::exists(geojson_path)) {
    try {
      const nlohmann::json fc = nlohmann::json::parse(read_file(geojson_path.string()));
      for (const auto& f : fc.at("features")) {
        const std::string role = f.at("properties").value("role", "");
        const auto& c = f.at("geometry").at("coordinates");
        if (role == "gnss_fix") {
          GnssSample g;
          g.lon_deg = c.at(0).get<double>();
          g.lat_deg = c.at(1).get<double>();
          g.alt_m = c.size() > 2 ? c.at(2).get<double>() : 0.0;
          track_fixes.push_back(g);
        } else if (role == "reference") {
          for (const auto& q : c) {
            TruthSample r;
            r.lon_deg = q.at(0).get<double>();
            r.lat_deg = q.at(1).get<double>();
            r.alt_m = q.size() > 2 ? q.at(2).get<double>() : 0.0;
            track_ref.push_back(r);
          }
        }
      }
      page.note("the GNSS fixes and the reference of the track plot are those of trajectory.geojson", rep.notes);
    } catch (const nlohmann::json::exception& e) {
      throw InputError(geojson_path.string(), 0, "", std::string("not a trajectory GeoJSON: ") + e.what(), FieldKind::none);
    }
  }

  std::vector<double> t;
  t.reserve(rows.size());
  const double t0 = rows.front().t;  // plots run from the first trajectory row
  for (const auto& r : rows) t.push_back(r.t - t0);
  const std::string x_label = "t - t0 (s), t0 = " + fmt(t0, 3) + " s";

  // ---- Summary
  page.section("Summary");
  if (summary.is_null()) page.note("no summary.json in " + run_dir, rep.notes);
  else page.html(summary_tables(summary));

  // ---- Track
  page.section("Track (local east-north plane about the reference)");
  {
    Plot p;
    p.title = "track";
    p.x_label = "east (m)";
    p.y_label = "north (m)";
    p.equal_aspect = true;
    p.x_is_time = false;  // east against north: decimated here by stride
    p.height = 620;
    if (!track_ref.empty()) {
      PlotSeries s{"reference", "#222", {}, {}, PlotSeries::Style::Dashed};
      for (std::size_t i : stride_indices(track_ref.size(), kMaxTrackPoints)) {
        const auto& q = track_ref[i];
        const Eigen::Vector3d p_n = ned_of(q.lat_deg, q.lon_deg, q.alt_m);
        s.x.push_back(p_n.y());
        s.y.push_back(p_n.x());
      }
      p.series.push_back(std::move(s));
    }
    if (!track_fixes.empty()) {
      PlotSeries s{"GNSS fixes", "#ff7f0e", {}, {}, PlotSeries::Style::Dots};
      for (std::size_t i : stride_indices(track_fixes.size(), kMaxTrackPoints)) {
        const auto& g = track_fixes[i];
        const Eigen::Vector3d p_n = ned_of(g.lat_deg, g.lon_deg, g.alt_m);
        s.x.push_back(p_n.y());
        s.y.push_back(p_n.x());
      }
      p.series.push_back(std::move(s));
    }
    PlotSeries s{"fused", "#1f77b4", {}, {}, PlotSeries::Style::Line};
    for (std::size_t i : stride_indices(rows.size(), kMaxTrackPoints)) {
      s.x.push_back(rows[i].p_ned.y());
      s.y.push_back(rows[i].p_ned.x());
    }
    p.series.push_back(std::move(s));
    page.plot(p);
  }

  // ---- States with 3-sigma bands
  static const char* const kNed[3] = {"north", "east", "down"};
  static const char* const kVel[3] = {"vn", "ve", "vd"};
  static const char* const kRpy[3] = {"roll", "pitch", "yaw"};
  page.section("Position");
  state_plots(page, rows, t, x_label, "position", kNed, "m", [](const TrajectoryRow& r, int k) { return r.p_ned[k]; },
              [](const TrajectoryRow& r, int k) { return r.sigma_p[k]; });
  page.section("Velocity");
  state_plots(page, rows, t, x_label, "velocity", kVel, "m/s", [](const TrajectoryRow& r, int k) { return r.v_ned[k]; },
              [](const TrajectoryRow& r, int k) { return r.sigma_v[k]; });
  page.section("Attitude");
  state_plots(page, rows, t, x_label, "attitude", kRpy, "deg", [](const TrajectoryRow& r, int k) { return r.rpy_deg[k]; },
              [](const TrajectoryRow& r, int k) { return r.sigma_rpy_deg[k]; });

  // ---- Errors against the reference
  page.section("Error against the reference (truth.csv)");
  if (!have_data || data.truth.empty()) {
    if (have_data) page.note("the input dataset has no truth.csv: no errors", rep.notes);
    else page.html("<p class=\"note\">no reference (see above)</p>\n");
  } else {
    std::vector<double> te, yaw_err, yaw_sig;
    std::vector<double> err[3], sig[3];
    double h2 = 0, v2 = 0, hmax = 0;
    std::size_t n = 0;
    bool have_q = false;
    for (const auto& q : data.truth) {
      const double en = interp(rows, q.t, [](const TrajectoryRow& r) { return r.p_ned.x(); });
      if (!std::isfinite(en)) continue;
      const Eigen::Vector3d p_ref = ned_of(q.lat_deg, q.lon_deg, q.alt_m);
      te.push_back(q.t - t0);
      for (int k = 0; k < 3; ++k) {
        err[k].push_back(interp(rows, q.t, [k](const TrajectoryRow& r) { return r.p_ned[k]; }) - p_ref[k]);
        sig[k].push_back(interp(rows, q.t, [k](const TrajectoryRow& r) { return r.sigma_p[k]; }));
      }
      const double h = std::hypot(err[0].back(), err[1].back());
      if (std::isfinite(h)) {
        h2 += h * h;
        v2 += err[2].back() * err[2].back();
        hmax = std::max(hmax, h);
        ++n;
      }
      double ye = kNaN;
      if (q.q_nb.allFinite()) {
        have_q = true;
        const Eigen::Vector4d& qq = q.q_nb;  // w, x, y, z; yaw of the ZYX Euler angles
        const double yaw_ref = std::atan2(2 * (qq[0] * qq[3] + qq[1] * qq[2]), 1 - 2 * (qq[2] * qq[2] + qq[3] * qq[3])) / kDeg;
        // Interpolate the estimate's yaw across the -180/180 wrap.
        const double y0 = interp(rows, q.t, [&](const TrajectoryRow& r) { return wrap180(r.rpy_deg[2] - yaw_ref); });
        ye = std::isfinite(y0) ? wrap180(y0) : kNaN;
      }
      yaw_err.push_back(ye);
      yaw_sig.push_back(interp(rows, q.t, [](const TrajectoryRow& r) { return r.sigma_rpy_deg[2]; }));
    }
    if (n == 0) {
      page.note("truth.csv does not overlap the trajectory in time: no errors", rep.notes);
    } else {
      page.html("<p>" + std::to_string(n) + " reference epochs: horizontal RMS " + fmt(std::sqrt(h2 / n)) +
                " m, max " + fmt(hmax) + " m, vertical RMS " + fmt(std::sqrt(v2 / n)) + " m</p>\n");
      for (int k = 0; k < 3; ++k) {
        Plot p;
        p.title = std::string("position error ") + kNed[k] + " (m), estimate - reference";
        p.x_label = x_label;
        p.y_label = std::string(kNed[k]) + " error (m)";
        PlotBand b{"-/+ 3 sigma", kAxisColor[k], te, {}, {}};
        for (double s : sig[k]) {
          b.lo.push_back(-3 * s);
          b.hi.push_back(3 * s);
        }
        p.bands.push_back(std::move(b));
        p.series.push_back({"error", kAxisColor[k], te, err[k], PlotSeries::Style::Line});
        page.plot(p);
      }
      if (have_q) {
        Plot p;
        p.title = "yaw error (deg), estimate - reference";
        p.x_label = x_label;
        p.y_label = "yaw error (deg)";
        PlotBand b{"-/+ 3 sigma", kAxisColor[2], te, {}, {}};
        for (double s : yaw_sig) {
          b.lo.push_back(-3 * s);
          b.hi.push_back(3 * s);
        }
        p.bands.push_back(std::move(b));
        p.series.push_back({"error", kAxisColor[2], te, yaw_err, PlotSeries::Style::Line});
        page.plot(p);
      }
    }
  }

  // ---- Biases and field (extra columns)
  page.section("Estimated biases and geomagnetic field");
  if (!std::isfinite(rows.front().b_g.x()) && !std::isfinite(rows.back().b_g.x())) {
    page.note("trajectory.csv has no extra columns (output.extra_columns): no biases", rep.notes);
  } else {
    struct Extra {
      const char* title;
      const char* unit;
      const char* names[3];
      double scale;
      Eigen::Vector3d TrajectoryRow::*member;
    };
    const Extra extras[] = {{"gyro bias", "deg/h", {"x", "y", "z"}, 3600.0 / kDeg, &TrajectoryRow::b_g},
                            {"accelerometer bias", "m/s^2", {"x", "y", "z"}, 1.0, &TrajectoryRow::b_a},
                            {"geomagnetic field", "uT", {"north", "east", "down"}, 1.0, &TrajectoryRow::m_n},
                            {"magnetometer bias", "uT", {"x", "y", "z"}, 1.0, &TrajectoryRow::b_m}};
    for (const Extra& e : extras) {
      Plot p;
      p.title = std::string(e.title) + " (" + e.unit + ")";
      p.x_label = x_label;
      p.y_label = e.unit;
      for (int k = 0; k < 3; ++k) {
        PlotSeries s{e.names[k], kAxisColor[k], t, {}, PlotSeries::Style::Line};
        for (const auto& r : rows) s.y.push_back((r.*e.member)[k] * e.scale);
        p.series.push_back(std::move(s));
      }
      page.plot(p);
    }
  }

  // ---- Innovations
  page.section("Normalised innovations (NIS)");
  const fs::path innov_path = dir / "innovations.csv";
  if (!fs::exists(innov_path)) {
    page.note("no innovations.csv in " + run_dir, rep.notes);
  } else {
    const auto innov = read_innovations(innov_path.string());
    if (innov.empty()) page.html("<p class=\"note\">no GNSS or magnetometer updates</p>\n");
    for (const auto& [sensor, v] : innov) {
      std::vector<double> tf, nf, tg, ng;
      double sum = 0;
      int dof = 3;
      for (const auto& r : v) {
        (r.gated ? tg : tf).push_back(r.t - t0);
        (r.gated ? ng : nf).push_back(r.nis);
        if (!r.gated) sum += r.nis;
        dof = r.dof;
      }
      Plot p;
      p.title = sensor + ": NIS of " + std::to_string(tf.size()) + " fused (mean " +
                fmt(tf.empty() ? 0.0 : sum / static_cast<double>(tf.size()), 2) + ", expected " + std::to_string(dof) +
                ") and " + std::to_string(tg.size()) + " gated updates; dashed: chi-square 95 %";
      p.x_label = x_label;
      p.y_label = "NIS";
      p.log_y = true;
      p.h_lines.push_back(chi2_95(dof));
      PlotSeries f{"fused", "#1f77b4", {}, {}, PlotSeries::Style::Dots};
      decimate_min_max(tf, nf, 1500, f.x, f.y);
      p.series.push_back(std::move(f));
      PlotSeries g{"gated", "#d62728", {}, {}, PlotSeries::Style::Crosses};
      for (std::size_t i : stride_indices(tg.size(), 3000)) {
        g.x.push_back(tg[i]);
        g.y.push_back(ng[i]);
      }
      p.series.push_back(std::move(g));
      page.plot(p);
    }
  }

  std::string title = "imunav report: " + (data.info.name.empty() ? fs::path(run_dir).lexically_normal().filename().string()
                                                                 : data.info.name);
  rep.html = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + esc(title) +
             "</title>\n<style>\n"
             "body{font-family:sans-serif;margin:1em 2em;color:#222;max-width:960px}\n"
             "h2{border-bottom:1px solid #ccc;margin-top:1.6em}\n"
             "table{border-collapse:collapse;margin:0.5em 0;font-size:13px;display:block;overflow-x:auto}\n"
             "td,th{border:1px solid #ddd;padding:2px 6px;text-align:left}\n"
             "table.counts td{text-align:right}table.counts td:first-child{text-align:left}\n"
             "figure{margin:0.6em 0}\n"
             "svg.plot{font-family:sans-serif;font-size:11px;background:#fff}\n"
             "svg .title{font-size:13px;font-weight:bold}\n"
             "svg .frame{fill:none;stroke:#888}\nsvg .grid{stroke:#eee}\nsvg .tick text{fill:#444}\n"
             ".note{color:#8a5a00;background:#fff6e0;padding:4px 8px}\n"
             "</style>\n</head>\n<body>\n<h1>" +
             esc(title) + "</h1>\n<p>run directory: " + esc(run_dir) +
             (dataset.empty() ? std::string() : ", input: " + esc(dataset)) + ", " + std::to_string(rows.size()) +
             " trajectory rows, t " + fmt(rows.front().t, 3) + " .. " + fmt(rows.back().t, 3) + " s</p>\n" +
             page.body() + "</body>\n</html>\n";
  rep.plots = page.plots();
  return rep;
}

Report write_report(const std::string& run_dir, const std::string& out_path, const ReportOptions& options) {
  Report r = build_report(run_dir, options);
  write_file_atomic(out_path, r.html);
  return r;
}

}  // namespace imunav::analysis
