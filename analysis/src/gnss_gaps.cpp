#include <imunav/analysis/gnss_gaps.hpp>

#include <imunav/analysis/evaluate.hpp>
#include <imunav/earth/earth.hpp>

#include <algorithm>

namespace imunav::analysis {

std::vector<TimeWindow> find_gnss_gaps(const std::vector<double>& t, double t_end, double min_gap_s) {
  std::vector<TimeWindow> gaps;
  if (t.empty()) return gaps;
  std::vector<double> dt;
  for (std::size_t i = 1; i < t.size(); ++i) dt.push_back(t[i] - t[i - 1]);
  double median = 0;
  if (!dt.empty()) {
    std::vector<double> sorted = dt;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    median = sorted[sorted.size() / 2];
  }
  const double longer_than = std::max(min_gap_s, 3 * median);
  for (std::size_t i = 0; i < dt.size(); ++i)
    if (dt[i] > longer_than) gaps.push_back({t[i], t[i + 1]});
  if (t_end - t.back() > longer_than) gaps.push_back({t.back(), t_end});
  return gaps;
}

std::vector<GapAccuracy> gap_accuracy(const std::vector<TrajectoryRow>& rows, const std::vector<TruthSample>& truth,
                                      const std::vector<TimeWindow>& gaps) {
  std::vector<GapAccuracy> out;
  std::vector<EpochError> epochs;
  if (!gaps.empty()) evaluate(rows, truth, &epochs);
  for (const TimeWindow& w : gaps) {
    GapAccuracy a;
    a.gap = w;
    // An epoch is scored when the trajectory row after it is still inside the gap: the one just
    // before the closing fix is otherwise interpolated towards the corrected state after it.
    const auto inside = [&](double t) {
      const auto next = std::upper_bound(rows.begin(), rows.end(), t, [](double v, const TrajectoryRow& r) { return v < r.t; });
      return w.contains(t) && (next == rows.end() || next->t < w.t1);
    };
    for (const EpochError& e : epochs) {
      if (!inside(e.t)) continue;
      ++a.epochs;
      a.max_horizontal_m = std::isnan(a.max_horizontal_m) ? e.horizontal_m : std::max(a.max_horizontal_m, e.horizontal_m);
      a.end_horizontal_m = e.horizontal_m;
    }
    // The distance along the reference positions inside the gap (horizontal, in a frame about its first).
    const TruthSample* first = nullptr;
    Eigen::Vector3d last = Eigen::Vector3d::Zero();
    double distance = 0;
    earth::LocalFrame frame({0, 0, 0});
    for (const TruthSample& q : truth) {
      if (!w.contains(q.t)) continue;
      if (!first) {
        first = &q;
        frame = earth::LocalFrame({q.lat_deg, q.lon_deg, q.alt_m});
        continue;
      }
      const Eigen::Vector3d p = frame.to_ned({q.lat_deg, q.lon_deg, q.alt_m});
      distance += std::hypot(p.x() - last.x(), p.y() - last.y());
      last = p;
    }
    if (first) a.distance_m = distance;
    if (a.epochs > 0 && distance >= 1.0) a.drift_percent = 100.0 * a.end_horizontal_m / distance;
    out.push_back(a);
  }
  return out;
}

}  // namespace imunav::analysis
