// Platform detection (engine/platform.hpp) on tracks made to measure: a car with a mounting
// offset, a platform that moves sideways, one that banks, one that hovers, one that takes off
// vertically, a walker.
#include "imunav/engine/platform.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "imunav/fusion/rotation.hpp"

namespace imunav::engine {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Track {
  std::vector<TrackSample> track;
  std::vector<double> t_imu;
  std::vector<std::uint8_t> still;
  std::vector<Step> steps;
};

// 120 s at 10 Hz (IMU at 100 Hz, never still): the body velocity v_b(k) of each sample, the
// heading turning slowly, roll from roll_deg(k).
template <class Vb, class Roll>
Track make_track(Vb v_b_of, Roll roll_deg, std::uint8_t still = 0) {
  Track t;
  for (int i = 0; i < 12000; ++i) {
    t.t_imu.push_back(0.01 * i);
    t.still.push_back(still);
  }
  for (int k = 0; k < 1200; ++k) {
    TrackSample s;
    s.t = 0.1 * k;
    s.q_nb = fusion::quat_from_euler(roll_deg(k) * kDeg, 0.0, 0.3 * std::sin(0.01 * k));
    s.v_n = s.q_nb * v_b_of(k);
    s.sigma_yaw = 1 * kDeg;
    s.heading_known = true;
    t.track.push_back(s);
  }
  return t;
}

PlatformDecision detect(const Track& t, const imunav::PlatformConfig& c = imunav::PlatformConfig()) {
  return detect_platform(t.track, t.steps, t.t_imu, t.still, c);
}

TEST(Platform, MountFromForwardAxisMapsTheAxisToTheVehicleForward) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d a = Eigen::Vector3d(1 + u(rng), u(rng), 0.5 * u(rng)).normalized();
    const Eigen::Vector3d rpy = mount_from_forward_axis(a);
    EXPECT_EQ(rpy.x(), 0.0);
    const Eigen::Matrix3d C_vb = fusion::quat_from_euler(rpy.x() * kDeg, rpy.y() * kDeg, rpy.z() * kDeg).toRotationMatrix();
    EXPECT_LT((C_vb * a - Eigen::Vector3d::UnitX()).norm(), 1e-12) << a.transpose();
  }
}

TEST(Platform, ACarIsAVehicleAndItsMountingIsFound) {
  // The IMU turned 8 deg in yaw and -3 deg in pitch against the car; the car drives at 10 m/s
  // with a little side slip noise, reversing for a while, rolling a degree in the turns.
  const Eigen::Matrix3d C_vb = fusion::quat_from_euler(0.0, -3 * kDeg, 8 * kDeg).toRotationMatrix();
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 0.1);
  const Track t = make_track(
      [&](int k) { return Eigen::Vector3d(C_vb.transpose() * Eigen::Vector3d(k > 1000 ? -4.0 : 10.0, n(rng), n(rng))); },
      [](int k) { return std::sin(0.05 * k); });
  const PlatformDecision d = detect(t);
  EXPECT_EQ(d.mode, "vehicle") << d.reason;
  EXPECT_LT(d.lateral_ratio, 0.03);
  EXPECT_LT(d.roll_p90_deg, 2.0);
  const Eigen::Vector3d rpy = mount_from_forward_axis(d.forward_b);
  EXPECT_NEAR(rpy.y(), -3.0, 0.2);
  EXPECT_NEAR(rpy.z(), 8.0, 0.2);
}

TEST(Platform, APlatformThatMovesSidewaysIsNoVehicle) {
  const Track t = make_track([](int k) { return Eigen::Vector3d(6 * std::cos(0.02 * k), 6 * std::sin(0.02 * k), 0); },
                             [](int) { return 0.0; });
  const PlatformDecision d = detect(t);
  EXPECT_EQ(d.mode, "none");
  EXPECT_GT(d.lateral_ratio, 0.3);
  EXPECT_NE(d.reason.find("sideways"), std::string::npos) << d.reason;
}

