// The simulator's sensor error models (sim/sensors.hpp) against their parameters:
// Allan deviations of long static IMU runs (white noise, bias random walk, bias instability),
// turn-on biases, deterministic errors, saturation and quantisation, IMU time stamps and gaps,
// GNSS errors, outliers and outages, magnetometer errors and disturbances.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "imunav/analysis/allan.hpp"
#include "imunav/sim/allan_variance.hpp"
#include "imunav/earth/magnetic.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/sensors.hpp"
#include "imunav/sim/simulate.hpp"

namespace {

using namespace imunav;
using namespace imunav::earth;
using namespace imunav::sim;
using namespace imunav::analysis;
using Eigen::Vector3d;

constexpr double kDeg = M_PI / 180.0;

// A static IMU: constant truth, per-axis outputs of the gyro (g) and accelerometer (a).
struct StaticRun {
  std::vector<double> g[3], a[3];
};
StaticRun run_static(const ImuModel& m, double duration_s, std::uint64_t seed) {
  ImuErrorModel e(m, seed);
  const auto n = static_cast<std::size_t>(duration_s * m.rate_hz);
  StaticRun r;
  for (int i = 0; i < 3; ++i) {
    r.g[i].reserve(n);
    r.a[i].reserve(n);
  }
  const Vector3d f(0, 0, -9.80665), w = Vector3d::Zero();
  Vector3d fm, wm;
  for (std::size_t k = 0; k < n; ++k) {
    e.measure(f, w, fm, wm);
    for (int i = 0; i < 3; ++i) {
      r.g[i].push_back(wm[i]);
      r.a[i].push_back(fm[i]);
    }
  }
  return r;
}

// The Allan deviation of the three axes pooled (AVAR averaged over the axes: 3x the degrees of
// freedom of one axis; the axes share their parameters in these tests).
double pooled_adev(const std::vector<double> (&y)[3], double rate_hz, double tau) {
  double v = 0;
  for (int i = 0; i < 3; ++i) v += std::pow(overlapping_allan_deviation(y[i], rate_hz, tau).adev, 2);
  return std::sqrt(v / 3);
}

double sample_std(const std::vector<double>& x) {
  double m = 0;
  for (double v : x) m += v;
  m /= static_cast<double>(x.size());
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(x.size() - 1));
}
double mean(const std::vector<double>& x) {
  double m = 0;
  for (double v : x) m += v;
  return m / static_cast<double>(x.size());
}

// ---- Allan deviation -----------------------------------------------------------------------

// The overlapping estimator on sequences with a known answer: white samples of sigma s at fs
// have ADEV(tau) = s / sqrt(fs tau); a ramp (constant rate slope) has ADEV = slope tau / sqrt 2.
TEST(Allan, KnownSequences) {
  Rng rng(42);
  std::vector<double> y(1000000);
  for (double& v : y) v = 0.5 + 2.0 * rng.normal();
  for (double tau : {0.01, 0.1, 1.0, 10.0}) {
    const AllanPoint p = overlapping_allan_deviation(y, 100.0, tau);
    EXPECT_NEAR(p.adev / (2.0 / std::sqrt(100.0 * tau)), 1.0, 0.05) << tau;
    EXPECT_EQ(p.terms, y.size() + 1 - 2 * static_cast<std::size_t>(std::round(tau * 100)));
  }
  std::vector<double> ramp(10000);
  for (std::size_t k = 0; k < ramp.size(); ++k) ramp[k] = 3e-3 * static_cast<double>(k) / 10.0;  // 3e-3 / s at 10 Hz
  for (double tau : {0.1, 1.0, 30.0}) EXPECT_NEAR(overlapping_allan_deviation(ramp, 10.0, tau).adev, 3e-3 * tau / std::sqrt(2.0), 1e-12);
  const std::vector<std::size_t> m = allan_cluster_sizes(1000, 5);
  EXPECT_EQ(m.front(), 1u);
  EXPECT_LE(m.back(), 499u);
  EXPECT_TRUE(std::is_sorted(m.begin(), m.end()));
  // GM Allan variance: small-tau series joins the closed form, peak 0.6174 sigma at 1.89 T.
  EXPECT_NEAR(allan_variance_gauss_markov(1, 100, 0.0999) / 0.0999, allan_variance_gauss_markov(1, 100, 0.1001) / 0.1001,
              1e-8);
  EXPECT_NEAR(std::sqrt(allan_variance_gauss_markov(1, 100, 189)), 0.6174, 5e-4);
}

