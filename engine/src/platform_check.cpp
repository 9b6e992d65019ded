#include "platform_check.hpp"

#include <cstdio>
#include <string>
#include <vector>

namespace imunav::engine {
namespace {

std::string mount_text(const Eigen::Vector3d& rpy) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "roll %.1f, pitch %.1f, yaw %.1f deg", rpy.x(), rpy.y(), rpy.z());
  return buf;
}

}  // namespace

void decide_platform(const imunav::Config& config, Setup& su, FuseSummary& sum, const ReferencePass& ref) {
  const bool vehicle_set = config.vehicle.enabled, walking_set = config.walking.enabled;
  const bool configured = vehicle_set || walking_set;
  PlatformDecision& d = sum.platform;
  if (!configured && !config.platform.detect) {
    d.source = "off";
    d.reason = "platform.detect is false: no aid";
    return;
  }
  const double g0 = sum.gravity_m_s2;
  // The detections a configured walking aid has already made, else made here (and handed on to
  // the aid the decision switches on, not made again).
  MotionDetections m;
  if (su.walk_on) {
    m.still = su.still_det;
    m.steps = su.steps;
  } else {
    m = detect_motion(config, g0, su);
  }
  std::vector<double> t(su.imu->size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = (*su.imu)[i].t;
  d = detect_platform(ref.ran ? ref.track : std::vector<TrackSample>{}, m.steps, t, m.still.still, config.platform);
  d.reference_end_t = ref.ran ? ref.t_end : NAN;
  d.reference_smoothed = ref.ran && ref.track_smoothed;
  const std::string detected = d.detected;
  if (configured) {
    d.mode = vehicle_set ? "vehicle" : "walking";
    d.source = "configured";
    d.reason = std::string("configured (") + (vehicle_set ? "vehicle" : "walking") + ".enabled); the detection says: " + d.reason;
  } else if (d.mode != "none") {
    enable_motion_aids(config, g0, d.mode == "vehicle", d.mode == "walking", su, &m);
    if (d.mode == "walking") su.walk_min_gnss_gap_s = config.platform.walking_gnss_gap_s;
  }
  // The mounting: the forward axis the reference pass found, where the data looked like a vehicle.
  d.mount_rpy_deg = config.vehicle.mount_rpy_deg;
  if (d.mode == "vehicle" && config.vehicle.estimate_mount && detected == "vehicle") {
    d.mount_rpy_deg = mount_from_forward_axis(d.forward_b);
    d.mount_rpy_deg.x() = config.vehicle.mount_rpy_deg.x();
    d.mount_estimated = true;
    const Eigen::Vector3d& rpy = d.mount_rpy_deg;
    su.C_vb = fusion::quat_from_euler(rpy.x() * kDeg, rpy.y() * kDeg, rpy.z() * kDeg).toRotationMatrix();
  } else if (d.mode == "vehicle" && vehicle_set && config.vehicle.estimate_mount) {
    sum.warnings.push_back("vehicle mode: the mounting could not be estimated (" + (ref.ran ? std::string("the recording does not look like a land vehicle's") : std::string("no GNSS-aided reference pass")) + "): vehicle.mount_rpy_deg (" + mount_text(d.mount_rpy_deg) + ") is used");
  }
}

}  // namespace imunav::engine
