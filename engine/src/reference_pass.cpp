#include "reference_pass.hpp"

#include <algorithm>
#include <cmath>

#include "checkpointed_pass.hpp"

namespace imunav::engine {
namespace {

// The track's attitude and velocity from the smoothed pass over the samples stepped so far: the
// forward pass's heading after a start in motion, in and after gaps, wanders by several of its
// sigmas (rtk-drive-a from its midpoint: 6-9 deg off for a minute with a sigma of 4 deg); the
// vehicle test reads the velocity's direction in the body, and the mounting estimate takes it
// whole. Where the forward pass had no heading yet the samples stay as they were (not used).
void smooth_track(CheckpointedPass& cp, ReferencePass& ref) {
  if (ref.track.empty()) return;
  std::vector<imunav::TrajectoryRow> rows;
  cp.smooth_back([&](const imunav::TrajectoryRow& r) { rows.push_back(r); }, {});
  if (rows.empty()) return;
  constexpr double kDeg = M_PI / 180.0;
  std::size_t j = 0;
  for (TrackSample& x : ref.track) {
    if (!x.heading_known) continue;
    while (j + 1 < rows.size() && std::abs(rows[j + 1].t - x.t) <= std::abs(rows[j].t - x.t)) ++j;
    const imunav::TrajectoryRow& r = rows[j];
    if (!(std::abs(r.t - x.t) < Pass::kTrackProbeInterval_s) || !r.q_nb.allFinite() || !r.v_ned.allFinite()) continue;
    x.q_nb = Eigen::Quaterniond(r.q_nb(0), r.q_nb(1), r.q_nb(2), r.q_nb(3)).normalized();
    x.v_n = r.v_ned;
    x.sigma_yaw = r.sigma_rpy_deg.z() * kDeg;
    x.sigma_v = std::sqrt(0.5 * (r.sigma_v.x() * r.sigma_v.x() + r.sigma_v.y() * r.sigma_v.y()));
    x.sigma_vd = r.sigma_v.z();
  }
  ref.track_smoothed = true;
}

// The platform detection or the mounting estimate reads the pass's track.
bool track_needed(const imunav::Config& config) {
  const bool configured = config.vehicle.enabled || config.walking.enabled;
  const bool detect = config.platform.detect && !configured;
  const bool mount = config.vehicle.enabled && config.vehicle.estimate_mount;
  return detect || mount;
}

}  // namespace

bool reference_pass_needed(const imunav::Config& config, const Setup& su) {
  const bool judge = su.mag_on && config.mag.judge;
  return judge || track_needed(config);
}

ReferencePass run_reference_pass(const imunav::Dataset& data, const imunav::Config& config, const Setup& su,
                                 const FuseSummary& sum, const InitialHeading& heading) {
  ReferencePass ref;
  if (!su.gnss_on || !heading.known || !reference_pass_needed(config, su)) return ref;
  ref.mag.reserve(data.mag.size());
  const double span = data.imu.back().t - data.imu.front().t;
  ref.track.reserve(static_cast<std::size_t>(std::max(0.0, span / Pass::kTrackProbeInterval_s)) + 2);
  // Rows at the track's interval, for the smoothed track.
  imunav::Config c = config;
  c.output.rate_hz = 1.0 / Pass::kTrackProbeInterval_s;
  c.output.at_times_s.clear();
  // It owes nothing to the magnetometer (recorded, not fused), nor to a configured aid: with the
  // vehicle's constraint the heading follows the mounting it is given, and the mounting estimated
  // from the track would be that one again.
  Setup s = su;
  s.mag_fuse = false;
  s.nhc_on = false;
  s.walk_on = false;
  FuseSummary scratch = sum;
  CheckpointedPass cp(data, c, s, scratch);
  Pass& pass = cp.pass();
  pass.probe_mag_into(&ref.mag);
  pass.probe_track_into(&ref.track);
  cp.begin(heading);
  // The track is smoothed when the detection or the mounting estimate reads it (not for the
  // judge alone): the forward pass keeps checkpoints until the track ends, then goes on alone.
  bool track_open = true, track_done = false;
  const bool smoothed_track = track_needed(config);
  // Enough evidence: the judge's and the detection's figures are medians and quantiles over the
  // moving part, which kReferenceMoving_s of motion with a good heading settles; the rest of a long
  // recording would only cost time (an hour's pass is most of a forward run).
  double moving_s = 0, t_probe = NAN, t_track_end = NAN;
  std::size_t probed = 0;
  const std::size_t n = data.imu.size();
  std::size_t k = 1;
  for (; k < n && moving_s < kReferenceMoving_s; ++k) {
    if (track_open && smoothed_track)
      cp.step(k);
    else
      pass.step(k);
    for (; probed < ref.track.size(); ++probed) {
      const TrackSample& x = ref.track[probed];
      if (x.heading_known && x.sigma_yaw < kReferenceMaxSigmaYaw_rad && x.v_n.head<2>().norm() > kReferenceMinSpeed_m_s &&
          std::isfinite(t_probe))
        moving_s += x.t - t_probe;
      t_probe = x.t;
      if (track_open && moving_s >= kReferenceTrackMoving_s) {
        t_track_end = x.t;  // the sample just stepped
        track_open = false;
      }
    }
    if (!track_open && smoothed_track && !track_done) {
      smooth_track(cp, ref);
      track_done = true;
    }
  }
  ref.t_end = data.imu[k - 1].t;
  ref.ran = true;
  if (std::isfinite(t_track_end))  // the platform's figures settle sooner than the judge's
    ref.track.erase(std::upper_bound(ref.track.begin(), ref.track.end(), t_track_end,
                                     [](double t, const TrackSample& x) { return t < x.t; }),
                    ref.track.end());
  else if (smoothed_track)
    smooth_track(cp, ref);  // the recording ended first
  return ref;
}

}  // namespace imunav::engine