// ---- IMU -----------------------------------------------------------------------------------

// The ADIS16505-2 preset, 1 h static at 100 Hz: ADEV(1 s) = the noise density N per axis (the
// other terms add < 0.5 % there). Measured: see the printed ratios.
TEST(ImuNoise, WhiteNoiseOfThePresetAtOneSecond) {
  ImuModel m = load_imu_preset(default_sensor_dir() + "/adis16505-2.json");
  m.rate_hz = 100;
  const StaticRun r = run_static(m, 3600, 11);
  for (int i = 0; i < 3; ++i) {
    const double g = overlapping_allan_deviation(r.g[i], m.rate_hz, 1.0).adev;
    const double a = overlapping_allan_deviation(r.a[i], m.rate_hz, 1.0).adev;
    std::printf("[ adev     ] axis %d tau 1 s: gyro %.4e (N %.4e, ratio %.4f)  accel %.4e (N %.4e, ratio %.4f)\n", i, g,
                m.gyro.noise_density[i], g / m.gyro.noise_density[i], a, m.accel.noise_density[i],
                a / m.accel.noise_density[i]);
    EXPECT_NEAR(g / m.gyro.noise_density[i], 1.0, 0.10);
    EXPECT_NEAR(a / m.accel.noise_density[i], 1.0, 0.10);
    EXPECT_NEAR(model_allan_deviation(m, true, i, 1.0) / m.gyro.noise_density[i], 1.0, 0.005);
  }
}

// White noise N and bias random walk K (no other terms), 100 h at 4 Hz: ADEV follows
// sqrt(N^2/tau + K^2 tau/3); at 1 s it is N, beyond ~100 s the random walk K sqrt(tau/3).
TEST(ImuNoise, RandomWalkAtLongAveragingTimes) {
  ImuModel m;
  m.rate_hz = 4;
  m.gyro.noise_density = Vector3d::Constant(1e-3);
  m.gyro.bias_random_walk = Vector3d::Constant(2e-4);
  m.accel.noise_density = Vector3d::Constant(2e-3);
  m.accel.bias_random_walk = Vector3d::Constant(5e-4);
  const StaticRun r = run_static(m, 100 * 3600, 12);
  const double g1 = pooled_adev(r.g, m.rate_hz, 1.0), a1 = pooled_adev(r.a, m.rate_hz, 1.0);
  std::printf("[ adev     ] white at 1 s: gyro %.4e vs N %.4e (%.4f), accel %.4e vs %.4e (%.4f)\n", g1, 1e-3, g1 / 1e-3, a1,
              2e-3, a1 / 2e-3);
  EXPECT_NEAR(g1 / model_allan_deviation(m, true, 0, 1.0), 1.0, 0.10);
  EXPECT_NEAR(a1 / model_allan_deviation(m, false, 0, 1.0), 1.0, 0.10);
  for (double tau : {100.0, 300.0, 1000.0}) {
    const double g = pooled_adev(r.g, m.rate_hz, tau), a = pooled_adev(r.a, m.rate_hz, tau);
    const double gk = 2e-4 * std::sqrt(tau / 3), ak = 5e-4 * std::sqrt(tau / 3);
    std::printf("[ adev     ] tau %5.0f s: gyro %.4e vs K sqrt(tau/3) %.4e (%.4f, model %.4f), accel %.4e vs %.4e (%.4f)\n",
                tau, g, gk, g / gk, g / model_allan_deviation(m, true, 0, tau), a, ak, a / ak);
    EXPECT_NEAR(g / model_allan_deviation(m, true, 0, tau), 1.0, 0.10) << tau;
    EXPECT_NEAR(a / model_allan_deviation(m, false, 0, tau), 1.0, 0.10) << tau;
    if (tau >= 300) {
      EXPECT_NEAR(g / gk, 1.0, 0.10) << tau;
      EXPECT_NEAR(a / ak, 1.0, 0.10) << tau;
    }
  }
}

