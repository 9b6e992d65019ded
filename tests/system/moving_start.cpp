// A recording that starts in motion: a logger switched on while driving, or a drive cut in two
// (engine/src/initial_alignment.cpp initial_position; the online engine's chord alignment in
// online/include/imunav/online/engine.hpp). The engine must start at the speed the first fixes
// show, not at rest: a car at 10 m/s held at zero velocity with a 0.5 m/s sigma ran 25 m off in
// 3 s and the filter restarted from a fix twice.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/online_run.hpp"
#include "imunav/fusion/rotation.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"
#include "support/consumer_drive.hpp"
#include "support/fuse_scored.hpp"

namespace {

using namespace imunav;

const std::string kRoot = IMUNAV_SOURCE_DIR;

// Everything from `a` seconds after the first IMU sample on.
template <class S>
void keep_from(std::vector<S>& v, double t) {
  v.erase(std::remove_if(v.begin(), v.end(), [&](const S& s) { return s.t < t; }), v.end());
}
imunav::Dataset cut_from(const imunav::Dataset& full, double a) {
  imunav::Dataset d = full;
  const double t = full.imu.front().t + a;
  keep_from(d.imu, t);
  keep_from(d.mag, t);
  keep_from(d.gnss, t);
  keep_from(d.truth, t);
  return d;
}

// Horizontal speed of the truth at its first epoch.
double truth_speed(const imunav::Dataset& d) { return std::hypot(d.truth.front().v_ned.x(), d.truth.front().v_ned.y()); }

struct Scored {
  double forward = 0, smoothed = 0, online = 0;
  engine::FuseSummary summary;  // the forward run's
};

Scored score(const imunav::Dataset& d) {
  Scored s;
  imunav::Config c = io::default_config();
  c.smoother.enabled = false;
  s.forward = test::fuse_and_score(d, c, d.truth, &s.summary).horizontal_rms_m;
  c.smoother.enabled = true;
  s.smoothed = test::fuse_and_score(d, c, d.truth).horizontal_rms_m;
  std::vector<imunav::TrajectoryRow> rows;
  engine::run_online(d, io::default_config(), {}, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
  s.online = analysis::evaluate(rows, d.truth).horizontal_rms_m;
  return s;
}

// The bundled real drive (1 Hz position-only fixes, 1.5 m noise) cut while the car drives at
// 8-11 m/s. Measured (docs/validation.md, "A start in motion"): forward / smoothed / online
// 1.280 / 0.617 / 2.115 m from the midpoint and 1.368 / 0.675 / 2.002 m from 100 s; before,
// 3.339 / 2.633 / 3.852 m and 2.383 / 2.076 / 2.410 m, with two divergence resets in each batch
// run. The start speed is a straight-line fit over 3.5 s of 1.5 m fixes: its 1-sigma, 1 m/s^2 of
// unmodelled acceleration over the ~2 s to the fixes' mean time included, is about 3 m/s.
TEST(MovingStart, TheRealDriveCutWhileDrivingStartsAtItsSpeed) {
  const imunav::Dataset full = io::read_dataset(kRoot + "/examples/rtk-drive-a");
  for (const double a : {100.0, 0.5 * (full.imu.back().t - full.imu.front().t)}) {
    const imunav::Dataset d = cut_from(full, a);
    const Scored s = score(d);
    const engine::Alignment& al = s.summary.alignment;
    std::printf("[ moving start ] rtk-drive-a from %.1f s (truth %.2f m/s, started at %.2f m/s from %s): forward %.3f m, "
                "smoothed %.3f m, online %.3f m; %zu divergence resets\n",
                a, truth_speed(d), al.speed_m_s, al.velocity_source.c_str(), s.forward, s.smoothed, s.online,
                s.summary.gnss_position.resets);
    EXPECT_EQ(al.velocity_source, "gnss");
    EXPECT_NEAR(al.speed_m_s, truth_speed(d), 2.0);
    EXPECT_EQ(s.summary.gnss_position.resets, 0u);
    EXPECT_LT(s.forward, 1.6);
    EXPECT_LT(s.smoothed, 0.8);
    EXPECT_LT(s.online, 2.7);
  }
}

// A simulated car on the motorway at a constant 16 m/s when the recording starts: to the IMU
// this is indistinguishable from standing still (no rotation, |f| = g), so the leveling window
// looks still and only the fixes (with their own velocity) say otherwise. Measured: forward
// 0.749 m, smoothed 0.702 m; before, 13.05 / 13.16 m (started at rest, two divergence resets).
TEST(MovingStart, AConstantSpeedThatLooksStillToTheImu) {
  const std::string path = kRoot + "/configs/scenarios/car-drive-short.json";
  const imunav::Dataset d = cut_from(sim::simulate(sim::load_scenario(path), 1), 100.0);
  const Scored s = score(d);
  const engine::Alignment& al = s.summary.alignment;
  std::printf("[ moving start ] car-drive-short from 100 s (truth %.2f m/s, leveling %s, started at %.2f m/s): forward "
              "%.3f m, smoothed %.3f m, online %.3f m; %zu divergence resets\n",
              truth_speed(d), al.still ? "still" : "moving", al.speed_m_s, s.forward, s.smoothed, s.online,
              s.summary.gnss_position.resets);
  ASSERT_GT(truth_speed(d), 10.0);
  EXPECT_TRUE(al.still);
  EXPECT_EQ(al.velocity_source, "gnss");
  EXPECT_NEAR(al.speed_m_s, truth_speed(d), 0.5);
  EXPECT_EQ(s.summary.gnss_position.resets, 0u);
  EXPECT_LT(s.forward, 1.2);
  EXPECT_LT(s.smoothed, 1.0);
}

// A car that pulls away from a stop (the drive cut at 196.4 s, 0.3 m/s): the first fixes' mean
// speed (2.4 m/s) is the acceleration's, not the start's, and they cannot tell it from noise. The
// start is at rest with a sigma that covers it. Measured: forward 1.270 m (1.280 m before any of
// this; 1.550 m when the fit's speed was taken).
TEST(MovingStart, ACarPullingAwayStartsAtRest) {
  const imunav::Dataset full = io::read_dataset(kRoot + "/examples/rtk-drive-a");
  const imunav::Dataset d = cut_from(full, 196.4);
  imunav::Config c = io::default_config();
  c.smoother.enabled = false;
  engine::FuseSummary sum;
  const double e = test::fuse_and_score(d, c, d.truth, &sum).horizontal_rms_m;
  std::printf("[ moving start ] rtk-drive-a from 196.4 s (truth %.2f m/s, leveling %s): started from %s, forward %.3f m\n",
              truth_speed(d), sum.alignment.still ? "still" : "moving", sum.alignment.velocity_source.c_str(), e);
  ASSERT_LT(truth_speed(d), 0.5);
  EXPECT_FALSE(sum.alignment.still);
  EXPECT_EQ(sum.alignment.velocity_source, "rest");
  EXPECT_LT(e, 1.35);
}

// A device at rest keeps starting at rest: the fixes' scatter is not motion.
TEST(MovingStart, AStillStartStaysAtRest) {
  const imunav::Dataset d = io::read_dataset(kRoot + "/examples/rtk-walk");
  imunav::Config c = io::default_config();
  c.smoother.enabled = false;
  engine::FuseSummary sum;
  test::fuse_and_score(d, c, d.truth, &sum);
  EXPECT_TRUE(sum.alignment.still);
  EXPECT_EQ(sum.alignment.velocity_source, "rest");
  EXPECT_EQ(sum.alignment.speed_m_s, 0.0);
}

}  // namespace

namespace {

// Roll and pitch of the truth at its first epoch, deg.
Eigen::Vector2d truth_roll_pitch_deg(const imunav::Dataset& d) {
  const Eigen::Vector4d& q = d.truth.front().q_nb;
  const Eigen::Vector3d rpy = fusion::euler_from_quat(Eigen::Quaterniond(q(0), q(1), q(2), q(3))) * (180.0 / M_PI);
  return rpy.head<2>();
}

// The two accelerating starts of the tests below: a simulated car in a curve at 22 m/s
// (car-drive-mag seed 1 from its midpoint) and one braking at 3.8 m/s^2 (car-drive-outages seed 2
// from 150 s), with the bound each test puts on its error.
struct AcceleratingCut {
  std::string name;
  imunav::Dataset data;
  double max_online_m, max_forward_m;
};
std::vector<AcceleratingCut> accelerating_cuts() {
  struct Case {
    const char* scenario;
    unsigned seed;
    double from_s;  // < 0: the midpoint
    double max_online_m, max_forward_m;
  };
  std::vector<AcceleratingCut> cuts;
  for (const Case& c : {Case{"car-drive-mag", 1, -1.0, 30.0, 2.0}, Case{"car-drive-outages", 2, 150.0, 5.0, 4.0}}) {
    const imunav::Dataset full =
        sim::simulate(sim::load_scenario(kRoot + "/configs/scenarios/" + c.scenario + ".json"), c.seed);
    const double a = c.from_s >= 0 ? c.from_s : 0.5 * (full.imu.back().t - full.imu.front().t);
    char name[96];
    std::snprintf(name, sizeof name, "%s seed %u from %.1f s", c.scenario, c.seed, a);
    cuts.push_back({name, cut_from(full, a), c.max_online_m, c.max_forward_m});
  }
  return cuts;
}

}  // namespace

// The cuts of AnAcceleratingStartIsLeveledFromTheFixesVelocities (below) through the online
// engine, which levels from its first second too and then, as
// the fixes of the next 5 s come in, again from their velocities (online/motion_leveling.hpp).
// Before, it never found its heading on either and said so; measured 15.5 and 3.33 m (the
// midpoint's curve lies inside the 5 s window; the straight after it holds no yaw, so the fit's
// increments are fed to the velocity-increment alignment).
TEST(MovingStart, TheOnlineEngineLevelsAnAcceleratingStartFromTheFixes) {
  for (const AcceleratingCut& c : accelerating_cuts()) {
    const imunav::Dataset& d = c.data;
    std::vector<imunav::TrajectoryRow> rows;
    const engine::OnlineRunSummary s =
        engine::run_online(d, io::default_config(), {}, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
    const double e = analysis::evaluate(rows, d.truth).horizontal_rms_m;
    std::printf("[ moving start ] online, %s: horizontal RMS %.3f m, motion leveled %u (heading %u)\n", c.name.c_str(), e,
                s.counts.motion_leveled, s.counts.motion_leveled_heading);
    EXPECT_LT(e, c.max_online_m);
    // It says so: in its counts and in a warning.
    EXPECT_EQ(s.counts.motion_leveled, 1u);
    EXPECT_TRUE(std::any_of(s.warnings.begin(), s.warnings.end(),
                            [](const std::string& w) { return w.find("a start in motion") != std::string::npos; }));
  }
}

// A start in motion that accelerates: a simulated car in a curve at 22 m/s (car-drive-mag seed 1
// from its midpoint) and one braking at 3.8 m/s^2 (car-drive-outages seed 2 from 150 s, which
// looks still to the IMU: no vibration in the simulation). The mean specific force took the
// curve's centripetal acceleration for gravity (roll 15.7 deg for a truth of -2.0) and the braking
// for a pitch of 21 deg; with that, the free-yaw in-motion alignment never converged and no fix
// was fused: 123 m and 158,674 m forward. Leveled from the first fixes' velocities against the
// gyro-integrated specific force (initial_alignment.cpp, level_from_velocity): 1.25 and 2.54 m.
TEST(MovingStart, AnAcceleratingStartIsLeveledFromTheFixesVelocities) {
  for (const AcceleratingCut& c : accelerating_cuts()) {
    const imunav::Dataset& d = c.data;
    imunav::Config cfg = io::default_config();
    cfg.smoother.enabled = false;
    engine::FuseSummary sum;
    const double e = test::fuse_and_score(d, cfg, d.truth, &sum).horizontal_rms_m;
    const engine::Alignment& al = sum.alignment;
    const Eigen::Vector2d truth = truth_roll_pitch_deg(d);
    std::printf("[ moving start ] %s (truth %.2f m/s): leveling %s (residual %.2f deg), roll %.2f / "
                "pitch %.2f deg (truth %.2f / %.2f), heading from %s, forward %.3f m, %zu divergence resets\n",
                c.name.c_str(), truth_speed(d), al.leveling.c_str(), al.leveling_residual_deg, al.roll_deg,
                al.pitch_deg, truth.x(), truth.y(), al.course_method.c_str(), e, sum.gnss_position.resets);
    EXPECT_EQ(al.leveling, "velocity_increments");
    EXPECT_NEAR(al.roll_deg, truth.x(), 1.0);
    EXPECT_NEAR(al.pitch_deg, truth.y(), 1.0);
    EXPECT_TRUE(al.heading_known);
    EXPECT_EQ(sum.gnss_position.resets, 0u);
    EXPECT_LT(e, c.max_forward_m);
  }
}

// A consumer gyro (the simulated drive with an MPU-6050, seed 1) cut at 150 s, as it brakes: the
// start's fit levels it and has the yaw 9.9 deg off at a sigma of 7.3 deg, more than the in-motion
// alignment waits for (5 deg). The gyro's unknown offset then tilts the free-yaw frame by degrees
// within seconds, its velocity increments never fit one yaw, and no fix was fused (47 km). The
// fit's heading is taken when the alignment never comes (initial_heading): 5.6 m forward.
TEST(MovingStart, AConsumerGyroTakesTheStartFitsHeadingWhenTheAlignmentNeverComes) {
  const imunav::Dataset d =
      cut_from(sim::simulate(test::consumer_drive({{"preset", "mpu6050"}, {"rate_hz", 200}}), 1), 150.0);
  imunav::Config cfg = io::default_config();
  cfg.smoother.enabled = false;
  engine::FuseSummary sum;
  const double e = test::fuse_and_score(d, cfg, d.truth, &sum).horizontal_rms_m;
  const engine::Alignment& al = sum.alignment;
  std::printf("[ moving start ] MPU-6050 from 150 s: heading from %s, sigma %.2f deg, forward %.3f m\n",
              al.course_method.c_str(), al.heading_sigma_deg, e);
  EXPECT_EQ(al.course_method, "start_fit");
  EXPECT_GT(al.heading_sigma_deg, cfg.init.alignment_max_sigma_yaw_deg);
  EXPECT_TRUE(al.heading_known);
  EXPECT_TRUE(std::any_of(sum.warnings.begin(), sum.warnings.end(),
                          [](const std::string& w) { return w.find("start's motion fit") != std::string::npos; }));
  EXPECT_LT(e, 10.0);
}
