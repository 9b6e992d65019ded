// A consumer gyro's zero-rate offset in the still detection (online/still_detector.hpp, the
// host's engine/src/motion_aids.cpp): the rate is tested after the offset is taken out.
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/online_run.hpp"
#include "imunav/sim/simulate.hpp"
#include "support/consumer_drive.hpp"

namespace {

using namespace imunav;
using nlohmann::json;
using imunav::test::consumer_drive;
using imunav::test::horizontal_rms;

// A consumer gyro whose zero-rate offset is 4 deg/s (the MPU-6050's datasheet allows 20): the
// still detection must take the offset out, or the car is never still (no ZUPT, no ZARU, the
// platform test calls it a hovering drone) and the online engine never learns the yaw gyro's
// offset while it stands. The same drive with and without the offset must come out alike.
TEST(GyroZeroRateOffset, AFewDegreesPerSecondDoNotHideTheStops) {
  const json base = {{"preset", "mpu6050"}, {"rate_hz", 200}, {"gyro_turn_on_bias", 0.0}};
  json offset = base;
  offset["gyro_bias"] = {0.01, -0.02, 0.07};  // rad/s: 0.6, -1.1, 4.0 deg/s
  const imunav::Dataset clean = sim::simulate(consumer_drive(base), 3), biased = sim::simulate(consumer_drive(offset), 3);
  engine::FuseSummary s0, s1;
  const double e0 = horizontal_rms(clean, false, &s0), e1 = horizontal_rms(biased, false, &s1);
  imunav::Config c = io::default_config();
  c.vehicle.enabled = true;
  auto online_rms = [&](const imunav::Dataset& d) {
    std::vector<imunav::TrajectoryRow> rows;
    engine::run_online(d, c, {}, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
    return analysis::evaluate(rows, d.truth).horizontal_rms_m;
  };
  const double o0 = online_rms(clean), o1 = online_rms(biased);
  std::printf("[ gyro offset ] batch forward %.3f / %.3f m (platform %s / %s, ZUPTs %zu / %zu); online --vehicle %.3f / "
              "%.3f m (without / with the offset)\n",
              e0, e1, s0.platform.mode.c_str(), s1.platform.mode.c_str(), s0.zupt.fused, s1.zupt.fused, o0, o1);
  EXPECT_TRUE(s1.alignment.still);
  EXPECT_EQ(s1.platform.mode, "vehicle");
  EXPECT_GT(s1.zupt.fused, s0.zupt.fused / 2);
  EXPECT_LT(e1, 1.25 * e0 + 0.1);
  EXPECT_LT(o1, 1.25 * o0 + 0.1);
}

// The online engine levels on the first second, takes the window's mean rate as the gyro bias,
// and its still detector then tests the rate without that bias. The detector's window had been
// filled with the leveling's raw rates, so the first ZARU measured the offset twice: a 2.2 deg/s
// roll-gyro offset became a 4 deg/s bias, the roll drifted 2 deg in a few seconds of standing,
// the gravity check stopped every ZUPT, and with --vehicle the drive never found its heading.
TEST(GyroZeroRateOffset, TheOnlineEngineTakesTheOffsetOnce) {
  json imu = {{"preset", "mpu6050"}, {"rate_hz", 200}, {"gyro_turn_on_bias", 0.0}};
  const Eigen::Vector3d offset(0.039, 0.018, -0.004);  // rad/s: 2.2, 1.0, -0.2 deg/s
  imu["gyro_bias"] = {offset.x(), offset.y(), offset.z()};
  const imunav::Dataset d = sim::simulate(consumer_drive(imu), 3);
  imunav::Config c = io::default_config();
  c.vehicle.enabled = true;
  std::vector<imunav::TrajectoryRow> rows;
  engine::run_online(d, c, {}, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
  double worst = 0;  // the bias estimate's error while the car stands (it sets off at 20 s)
  for (const imunav::TrajectoryRow& r : rows)
    if (r.t > 2 && r.t < 19) worst = std::max(worst, (r.b_g - offset).norm());
  const double rms = analysis::evaluate(rows, d.truth).horizontal_rms_m;
  std::printf("[ gyro offset ] online --vehicle, a 2.2 deg/s roll-gyro offset: bias error at rest %.3f deg/s at most, "
              "horizontal RMS %.3f m\n", worst * 180 / M_PI, rms);
  EXPECT_LT(worst * 180 / M_PI, 0.2);  // 1.8 deg/s before
  EXPECT_LT(rms, 10.0);                // no heading, no trajectory before
}

}  // namespace