// Bias instability B alone: as one Gauss-Markov process the Allan deviation peaks at B near
// tau = 1.89 T; as flicker it is flat at about B from ~2 T_min to ~T_max / 2.
TEST(ImuNoise, BiasInstabilityFloor) {
  ImuModel m;
  m.rate_hz = 10;
  m.gyro.bias_instability = Vector3d::Constant(1e-4);
  m.accel.bias_instability = Vector3d::Constant(5e-4);
  m.bias_instability_correlation_s = 100;
  const StaticRun r = run_static(m, 40 * 3600, 13);
  const double g = pooled_adev(r.g, m.rate_hz, 189), a = pooled_adev(r.a, m.rate_hz, 189);
  std::printf("[ adev     ] Gauss-Markov T 100 s, peak at 189 s: gyro %.4e vs B %.4e (%.4f), accel %.4e vs %.4e (%.4f)\n", g,
              1e-4, g / 1e-4, a, 5e-4, a / 5e-4);
  EXPECT_NEAR(g / 1e-4, 1.0, 0.10);
  EXPECT_NEAR(a / 5e-4, 1.0, 0.10);
  for (double tau : {10.0, 50.0, 500.0, 2000.0})
    EXPECT_NEAR(pooled_adev(r.g, m.rate_hz, tau) / model_allan_deviation(m, true, 0, tau), 1.0, 0.10) << tau;

  m.bias_instability_model = BiasInstabilityModel::Flicker;
  m.flicker_min_correlation_s = 2;
  m.bias_instability_correlation_s = 2000;
  ASSERT_EQ(bias_instability_terms(m, m.gyro.bias_instability).size(), 7u);
  double lo = 1, hi = 0;
  for (double tau = 5; tau <= 1000; tau *= 1.5) {
    const double ratio = model_allan_deviation(m, true, 0, tau) / 1e-4;
    lo = std::min(lo, ratio);
    hi = std::max(hi, ratio);
  }
  std::printf("[ adev     ] flicker 2 .. 2000 s: model ADEV / B in [%.3f, %.3f] for tau 5 .. 1000 s\n", lo, hi);
  EXPECT_LE(hi, 1.0 + 1e-9);
  EXPECT_GT(lo, 0.85);
  const StaticRun rf = run_static(m, 40 * 3600, 14);
  for (double tau : {10.0, 100.0, 500.0}) {
    const double v = pooled_adev(rf.g, m.rate_hz, tau);
    std::printf("[ adev     ] flicker tau %4.0f s: gyro %.4e (%.4f of B, model %.4f)\n", tau, v, v / 1e-4,
                v / model_allan_deviation(m, true, 0, tau));
    EXPECT_NEAR(v / model_allan_deviation(m, true, 0, tau), 1.0, 0.10) << tau;
  }
}

