// fuse(): a dataset through the filter, step by step (setup.cpp, initial_alignment.cpp, then
// one pass in pass.cpp or the smoother in smoothing.cpp).
#include "imunav/engine/fuse.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <limits>
#include <stdexcept>
#include <string>
#include <system_error>

#include "imunav/base/error.hpp"
#include "imunav/engine/verdict.hpp"
#include "imunav/fusion/covariance_repair.hpp"
#include "gnss_correlation.hpp"
#include "gnss_latency.hpp"
#include "initial_alignment.hpp"
#include "mag_check.hpp"
#include "online_start.hpp"
#include "pass.hpp"
#include "platform_check.hpp"
#include "reference_pass.hpp"
#include "run_start.hpp"
#include "setup.hpp"
#include "smoothing.hpp"
#include "text.hpp"

namespace imunav::engine {
namespace {

// The correlation is estimated when asked for and not given.
bool estimates_correlation(const imunav::Config& c) {
  return c.gnss.estimate_correlation && c.gnss.correlation_noise_scale == 1.0;
}

// Receiver latency: every fix is the state at its stamp minus the offset. The updates are
// applied at their own times between IMU samples, so moving the stamps applies it exactly.
FuseSummary fuse_with_time_offset(const imunav::Dataset& data, const imunav::Config& config, const RowSink& sink,
                                  const Progress& progress) {
  imunav::Dataset shifted = data;
  const std::size_t dropped = apply_gnss_delays(shifted.gnss, config.gnss.time_offset_s, config.gnss.velocity_lag_s);
  imunav::Config c = config;
  c.gnss.time_offset_s = 0;
  c.gnss.velocity_lag_s = 0;
  c.gnss.estimate_time_offset = false;
  FuseSummary s = fuse(shifted, c, sink, progress);
  s.gnss_time_offset_s = config.gnss.time_offset_s;
  s.gnss_time_offset_estimate.status = "known";
  s.gnss_time_offset_estimate.reason = "gnss.time_offset_s / gnss.velocity_lag_s given";
  s.gnss_time_offset_estimate.velocity_lag_s = config.gnss.velocity_lag_s;
  s.gnss_time_offset_estimate.velocity_dropped = dropped;
  if (dropped > 0)
    s.warnings.push_back(std::to_string(dropped) + " GNSS fixes lost their velocity to gnss.velocity_lag_s " +
                         "(no velocity within 3 fix intervals on the lag's side to interpolate from)");
  return s;
}

// GNSS position errors possibly correlated over many fixes: estimated on the first ten minutes
// (gnss_correlation.hpp), then the whole recording fused with the position noise it asks for.
imunav::Config with_correlation(const imunav::Config& config, const GnssCorrelationEstimate& e) {
  imunav::Config c = config;
  c.gnss.estimate_correlation = false;
  if (e.status == "applied") c.gnss.correlation_noise_scale = e.noise_scale;
  return c;
}
void note_correlation(FuseSummary& s, const GnssCorrelationEstimate& e) {
  s.gnss_correlation_estimate = e;
  if (e.status == "applied") {
    char line[300];
    std::snprintf(line, sizeof line,
                  "GNSS position errors correlated over about %.1f s (fix-to-fix change ratio %.3f at %.2f s, %.3f at "
                  "%.2f s; 1 for independent errors): position noise x %.2f so that the fixes of one correlation time "
                  "count as about one (gnss.estimate_correlation)",
                  e.correlation_s, e.ratio[0], e.lag_s[0], e.ratio[1], e.lag_s[1], e.noise_scale);
    s.warnings.push_back(line);
  }
  s.run_time_s += e.run_time_s;
}
FuseSummary fuse_with_correlation(const imunav::Dataset& data, const imunav::Config& config,
                                  const GnssCorrelationEstimate& e, const RowSink& sink, const Progress& progress) {
  FuseSummary s = fuse(data, with_correlation(config, e), sink, progress);
  note_correlation(s, e);
  return s;
}
FuseSummary fuse_estimating_correlation(const imunav::Dataset& data, const imunav::Config& config, const RowSink& sink,
                                        const Progress& progress) {
  return fuse_with_correlation(data, config, estimate_gnss_correlation(data, config), sink, progress);
}

void warn_about_imu(FuseSummary& sum) {
  if (sum.imu.max_gap_s > 0.1)
    sum.warnings.push_back("IMU gap of " + number_text(sum.imu.max_gap_s) + " s after t = " +
                           number_text(sum.imu.max_gap_at_t, 10) + " (bridged by propagation)");
  if (sum.imu.saturated > 0)
    sum.warnings.push_back(std::to_string(sum.imu.saturated) +
                           " IMU samples at the sensor range (imu.saturation_*): the motion there is underestimated");
}

}  // namespace

FuseSummary count_inputs(const imunav::Dataset& data) {
  FuseSummary sum;
  const std::vector<imunav::ImuSample>& imu = data.imu;
  if (imu.size() < 2)
    throw InputError(data.dir, 0, "", "the IMU data (imu.csv) needs at least two samples", FieldKind::none);
  sum.imu.input = imu.size();
  sum.mag.input = data.mag.size();
  sum.gnss_position.input = data.gnss.size();
  for (const auto& g : data.gnss) sum.gnss_velocity.input += has_horizontal_velocity(g) ? 1 : 0;
  sum.warnings = data.warnings;
  sum.innovations.reserve(data.mag.size() + 2 * data.gnss.size());  // one per update (aids add more)
  return sum;
}

bool has_usable_gnss_inside_imu(const imunav::Dataset& data, const imunav::Config& config) {
  if (!config.gnss.enabled || data.imu.size() < 2) return false;
  return std::any_of(data.gnss.begin(), data.gnss.end(), [&](const imunav::GnssSample& g) {
    return gnss_usable(g, config.gnss) && g.t >= data.imu.front().t && g.t <= data.imu.back().t;
  });
}

imunav::Dataset gnss_window(const imunav::Dataset& data, const imunav::Config& config, double window_s,
                            double imu_margin_s) {
  double t_first = NAN;
  for (const auto& g : data.gnss)
    if (gnss_usable(g, config.gnss) && g.t >= data.imu.front().t) {
      t_first = g.t;
      break;
    }
  imunav::Dataset w;
  w.dir = data.dir;
  w.info = data.info;
  const double t_end = t_first + window_s;
  const double t_imu_end = t_end + imu_margin_s;
  for (const auto& s : data.imu)
    if (s.t <= t_imu_end) w.imu.push_back(s);
  for (const auto& m : data.mag)
    if (m.t <= t_imu_end) w.mag.push_back(m);
  for (const auto& g : data.gnss)
    if (g.t <= t_end) w.gnss.push_back(g);
  return w;
}

Setup start_run(const imunav::Dataset& data, const imunav::Config& config, FuseSummary& sum, InitialHeading& heading) {
  Setup su = make_setup(data, config, sum);
  // Initial alignment: leveling, then heading (possibly from a first pass to the in-motion
  // alignment), and the initial position.
  level(data, config, su, sum);
  heading = initial_heading(data, config, su, sum);
  initial_position(data, config, su, sum);
  align(data, config, su, sum, heading);
  // The magnetometer judge and the platform detection look at one GNSS-aided reference pass.
  const ReferencePass ref = run_reference_pass(data, config, su, sum, heading);
  judge_mag(data, config, su, sum, heading, ref);
  decide_platform(config, su, sum, ref);
  return su;
}

bool repair_covariance(Eigen::Matrix<double, 21, 21>& P, double floor) { return fusion::repair_covariance(P, floor); }

namespace {

// What a run has before its pass: the input counts, the setup and the initial alignment
// (start_run), and when it began.
struct Prepared {
  std::chrono::steady_clock::time_point wall_start;
  FuseSummary sum;
  InitialHeading heading;
  Setup su;
};

Prepared prepare_run(const imunav::Dataset& data, const imunav::Config& config) {
  Prepared p;
  p.wall_start = std::chrono::steady_clock::now();
  p.sum = count_inputs(data);
  if (config.gnss.correlation_noise_scale != 1.0) {  // given (fuse_with_correlation() puts its estimate here after)
    p.sum.gnss_correlation_estimate.status = "known";
    p.sum.gnss_correlation_estimate.reason = "gnss.correlation_noise_scale given";
    p.sum.gnss_correlation_estimate.noise_scale = config.gnss.correlation_noise_scale;
  }
  p.su = start_run(data, config, p.sum, p.heading);
  return p;
}

// The pass (or the smoother) over the whole recording, then the verdict.
FuseSummary finish_run(const imunav::Dataset& data, const imunav::Config& config, Prepared& p, const RowSink& sink,
                       const Progress& progress) {
  FuseSummary& sum = p.sum;
  const Setup& su = p.su;
  const InitialHeading& heading = p.heading;

  // The output as it leaves: what the verdict is judged from besides the counts.
  RunHealth health;
  health.t_begin = data.imu.front().t;
  health.t_end = data.imu.back().t;
  // Without a geodetic reference (no GNSS fix, none configured) the position is relative to the
  // start: lat, lon and alt are no value (empty cells in trajectory.csv), not coordinates near 0 N 0 E.
  const bool geodetic = has_geodetic_reference(sum);
  const RowSink judged_sink = [&](const imunav::TrajectoryRow& r) {
    const double sigma_h = std::hypot(r.sigma_p.x(), r.sigma_p.y());
    if (std::isfinite(sigma_h)) health.max_sigma_h_m = std::max(health.max_sigma_h_m, sigma_h);
    if (!(std::isfinite(r.t) && r.p_ned.allFinite() && r.v_ned.allFinite() && r.q_nb.allFinite() && std::isfinite(sigma_h)))
      ++health.nonfinite_cells;
    if (geodetic) return sink(r);
    imunav::TrajectoryRow relative = r;
    relative.lat = relative.lon = relative.alt = std::numeric_limits<double>::quiet_NaN();
    sink(relative);
  };
  const Alignment aligned = sum.alignment;
  if (config.smoother.enabled) {
    smooth(data, config, su, sum, heading, judged_sink, progress);
  } else if (config.forward_engine == "online") {
    // The online engine's forward pass, what firmware runs (online_pass.cpp), from this setup.
    online_pass(HostSetup{data, config, sum, su, heading}, sum, judged_sink, progress);
  } else if (config.imu.scale_factor_states) {
    PassOf<fusion::ScaleFactors> pass(data, config, su, sum);
    pass.run(heading, &judged_sink, progress, false);
    sum.scale_factors = scale_factor_estimate(pass.filter());
  } else {
    Pass(data, config, su, sum).run(heading, &judged_sink, progress, false);
  }
  // The second pass knows the heading from t0; keep what the alignment pass found.
  sum.alignment = aligned;

  warn_about_imu(sum);
  sum.verdict = judge_run(sum, health);
  if (progress) progress(1.0);
  sum.run_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - p.wall_start).count();
  return std::move(sum);
}

// Receiver latency unknown: estimated on the first window of the recording (gnss_latency.hpp),
// then the whole recording fused with the offset found, or with none. Fixes whose errors are
// correlated over many fixes weigh too much in the estimation's passes (its position-only search
// found 0.267 s for 0.15 s on a simulated drive with errors correlated over 20 s; 0.133 s with the
// noise raised): the correlation estimate (gnss_correlation.hpp) runs first, at offset 0, and its
// noise factor is used in the passes. It stands for the fuse when no delay is applied; otherwise
// the fuse estimates it again on the moved fixes.
FuseSummary fuse_estimating_time_offset(const imunav::Dataset& data, const imunav::Config& config, const RowSink& sink,
                                        const Progress& progress) {
  const auto wall_start = std::chrono::steady_clock::now();
  imunav::Config for_latency = config;
  GnssCorrelationEstimate pre;
  if (estimates_correlation(config)) {
    pre = estimate_gnss_correlation(data, config);
    if (pre.status == "applied") for_latency.gnss.correlation_noise_scale = pre.noise_scale;
    for_latency.gnss.estimate_correlation = false;
  }
  imunav::Config c = config;
  c.gnss.estimate_time_offset = false;
  // The run's start-up (alignment, reference pass) as it is when no delay is applied, the common
  // case: on a second thread while the latency is searched, used if no delay is (and discarded,
  // the start-up made again on the moved fixes, if one is).
  const imunav::Config undelayed = estimates_correlation(config) ? with_correlation(c, pre) : c;
  std::future<Prepared> start;
  if (config.second_thread) {
    try {
      start = std::async(std::launch::async, [&] { return prepare_run(data, undelayed); });
    } catch (const std::system_error&) {
      // no thread to be had: the start-up is made after the search, as with second_thread false
    }
  }
  GnssLatencyEstimate e;
  try {
    e = estimate_gnss_latency(data, for_latency);
  } catch (...) {
    if (start.valid()) start.wait();
    throw;
  }
  const bool applied = e.status == "applied";
  if (applied) c.gnss.time_offset_s = e.value_s;
  c.gnss.velocity_lag_s = e.velocity_lag_s;
  // Fixes left as they are: the correlation estimate made on them stands; moved, it is made again.
  const bool moved = applied || e.velocity_lag_s != 0;
  FuseSummary s;
  if (moved) {
    if (start.valid()) {
      start.wait();  // its result (or failure) belongs to fixes that are no longer the run's
    }
    s = fuse(data, c, sink, progress);
  } else {
    Prepared p = start.valid() ? start.get() : prepare_run(data, undelayed);
    s = finish_run(data, undelayed, p, sink, progress);
    if (estimates_correlation(config)) note_correlation(s, pre);
  }
  const std::size_t dropped = s.gnss_time_offset_estimate.velocity_dropped;
  s.gnss_time_offset_estimate = e;  // in place of what fuse_with_time_offset() said ("known")
  s.gnss_time_offset_estimate.velocity_dropped = dropped;
  char line[200];
  if (applied) {
    std::snprintf(line, sizeof line,
                  "GNSS receiver latency estimated and applied: fixes taken as %.3f s (+- %.3f) older than their "
                  "stamps (likelihood gain %.1f > %.1f; gnss.estimate_time_offset)",
                  e.value_s, e.sigma_s, e.nll_gain, e.threshold);
    s.warnings.push_back(line);
  }
  if (e.velocity_lag_s != 0) {
    std::snprintf(line, sizeof line,
                  "GNSS velocity lag estimated and applied: the velocity is %.3f s (+- %.3f) older than its stamp "
                  "against the IMU, %.3f s more than the position (gnss.velocity_lag_s)",
                  e.velocity_value_s, e.velocity_sigma_s, e.velocity_lag_s);
    s.warnings.push_back(line);
  }
  if (!applied && std::isfinite(e.nll_gain) && e.nll_gain > e.threshold) {
    std::snprintf(line, sizeof line, "GNSS receiver latency not applied: best offset %.3f s, %s", e.value_s,
                  e.reason.c_str());
    s.warnings.push_back(line);
  }
  // The whole of it: the correlation estimate, the search (the start-up beside it), the run.
  s.run_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return s;
}

}  // namespace

FuseSummary fuse(const imunav::Dataset& data, const imunav::Config& config, const RowSink& sink, const Progress& progress) {
  if (config.gnss.time_offset_s != 0 || config.gnss.velocity_lag_s != 0)
    return fuse_with_time_offset(data, config, sink, progress);
  if (config.gnss.estimate_time_offset) return fuse_estimating_time_offset(data, config, sink, progress);
  if (estimates_correlation(config)) return fuse_estimating_correlation(data, config, sink, progress);
  Prepared p = prepare_run(data, config);
  return finish_run(data, config, p, sink, progress);
}

}  // namespace imunav::engine
