// The magnetometer judge (engine/mag_judge.hpp) on synthetic samples: a platform turning through
// every heading at 10 Hz with a known attitude, the field of Munich (WMM2025), and the faults it
// must see: a hard iron (fitted, used), a field rotated off the model, a soft iron, an
// uncalibrated magnitude, a short disturbance (ignored), too little data.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "imunav/engine/mag_judge.hpp"
#include "imunav/fusion/rotation.hpp"

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using imunav::engine::judge_magnetometer;
using imunav::engine::MagJudgeSample;
using imunav::engine::MagJudgement;

const Vector3d kField(20.9, 1.3, 43.9);  // NED, uT (48.6 uT, inclination 64.5 deg)
constexpr double kDeg = M_PI / 180.0;

// 120 s at 10 Hz, yaw turning at 3 deg/s, small roll and pitch; measured m_b = W (R^T (m_n + d_n)) + b.
struct Platform {
  Vector3d hard_iron = Vector3d::Zero();
  Matrix3d soft_iron = Matrix3d::Identity();
  Vector3d field_offset_ned = Vector3d::Zero();
  double offset_from = 0, offset_to = 1e9;
  bool attitude_known = true;
  double yaw_rate_deg_s = 3.0;
  std::vector<MagJudgeSample> samples() const {
    std::vector<MagJudgeSample> out;
    for (int k = 0; k < 1200; ++k) {
      MagJudgeSample s;
      s.t = 0.1 * k;
      const Eigen::Quaterniond q = imunav::fusion::quat_from_euler<double>(2 * kDeg * std::sin(0.3 * s.t), 1 * kDeg * std::cos(0.2 * s.t),
                                                                   yaw_rate_deg_s * kDeg * s.t);
      const Vector3d d = s.t >= offset_from && s.t < offset_to ? field_offset_ned : Vector3d::Zero();
      s.m_b = soft_iron * (q.conjugate() * (kField + d)) + hard_iron + 0.3 * Vector3d(std::sin(7.1 * k), std::cos(5.3 * k), std::sin(3.7 * k));
      s.attitude_known = attitude_known;
      s.q_nb = q;
      s.sigma_yaw = 0.5 * kDeg;
      s.speed = 10;
      s.down_b = q.conjugate() * Vector3d::UnitZ();
      out.push_back(s);
    }
    return out;
  }
};

MagJudgement judge(const Platform& p, bool location_known = true) {
  return judge_magnetometer(p.samples(), kField, location_known, imunav::MagConfig{});
}

TEST(MagJudge, AGoodMagnetometerIsUsed) {
  const MagJudgement j = judge(Platform{});
  EXPECT_EQ(j.status, "used");
  EXPECT_TRUE(j.reasons.empty());
  EXPECT_DOUBLE_EQ(j.noise_scale, 1.0);
  EXPECT_NEAR(j.magnitude_ut, kField.norm(), 0.3);
  EXPECT_NEAR(j.inclination_deg, j.wmm_inclination_deg, 0.5);
  EXPECT_LT(j.heading_residual_deg, 1.0);
  EXPECT_EQ(j.magnitude_windows, 60u);
  EXPECT_EQ(j.heading_windows, 60u);
  EXPECT_TRUE(j.bias_fitted);
  EXPECT_LT(j.bias_ut.norm(), 0.3);
}

TEST(MagJudge, AHardIronIsFittedAndTheMagnetometerUsed) {
  Platform p;
  p.hard_iron = Vector3d(10, -25, -45);  // 53 uT: the raw magnitude is far off, the model holds
  const MagJudgement j = judge(p);
  EXPECT_EQ(j.status, "used");
  EXPECT_LT((j.bias_ut - p.hard_iron).norm(), 0.3);
  EXPECT_NEAR(j.magnitude_ut, kField.norm(), 0.3);
  EXPECT_LT(j.heading_residual_deg, 1.0);
  EXPECT_GT(j.bias_sigma_ut.minCoeff(), 0.3);  // at least the WMM's uncertainty
  EXPECT_LT(j.bias_sigma_ut.maxCoeff(), 1.0);
}