// Turn-on biases are constant within a run and N(0, sigma^2) across runs.
TEST(ImuErrors, TurnOnBiasAcrossRuns) {
  ImuModel m;
  m.gyro.turn_on_bias = Vector3d(1e-3, 2e-3, 3e-3);
  m.accel.turn_on_bias = Vector3d::Constant(0.05);
  std::vector<double> g[3], a[3];
  for (std::uint64_t seed = 0; seed < 1000; ++seed) {
    ImuErrorModel e(m, stream_seed(seed, 1));
    for (int i = 0; i < 3; ++i) {
      g[i].push_back(e.gyro_turn_on_bias()[i]);
      a[i].push_back(e.accel_turn_on_bias()[i]);
    }
    if (seed == 0) {  // constant within the run, and the whole bias
      const Vector3d b0 = e.gyro_bias();
      Vector3d f, w;
      for (int k = 0; k < 100; ++k) e.measure(Vector3d::Zero(), Vector3d::Zero(), f, w);
      EXPECT_EQ(e.gyro_bias(), b0);
      EXPECT_LT((w - b0).norm(), 1e-15);
    }
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(sample_std(g[i]) / m.gyro.turn_on_bias[i], 1.0, 0.08) << i;
    EXPECT_NEAR(sample_std(a[i]) / 0.05, 1.0, 0.08) << i;
    EXPECT_LT(std::abs(mean(g[i])), 4 * m.gyro.turn_on_bias[i] / std::sqrt(1000.0));
  }
}

// Scale factor, misalignment and a fixed bias act as y = (I + diag(s) + M) x + b exactly;
// saturation clamps; quantisation rounds to multiples of the LSB.
TEST(ImuErrors, DeterministicErrorsSaturationQuantisation) {
  ImuModel m;
  m.gyro.scale_factor_ppm = Vector3d(1000, -2000, 500);
  m.gyro.misalignment << 0, 1e-3, -2e-3, 3e-3, 0, 1e-3, -1e-3, 2e-3, 0;
  m.gyro.bias = Vector3d(0.01, -0.02, 0.03);
  m.accel.range = Vector3d::Constant(20.0);
  m.accel.lsb = Vector3d::Constant(0.01);
  ImuErrorModel e(m, 5);
  const Vector3d w(0.5, -1.0, 2.0), f(3.14159, -25.0, 30.0);
  Vector3d fm, wm;
  e.measure(f, w, fm, wm);
  Eigen::Matrix3d M = Eigen::Matrix3d::Identity() + m.gyro.misalignment;
  M.diagonal() += m.gyro.scale_factor_ppm * 1e-6;
  EXPECT_LT((wm - (M * w + m.gyro.bias)).norm(), 1e-15);
  EXPECT_NEAR(fm.x(), 3.14, 1e-12);
  EXPECT_EQ(fm.y(), -20.0);
  EXPECT_EQ(fm.z(), 20.0);
  // Noise with a coarse LSB: every value a multiple of it.
  m.accel.noise_density = Vector3d::Constant(0.01);
  ImuErrorModel q(m, 6);
  for (int k = 0; k < 1000; ++k) {
    q.measure(Vector3d(0.123, 0, -9.8), Vector3d::Zero(), fm, wm);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(fm[i] / 0.01, std::round(fm[i] / 0.01), 1e-9);
  }
  // Process noise that matches the model (insfilterMARG semantics).
  ImuModel n;
  n.rate_hz = 200;
  n.gyro.noise_density = Vector3d::Constant(1e-4);
  n.gyro.bias_random_walk = Vector3d::Constant(1e-6);
  n.accel.noise_density = Vector3d::Constant(2e-3);
  n.accel.lsb = Vector3d::Constant(1e-3);
  const imunav::fusion::ProcessNoise<double> pn = matching_process_noise(n);
  EXPECT_DOUBLE_EQ(pn.gyroscope_noise.x(), 1e-8 * 200);
  EXPECT_DOUBLE_EQ(pn.gyroscope_bias_noise.x(), 1e-12 / 200);
  EXPECT_DOUBLE_EQ(pn.accelerometer_noise.x(), 4e-6 * 200 + 1e-6 / 12);
}

// ---- Through the simulator: IMU stamps, GNSS, magnetometer ------------------------------------

Scenario scenario_from_text(const std::string& text) {
  return scenario_from_json(nlohmann::json::parse(text), "inline.json", scenario_preset_dirs("inline.json"));
}

