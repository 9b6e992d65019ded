// The scale-factor states in the batch engine (imu.scale_factor_states, `imunav fuse
// --scale-factors`): the forward pass and the smoother run the 27-state layout.
//
// 1. Held at zero (a prior of 1e-9, no random walk) they change nothing: the rows are the
//    22-state rows, forward and smoothed.
// 2. On a consumer IMU with scale errors (the MPU-6050 preset: gyro 0.8 / -0.6 / 1.0 %,
//    accelerometer 0.5 / -0.4 / 0.7 %), the 10-minute drive with four outages, defaults
//    otherwise: they lower the forward error and learn the yaw axis's scale.
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"
#include "support/consumer_drive.hpp"

namespace {

using imunav::Config;
using imunav::Dataset;
using imunav::TrajectoryRow;
namespace engine = imunav::engine;
namespace sim = imunav::sim;

const std::string kScenarios = std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/";

struct Fused {
  std::vector<TrajectoryRow> rows;
  engine::FuseSummary summary;
};

Fused fuse(const Dataset& d, const Config& c) {
  Fused r;
  r.summary = engine::fuse(d, c, [&](const TrajectoryRow& row) { r.rows.push_back(row); });
  return r;
}

TEST(EngineScaleFactors, HeldAtZeroTheyChangeNothingForwardOrSmoothed) {
  const Dataset d = sim::simulate(sim::load_scenario(kScenarios + "car-drive-short.json"), 1);
  for (const bool smoothed : {false, true}) {
    Config c = imunav::io::default_config();
    c.smoother.enabled = smoothed;
    const Fused plain = fuse(d, c);
    c.imu.scale_factor_states = true;
    c.imu.scale_sigma_gyro = c.imu.scale_sigma_accel = 1e-9;
    c.imu.scale_noise_gyro = c.imu.scale_noise_accel = 0;
    const Fused held = fuse(d, c);
    ASSERT_EQ(plain.rows.size(), held.rows.size());
    ASSERT_GT(plain.rows.size(), 100u);
    double dp = 0, dsig = 0;
    for (std::size_t i = 0; i < plain.rows.size(); ++i) {
      ASSERT_EQ(plain.rows[i].t, held.rows[i].t);
      dp = std::max(dp, (plain.rows[i].p_ned - held.rows[i].p_ned).cwiseAbs().maxCoeff());
      dsig = std::max(dsig, ((plain.rows[i].sigma_p - held.rows[i].sigma_p).array() / plain.rows[i].sigma_p.array())
                                .abs()
                                .maxCoeff());
    }
    std::printf("%s: max |dp| %.3g m, max relative sigma_p difference %.3g\n", smoothed ? "smoothed" : "forward", dp,
                dsig);
    EXPECT_LT(dp, 1e-8);
    EXPECT_LT(dsig, 1e-8);
    EXPECT_FALSE(plain.summary.scale_factors.estimated);
    EXPECT_TRUE(held.summary.scale_factors.estimated);
    // imu.scale_noise_* reach the filter: no random walk, the sigma stays the prior's.
    EXPECT_LT(held.summary.scale_factors.gyro_sigma.maxCoeff(), 1.01e-9);
    EXPECT_LT(held.summary.scale_factors.gyro.cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(EngineScaleFactors, AConsumerImusScaleErrorsAreLearntAndLowerTheForwardError) {
  const Dataset d = sim::simulate(imunav::test::consumer_drive({{"preset", "mpu6050"}, {"rate_hz", 200}}), 1);
  const Eigen::Vector3d truth(0.008, -0.006, 0.010);  // the preset's gyro scale errors
  for (const bool smoothed : {false, true}) {
    Config c = imunav::io::default_config();
    c.smoother.enabled = smoothed;
    const Fused r22 = fuse(d, c);
    c.imu.scale_factor_states = true;
    const Fused r27 = fuse(d, c);
    const imunav::analysis::ErrorStats e22 = imunav::analysis::evaluate(r22.rows, d.truth);
    const imunav::analysis::ErrorStats e27 = imunav::analysis::evaluate(r27.rows, d.truth);
    const Eigen::Vector3d k = r27.summary.scale_factors.gyro, s = r27.summary.scale_factors.gyro_sigma;
    std::printf("%s: horizontal RMS %.3f m (22 states) vs %.3f m (27); gyro scale %.2f %.2f %.2f %% +- %.2f %.2f %.2f\n",
                smoothed ? "smoothed" : "forward", e22.horizontal_rms_m, e27.horizontal_rms_m, 100 * k.x(), 100 * k.y(),
                100 * k.z(), 100 * s.x(), 100 * s.y(), 100 * s.z());
    if (smoothed)
      EXPECT_LT(e27.horizontal_rms_m, 1.02 * e22.horizontal_rms_m);  // the smoother bridges the outages anyway
    else
      EXPECT_LT(e27.horizontal_rms_m, 0.6 * e22.horizontal_rms_m);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(std::abs(k(i) - truth(i)), 3 * s(i)) << "axis " << i;
      EXPECT_LE(s(i), 0.0100001);
    }
    EXPECT_LT(s.z(), 0.3 * 0.01);  // the drive's turns tell the yaw axis's scale
    // Degraded both (the 60 s outage's sigma, 80 % GNSS cover): the same verdict.
    EXPECT_EQ(r27.summary.verdict.status, r22.summary.verdict.status);
    EXPECT_EQ(r27.summary.verdict.reasons.size(), r22.summary.verdict.reasons.size());
  }
}

}  // namespace