TEST(MagJudge, AFieldRotatedOffTheModelIsDisabled) {
  Platform p;
  p.field_offset_ned = Vector3d(0, -30, -67);  // the phone in a car: (23, -25, -25) against (23, 5, 42)
  const MagJudgement j = judge(p);
  EXPECT_EQ(j.status, "disabled");
  EXPECT_FALSE(j.reasons.empty());
  EXPECT_GT(j.heading_residual_deg, 5.0);
}

TEST(MagJudge, ASoftIronIsDisabled) {
  Platform p;
  p.soft_iron << 1.3, 0.25, 0, 0.25, 0.75, 0, 0, 0, 1.0;
  const MagJudgement j = judge(p);
  EXPECT_EQ(j.status, "disabled");
  EXPECT_GT(j.heading_residual_deg, 5.0);
}

TEST(MagJudge, WithoutAttitudeAnUncalibratedMagnitudeIsDisabled) {
  Platform p;
  p.hard_iron = Vector3d(20, -15, 30);
  p.attitude_known = false;
  const MagJudgement j = judge(p);
  EXPECT_EQ(j.status, "disabled");
  EXPECT_FALSE(j.bias_fitted);
  EXPECT_EQ(j.heading_windows, 0u);
  EXPECT_TRUE(std::isnan(j.heading_residual_deg));
  EXPECT_GT(j.magnitude_spread_pct, 5.0);  // the hard iron turns with the platform
}

TEST(MagJudge, AModerateMagnitudeErrorIsDeweighted) {
  Platform p;
  p.soft_iron = Matrix3d::Identity() * 1.15;  // a scale error: magnitude 15 % high, heading and inclination right
  p.attitude_known = false;
  const MagJudgement j = judge(p);
  EXPECT_EQ(j.status, "deweighted");
  ASSERT_EQ(j.reasons.size(), 1u);
  EXPECT_NE(j.reasons[0].find("15 % off"), std::string::npos) << j.reasons[0];
  // The error (7.3 uT) over the 20 samples of a 2 s window: 7.3 * sqrt(20) / 2 uT.
  EXPECT_NEAR(j.noise_scale, 0.15 * kField.norm() * std::sqrt(20.0) / 2.0, 1.0);
}

TEST(MagJudge, WithTheLocationUnknownTheMagnetometerIsDisabled) {
  Platform p;
  p.attitude_known = false;
  MagJudgement j = judge(p, false);
  EXPECT_EQ(j.status, "disabled");
  ASSERT_EQ(j.reasons.size(), 1u);
  EXPECT_NE(j.reasons[0].find("location is unknown"), std::string::npos);
  EXPECT_EQ(j.inclination_windows, 0u);
  p.soft_iron = Matrix3d::Identity() * 2.0;  // 97 uT: no place on Earth has that field
  j = judge(p, false);
  EXPECT_EQ(j.status, "disabled");
  EXPECT_NE(j.reasons.front().find("range of the Earth's field"), std::string::npos);
}

TEST(MagJudge, AShortDisturbanceDoesNotChangeTheDecision) {
  Platform p;
  p.field_offset_ned = Vector3d(30, -30, 28);  // 50 uT of steel for 15 s of 120
  p.offset_from = 50;
  p.offset_to = 65;
  EXPECT_EQ(judge(p).status, "used");
}

TEST(MagJudge, TooLittleDataIsNotJudged) {
  std::vector<MagJudgeSample> s = Platform{}.samples();
  s.resize(40);  // 4 s: two windows
  const MagJudgement j = judge_magnetometer(s, kField, true, imunav::MagConfig{});
  EXPECT_EQ(j.status, "not_judged");
  EXPECT_DOUBLE_EQ(j.noise_scale, 1.0);
}

}  // namespace