// A car seen through a reference pass whose heading is off by N(0, 10 deg), slowly varying (the
// forward pass after a start in motion): its lateral share is the heading error's (a median of
// about 0.674 x 10 deg = 0.118), which the allowance for the pass's own sigma takes out (up to
// the limit again, 0.1). A pass
// that says it knows that heading to 1 deg gets no such allowance; a platform whose velocity
// swings 25 deg either side of its x axis is not excused by the same sigma.
TEST(Platform, AHeadingThePassDoesNotKnowIsNotTakenForSidewaysMotion) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  double e = 0;  // the heading error, deg: a first-order Gauss-Markov process of 1-sigma 10 deg
  std::vector<double> err;
  for (int k = 0; k < 1200; ++k) err.push_back(e = 0.98 * e + 10.0 * std::sqrt(1 - 0.98 * 0.98) * n(rng));
  const auto seen = [&](double swing_deg, double sigma_yaw_deg) {
    Track t = make_track(
        [&](int k) {
          const double a = (err[k] + swing_deg * std::sin(0.05 * k)) * kDeg;  // the velocity's angle to body x
          return Eigen::Vector3d(10.0 * std::cos(a), 10.0 * std::sin(a), 0);
        },
        [](int) { return 0.0; });
    for (TrackSample& s : t.track) s.sigma_yaw = sigma_yaw_deg * kDeg;
    return detect(t);
  };
  const PlatformDecision car = seen(0, 10), sure = seen(0, 1), swinging = seen(25, 10);
  std::printf("lateral share %.3f, allowance %.3f: %s; said to be known to 1 deg: %s; swinging 25 deg: %.3f, %s\n",
              car.lateral_ratio, car.lateral_allowance, car.mode.c_str(), sure.mode.c_str(), swinging.lateral_ratio,
              swinging.mode.c_str());
  EXPECT_GT(car.lateral_ratio, 0.1 + 0.6745 * kDeg);  // the heading error alone is over the limit
  EXPECT_NEAR(car.lateral_allowance, 0.1, 1e-12);  // 0.6745 x 10 deg = 0.118, at most the limit
  EXPECT_NEAR(seen(0, 5).lateral_allowance, 0.6745 * 5 * kDeg, 1e-9);
  EXPECT_EQ(car.mode, "vehicle") << car.reason;
  EXPECT_EQ(sure.mode, "none") << sure.reason;
  EXPECT_NE(sure.reason.find("sideways"), std::string::npos) << sure.reason;
  EXPECT_EQ(swinging.mode, "none") << swinging.reason;
}

TEST(Platform, OnlyAVelocityThePassKnowsCounts) {
  // A car (x forward, 10 m/s) whose reference pass loses the GNSS for 30 s of every 45: there the
  // free-inertial velocity wanders 40 % sideways and its sigma says so (3 m/s). Counted, those
  // samples made a car "move sideways"; the well-known ones (0.3 m/s) say vehicle.
  Track t = make_track(
      [](int k) { return Eigen::Vector3d(10, (k % 450) < 300 ? ((k / 450) % 2 ? -4.0 : 4.0) : 0.1, 0); },
      [](int) { return 0.0; });
  for (std::size_t k = 0; k < t.track.size(); ++k) t.track[k].sigma_v = (k % 450) < 300 ? 3.0 : 0.3;
  const PlatformDecision known = detect(t);
  EXPECT_EQ(known.mode, "vehicle") << known.reason;
  EXPECT_LT(known.lateral_ratio, 0.05);
  for (auto& s : t.track) s.sigma_v = NAN;  // not known: every sample counts
  const PlatformDecision all = detect(t);
  EXPECT_EQ(all.mode, "none") << all.reason;
  EXPECT_GT(all.lateral_ratio, 0.2);
}

TEST(Platform, APlatformThatBanksIsNoLandVehicle) {
  const Track t = make_track([](int) { return Eigen::Vector3d(20, 0, 0); }, [](int k) { return 30 * std::sin(0.03 * k); });
  const PlatformDecision d = detect(t);
  EXPECT_EQ(d.mode, "none");
  EXPECT_GT(d.roll_p90_deg, 15.0);
  EXPECT_NE(d.reason.find("banks"), std::string::npos) << d.reason;
}

TEST(Platform, APlatformThatHoversIsNoVehicle) {
  // Flies straight along its x axis, but a third of the time it hangs in the air (slow, and
  // never still to the detector); the same with the slow time still is a car at lights.
  const auto v = [](int k) { return Eigen::Vector3d((k / 200) % 3 == 0 ? 0.05 : 8.0, 0, 0); };
  const auto level = [](int) { return 0.0; };
  const PlatformDecision hover = detect(make_track(v, level, 0));
  EXPECT_EQ(hover.mode, "none");
  EXPECT_NE(hover.reason.find("hovers"), std::string::npos) << hover.reason;
  EXPECT_EQ(detect(make_track(v, level, 1)).mode, "vehicle");
}

