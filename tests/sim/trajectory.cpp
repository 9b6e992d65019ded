// Strapdown propagation against analytic trajectories with exact, noise-free IMU samples.
//
// The generator (sim/trajectory.hpp) is first checked against closed forms and against its
// own derivatives; then ErrorStateFilter::predict(), started at the true state and never
// updated, must reproduce each test route. What remains is the filter's own discretisation:
//   - gravity is taken at the start of each interval: error G v dt^2/2 per sample
//     (G ~ 3e-6 1/s^2), ~2e-6 m/s and ~4e-5 m after 60 s at 20 m/s;
//   - the rotation of dvel is second order and there is no coning/sculling correction:
//     only the Combined route (coning roll/pitch sway) shows it, ~1.4e-6 rad, ~5e-4 m.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "imunav/fusion/filter.hpp"
#include "imunav/sim/trajectory.hpp"

namespace {

using imunav::fusion::boxminus;
using imunav::fusion::ErrorStateFilter;
using imunav::fusion::FilterParams;
using imunav::fusion::Gravity;
using imunav::fusion::NominalVector;
using imunav::sim::ImuTruthSample;
using imunav::sim::TestRoute;
using imunav::sim::Trajectory;
using imunav::sim::TrajectoryPoint;
using imunav::sim::TrajectorySpec;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kDeg = M_PI / 180.0;
constexpr double kImuRateHz = 400.0;

// The same gravity model in the generator and in the filter.
Gravity<double> test_gravity() {
  Gravity<double> g;
  g.g0_n = Vector3d(0, 0, 9.80);
  g.gradient = Vector3d(-1.54e-6, -1.54e-6, 3.086e-6);
  return g;
}

const TestRoute kRoutes[] = {TestRoute::StraightAccelerating, TestRoute::LevelTurnRight, TestRoute::LevelTurnLeft,
                             TestRoute::Climb, TestRoute::Combined};

// ---- The generator -------------------------------------------------------------------------

// Constant velocity: p_n(t) = p0_n + v_n t, R_nb = euler(0, gamma, chi), w_b = 0, and the
// specific force is -R_nb^T g_n(p); g_n is linear in p and p linear in t, so the interval
// average of f_b is -R_nb^T g_n(p at mid-interval).
TEST(Trajectory, StraightLineClosedForm) {
  const Vector3d p0_n(10, -20, -30);
  const double V = 12, chi = 30 * kDeg, gam = 5 * kDeg;
  const Trajectory traj = imunav::sim::straight_line(p0_n, V, chi, 60, gam);
  const Vector3d v_n = V * Vector3d(std::cos(gam) * std::cos(chi), std::cos(gam) * std::sin(chi), -std::sin(gam));
  const Quaterniond q_nb = imunav::fusion::quat_from_euler<double>(0, gam, chi);
  for (double t = 0; t <= 60; t += 0.37) {
    const TrajectoryPoint pt = traj.at(t);
    EXPECT_LT((pt.p_n - (p0_n + v_n * t)).norm(), 1e-10) << t;
    EXPECT_LT((pt.v_n - v_n).norm(), 1e-13);
    EXPECT_LT(pt.a_n.norm(), 1e-13);
    EXPECT_LT(pt.w_b.norm(), 1e-13);
    EXPECT_LT(boxminus<double>(pt.q_nb, q_nb).norm(), 1e-14);
  }
  const Gravity<double> g = test_gravity();
  const std::vector<ImuTruthSample> imu = imunav::sim::exact_imu(traj, 100.0, g);
  ASSERT_EQ(imu.size(), 6000u);
  EXPECT_NEAR(imu.back().t, 60.0, 1e-12);
  const Eigen::Matrix3d R_bn = q_nb.toRotationMatrix().transpose();
  for (const ImuTruthSample& s : imu) {
    const Vector3d f_b = -R_bn * g.at(p0_n + v_n * (s.t - 0.005));
    EXPECT_LT((s.f_b - f_b).norm(), 1e-12) << s.t;
    EXPECT_LT(s.w_b.norm(), 1e-13);
  }
}

// A smoothstep speed change 5 -> 20 m/s over 20 s covers 5*20 + 15*20/2 = 250 m.
TEST(Trajectory, SpeedBlendDistance) {
  TrajectorySpec spec;
  spec.initial.speed_mps = 5;
  spec.initial.course_rad = -60 * kDeg;
  imunav::sim::Segment s;
  s.duration_s = 20;
  s.speed_mps = imunav::sim::Change{20, 0};
  spec.segments.push_back(s);
  const Trajectory traj(spec);
  const Vector3d u_n(std::cos(-60 * kDeg), std::sin(-60 * kDeg), 0);
  EXPECT_LT((traj.at(20).p_n - 250 * u_n).norm(), 1e-10);
  EXPECT_LT((traj.at(20).v_n - 20 * u_n).norm(), 1e-12);
  EXPECT_LT((traj.at(10).v_n - 12.5 * u_n).norm(), 1e-12);  // s(1/2) = 1/2
  // Peak acceleration 15/20 * s'(1/2) = 0.75 * 1.875 m/s^2 at mid-segment.
  EXPECT_NEAR(traj.at(10).a_n.dot(u_n), 0.75 * 1.875, 1e-12);
}

// A steady turn (initial course rate, no blend): a circle of radius V / r, after 60 s.
TEST(Trajectory, SteadyTurnIsACircle) {
  TrajectorySpec spec;
  const double V = 15, r = 7 * kDeg, chi0 = 20 * kDeg;
  spec.initial.p_n = Vector3d(5, 6, -7);
  spec.initial.speed_mps = V;
  spec.initial.course_rad = chi0;
  spec.initial.course_rate_rps = r;
  spec.segments.resize(1);
  spec.segments[0].duration_s = 60;
  const Trajectory traj(spec);
  const double R = V / r;
  for (double t = 0; t <= 60; t += 1.3) {
    const TrajectoryPoint pt = traj.at(t);
    const double chi = chi0 + r * t;
    const Vector3d p_n = spec.initial.p_n + R * Vector3d(std::sin(chi) - std::sin(chi0), -std::cos(chi) + std::cos(chi0), 0);
    EXPECT_LT((pt.p_n - p_n).norm(), 1e-9) << t;  // the brief: < 1e-9 m per minute
    EXPECT_LT((pt.a_n - V * r * Vector3d(-std::sin(chi), std::cos(chi), 0)).norm(), 1e-12);
    EXPECT_LT((pt.w_b - Vector3d(0, 0, r)).norm(), 1e-15);
  }
}

// p, v, q and their derivatives a, w_b agree (central differences) on the Combined route,
// and the position integral agrees with an independent composite Simpson rule.
TEST(Trajectory, DerivativesAreConsistent) {
  const Trajectory traj = imunav::sim::test_route(TestRoute::Combined);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0.01, 59.99);
  const double h = 1e-4;
  for (int i = 0; i < 200; ++i) {
    const double t = U(rng);
    const TrajectoryPoint pm = traj.at(t - h), p0 = traj.at(t), pp = traj.at(t + h);
    EXPECT_LT(((pp.p_n - pm.p_n) / (2 * h) - p0.v_n).norm(), 1e-6) << t;
    EXPECT_LT(((pp.v_n - pm.v_n) / (2 * h) - p0.a_n).norm(), 1e-6) << t;
    // q(t+h) = q(t-h) Exp(2h w_b(t) + O(h^3)).
    EXPECT_LT((boxminus<double>(pp.q_nb, pm.q_nb) / (2 * h) - p0.w_b).norm(), 1e-6) << t;
  }
  // Composite Simpson with 1 ms steps (error ~1e-13 m) and compensated sums.
  const int n = 60000;
  const double dt = 60.0 / n;
  Vector3d sum = Vector3d::Zero(), c = Vector3d::Zero();
  for (int k = 0; k <= n; ++k) {
    const double w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
    const Vector3d y = w * dt / 3 * traj.velocity_n(k * dt) - c;
    const Vector3d s = sum + y;
    c = (s - sum) - y;
    sum = s;
  }
  EXPECT_LT((traj.at(60).p_n - traj.spec().initial.p_n - sum).norm(), 1e-8);
}

