#include "report_trust.hpp"

#include <imunav/analysis/evaluate.hpp>
#include <imunav/analysis/gnss_gaps.hpp>
#include <imunav/analysis/svg_plot.hpp>
#include <imunav/io/run_csv.hpp>
#include <imunav/io/xml_escape.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace imunav::analysis::detail {
namespace {

namespace fs = std::filesystem;
using io::xml_escape;

constexpr std::size_t kMaxGapRows = 40;  // a recording with more gaps: the first ones and a count

double sigma_h(const TrajectoryRow& r) { return std::hypot(r.sigma_p.x(), r.sigma_p.y()); }

// The horizontal 1-sigma of the last row at or before t.
double sigma_h_at(const std::vector<TrajectoryRow>& rows, double t) {
  const auto it = std::upper_bound(rows.begin(), rows.end(), t, [](double v, const TrajectoryRow& r) { return v < r.t; });
  return it == rows.begin() ? NAN : sigma_h(*(it - 1));
}

std::string cell(double v, int prec = 2) { return "<td>" + (std::isfinite(v) ? fmt(v, prec) : std::string("-")) + "</td>"; }

std::string verdict_html(const nlohmann::json& summary) {
  std::string h;
  const nlohmann::json* verdict = summary.is_object() && summary.contains("verdict") ? &summary["verdict"] : nullptr;
  if (!(verdict && verdict->contains("status") && (*verdict)["status"].is_string()))
    return "<p class=\"verdict\">verdict: not available (summary.json has none)</p>\n";
  const std::string status = (*verdict)["status"].get<std::string>();
  h += "<p class=\"verdict verdict-" + xml_escape(status) + "\">verdict: <b>" + xml_escape(status) + "</b>";
  h += status == "ok" ? " (nothing the filter counted speaks against the result)</p>\n" : "</p>\n";
  if (verdict->contains("reasons") && (*verdict)["reasons"].is_array() && !(*verdict)["reasons"].empty()) {
    h += "<ul>\n";
    for (const auto& r : (*verdict)["reasons"]) h += "<li>" + xml_escape(r.is_string() ? r.get<std::string>() : r.dump()) + "</li>\n";
    h += "</ul>\n";
  }
  return h;
}

// The accuracy line; true when errors against the reference can be computed.
bool accuracy_html(std::string& h, const nlohmann::json& summary, const std::vector<TrajectoryRow>& rows,
                   const Dataset* data) {
  if (!geodetic_reference(summary)) {
    h += "<p>accuracy against the reference: not available (" + std::string(kNoGeodeticReference) + ")</p>\n";
    return false;
  }
  if (!data || data->truth.empty()) {
    h += "<p>accuracy against the reference: not available (no truth.csv)</p>\n";
    return false;
  }
  const ErrorStats st = evaluate(rows, data->truth);
  if (st.epochs == 0) {
    h += "<p>accuracy against the reference: not available (truth.csv does not overlap the trajectory)</p>\n";
    return false;
  }
  h += "<p>accuracy against the reference (" + std::to_string(st.epochs) + " epochs): horizontal RMS " +
       fmt(st.horizontal_rms_m) + " m, 95 % " + fmt(st.horizontal_p95_m) + " m, max " + fmt(st.horizontal_max_m) +
       " m; vertical RMS " + fmt(st.vertical_rms_m) + " m</p>\n";
  return true;
}

// One row per GNSS gap: where it starts, how long it is, the errors in it (with a reference) and
// the horizontal 1-sigma at its end.
std::string gaps_html(const std::vector<TimeWindow>& gaps, const std::vector<GapAccuracy>& acc,
                      const std::vector<TrajectoryRow>& rows, double t0, bool with_errors) {
  std::string h = "<table class=\"gaps\"><tr><th>gap start (s)</th><th>length (s)</th>";
  if (with_errors)
    h += "<th>max horizontal error (m)</th><th>horizontal error at the end (m)</th><th>distance travelled (m)</th>"
         "<th>drift (% of distance)</th>";
  h += "<th>horizontal 1-sigma at the end (m)</th></tr>\n";
  for (std::size_t i = 0; i < gaps.size() && i < kMaxGapRows; ++i) {
    h += "<tr>" + cell(gaps[i].t0 - t0, 1) + cell(gaps[i].length(), 1);
    if (with_errors) {
      const GapAccuracy& a = acc[i];
      h += cell(a.max_horizontal_m) + cell(a.end_horizontal_m) + cell(a.distance_m, 1) + cell(a.drift_percent, 1);
    }
    h += cell(sigma_h_at(rows, gaps[i].t1)) + "</tr>\n";
  }
  h += "</table>\n";
  if (gaps.size() > kMaxGapRows)
    h += "<p>... and " + std::to_string(gaps.size() - kMaxGapRows) + " more gaps (the first " +
         std::to_string(kMaxGapRows) + " are listed)</p>\n";
  return h;
}

// The horizontal error (or only the 1-sigma) against time, gaps shaded, gated updates and resets marked.
Plot horizontal_plot(const std::vector<TrajectoryRow>& rows, const std::vector<EpochError>& epochs,
                     const std::vector<TimeWindow>& gaps, const RunTimes& times, double t0, const std::string& x_label) {
  Plot p;
  const bool errors = !epochs.empty();
  p.title = errors ? "horizontal error against the reference (m), and 3 x the horizontal 1-sigma"
                   : "horizontal 1-sigma (m): no reference to score against";
  p.note = "shaded: GNSS gaps; red ticks: gated updates; purple lines: divergence resets";
  p.x_label = x_label;
  p.y_label = errors ? "horizontal error (m)" : "1-sigma (m)";
  p.height = 280;
  PlotSpans spans{"GNSS gap", "#ffbf60", {}, {}};
  for (const TimeWindow& w : gaps) {
    spans.x0.push_back(w.t0 - t0);
    spans.x1.push_back(w.t1 - t0);
  }
  p.spans.push_back(std::move(spans));
  PlotSeries sig{errors ? "3 sigma" : "1 sigma", "#7f7f7f", {}, {}, errors ? PlotSeries::Style::Dashed : PlotSeries::Style::Line};
  for (const TrajectoryRow& r : rows) {
    sig.x.push_back(r.t - t0);
    sig.y.push_back((errors ? 3 : 1) * sigma_h(r));
  }
  p.series.push_back(std::move(sig));
  if (errors) {
    PlotSeries e{"error", "#1f77b4", {}, {}, PlotSeries::Style::Line};
    for (const EpochError& ee : epochs) {
      e.x.push_back(ee.t - t0);
      e.y.push_back(ee.horizontal_m);
    }
    p.series.push_back(std::move(e));
  }
  PlotMarks gated{"gated", "#d62728", {}, 10};
  for (double t : times.gated) gated.x.push_back(t - t0);
  PlotMarks resets{"reset", "#9467bd", {}, 0};
  for (double t : times.resets) resets.x.push_back(t - t0);
  p.marks.push_back(std::move(gated));
  p.marks.push_back(std::move(resets));
  return p;
}

}  // namespace

