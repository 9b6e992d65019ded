// IMU scale factors from a drive (engine/scale_estimate.hpp, `imunav calibrate scale`).
//
// The drive: configs/scenarios/car-drive-outages.json (10 minutes, outages of 15, 30, 60 and
// 25 s) with the MPU-6050 preset at 200 Hz instead of the ADIS16505 (gyro scale errors
// 0.8 / -0.6 / 1.0 %, accelerometer 0.5 / -0.4 / 0.7 %). A car drives mostly level, so only the
// yaw gyro's scale is well observed (turns); the estimate on one seed, applied as a calibration to
// the other (the same part, another drive), must lower the batch engine's error there.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/engine/scale_estimate.hpp"
#include "imunav/io/calibration.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"
#include "support/consumer_drive.hpp"

namespace {

using namespace imunav;
using nlohmann::json;
using imunav::test::consumer_drive;
using imunav::test::horizontal_rms;
using imunav::test::kConsumerDriveScenario;

imunav::Dataset calibrated(imunav::Dataset d, const engine::ScaleEstimate& e) {
  io::Calibration cal;
  cal.gyro = io::TriadCorrection{};
  cal.gyro->matrix = e.gyro_matrix;
  cal.accel = io::TriadCorrection{};
  cal.accel->matrix = e.accel_matrix;
  io::apply_calibration(d, cal);
  return d;
}

TEST(ScaleCalibration, AConsumerGyrosScaleFromOneDriveImprovesAnother) {
  const sim::Scenario sc = consumer_drive({{"preset", "mpu6050"}, {"rate_hz", 200}});
  const imunav::Dataset d1 = sim::simulate(sc, 1), d2 = sim::simulate(sc, 2);
  const engine::ScaleEstimate e = engine::estimate_imu_scale(d1, io::default_config());
  const Eigen::Vector3d k_gyro = sc.imu.gyro.scale_factor_ppm * 1e-6, k_accel = sc.imu.accel.scale_factor_ppm * 1e-6;
  for (int i = 0; i < 3; ++i)
    std::printf("[ scale ] gyro %c %+.3f %% +- %.3f %% (truth %+.2f %%)%s; accel %c %+.3f %% +- %.3f %% (truth %+.2f %%)%s\n",
                "xyz"[i], 100 * e.gyro[i].k, 100 * e.gyro[i].sigma, 100 * k_gyro(i), e.gyro[i].corrected ? " corrected" : "",
                "xyz"[i], 100 * e.accel[i].k, 100 * e.accel[i].sigma, 100 * k_accel(i), e.accel[i].corrected ? " corrected" : "");
  EXPECT_EQ(e.platform, "vehicle");
  // The yaw gyro turns with the car: its scale is found and corrected, within 3 sigma of the truth.
  ASSERT_TRUE(e.gyro[2].corrected);
  EXPECT_LT(std::abs(e.gyro[2].k - k_gyro(2)), 3 * e.gyro[2].sigma);
  EXPECT_LT(e.gyro[2].sigma, 0.003);
  for (int i = 0; i < 3; ++i) {  // whatever is corrected is right to 3 sigma
    if (e.gyro[i].corrected) {
      EXPECT_LT(std::abs(e.gyro[i].k - k_gyro(i)), 3 * e.gyro[i].sigma) << i;
    }
    if (e.accel[i].corrected) {
      EXPECT_LT(std::abs(e.accel[i].k - k_accel(i)), 3 * e.accel[i].sigma) << i;
    }
  }
  // The sensor-axis correction (identity mounting here) undoes the estimated scale.
  EXPECT_NEAR(e.gyro_matrix(2, 2) * (1 + e.gyro[2].k), 1.0, 1e-12);

  const double fwd = horizontal_rms(d2, false), fwd_cal = horizontal_rms(calibrated(d2, e), false);
  const double sm = horizontal_rms(d2, true), sm_cal = horizontal_rms(calibrated(d2, e), true);
  std::printf("[ scale ] seed 2 with seed 1's calibration: forward %.3f -> %.3f m, smoothed %.3f -> %.3f m\n", fwd, fwd_cal,
              sm, sm_cal);
  EXPECT_LT(fwd_cal, 0.7 * fwd);
  EXPECT_LT(sm_cal, sm);
}

// A tactical IMU (the drive as the scenario has it, ADIS16505: 300 ppm scale errors) gives
// nothing to correct: the calibration is the identity.
TEST(ScaleCalibration, ATacticalImuIsLeftAlone) {
  const imunav::Dataset d = sim::simulate(sim::load_scenario(kConsumerDriveScenario), 1);
  const engine::ScaleEstimate e = engine::estimate_imu_scale(d, io::default_config());
  EXPECT_FALSE(e.any_gyro());
  EXPECT_FALSE(e.any_accel());
  EXPECT_TRUE(e.gyro_matrix.isIdentity(0));
  EXPECT_TRUE(e.accel_matrix.isIdentity(0));
}

TEST(ScaleCalibration, NoGnssIsAClearError) {
  imunav::Dataset d = sim::simulate(sim::load_scenario(kConsumerDriveScenario), 1);
  d.gnss.clear();
  try {
    engine::estimate_imu_scale(d, io::default_config());
    FAIL() << "expected an InputError";
  } catch (const imunav::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no usable GNSS fix"), std::string::npos) << e.what();
  }
}

}  // namespace
