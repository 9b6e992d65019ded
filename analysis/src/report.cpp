#include <imunav/analysis/report.hpp>

#include "report_page.hpp"
#include "report_trust.hpp"

#include <imunav/analysis/evaluate.hpp>
#include <imunav/io/run_csv.hpp>
#include <imunav/analysis/svg_plot.hpp>
#include <imunav/base/error.hpp>
#include <imunav/base/files.hpp>
#include <imunav/earth/earth.hpp>
#include <imunav/fusion/chi_square.hpp>
#include <imunav/io/dataset_reader.hpp>
#include <imunav/io/trajectory_writer.hpp>
#include <imunav/io/xml_escape.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <sstream>

namespace imunav::analysis {
namespace {

namespace fs = std::filesystem;
using detail::fmt;
using detail::Page;
constexpr double kDeg = M_PI / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMaxTrackPoints = 4000;  // per series of the east-north plot

const char* const kAxisColor[3] = {"#1f77b4", "#2ca02c", "#d62728"};
const char* const kNed[3] = {"north", "east", "down"};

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

std::vector<std::size_t> stride_indices(std::size_t n, std::size_t max) {
  std::vector<std::size_t> idx;
  const std::size_t every = n / std::max<std::size_t>(max, 1) + 1;
  for (std::size_t i = 0; i < n; i += every) idx.push_back(i);
  return idx;
}

// The local north-east-down position of a geodetic point in the frame of the run's p_ned
// column: summary.json's reference, else the first row's position.
using NedOf = std::function<Eigen::Vector3d(double lat_deg, double lon_deg, double alt_m)>;

NedOf run_frame(const std::vector<TrajectoryRow>& rows, const nlohmann::json& summary) {
  earth::Geodetic ref{rows.front().lat, rows.front().lon, rows.front().alt};
  Eigen::Vector3d ned_offset = rows.front().p_ned;
  if (summary.contains("reference") && summary["reference"].contains("lat_deg")) {
    ref = {summary["reference"]["lat_deg"].get<double>(), summary["reference"]["lon_deg"].get<double>(),
           summary["reference"]["alt_m"].get<double>()};
    ned_offset.setZero();
  }
  if (!ned_offset.allFinite()) ned_offset.setZero();
  return [frame = earth::LocalFrame(ref), ned_offset](double lat, double lon, double alt) -> Eigen::Vector3d {
    return frame.to_ned({lat, lon, alt}) + ned_offset;
  };
}

// The GNSS fixes and the reference track of trajectory.geojson (imunav fuse writes it, also for
// a device log).
void read_geojson_track(const fs::path& path, std::vector<GnssSample>& fixes, std::vector<TruthSample>& reference) {
  try {
    const nlohmann::json fc = nlohmann::json::parse(read_file(path.string()));
    for (const auto& f : fc.at("features")) {
      const std::string role = f.at("properties").value("role", "");
      const auto& c = f.at("geometry").at("coordinates");
      if (role == "gnss_fix") {
        GnssSample g;
        g.lon_deg = c.at(0).get<double>();
        g.lat_deg = c.at(1).get<double>();
        g.alt_m = c.size() > 2 ? c.at(2).get<double>() : 0.0;
        fixes.push_back(g);
      } else if (role == "reference") {
        for (const auto& q : c) {
          TruthSample r;
          r.lon_deg = q.at(0).get<double>();
          r.lat_deg = q.at(1).get<double>();
          r.alt_m = q.size() > 2 ? q.at(2).get<double>() : 0.0;
          reference.push_back(r);
        }
      }
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path.string(), 0, "", std::string("not a trajectory GeoJSON: ") + e.what(), FieldKind::none);
  }
}

// The track in the east-north plane of the run's frame: reference, GNSS fixes and the fused p_ned.
void track_plot(Page& page, const std::vector<TrajectoryRow>& rows, const std::vector<TruthSample>& reference,
                const std::vector<GnssSample>& fixes, const NedOf& ned_of) {
  Plot p;
  p.title = "track";
  p.x_label = "east (m)";
  p.y_label = "north (m)";
  p.equal_aspect = true;
  p.x_is_time = false;  // east against north: decimated here by stride
  p.height = 620;
  if (!reference.empty()) {
    PlotSeries s{"reference", "#222", {}, {}, PlotSeries::Style::Dashed};
    for (std::size_t i : stride_indices(reference.size(), kMaxTrackPoints)) {
      const auto& q = reference[i];
      const Eigen::Vector3d p_n = ned_of(q.lat_deg, q.lon_deg, q.alt_m);
      s.x.push_back(p_n.y());
      s.y.push_back(p_n.x());
    }
    p.series.push_back(std::move(s));
  }
  if (!fixes.empty()) {
    PlotSeries s{"GNSS fixes", "#ff7f0e", {}, {}, PlotSeries::Style::Dots};
    for (std::size_t i : stride_indices(fixes.size(), kMaxTrackPoints)) {
      const auto& g = fixes[i];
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

// An error against time with the -/+ 3 sigma band of the estimate about zero.
Plot error_plot(const std::string& title, const std::string& x_label, const std::string& y_label, const char* color,
                const std::vector<double>& t, const std::vector<double>& err, const std::vector<double>& sigma) {
  Plot p;
  p.title = title;
  p.x_label = x_label;
  p.y_label = y_label;
  PlotBand b{"-/+ 3 sigma", color, t, {}, {}};
  for (double s : sigma) {
    b.lo.push_back(-3 * s);
    b.hi.push_back(3 * s);
  }
  p.bands.push_back(std::move(b));
  p.series.push_back({"error", color, t, err, PlotSeries::Style::Line});
  return p;
}

// The errors against truth.csv as evaluate() scores them (trajectory interpolated to the
// reference epochs, local frame about the first one): the RMS line, north / east / down and yaw.
// With a GNSS lever arm, the same figures with the trajectory (the IMU's) moved to the antenna,
// where a receiver's own RTK reference is.
void error_plots(Page& page, std::vector<std::string>& notes, const std::vector<TrajectoryRow>& rows,
                 const std::vector<TruthSample>& truth, const Eigen::Vector3d& lever_arm_b, double t0,
                 const std::string& x_label) {
  std::vector<EpochError> epochs;
  const ErrorStats st = evaluate(rows, truth, &epochs);
  if (st.epochs == 0) {
    page.note("truth.csv does not overlap the trajectory in time: no errors", notes);
    return;
  }
  page.html("<p>" + std::to_string(st.epochs) + " reference epochs: horizontal RMS " + fmt(st.horizontal_rms_m) +
            " m, max " + fmt(st.horizontal_max_m) + " m, vertical RMS " + fmt(st.vertical_rms_m) + " m</p>\n");
  if (!lever_arm_b.isZero()) {
    const ErrorStats at = evaluate(rows, truth, nullptr, nullptr, lever_arm_b);
    page.html("<p>at the GNSS antenna (the trajectory is the IMU's, the lever arm " + fmt(lever_arm_b.norm()) +
              " m; a receiver's own RTK reference is there): horizontal RMS " + fmt(at.horizontal_rms_m) + " m, max " +
              fmt(at.horizontal_max_m) + " m, vertical RMS " + fmt(at.vertical_rms_m) + " m</p>\n");
  }
  std::vector<double> te, err, sig;
  for (const EpochError& e : epochs) te.push_back(e.t - t0);
  for (int k = 0; k < 3; ++k) {
    err.clear();
    sig.clear();
    for (const EpochError& e : epochs) {
      err.push_back(e.dp_n[k]);
      sig.push_back(interp(rows, e.t, [k](const TrajectoryRow& r) { return r.sigma_p[k]; }));
    }
    page.plot(error_plot(std::string("position error ") + kNed[k] + " (m), estimate - reference", x_label,
                         std::string(kNed[k]) + " error (m)", kAxisColor[k], te, err, sig));
  }
  if (std::none_of(epochs.begin(), epochs.end(), [](const EpochError& e) { return std::isfinite(e.yaw_deg); })) return;
  err.clear();
  sig.clear();
  for (const EpochError& e : epochs) {
    err.push_back(e.yaw_deg);
    sig.push_back(interp(rows, e.t, [](const TrajectoryRow& r) { return r.sigma_rpy_deg[2]; }));
  }
  page.plot(error_plot("yaw error (deg), estimate - reference", x_label, "yaw error (deg)", kAxisColor[2], te, err, sig));
}

// The extra columns of trajectory.csv: biases and the geomagnetic field against time.
void extra_plots(Page& page, const std::vector<TrajectoryRow>& rows, const std::vector<double>& t,
                 const std::string& x_label) {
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

// One NIS plot per sensor of innovations.csv: fused and gated updates, the chi-square 95 % line.
void innovation_plots(Page& page, const fs::path& innov_path, double t0, const std::string& x_label) {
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
    p.h_lines.push_back(fusion::chi_square_quantile(std::max(1, dof), 0.95));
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

  // What the track plot draws: the dataset's fixes and truth, else those of trajectory.geojson.
  std::vector<GnssSample> track_fixes = data.gnss;
  std::vector<TruthSample> track_ref = data.truth;
  const fs::path geojson_path = dir / "trajectory.geojson";
  const bool geodetic = detail::geodetic_reference(summary);
  if (!geodetic) {  // positions relative to the start: nothing geodetic can be drawn with them
    track_fixes.clear();
    track_ref.clear();
    page.note("no geodetic reference: the track plot shows the fused positions relative to the start only", rep.notes);
  } else if (!have_data && fs::exists(geojson_path)) {
    read_geojson_track(geojson_path, track_fixes, track_ref);
    page.note("the GNSS fixes and the reference of the track plot are those of trajectory.geojson", rep.notes);
  }

  std::vector<double> t;
  t.reserve(rows.size());
  const double t0 = rows.front().t;  // plots run from the first trajectory row
  for (const auto& r : rows) t.push_back(r.t - t0);
  const std::string x_label = "t - t0 (s), t0 = " + fmt(t0, 3) + " s";

  detail::trust_section(page, summary, rows, have_data ? &data : nullptr,
                        detail::read_run_times(run_dir, have_data ? &data : nullptr), t0, x_label);

  page.section("Summary");
  if (summary.is_null()) page.note("no summary.json in " + run_dir, rep.notes);
  else page.html(detail::summary_tables(summary));  // without the configuration: at the end

  page.section("Track (local east-north plane about the reference)");
  track_plot(page, rows, track_ref, track_fixes, run_frame(rows, summary));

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

  page.section("Error against the reference (truth.csv)");
  if (!geodetic) page.note(std::string("no errors: ") + kNoGeodeticReference, rep.notes);
  else if (!have_data) page.html("<p class=\"note\">no reference (see above)</p>\n");
  else if (data.truth.empty()) page.note("the input dataset has no truth.csv: no errors", rep.notes);
  else error_plots(page, rep.notes, rows, data.truth, data.info.gnss_lever_arm_b, t0, x_label);

  page.section("Estimated biases and geomagnetic field");
  if (!std::isfinite(rows.front().b_g.x()) && !std::isfinite(rows.back().b_g.x()))
    page.note("trajectory.csv has no extra columns (output.extra_columns): no biases", rep.notes);
  else
    extra_plots(page, rows, t, x_label);

  page.section("Normalised innovations (NIS)");
  const fs::path innov_path = dir / "innovations.csv";
  if (!fs::exists(innov_path)) page.note("no innovations.csv in " + run_dir, rep.notes);
  else innovation_plots(page, innov_path, t0, x_label);

  detail::reproduce_section(page, summary);

  const std::string title = "imunav report: " + (data.info.name.empty()
                                                     ? fs::path(run_dir).lexically_normal().filename().string()
                                                     : data.info.name);
  const std::string header = "run directory: " + io::xml_escape(run_dir) +
                             (dataset.empty() ? std::string() : ", input: " + io::xml_escape(dataset)) + ", " +
                             std::to_string(rows.size()) + " trajectory rows, t " + fmt(rows.front().t, 3) + " .. " +
                             fmt(rows.back().t, 3) + " s";
  rep.html = detail::html_document(title, header, page.body());
  rep.plots = page.plots();
  return rep;
}

Report write_report(const std::string& run_dir, const std::string& out_path, const ReportOptions& options) {
  Report r = build_report(run_dir, options);
  write_file_atomic(out_path, r.html);
  return r;
}

}  // namespace imunav::analysis
