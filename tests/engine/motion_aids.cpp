// The motion-aid detectors of engine/motion_aids.hpp on clean synthetic signals: the still
// detector (window, decisions, the mean rate the ZARU takes as the bias) and the step detector
// (periods, Weinberg step lengths, a missed step). The aids on whole drives and walks are in
// system/motion_aids.cpp.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "imunav/engine/motion_aids.hpp"
#include "imunav/fusion/rotation.hpp"

namespace {

using namespace imunav;
using Eigen::Vector3d;

TEST(MotionAids, StillDetectorAndStepDetectorOnCleanSignals) {
  const double fs = 100, g = 9.81;
  std::vector<Vector3d> f, w;
  std::vector<double> t;
  // 5 s still, 10 s of steps at 2 Hz (|f| = g + 3 sin), 5 s still with a 0.01 rad/s gyro bias.
  for (int k = 0; k < 2000; ++k) {
    const double tk = k / fs;
    t.push_back(tk);
    const bool walking = tk >= 5 && tk < 15;
    const double a = walking ? 3.0 * std::sin(2 * M_PI * 2.0 * (tk - 5)) : 0.0;
    f.push_back(Vector3d(0, 0, -(g + a)));
    w.push_back(walking ? Vector3d(0.3 * std::sin(2 * M_PI * tk), 0, 0) : Vector3d(0.01, -0.005, 0.002));
  }
  imunav::ZuptConfig zc;
  const engine::StillDetection s = engine::detect_still(f, w, fs, g, zc);
  EXPECT_EQ(s.window, 50u);
  EXPECT_FALSE(s.still[10]);  // before the first full window
  EXPECT_TRUE(s.still[100]);
  EXPECT_FALSE(s.still[600]);
  EXPECT_FALSE(s.still[1540]);  // the window still holds steps
  EXPECT_TRUE(s.still[1600]);
  EXPECT_NEAR(s.mean_w_b[1900].x(), 0.01, 1e-12);  // what the ZARU takes as the bias
  EXPECT_NEAR(s.mean_w_b[1900].y(), -0.005, 1e-12);

  imunav::WalkingConfig wc;
  wc.smoothing_s = 0.01;  // one sample: no smoothing, the peaks keep their height
  const std::vector<engine::Step> steps = engine::detect_steps(f, t, fs, g, wc);
  ASSERT_EQ(steps.size(), 20u);
  for (std::size_t i = 1; i < steps.size(); ++i) {
    EXPECT_NEAR(steps[i].period_s, 0.5, 0.011) << i;
    // Weinberg: K (amax - amin)^(1/4) with amax - amin = 6 m/s^2.
    EXPECT_NEAR(steps[i].length_m, wc.weinberg_k * std::pow(6.0, 0.25), 0.01) << i;
    EXPECT_GT(steps[i].k, steps[i].k_peak);  // known when |f| falls back below its mean
  }
  EXPECT_NEAR(steps[0].period_s, 0.5 * wc.max_step_interval_s, 1e-12);  // the first step after a pause
  // Every other peak too weak to count (a missed step): the period is still one step's.
  std::vector<Vector3d> f2 = f;
  for (int k = 500; k < 1500; ++k)
    if ((k - 500) / 50 % 2 == 1) f2[k] = Vector3d(0, 0, -g);  // every second period flat
  const std::vector<engine::Step> half = engine::detect_steps(f2, t, fs, g, wc);
  ASSERT_EQ(half.size(), 10u);
  for (std::size_t i = 1; i < half.size(); ++i) EXPECT_NEAR(half[i].period_s, 0.5, 0.011) << i;
}

// The overloads on sensor-axis samples (what the engine runs, without copying the recording into
// body axes) decide the same as the body-axis ones and give the means in body axes.
TEST(MotionAids, SensorAxisSamplesDecideAsTheBodyAxisOnes) {
  const double fs = 200, g = 9.81;
  const Eigen::Matrix3d R_bs = fusion::quat_from_euler(0.3, -0.2, 1.1).toRotationMatrix();
  std::vector<ImuSample> imu;
  std::vector<Vector3d> f_b, w_b;
  std::vector<double> t;
  for (int k = 0; k < 3000; ++k) {
    const double tk = k / fs;
    const bool walking = tk >= 4 && tk < 11;
    const Vector3d f(0.2 * std::sin(tk), 0.1, -(g + (walking ? 2.5 * std::sin(2 * M_PI * 1.8 * (tk - 4)) : 0.0)));
    const Vector3d w = walking ? Vector3d(0.2 * std::sin(3 * tk), 0.1, 0) : Vector3d(0.004, -0.002, 0.001);
    f_b.push_back(f);
    w_b.push_back(w);
    t.push_back(tk);
    imu.push_back({tk, R_bs.transpose() * f, R_bs.transpose() * w});
  }
  imunav::ZuptConfig zc;
  const engine::StillDetection body = engine::detect_still(f_b, w_b, fs, g, zc);
  const engine::StillDetection sensor = engine::detect_still(imu, R_bs, fs, g, zc);
  ASSERT_EQ(body.still, sensor.still);
  std::size_t still = 0;
  for (std::size_t k = 0; k < imu.size(); ++k) {
    still += body.still[k];
    EXPECT_LT((body.mean_w_b[k] - sensor.mean_w_b[k]).norm(), 1e-12) << k;
    EXPECT_LT((body.mean_f_b[k] - sensor.mean_f_b[k]).norm(), 1e-9) << k;
  }
  EXPECT_GT(still, 1000u);  // both stills are found
  EXPECT_LT(still, 2000u);  // the walk is not
  imunav::WalkingConfig wc;
  const std::vector<engine::Step> a = engine::detect_steps(f_b, t, fs, g, wc), b = engine::detect_steps(imu, fs, g, wc);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(a.size(), 10u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].k, b[i].k);
    EXPECT_NEAR(a[i].length_m, b[i].length_m, 1e-9);
  }
}

// A gyro's zero-rate offset (a few deg/s on a consumer part) is taken out of the rate test when
// it is given: at rest with a 4 deg/s offset the window is still only with the offset, and the
// mean rate it keeps for the ZARU is the raw one (the offset is what the ZARU measures).
TEST(MotionAidsOffset, AGivenZeroRateOffsetIsTakenOutOfTheRateTest) {
  const double fs = 200, g = 9.81;
  const Vector3d offset(0.01, -0.02, 0.07);  // rad/s
  std::vector<ImuSample> imu;
  for (int k = 0; k < 1000; ++k) imu.push_back({k / fs, Vector3d(0, 0, -g), offset});
  imunav::ZuptConfig zc;
  const engine::StillDetection raw = engine::detect_still(imu, Eigen::Matrix3d::Identity(), fs, g, zc);
  const engine::StillDetection taken_out = engine::detect_still(imu, Eigen::Matrix3d::Identity(), fs, g, zc, offset);
  std::size_t n_raw = 0, n_out = 0;
  for (std::size_t k = 0; k < imu.size(); ++k) {
    n_raw += raw.still[k];
    n_out += taken_out.still[k];
  }
  EXPECT_EQ(n_raw, 0u);
  EXPECT_EQ(n_out, imu.size() - taken_out.window + 1);
  EXPECT_LT((taken_out.mean_w_b[900] - offset).norm(), 1e-12);
}

}  // namespace
