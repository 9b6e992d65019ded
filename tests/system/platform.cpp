// Platform detection on whole recordings, with the defaults of `imunav fuse`: the bundled real
// drive is a vehicle and its aid lowers the error; walkers get their steps in long outages only;
// a simulated drive with the IMU mounted askew gets its mounting back; the reference pass stops
// after ten minutes of motion.
#include <cmath>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/fusion/rotation.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/base/files.hpp"
#include "imunav/sim/simulate.hpp"
#include "support/matching_config.hpp"

namespace imunav {
namespace {

const std::string kRoot = IMUNAV_SOURCE_DIR;

struct PlatformRun {
  engine::FuseSummary summary;
  analysis::ErrorStats stats;
};

PlatformRun fuse(const imunav::Dataset& ds, const imunav::Config& c) {
  PlatformRun r;
  std::vector<imunav::TrajectoryRow> rows;
  r.summary = engine::fuse(ds, c, [&](const imunav::TrajectoryRow& row) { rows.push_back(row); });
  r.stats = analysis::evaluate(rows, ds.truth);
  return r;
}

TEST(PlatformRecordings, TheRealDriveIsAVehicleAndItsAidLowersTheError) {
  const imunav::Dataset ds = io::read_dataset(kRoot + "/examples/rtk-drive-a");
  for (const bool smooth : {false, true}) {
    imunav::Config c = io::default_config();
    c.smoother.enabled = smooth;
    const PlatformRun aided = fuse(ds, c);
    EXPECT_EQ(aided.summary.platform.mode, "vehicle") << aided.summary.platform.reason;
    EXPECT_EQ(aided.summary.platform.source, "detected");
    EXPECT_TRUE(aided.summary.platform.mount_estimated);
    EXPECT_GT(aided.summary.nhc.fused, 1000u);
    c.platform.detect = false;
    const PlatformRun plain = fuse(ds, c);
    EXPECT_EQ(plain.summary.nhc.input, 0u);
    std::printf("[ platform ] rtk-drive-a %s: horizontal RMS %.3f m detected vehicle, %.3f m without an aid\n",
                smooth ? "smoothed" : "forward ", aided.stats.horizontal_rms_m, plain.stats.horizontal_rms_m);
    EXPECT_LT(aided.stats.horizontal_rms_m, 0.95 * plain.stats.horizontal_rms_m);
  }
}

// The real drive as a device nobody configured would record it: no sensor_to_body, no lever arm,
// the IMU in its own axes (upside down and facing backwards in the car), and turned again about
// each axis. Its fixes have no velocity, and the course-over-ground alignment took the IMU's x
// axis as forward: 126 m horizontal RMS (a heading 180 deg off), 104-123 m turned. The start is
// at rest, so the fixes' displacement is now compared with the free-yaw frame's own since the
// last fix at rest, whatever the mounting: each run is a vehicle again, as good as configured.
TEST(PlatformRecordings, TheRealDriveRecordedInAnyMountingIsAsGoodAsConfigured) {
  const imunav::Dataset recorded = io::read_dataset(kRoot + "/examples/rtk-drive-a");
  imunav::Config c = io::default_config();
  c.smoother.enabled = false;
  const double configured = fuse(recorded, c).stats.horizontal_rms_m;
  const Eigen::Vector3d turns[] = {{0, 0, 0}, {90, 0, 0}, {0, 90, 0}, {0, 0, 90}};
  for (const Eigen::Vector3d& rpy : turns) {
    imunav::Dataset ds = recorded;
    // Sensor axes s' turned by R from the recorded ones: v_s' = R^T v_s.
    const Eigen::Matrix3d R = fusion::quat_from_euler(rpy.x() * M_PI / 180, rpy.y() * M_PI / 180, rpy.z() * M_PI / 180).toRotationMatrix();
    for (imunav::ImuSample& m : ds.imu) {
      m.f_s = R.transpose() * m.f_s;
      m.w_s = R.transpose() * m.w_s;
    }
    ds.info.R_body_sensor.setIdentity();
    ds.info.gnss_lever_arm_b.setZero();
    const PlatformRun r = fuse(ds, c);
    std::printf("[ platform ] rtk-drive-a unconfigured, IMU turned (%.0f, %.0f, %.0f) deg: forward horizontal RMS %.3f m "
                "(configured %.3f m), %s\n",
                rpy.x(), rpy.y(), rpy.z(), r.stats.horizontal_rms_m, configured, r.summary.platform.mode.c_str());
    EXPECT_EQ(r.summary.platform.mode, "vehicle") << r.summary.platform.reason;
    EXPECT_EQ(r.summary.alignment.course_method, "displacement");
    EXPECT_LT(r.stats.horizontal_rms_m, 1.1 * configured);
  }
}

// The walker's step update waits for an outage longer than the IMU bridges by itself: the bundled
// real walk (full-rate RTK-grade fixes) keeps its accuracy, and the simulated indoor walk (a
// 151 s GNSS gap) is bridged.
TEST(PlatformRecordings, AWalkerGetsItsStepsOnlyInALongOutage) {
  const imunav::Dataset walk = io::read_dataset(kRoot + "/examples/rtk-walk");
  imunav::Config c = io::default_config();
  c.smoother.enabled = false;
  const PlatformRun r = fuse(walk, c);
  EXPECT_EQ(r.summary.platform.mode, "walking") << r.summary.platform.reason;
  EXPECT_NEAR(r.summary.platform.cadence_hz, 2.0, 0.3);
  EXPECT_GT(r.summary.steps.input, 100u);
  EXPECT_EQ(r.summary.steps.fused, 0u);  // no outage
  c.platform.detect = false;
  EXPECT_LT(r.stats.horizontal_rms_m, 1.1 * fuse(walk, c).stats.horizontal_rms_m);

  const sim::Scenario sc = sim::load_scenario(kRoot + "/configs/scenarios/walk-indoors.json");
  const imunav::Dataset indoor = sim::simulate(sc, 1);
  imunav::Config d = io::default_config();
  d.smoother.enabled = false;
  const PlatformRun aided = fuse(indoor, d);
  ASSERT_EQ(aided.summary.platform.mode, "walking") << aided.summary.platform.reason;
  EXPECT_GT(aided.summary.steps.fused, 100u);
  d.platform.detect = false;
  const PlatformRun plain = fuse(indoor, d);
  std::printf("[ platform ] walk-indoors forward: horizontal RMS %.2f m detected walker, %.2f m without an aid\n",
              aided.stats.horizontal_rms_m, plain.stats.horizontal_rms_m);
  EXPECT_LT(aided.stats.horizontal_rms_m, 0.1 * plain.stats.horizontal_rms_m);
}

TEST(PlatformRecordings, ASimulatedDriveWithTheImuMountedAskewGetsItsMountingBack) {
  imunav::Dataset ds = io::read_dataset(kRoot + "/examples/sim-drive");
  // The IMU's axes turned 6 deg in yaw and 2 deg in pitch against the car: the samples in the
  // new axes are R_sb f, the dataset still says sensor = body.
  const Eigen::Matrix3d C_vb = fusion::quat_from_euler(0.0, 2 * M_PI / 180, 6 * M_PI / 180).toRotationMatrix();
  for (imunav::ImuSample& s : ds.imu) {
    s.f_s = C_vb.transpose() * s.f_s;
    s.w_s = C_vb.transpose() * s.w_s;
  }
  for (imunav::MagSample& m : ds.mag) m.m_s = C_vb.transpose() * m.m_s;
  imunav::Config c = io::default_config();
  c.smoother.enabled = false;
  const PlatformRun r = fuse(ds, c);
  ASSERT_EQ(r.summary.platform.mode, "vehicle") << r.summary.platform.reason;
  EXPECT_NEAR(r.summary.platform.mount_rpy_deg.y(), 2.0, 0.5);
  EXPECT_NEAR(r.summary.platform.mount_rpy_deg.z(), 6.0, 0.5);
  // Without the estimate the constraint holds the wrong axis: worse than with it.
  c.vehicle.estimate_mount = false;
  const PlatformRun fixed = fuse(ds, c);
  std::printf("[ platform ] sim-drive, IMU 6 deg / 2 deg askew: mounting %.2f / %.2f deg, horizontal RMS %.3f m "
              "(%.3f m with the mounting taken as 0)\n", r.summary.platform.mount_rpy_deg.z(),
              r.summary.platform.mount_rpy_deg.y(), r.stats.horizontal_rms_m, fixed.stats.horizontal_rms_m);
  EXPECT_LT(r.stats.horizontal_rms_m, fixed.stats.horizontal_rms_m);
}

// The judge's and the detection's reference pass looks at the start of a long recording only:
// ten minutes of motion, then it stops; a shorter drive is looked at to its end. The decisions
// are those of the whole drive (a vehicle, its mounting near 0).
TEST(PlatformRecordings, TheReferencePassStopsAfterTenMinutesOfMotion) {
  const std::string path = kRoot + "/configs/scenarios/car-drive-short.json";
  nlohmann::json j = nlohmann::json::parse(read_file(path));
  // Twelve minutes of town driving: 50 s straight, then a 90 deg turn, left and right in turn.
  nlohmann::json segments = nlohmann::json::parse(
      R"([{"hold": {"duration_s": 10}}, {"accelerate": {"to_speed_mps": 15, "duration_s": 8}}])");
  for (int i = 0; i < 12; ++i) {
    segments.push_back({{"cruise", {{"duration_s", 50}}}});
    segments.push_back({{"turn", {{"radius_m", i % 2 ? -80 : 80}, {"angle_deg", 90}, {"roll_deg", i % 2 ? 1 : -1}}}});
  }
  segments.push_back(nlohmann::json::parse(R"({"stop": {"duration_s": 8}})"));
  segments.push_back(nlohmann::json::parse(R"({"hold": {"duration_s": 10}})"));
  j["segments"] = segments;
  j["gnss"].erase("outages");
  j["imu"]["rate_hz"] = 50;
  j["truth_rate_hz"] = 1;
  const imunav::Dataset ds = sim::simulate(sim::scenario_from_json(j, path, sim::scenario_preset_dirs(path)), 1);
  imunav::Config c = io::default_config();
  c.smoother.enabled = false;
  c.output.rate_hz = 1;
  const PlatformRun r = fuse(ds, c);
  const engine::PlatformDecision& p = r.summary.platform;
  ASSERT_EQ(p.mode, "vehicle") << p.reason;
  // Motion from about t = 12 s (above 0.5 m/s, the heading aligned): stopped ten minutes later.
  EXPECT_GT(p.reference_end_t, 610.0);
  EXPECT_LT(p.reference_end_t, 640.0);
  EXPECT_LT(p.reference_end_t, ds.imu.back().t - 100);
  EXPECT_LT(std::abs(p.mount_rpy_deg.z()), 0.5);
  EXPECT_LT(r.stats.horizontal_rms_m, 2.0);

  const imunav::Dataset short_drive = io::read_dataset(kRoot + "/examples/sim-drive");
  const PlatformRun s = fuse(short_drive, c);
  EXPECT_EQ(s.summary.platform.reference_end_t, short_drive.imu.back().t);
}

}  // namespace
}  // namespace imunav