// Missing samples (probability of a gap, 1..burst samples each) and time-stamp jitter.
TEST(ImuErrors, MissingSamplesAndJitter) {
  const Scenario sc = scenario_from_text(R"({
    "start": {"lat_deg": 10, "lon_deg": 20, "utc": "2026-01-01T00:00:00Z"},
    "segments": [{"hold": {"duration_s": 600}}],
    "imu": {"rate_hz": 100, "missing_sample_probability": 0.002, "missing_burst_samples": 5, "time_jitter_s": 0.0005}
  })");
  SimulationReport rep;
  const imunav::Dataset ds = simulate(sc, 3, &rep);
  const std::size_t n = 60000;
  ASSERT_EQ(rep.imu_samples + rep.imu_dropped, n);
  // Each sample not already in a gap starts one with p, of mean length 3: a fraction 3p / (1 + 2p).
  const double expected = n * 0.002 * 3 / (1 + 0.002 * 2);
  std::printf("[ imu      ] %zu of %zu samples missing (expected about %.0f)\n", rep.imu_dropped, n, expected);
  EXPECT_NEAR(static_cast<double>(rep.imu_dropped), expected, 4 * std::sqrt(expected * 11 / 3));  // var: gaps (9 + 2)
  std::vector<double> jitter;
  for (std::size_t k = 0; k < ds.imu.size(); ++k) {
    if (k) {
      ASSERT_GT(ds.imu[k].t, ds.imu[k - 1].t);
    }
    const double grid = std::round(ds.imu[k].t * 100) / 100;
    jitter.push_back(ds.imu[k].t - grid);
    ASSERT_LE(std::abs(jitter.back()), 0.4 / 100 + 1e-12);
  }
  EXPECT_NEAR(sample_std(jitter) / 0.0005, 1.0, 0.03);
}