bool geodetic_reference(const nlohmann::json& summary) {
  return !(summary.is_object() && summary.contains("reference") && summary["reference"].is_object() &&
           summary["reference"].value("source", "") == "none");
}

RunTimes read_run_times(const std::string& run_dir, const Dataset* data) {
  RunTimes r;
  const fs::path dir(run_dir);
  if (fs::exists(dir / "innovations.csv")) {
    r.have_innovations = true;
    for (const io::Innovation& v : io::read_innovations_csv((dir / "innovations.csv").string())) {
      if (v.gated) r.gated.push_back(v.t);
      else if (v.stream == io::EventStream::GnssPosition) r.gnss_fused.push_back(v.t);
    }
  } else if (data) {
    for (const GnssSample& g : data->gnss) r.gnss_fused.push_back(g.t);
  }
  if (fs::exists(dir / "events.csv"))
    for (const io::FuseEvent& e : io::read_events_csv((dir / "events.csv").string()))
      if (e.kind == io::EventKind::Reset) r.resets.push_back(e.t);
  for (auto* v : {&r.gnss_fused, &r.gated, &r.resets}) std::sort(v->begin(), v->end());
  return r;
}

void trust_section(Page& page, const nlohmann::json& summary, const std::vector<TrajectoryRow>& rows,
                   const Dataset* data, const RunTimes& times, double t0, const std::string& x_label) {
  page.section("Can I trust this run?");
  std::string h = verdict_html(summary);
  const bool scored = accuracy_html(h, summary, rows, data);
  const std::vector<TimeWindow> gaps = find_gnss_gaps(times.gnss_fused, rows.back().t);
  if (times.gnss_fused.empty()) {
    h += "<p>GNSS gaps: no GNSS position was fused</p>\n";
  } else if (gaps.empty()) {
    h += "<p>GNSS gaps: none longer than 3 s</p>\n";
  } else {
    h += "<p>accuracy per GNSS gap (" + std::to_string(gaps.size()) + " without a fused GNSS position" +
         (scored ? "" : "; no errors: no reference to score against") + "); drift: the error at the gap's end in % of "
         "the distance travelled in it</p>\n";
    h += gaps_html(gaps, scored ? gap_accuracy(rows, data->truth, gaps) : std::vector<GapAccuracy>{}, rows, t0, scored);
  }
  page.html(h);
  std::vector<EpochError> epochs;
  if (scored) evaluate(rows, data->truth, &epochs);
  page.plot(horizontal_plot(rows, epochs, gaps, times, t0, x_label));
  h.clear();
  const nlohmann::json* warnings = summary.is_object() && summary.contains("warnings") ? &summary["warnings"] : nullptr;
  if (warnings && warnings->is_array() && !warnings->empty()) {
    h += "<p>warnings:</p>\n<ul>\n";
    for (const auto& w : *warnings) h += "<li>" + xml_escape(w.is_string() ? w.get<std::string>() : w.dump()) + "</li>\n";
    h += "</ul>\n";
  } else {
    h += "<p>warnings: none</p>\n";
  }
  page.html(h);
}

}  // namespace imunav::analysis::detail