// Each sample is the average over its interval, also for irregular stamps across breakpoints.
TEST(Trajectory, ImuSamplesAreIntervalAverages) {
  const Trajectory traj = imunav::sim::test_route(TestRoute::Combined);
  const Gravity<double> g = test_gravity();
  // Intervals crossing the breakpoints 5, 9, 11, 20, 24, 26, 30, 35 and 45 s.
  const std::vector<double> stamps = {0.013, 4.9987, 5.0021, 5.3, 25.0, 29.0001, 29.1, 45.5};
  const std::vector<ImuTruthSample> imu = imunav::sim::exact_imu(traj, stamps, g);
  ASSERT_EQ(imu.size(), stamps.size());
  double a = 0;
  for (size_t k = 0; k < stamps.size(); ++k) {
    const double b = stamps[k];
    const int n = 4000;  // composite Simpson
    Vector3d int_w = Vector3d::Zero(), int_f = Vector3d::Zero();
    for (int i = 0; i <= n; ++i) {
      const double w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
      const TrajectoryPoint pt = traj.at(a + (b - a) * i / n);
      int_w += w * pt.w_b;
      int_f += w * (pt.q_nb.toRotationMatrix().transpose() * (pt.a_n - g.at(pt.p_n)));
    }
    int_w /= 3.0 * n;
    int_f /= 3.0 * n;
    EXPECT_EQ(imu[k].t, b);
    EXPECT_LT((imu[k].w_b - int_w).norm(), 1e-10) << b;
    EXPECT_LT((imu[k].f_b - int_f).norm(), 1e-9) << b;
    a = b;
  }
  EXPECT_THROW(imunav::sim::exact_imu(traj, std::vector<double>{1.0, 1.0}, g), std::invalid_argument);
  EXPECT_THROW(traj.at(60.5), std::out_of_range);
}

