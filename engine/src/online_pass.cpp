// fuse()'s forward pass through the online engine (online_start.hpp): the run, then what it did
// in the host pass's terms.
#include <algorithm>
#include <vector>

#include "imunav/engine/online_run.hpp"
#include "online_start.hpp"
#include "setup.hpp"

namespace imunav::engine {

void online_pass(const HostSetup& hs, FuseSummary& sum, const RowSink& sink, const Progress& progress) {
  const imunav::Dataset& data = hs.data;
  OnlineRunOptions opt;
  opt.host_setup = true;
  opt.filter_rows = true;
  opt.scale_factor_states = hs.config.imu.scale_factor_states;
  OnlineRunSummary o;
  run_online_checked(data, hs.config, opt, &hs, o, sink, progress);
  // From here on `sum` is written (it may be hs.sum).
  const online::Counts& c = o.counts;
  const OnlineNoteCounts& n = o.notes;
  auto updates = [](StreamCounts& to, const OnlineStreamNotes& from) {
    to.fused = from.fused;
    to.gated = from.gated;
    to.failed = from.failed;
    to.resets = from.resets;
    to.nis_sum = from.nis_sum;
    to.nll_sum = from.nll_sum;
  };
  // What never reached the filter, as the host pass counts it.
  const double t0 = data.imu.front().t, t1 = data.imu.back().t;
  const bool gnss_on = hs.config.gnss.enabled, mag_fused = o.config.use_mag != 0;
  std::size_t before = 0;  // pushed before the first IMU sample: the engine gives them up
  for (const imunav::GnssSample& g : data.gnss) {
    const bool vel = has_horizontal_velocity(g);
    before += gnss_on && g.t < t0 && gnss_usable(g, hs.config.gnss);
    std::size_t StreamCounts::*field = nullptr;
    if (g.t < t0 || g.t > t1) field = &StreamCounts::outside_imu;
    else if (!gnss_on) field = &StreamCounts::disabled;
    else if (!gnss_usable(g, hs.config.gnss)) field = &StreamCounts::below_min_fix;
    else if (vel && !hs.config.gnss.use_velocity) ++sum.gnss_velocity.disabled;
    if (!field) continue;
    ++(sum.gnss_position.*field);
    if (vel) ++(sum.gnss_velocity.*field);
  }
  for (const imunav::MagSample& m : data.mag) {
    before += mag_fused && m.t < t0;
    if (m.t < t0 || m.t > t1) ++sum.mag.outside_imu;
    else if (!mag_fused) ++sum.mag.disabled;
  }
  updates(sum.gnss_position, n.gnss_position);
  updates(sum.gnss_velocity, n.gnss_velocity);
  updates(sum.mag, n.mag);
  updates(sum.zupt, n.zupt);
  updates(sum.zaru, n.zaru);
  updates(sum.nhc, n.vehicle);
  updates(sum.steps, n.steps);
  // Fixes and magnetometer samples the engine took for its alignment (none after a seed).
  sum.gnss_position.before_alignment = c.alignment_only + c.while_leveling;
  // Judged off the model: the setup's spans, and the engine's own judge's suspensions.
  sum.mag.excluded = o.host_setup.mag_excluded + c.mag_suspended;
  if (mag_fused) {
    const std::size_t used = c.mag.fused + c.mag.gated + c.mag.refused + c.mag_suspended + c.mag.late + c.mag.dropped +
                             static_cast<std::size_t>(o.mag_pending);
    sum.mag.before_alignment = c.mag.received > used ? c.mag.received - used : 0;
  }
  for (StreamCounts* k : {&sum.zupt, &sum.zaru, &sum.nhc}) k->input = k->fused + k->gated + k->failed;
  sum.steps.input = c.steps;
  sum.steps.disabled = c.steps - (n.steps.fused + n.steps.gated + n.steps.failed);
  sum.still_periods = c.still_periods;
  sum.filter.covariance_repairs = n.covariance_repairs;
  sum.output_rows = o.rows;
  sum.scale_factors = o.scale_factors;
  // The IMU: every sample used; gaps from the engine's notes; saturation from the samples.
  sum.imu.used = c.imu_processed;
  sum.imu.gaps = c.imu_gaps;
  std::vector<FuseEvent> events = std::move(o.events);
  for (const FuseEvent& e : events)
    if (e.kind == EventKind::ImuGap && e.value > sum.imu.max_gap_s) {
      sum.imu.max_gap_s = e.value;
      sum.imu.max_gap_at_t = e.t;
    }
  for (const imunav::ImuSample& s : data.imu) {
    const double r = saturation_ratio(s, hs.config.imu);
    if (!(r >= 1.0)) continue;
    ++sum.imu.saturated;
    events.push_back({s.t, EventStream::Imu, EventKind::Saturated, r});
  }
  std::stable_sort(events.begin(), events.end(), [](const FuseEvent& a, const FuseEvent& b) { return a.t < b.t; });
  sum.events_dropped = o.events_dropped + (events.size() > kMaxEvents ? events.size() - kMaxEvents : 0);
  if (events.size() > kMaxEvents) events.resize(kMaxEvents);
  sum.events = std::move(events);
  sum.innovations = std::move(o.innovations);
  for (std::string& w : o.warnings) sum.warnings.push_back(std::move(w));
  // Those before the first IMU sample are counted outside_imu above.
  const std::size_t given_up = c.gnss_position.late + c.gnss_position.dropped + c.mag.late + c.mag.dropped;
  const std::size_t lost = given_up > before ? given_up - before : 0;
  if (lost > 0)
    sum.warnings.push_back(std::to_string(lost) + " GNSS fixes or magnetometer samples came too late for the online "
                           "engine's horizon or overflowed its queues (not fused)");
  if (!std::isfinite(o.first_navigating_t))
    sum.warnings.push_back("the heading never became known (not enough motion for the GNSS alignment)");
}

}  // namespace imunav::engine