// A multicopter on a mission flies nose first like a car (no lateral velocity, little roll,
// still on the ground before and after), but takes off and lands vertically; a car on a 12 deg
// road (21 %) at 15 m/s descends at 3 m/s, but not steeply.
TEST(Platform, APlatformThatTakesOffVerticallyIsNoLandVehicle) {
  const auto level = [](int) { return 0.0; };
  const auto mission = [](int k) {  // body FRD: 2 m/s up for 6 s, then forward at 10 m/s
    return k < 60 ? Eigen::Vector3d(0.2, 0, -2.0) : Eigen::Vector3d(10, 0, 0);
  };
  Track t = make_track(mission, level);
  for (TrackSample& s : t.track) s.sigma_vd = 0.1;
  const PlatformDecision d = detect(t);
  EXPECT_EQ(d.mode, "none") << d.reason;
  EXPECT_NEAR(d.steep_s, 6.0, 0.15);
  EXPECT_NE(d.reason.find("steeply"), std::string::npos) << d.reason;
  // The same climb with its vertical speed not known (sigma 0.5 m/s: 2 m/s is 4 sigma) tells nothing.
  for (TrackSample& s : t.track) s.sigma_vd = 0.5;
  EXPECT_EQ(detect(t).mode, "vehicle");
  // Nor do short spikes: 0.9 s runs, 10 of them (a parked car's vertical velocity noise).
  Track spikes = make_track([](int k) { return k % 50 < 9 ? Eigen::Vector3d(0.2, 0, -2.0) : Eigen::Vector3d(10, 0, 0); },
                            level);
  for (TrackSample& s : spikes.track) s.sigma_vd = 0.1;
  const PlatformDecision sp = detect(spikes);
  EXPECT_EQ(sp.steep_s, 0.0);
  EXPECT_EQ(sp.mode, "vehicle") << sp.reason;
  const auto downhill = [](int) { return Eigen::Vector3d(15 * std::cos(12 * kDeg), 0, 15 * std::sin(12 * kDeg)); };
  Track road = make_track(downhill, level);
  for (TrackSample& s : road.track) s.sigma_vd = 0.1;
  const PlatformDecision r = detect(road);
  EXPECT_EQ(r.mode, "vehicle") << r.reason;
  EXPECT_EQ(r.steep_s, 0.0);
}

TEST(Platform, AWalkerIsDetectedAndGetsTheAidUnlessSwitchedOff) {
  Track t = make_track([](int) { return Eigen::Vector3d(1.3, 0, 0); }, [](int) { return 0.0; });
  for (std::size_t k = 30; k < t.t_imu.size(); k += 55) {  // 1.8 Hz
    Step s;
    s.k = s.k_peak = k;
    s.period_s = 0.55;
    s.length_m = 0.7;
    t.steps.push_back(s);
  }
  imunav::PlatformConfig c;
  PlatformDecision d = detect(t, c);
  EXPECT_EQ(d.detected, "walking") << d.reason;
  EXPECT_EQ(d.mode, "walking");
  EXPECT_NEAR(d.cadence_hz, 1.0 / 0.55, 0.01);
  EXPECT_NEAR(d.walk_speed_m_s, 1.3, 1e-9);
  EXPECT_LT(d.walk_axis_offset_deg, 1.0);
  c.walking_aid = false;
  EXPECT_EQ(detect(t, c).mode, "none");
  EXPECT_EQ(detect(t, c).detected, "walking");
  c.walking_aid = true;
  // The same cadence at 8 m/s is not walking (a car's bumps).
  Track fast = t;
  for (TrackSample& s : fast.track) s.v_n *= 8.0 / 1.3;
  EXPECT_NE(detect(fast, c).detected, "walking");
  // Carried with its x axis across the walking direction: the step update would push sideways.
  Track across = t;
  for (TrackSample& s : across.track) s.v_n = s.q_nb * Eigen::Vector3d(0, 1.3, 0);
  d = detect(across, c);
  EXPECT_EQ(d.mode, "none");
  EXPECT_NEAR(d.walk_axis_offset_deg, 90.0, 1.0);
  // A pass that lost the GNSS for the second half and drifted to 5.3 m/s there, its velocity
  // sigma saying so: the speed is the known half's, and the walker stays one.
  Track drifted = t;
  for (std::size_t k = drifted.track.size() / 2; k < drifted.track.size(); ++k) {
    drifted.track[k].v_n *= 5.3 / 1.3;
    drifted.track[k].sigma_v = 2.0;
  }
  d = detect(drifted, c);
  EXPECT_EQ(d.mode, "walking") << d.reason;
  EXPECT_NEAR(d.walk_speed_m_s, 1.3, 1e-9);
}

TEST(Platform, TooLittleMotionDecidesNothing) {
  Track t = make_track([](int k) { return Eigen::Vector3d(k < 100 ? 10.0 : 0.0, 0, 0); }, [](int) { return 0.0; }, 1);
  const PlatformDecision d = detect(t);
  EXPECT_EQ(d.mode, "none");
  EXPECT_LT(d.vehicle_moving_s, 20.0);
  EXPECT_NE(d.reason.find("too little motion"), std::string::npos) << d.reason;
  EXPECT_EQ(detect_platform({}, {}, t.t_imu, t.still, imunav::PlatformConfig()).reference_pass, false);
}

}  // namespace
}  // namespace imunav::engine