TEST(Trajectory, RejectsBadSegments) {
  TrajectorySpec spec;
  EXPECT_THROW(Trajectory{spec}, std::invalid_argument);  // no segments
  spec.segments.resize(1);
  spec.segments[0].duration_s = 10;
  spec.segments[0].roll_rad = imunav::sim::Change{0.1, 11};
  EXPECT_THROW(Trajectory{spec}, std::invalid_argument);  // blend longer than the segment
  spec.segments[0].roll_rad.reset();
  spec.segments[0].course_rate_rps = imunav::sim::Change{0.1, 1};
  spec.segments[0].turn_radius_m = imunav::sim::Change{100, 1};
  EXPECT_THROW(Trajectory{spec}, std::invalid_argument);  // rate and radius
}

// ---- The filter's strapdown propagation ----------------------------------------------------

struct Errors {
  double p = 0, v = 0, att = 0;              // at the last sample: m, m/s, rad
  double max_p = 0, max_v = 0, max_att = 0;  // over all samples
};

// Pure propagation with the given samples, each held over (previous stamp, its stamp].
template <typename T>
Errors propagate(const Trajectory& traj, const std::vector<ImuTruthSample>& imu, const Gravity<double>& g) {
  FilterParams<T> params;
  params.imu_sample_rate_hz = T(kImuRateHz);
  params.gravity.g0_n = g.g0_n.cast<T>();
  params.gravity.gradient = g.gradient.cast<T>();
  ErrorStateFilter<T> filter(params);
  const TrajectoryPoint p0 = traj.at(traj.start_time());
  NominalVector<T> x = filter.state();
  namespace S = imunav::fusion::State;
  imunav::fusion::seg<S::Orientation>(x) = imunav::fusion::vec_from_quat<double>(p0.q_nb).cast<T>();
  imunav::fusion::seg<S::Position>(x) = p0.p_n.cast<T>();
  imunav::fusion::seg<S::Velocity>(x) = p0.v_n.cast<T>();
  EXPECT_TRUE(filter.set_state(x));

  Errors e;
  double t_prev = traj.start_time();
  for (const ImuTruthSample& s : imu) {
    EXPECT_TRUE(filter.predict(s.f_b.cast<T>(), s.w_b.cast<T>(), T(s.t - t_prev)));
    t_prev = s.t;
    const TrajectoryPoint truth = traj.at(s.t);
    e.p = (filter.position().template cast<double>() - truth.p_n).norm();
    e.v = (filter.velocity().template cast<double>() - truth.v_n).norm();
    e.att = boxminus<double>(truth.q_nb, filter.orientation().template cast<double>()).norm();
    e.max_p = std::max(e.max_p, e.p);
    e.max_v = std::max(e.max_v, e.v);
    e.max_att = std::max(e.max_att, e.att);
  }
  return e;
}

void report(const char* what, TestRoute route, const Errors& e) {
  std::printf("[ %-8s ] %-22s after 60 s: p %.2e m, v %.2e m/s, att %.2e rad (max %.2e m, %.2e m/s, %.2e rad)\n",
              what, imunav::sim::to_string(route), e.p, e.v, e.att, e.max_p, e.max_v, e.max_att);
}

class StrapdownExact : public ::testing::TestWithParam<TestRoute> {};