// GNSS: position and velocity errors against the truth at t - latency have the configured
// spread; outliers come at the configured rate; nothing inside the outages; correlated errors
// have the configured correlation.
TEST(GnssErrors, SpreadOutliersOutagesLatency) {
  const Scenario sc = scenario_from_text(R"({
    "start": {"lat_deg": 45, "lon_deg": 7, "alt_m": 300, "utc": "2026-01-01T00:00:00Z", "course_deg": 30},
    "segments": [{"accelerate": {"to_speed_mps": 15, "duration_s": 20}},
                 {"turn": {"rate_deg_s": 3, "duration_s": 400}},
                 {"turn": {"rate_deg_s": -5, "duration_s": 580}}],
    "imu": {"rate_hz": 5},
    "gnss": {"rate_hz": 10, "horizontal_sigma_m": 2.0, "vertical_sigma_m": 4.0, "velocity_sigma_m_s": 0.1,
             "latency_s": 0.25, "outlier_probability": 0.02, "outlier_min_m": 30, "outlier_max_m": 60,
             "reported_h_acc_m": 1.5, "reported_accuracy_factor": 0.8, "fix": 4,
             "outages": [{"start_s": 100, "end_s": 130}, {"start_s": 500, "end_s": 560}]},
    "gnss_lever_arm_m": [1.0, 0.5, -1.5]
  })");
  SimulationReport rep;
  const imunav::Dataset ds = simulate(sc, 21, &rep);
  const Trajectory traj(sc.trajectory);
  const LocalFrame frame(sc.start);
  ASSERT_EQ(rep.gnss_fixes + rep.gnss_outage_slots, 10000u);
  EXPECT_EQ(rep.gnss_outage_slots, 300u + 600u + 2u);  // two outages, and t - latency < 0 for 0.1, 0.2
  std::vector<double> en, ee, ed, evn, eve, evd;
  std::size_t big = 0;
  double mean_lag_error = 0;
  for (const auto& g : ds.gnss) {
    ASSERT_FALSE((g.t >= 100 && g.t < 130) || (g.t >= 500 && g.t < 560)) << g.t;
    ASSERT_EQ(g.fix, 4);
    ASSERT_DOUBLE_EQ(g.h_acc_m, 1.5 * 0.8);
    ASSERT_DOUBLE_EQ(g.v_acc_m, 4.0 * 0.8);
    const TrajectoryPoint pt = traj.at(g.t - 0.25);
    const Eigen::Matrix3d R = pt.q_nb.toRotationMatrix();
    const Vector3d l(1.0, 0.5, -1.5);
    const Vector3d e = frame.to_ned({g.lat_deg, g.lon_deg, g.alt_m}) - (pt.p_n + R * l);
    // Velocity in the local NED at the fix, nearly the tangent-plane axes (< 1e-4 rad here).
    const Vector3d ev = g.v_ned - (pt.v_n + R * pt.w_b.cross(l));
    mean_lag_error += (frame.to_ned({g.lat_deg, g.lon_deg, g.alt_m}) - traj.at(g.t).p_n - traj.at(g.t).q_nb * l).norm();
    if (e.norm() > 20) {
      ++big;
      EXPECT_TRUE(std::binary_search(rep.gnss_outlier_t.begin(), rep.gnss_outlier_t.end(), g.t));
      continue;
    }
    en.push_back(e.x());
    ee.push_back(e.y());
    ed.push_back(e.z());
    evn.push_back(ev.x());
    eve.push_back(ev.y());
    evd.push_back(ev.z());
  }
  const double N = static_cast<double>(ds.gnss.size());
  std::printf("[ gnss     ] %zu fixes, %zu outliers (%.4f, configured 0.02); std N %.4f E %.4f D %.4f m (2, 2, 4), "
              "velocity %.4f %.4f %.4f m/s (0.1)\n",
              ds.gnss.size(), big, big / N, sample_std(en), sample_std(ee), sample_std(ed), sample_std(evn),
              sample_std(eve), sample_std(evd));
  EXPECT_EQ(big, rep.gnss_outlier_t.size());
  EXPECT_NEAR(big / N, 0.02, 3 * std::sqrt(0.02 * 0.98 / N));
  EXPECT_NEAR(sample_std(en) / 2.0, 1.0, 0.03);
  EXPECT_NEAR(sample_std(ee) / 2.0, 1.0, 0.03);
  EXPECT_NEAR(sample_std(ed) / 4.0, 1.0, 0.03);
  for (const auto* v : {&evn, &eve, &evd}) EXPECT_NEAR(sample_std(*v) / 0.1, 1.0, 0.03);
  for (const auto* v : {&en, &ee}) EXPECT_LT(std::abs(mean(*v)), 4 * 2.0 / std::sqrt(N));
  // Against the truth at the stamp the latency shows: 15 m/s * 0.25 s.
  EXPECT_GT(mean_lag_error / N, 3.0);

  // Correlated position errors: lag-1 autocorrelation e^(-dt / T), stationary sigma.
  Scenario sc2 = sc;
  sc2.gnss->outlier_probability = 0;
  sc2.gnss->latency_s = 0;
  sc2.gnss->outages.clear();
  sc2.gnss->correlation_s = 5;
  const imunav::Dataset d2 = simulate(sc2, 22);
  std::vector<double> x;
  for (const auto& g : d2.gnss) {
    const TrajectoryPoint pt = traj.at(g.t);
    x.push_back((frame.to_ned({g.lat_deg, g.lon_deg, g.alt_m}) - (pt.p_n + pt.q_nb * Vector3d(1.0, 0.5, -1.5))).x());
  }
  double c = 0, s = 0;
  const double mx = mean(x);
  for (std::size_t k = 1; k < x.size(); ++k) c += (x[k] - mx) * (x[k - 1] - mx);
  for (double v : x) s += (v - mx) * (v - mx);
  std::printf("[ gnss     ] correlated: lag-1 autocorrelation %.4f (expected %.4f), std %.3f m\n", c / s,
              std::exp(-0.1 / 5), sample_std(x));
  EXPECT_NEAR(c / s, std::exp(-0.1 / 5), 0.01);
  EXPECT_NEAR(sample_std(x) / 2.0, 1.0, 0.25);  // few independent values: 1000 s / 5 s
}

