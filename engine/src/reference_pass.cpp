#include "reference_pass.hpp"

#include <cmath>

namespace imunav::engine {

bool reference_pass_needed(const imunav::Config& config, const Setup& su) {
  const bool judge = su.mag_on && config.mag.judge;
  const bool configured = config.vehicle.enabled || config.walking.enabled;
  const bool detect = config.platform.detect && !configured;
  const bool mount = config.vehicle.enabled && config.vehicle.estimate_mount;
  return judge || detect || mount;
}

ReferencePass run_reference_pass(const imunav::Dataset& data, const imunav::Config& config, const Setup& su,
                                 const FuseSummary& sum, const InitialHeading& heading) {
  ReferencePass ref;
  if (!su.gnss_on || !heading.known || !reference_pass_needed(config, su)) return ref;
  ref.mag.reserve(data.mag.size());
  const double span = data.imu.back().t - data.imu.front().t;
  ref.track.reserve(static_cast<std::size_t>(std::max(0.0, span / Pass::kTrackProbeInterval_s)) + 2);
  FuseSummary scratch = sum;
  Pass pass(data, config, su, scratch);
  pass.probe_mag_into(&ref.mag);
  pass.probe_track_into(&ref.track);
  pass.begin(heading, nullptr);
  // Enough evidence: the judge's and the detection's figures are medians and quantiles over the
  // moving part, which kReferenceMoving_s of motion with a good heading settles; the rest of a long
  // recording would only cost time (an hour's pass is most of a forward run).
  double moving_s = 0, t_probe = NAN;
  std::size_t probed = 0;
  const std::size_t n = data.imu.size();
  std::size_t k = 1;
  for (; k < n && moving_s < kReferenceMoving_s; ++k) {
    pass.step(k);
    for (; probed < ref.track.size(); ++probed) {
      const TrackSample& s = ref.track[probed];
      if (s.heading_known && s.sigma_yaw < kReferenceMaxSigmaYaw_rad && s.v_n.head<2>().norm() > kReferenceMinSpeed_m_s &&
          std::isfinite(t_probe))
        moving_s += s.t - t_probe;
      t_probe = s.t;
    }
  }
  ref.t_end = data.imu[k - 1].t;
  ref.ran = true;
  return ref;
}

}  // namespace imunav::engine