// Regular 400 Hz samples, double. Measured (final position / max velocity / max attitude):
//   StraightAccelerating 4.0e-5 m / 1.5e-6 m/s / 0;  LevelTurnRight 1.6e-5 / 5.9e-7 / 2.5e-14;
//   LevelTurnLeft 3.6e-6 / 4.9e-7 / 1.6e-14;  Climb 7.0e-5 / 2.3e-6 / 9.0e-15;
//   Combined 5.0e-4 / 4.9e-5 / 1.4e-6 (coning).
TEST_P(StrapdownExact, DoubleReproducesTrajectory) {
  const Trajectory traj = imunav::sim::test_route(GetParam());
  ASSERT_DOUBLE_EQ(traj.duration(), 60.0);
  const Gravity<double> g = test_gravity();
  const Errors e = propagate<double>(traj, imunav::sim::exact_imu(traj, kImuRateHz, g), g);
  report("double", GetParam(), e);
  EXPECT_LT(e.p, 0.01);
  EXPECT_LT(e.max_p, 0.01);
  EXPECT_LT(e.max_v, 2e-4);
  EXPECT_LT(e.max_att, 5e-6);
}

// Stamps jittered by +-20 % of the interval about the 400 Hz grid, and 6 samples dropped
// (the next sample is then held over two intervals). Jitter alone changes nothing (Combined:
// 5.4e-4 m instead of 5.0e-4 m). A dropped sample loses information: the attitude error is
// (w_k - w_k+1) dt ~ dw/dt dt^2, ~3e-6 rad in the Combined route's sway (0.5 rad/s^2), which
// tilts gravity into the horizontal channels: 0.4 .. 3 cm after 60 s per dropped sample.
// Measured final position: 4e-6 .. 1.4e-4 m for the first four routes, 3.5e-2 m for Combined.
TEST_P(StrapdownExact, IrregularStampsAndDroppedSamples) {
  const Trajectory traj = imunav::sim::test_route(GetParam());
  const Gravity<double> g = test_gravity();
  std::mt19937_64 rng(20240611 + static_cast<int>(GetParam()));
  std::uniform_real_distribution<double> jitter(-0.2 / kImuRateHz, 0.2 / kImuRateHz);
  const int n = static_cast<int>(traj.duration() * kImuRateHz);
  std::vector<double> stamps;
  for (int k = 1; k < n; ++k) stamps.push_back(traj.start_time() + k / kImuRateHz + jitter(rng));
  stamps.push_back(traj.end_time());
  // The sensor measures over its own intervals; the filter does not receive some samples.
  const std::vector<ImuTruthSample> measured = imunav::sim::exact_imu(traj, stamps, g);
  std::vector<bool> dropped(measured.size(), false);
  std::uniform_int_distribution<size_t> pick(1, measured.size() - 2);
  for (int i = 0; i < 6; ++i) dropped[pick(rng)] = true;
  std::vector<ImuTruthSample> received;
  for (size_t k = 0; k < measured.size(); ++k)
    if (!dropped[k]) received.push_back(measured[k]);
  ASSERT_LT(received.size(), measured.size());

  const Errors e = propagate<double>(traj, received, g);
  report("jitter", GetParam(), e);
  EXPECT_LT(e.p, 0.05);
  EXPECT_LT(e.max_p, 0.05);
  EXPECT_LT(e.max_v, 2e-3);
  EXPECT_LT(e.max_att, 1e-4);
}

// Single precision (the embedded build): round-off dominates. Measured final position
// 8e-3 .. 0.17 m (max 0.17 m, Climb), velocity <= 1.1e-2 m/s, attitude <= 7e-5 rad.
TEST_P(StrapdownExact, FloatStaysClose) {
  const Trajectory traj = imunav::sim::test_route(GetParam());
  const Gravity<double> g = test_gravity();
  const Errors e = propagate<float>(traj, imunav::sim::exact_imu(traj, kImuRateHz, g), g);
  report("float", GetParam(), e);
  EXPECT_LT(e.max_p, 0.5);
  EXPECT_LT(e.max_v, 0.05);
  EXPECT_LT(e.max_att, 5e-4);
}

INSTANTIATE_TEST_SUITE_P(Routes, StrapdownExact, ::testing::ValuesIn(kRoutes),
                         [](const ::testing::TestParamInfo<TestRoute>& param_info) {
                           return std::string(imunav::sim::to_string(param_info.param));
                         });

}  // namespace