// Magnetometer: measured - (W (R_sb m_b) + b_hard) has the configured noise; the disturbances
// shift it by their offsets inside their windows (rotated into the sensor axes).
TEST(MagErrors, NoiseHardSoftIronDisturbances) {
  const Scenario sc = scenario_from_text(R"({
    "start": {"lat_deg": 60, "lon_deg": 25, "alt_m": 20, "utc": "2026-03-01T12:00:00Z", "course_deg": 10},
    "segments": [{"hold": {"duration_s": 10}},
                 {"walk": {"speed_mps": 1.4, "duration_s": 200}},
                 {"turn": {"rate_deg_s": 30, "angle_deg": 270}},
                 {"walk": {"speed_mps": 1.4, "duration_s": 100}}],
    "imu": {"rate_hz": 5},
    "mag": {"rate_hz": 50, "noise_ut": [0.5, 0.4, 0.6], "hard_iron_ut": [10, -5, 20],
            "soft_iron": [[1.05, 0.02, 0], [0.02, 0.95, 0.01], [0, 0.01, 1.0]],
            "disturbances": [{"start_s": 50, "end_s": 80, "offset_ut": [5, -3, 7]},
                             {"start_s": 150, "end_s": 170, "offset_ut": [0, 8, 0], "frame": "body"}]},
    "sensor_to_body": {"rpy_deg": [180, 0, 90]}
  })");
  const imunav::Dataset ds = simulate(sc, 31);
  const Trajectory traj(sc.trajectory);
  const LocalFrame frame(sc.start);
  const MagneticField wmm;
  const MagModel& m = *sc.mag;
  const Eigen::Matrix3d R_sb = sc.R_body_sensor.transpose();
  std::vector<double> r[3];
  Vector3d in_ned = Vector3d::Zero(), in_body = Vector3d::Zero();
  int n_ned = 0, n_body = 0;
  for (const auto& s : ds.mag) {
    const TrajectoryPoint pt = traj.at(s.t);
    const Geodetic p = frame.to_geodetic(pt.p_n);
    const Vector3d m_n = R_ned_ecef(sc.start) * R_ned_ecef(p).transpose() *
                         wmm.field_ned_ut(p, sc.decimal_year + s.t / (365.25 * 86400));
    const Eigen::Matrix3d R_bn = pt.q_nb.toRotationMatrix().transpose();
    const Vector3d expected = m.soft_iron * (R_sb * (R_bn * m_n)) + m.hard_iron_ut;
    const Vector3d d = s.m_s - expected;
    if (s.t >= 50 && s.t < 80) {
      in_ned += d - m.soft_iron * R_sb * R_bn * Vector3d(5, -3, 7);
      ++n_ned;
    } else if (s.t >= 150 && s.t < 170) {
      in_body += d - m.soft_iron * R_sb * Vector3d(0, 8, 0);
      ++n_body;
    } else {
      for (int i = 0; i < 3; ++i) r[i].push_back(d[i]);
    }
  }
  std::printf("[ mag      ] %zu samples; noise std %.4f %.4f %.4f uT (0.5, 0.4, 0.6)\n", ds.mag.size(), sample_std(r[0]),
              sample_std(r[1]), sample_std(r[2]));
  EXPECT_NEAR(sample_std(r[0]) / 0.5, 1.0, 0.03);
  EXPECT_NEAR(sample_std(r[1]) / 0.4, 1.0, 0.03);
  EXPECT_NEAR(sample_std(r[2]) / 0.6, 1.0, 0.03);
  for (int i = 0; i < 3; ++i) EXPECT_LT(std::abs(mean(r[i])), 0.05);
  ASSERT_EQ(n_ned, 1500);
  ASSERT_EQ(n_body, 1000);
  EXPECT_LT((in_ned / n_ned).norm(), 0.1);  // the offset explains the shift (mean noise ~0.015)
  EXPECT_LT((in_body / n_body).norm(), 0.1);
}

}  // namespace
