// Platform detection on whole recordings, with the defaults of `imunav fuse`: the bundled real
// drive is a vehicle and its aid lowers the error; walkers get their steps in long outages only;
// a simulated drive with the IMU mounted askew gets its mounting back.
#include <cmath>

#include <gtest/gtest.h>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/fusion/rotation.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/sim/scenario.hpp"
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

}  // namespace
}  // namespace imunav
