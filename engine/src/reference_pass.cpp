#include "reference_pass.hpp"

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
  pass.run(heading, nullptr, nullptr, false);
  ref.ran = true;
  return ref;
}

}  // namespace imunav::engine
