// Noise tuning (tuning/tune.hpp) on simulated drives with known sensors (sim/simulate.hpp):
//  - truth-free tuning (negative log-likelihood of the innovations) recovers the gyro and
//    accelerometer noise densities within a factor of 1.5 from starting values 10x off;
//  - tuning against the reference or truth-free on one seed lowers the forward position error on
//    another seed compared with the untuned defaults, and the sigmas stay honest there; the prior
//    keeps it from over-fitting one recording;
//  - the tuned file loads back with io::load_config (its tuning_report is ignored).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "imunav/engine/fuse.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/dataset_writer.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/sensors.hpp"
#include "imunav/sim/simulate.hpp"
#include "imunav/tuning/tune.hpp"
#include "tuning/drives.hpp"
#include "support/matching_config.hpp"

namespace {

using namespace imunav;
using namespace imunav::test_tune;
using nlohmann::json;

TEST(Tune, TruthFreeRecoversImuNoiseDensities) {
  const auto t0 = std::chrono::steady_clock::now();
  const json sc = precise_scenario();
  const imunav::Dataset data = simulate(sc, 7);
  const imunav::Config truth_cfg = matching_config(sc, 0.05);
  const double fs = 100;
  const double Ng = std::sqrt(truth_cfg.process_noise.gyroscope_noise[0] / fs);
  const double Na = std::sqrt(truth_cfg.process_noise.accelerometer_noise[0] / fs);

  // Densities 10x off (variances 100x): gyro too large, accelerometer too small.
  imunav::Config start_cfg = truth_cfg;
  start_cfg.process_noise.gyroscope_noise *= 100.0;
  start_cfg.process_noise.accelerometer_noise /= 100.0;

  tuning::TuneOptions opt;
  opt.truth_free = true;
  opt.params = {"gyroscope_noise", "accelerometer_noise"};
  opt.on_iteration = print_iteration;
  const tuning::TuneResult r = tuning::tune({data}, start_cfg, opt);

  const double ng = std::sqrt(r.config.process_noise.gyroscope_noise[0] / fs);
  const double na = std::sqrt(r.config.process_noise.accelerometer_noise[0] / fs);
  std::printf("truth-free: gyro_noise_density %.4g (true %.4g, factor %.3f), accel_noise_density %.4g (true %.4g, "
              "factor %.3f); NLL %.2f -> %.2f, %d iterations, %zu runs, %.1f s\n",
              ng, Ng, ng / Ng, na, Na, na / Na, r.cost_before, r.cost_after, r.iterations, r.filter_runs,
              seconds_since(t0));
  EXPECT_LT(std::abs(std::log(ng / Ng)), std::log(1.5));
  EXPECT_LT(std::abs(std::log(na / Na)), std::log(1.5));
  EXPECT_LT(r.cost_after, r.cost_before);
}

TEST(Tune, TunedOnOneSeedLowersThePositionErrorOnAnother) {
  const auto t0 = std::chrono::steady_clock::now();
  const json sc = consumer_scenario();
  const imunav::Dataset train = simulate(sc, 1), test = simulate(sc, 2);
  // The untuned defaults, with the heading from the magnetometer (the GNSS in-motion alignment is
  // not what is tested here) and the forward filter only (the smoother costs 30x the run time).
  imunav::Config defaults = imunav::test::plain_config();
  defaults.init.heading_source = "mag";
  defaults.smoother.enabled = false;

  tuning::TuneOptions opt;
  opt.max_iterations = 15;
  opt.on_iteration = print_iteration;
  const analysis::ErrorStats matched = tuning::truth_errors(test, [&] {
    imunav::Config c = matching_config(sc, 0.5);
    c.init.heading_source = "mag";
    c.smoother.enabled = false;
    return c;
  }());
  std::printf("seed 2 with the matching noises: horizontal RMS %.3f m\n", matched.horizontal_rms_m);
  const tuning::TuneResult r = tuning::tune({train}, defaults, opt);
  const analysis::ErrorStats before = tuning::truth_errors(test, defaults);
  const analysis::ErrorStats after = tuning::truth_errors(test, r.config);
  std::printf("truth tuning on seed 1 (%d iterations, %zu runs, cost %.4g -> %.4g): seed 2 horizontal RMS %.3f -> %.3f m, "
              "vertical RMS %.3f -> %.3f m, %.1f s\n",
              r.iterations, r.filter_runs, r.cost_before, r.cost_after, before.horizontal_rms_m, after.horizontal_rms_m,
              before.vertical_rms_m, after.vertical_rms_m, seconds_since(t0));
  for (const auto& p : r.params) std::printf("  %s %.4g -> %.4g\n", p.key.c_str(), p.start, p.value);
  EXPECT_LT(r.cost_after, r.cost_before);
  EXPECT_LT(after.horizontal_rms_m, before.horizontal_rms_m);
  for (const auto& p : r.params) EXPECT_FALSE(p.at_bound) << p.key;  // the prior keeps them determined
  // The tuned sigmas describe seed 2's forward errors (the consistency penalties, tune.hpp).
  const tuning::Consistency honest = tuning::assess(test, r.config, tuning::Objective::forward);
  print_consistency("truth-tuned, seed 2", honest);
  expect_honest(honest, "truth-tuned, seed 2");

  // The same without the reference: the innovations alone also improve on the defaults.
  tuning::TuneOptions tf = opt;
  tf.truth_free = true;
  const tuning::TuneResult f = tuning::tune({train}, defaults, tf);
  const analysis::ErrorStats after_tf = tuning::truth_errors(test, f.config);
  const tuning::Consistency honest_tf = tuning::assess(test, f.config, tuning::Objective::forward);
  print_consistency("truth-free-tuned, seed 2", honest_tf);
  expect_honest(honest_tf, "truth-free-tuned, seed 2");
  std::printf("truth-free tuning on seed 1 (%d iterations, NLL %.6g -> %.6g): seed 2 horizontal RMS %.3f -> %.3f m, %.1f s\n",
              f.iterations, f.cost_before, f.cost_after, before.horizontal_rms_m, after_tf.horizontal_rms_m, seconds_since(t0));
  for (const auto& p : f.params) std::printf("  %s %.4g -> %.4g\n", p.key.c_str(), p.start, p.value);
  EXPECT_LT(after_tf.horizontal_rms_m, before.horizontal_rms_m);
}

// The log-normal prior (TuneOptions::prior_decades). Without it (prior_decades = 0), truth tuning
// on seeds 3, 5, 7, 9, 11 left 2 to 5 parameters at their bounds each (process noises of 1e-12),
// and the tuned filter did worse on the next seed for seeds 5 (1.04 -> 1.95 m) and 11 (diverged:
// 1.08 -> 56 m). With it, on the same pairs the tuned noises stay inside their bounds, never do
// much worse than the untuned start and not worse on average; a very narrow prior keeps the start.
// How much worse a single pair may get is set by how the 15 iterations end, not by the prior:
// the training cost flattens out (2.47 -> 2.46 over the last 8 iterations of seed 3) along a
// valley where the next seed's RMS differs by tens of percent, and where the search stops in it
// depends on rounding. Seed 3 -> 4 measured -19 %, -15 % and +38 % with three covariance kernels
// that agree to 1e-16 (the previous and the present row kernel, and the column kernel); the other
// four pairs were identical (+20, -17, +17, -8 %). The bounds (1.5 per pair, 1.15 for the
// geometric mean) leave room for that and still fail the over-fit above (1.95x, 56x).
TEST(Tune, ThePriorStopsTheOverFitToOneRecording) {
  const auto t0 = std::chrono::steady_clock::now();
  const json sc = consumer_scenario();
  imunav::Config defaults = imunav::test::plain_config();
  defaults.init.heading_source = "mag";
  defaults.smoother.enabled = false;
  tuning::TuneOptions opt;
  opt.max_iterations = 15;
  double log_ratio_sum = 0;
  int pairs = 0;
  for (std::uint64_t seed = 3; seed <= 11; seed += 2, ++pairs) {
    const imunav::Dataset train = simulate(sc, seed), test = simulate(sc, seed + 1);
    const tuning::TuneResult r = tuning::tune({train}, defaults, opt);
    const analysis::ErrorStats before = tuning::truth_errors(test, defaults);
    const analysis::ErrorStats after = tuning::truth_errors(test, r.config);
    const double ratio = after.horizontal_rms_m / before.horizontal_rms_m;
    log_ratio_sum += std::log(ratio);
    std::printf("prior %.1f decades, seed %d -> %d: horizontal RMS %.3f -> %.3f m (%+.0f %%), prior cost %.3g, %.1f s\n",
                r.prior_decades, static_cast<int>(seed), static_cast<int>(seed + 1), before.horizontal_rms_m,
                after.horizontal_rms_m, 100 * (ratio - 1), r.prior_cost, seconds_since(t0));
    EXPECT_LT(ratio, 1.5) << "seed " << seed;
    EXPECT_LT(r.cost_after, r.cost_before);
    EXPECT_GT(r.prior_cost, 0.0);
    for (const auto& p : r.params) EXPECT_FALSE(p.at_bound) << p.key << " seed " << seed;
  }
  // Geometric mean of the ratios (measured 0.97 and 1.08, see above): one 100 s drive holds
  // little to tune on.
  EXPECT_LT(std::exp(log_ratio_sum / pairs), 1.15);

  const imunav::Dataset train = simulate(sc, 11);
  // A prior of 0.01 decades: every parameter stays within a few percent of its start.
  tuning::TuneOptions narrow = opt;
  narrow.max_iterations = 5;
  narrow.prior_decades = 0.01;
  const tuning::TuneResult n = tuning::tune({train}, defaults, narrow);
  for (const auto& p : n.params) EXPECT_LT(std::abs(std::log(p.value / p.start)), 0.05) << p.key << " " << p.value;

  tuning::TuneOptions bad = opt;
  bad.prior_decades = -1;
  EXPECT_THROW(tuning::tune({train}, defaults, bad), std::invalid_argument);
  bad = opt;
  bad.error_correlation_s = 0;
  EXPECT_THROW(tuning::tune({train}, defaults, bad), std::invalid_argument);
}

TEST(Tune, ParameterNamesAndValues) {
  EXPECT_EQ(tuning::tunable_key("gyroscope_noise"), "process_noise.gyroscope_noise");
  EXPECT_EQ(tuning::tunable_key("mag.noise_ut"), "mag.noise_ut");
  EXPECT_EQ(tuning::tunable_key("noise_ut"), "mag.noise_ut");
  EXPECT_EQ(tuning::tunable_key("time_offset_s"), "gnss.time_offset_s");
  EXPECT_EQ(tuning::tunable_key("velocity_lag_s"), "gnss.velocity_lag_s");
  EXPECT_THROW(tuning::tunable_key("gyro_noise"), std::invalid_argument);
  imunav::Config c = imunav::test::plain_config();
  c.process_noise.accelerometer_noise = Eigen::Vector3d(1, 2, 4);
  EXPECT_NEAR(tuning::get_parameter(c, "process_noise.accelerometer_noise"), 2.0, 1e-12);  // geometric mean
  tuning::set_parameter(c, "process_noise.accelerometer_noise", 4.0);                     // ratios kept
  EXPECT_NEAR(c.process_noise.accelerometer_noise[0], 2.0, 1e-12);
  EXPECT_NEAR(c.process_noise.accelerometer_noise[2], 8.0, 1e-12);
  tuning::set_parameter(c, "gnss.velocity_noise_scale", 2.5);
  EXPECT_EQ(c.gnss.velocity_noise_scale, 2.5);
  // The default set follows the data: no magnetometer, GNSS with reported accuracies.
  const imunav::Dataset d = simulate(precise_scenario(), 3);
  const std::vector<std::string> k = tuning::default_tune_parameters({d}, imunav::test::plain_config());
  EXPECT_EQ(k, (std::vector<std::string>{"process_noise.gyroscope_noise", "process_noise.accelerometer_noise",
                                          "process_noise.gyroscope_bias_noise", "process_noise.accelerometer_bias_noise",
                                          "gnss.position_noise_scale", "gnss.velocity_noise_scale"}));
  // With the scale-factor states their random walks join the default set (their priors are
  // tunable on request).
  imunav::Config scaled = imunav::test::plain_config();
  scaled.imu.scale_factor_states = true;
  const std::vector<std::string> ks = tuning::default_tune_parameters({d}, scaled);
  ASSERT_EQ(ks.size(), k.size() + 2);
  EXPECT_EQ(std::vector<std::string>(ks.end() - 2, ks.end()),
            (std::vector<std::string>{"imu.scale_noise_gyro", "imu.scale_noise_accel"}));
  EXPECT_EQ(tuning::tunable_key("scale_sigma_gyro"), "imu.scale_sigma_gyro");
  EXPECT_EQ(tuning::tunable_key("scale_noise_accel"), "imu.scale_noise_accel");
  tuning::set_parameter(scaled, "imu.scale_sigma_gyro", 0.003);
  EXPECT_EQ(scaled.imu.scale_sigma_gyro, 0.003);
  EXPECT_EQ(tuning::get_parameter(scaled, "imu.scale_noise_gyro"), scaled.imu.scale_noise_gyro);
}

// The tuner's filter runs do not estimate the receiver latency (it is a parameter of its own).
TEST(Tune, InnerRunsDoNotEstimateTheLatency) {
  ASSERT_TRUE(io::default_config().gnss.estimate_time_offset);
  EXPECT_FALSE(tuning::tuning_config(io::default_config()).gnss.estimate_time_offset);
}

// GNSS time offset (gnss.time_offset_s): a receiver that stamps its fixes 0.2 s late.
imunav::Dataset stamped_late(const imunav::Dataset& d, double latency_s) {
  imunav::Dataset late = d;
  for (auto& g : late.gnss) g.t += latency_s;
  return late;
}

imunav::Config forward_config(const json& scenario) {
  imunav::Config c = matching_config(scenario, 0.05);
  c.smoother.enabled = false;
  c.init.heading_source = "course";
  c.gnss.estimate_time_offset = false;  // the offsets here are the configured or the tuned one
  return c;
}

TEST(GnssTimeOffset, IsAppliedExactly) {
  const json sc = precise_scenario();
  const imunav::Dataset d = simulate(sc, 11);
  const imunav::Dataset late = stamped_late(d, 0.2);
  const imunav::Config c = forward_config(sc);
  imunav::Config compensated = c;
  compensated.gnss.time_offset_s = 0.2;
  std::vector<imunav::TrajectoryRow> a, b;
  engine::fuse(d, c, [&](const imunav::TrajectoryRow& r) { a.push_back(r); });
  const engine::FuseSummary s = engine::fuse(late, compensated, [&](const imunav::TrajectoryRow& r) { b.push_back(r); });
  ASSERT_EQ(a.size(), b.size());
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, (a[i].p_ned - b[i].p_ned).norm());
  EXPECT_LT(worst, 1e-6) << "the compensated late receiver must give the on-time trajectory";
  EXPECT_EQ(s.gnss_time_offset_s, 0.2);
  EXPECT_EQ(engine::summary_to_json(s)["gnss_time_offset_s"].get<double>(), 0.2);

  // Uncompensated, 0.2 s at up to 15 m/s is metres of error against the truth.
  const double on_time = tuning::truth_errors(d, c).horizontal_rms_m;
  const double uncompensated = tuning::truth_errors(late, c).horizontal_rms_m;
  std::printf("horizontal RMS: on time %.3f m, 0.2 s late uncompensated %.3f m\n", on_time, uncompensated);
  EXPECT_GT(uncompensated, 5 * on_time);
}

TEST(GnssTimeOffset, TunerFindsTheLatency) {
  const json sc = precise_scenario();
  const imunav::Dataset late = stamped_late(simulate(sc, 12), 0.2);
  tuning::TuneOptions opt;
  opt.params = {"time_offset_s"};
  opt.on_iteration = print_iteration;
  const tuning::TuneResult r = tuning::tune({late}, forward_config(sc), opt);
  std::printf("truth tuning: time offset %.4f s (true 0.2), cost %.4g -> %.4g\n", r.config.gnss.time_offset_s,
              r.cost_before, r.cost_after);
  EXPECT_NEAR(r.config.gnss.time_offset_s, 0.2, 0.01);
  tuning::TuneOptions tf = opt;
  tf.truth_free = true;
  const tuning::TuneResult f = tuning::tune({late}, forward_config(sc), tf);
  std::printf("truth-free tuning: time offset %.4f s (true 0.2), NLL %.6g -> %.6g\n", f.config.gnss.time_offset_s,
              f.cost_before, f.cost_after);
  EXPECT_NEAR(f.config.gnss.time_offset_s, 0.2, 0.02);
}

// A base that estimates the latency: the tuner holds each dataset at the engine's estimate (its
// noises tuned on fixes at the times the engine will use), and the output still estimates it.
// The engine's estimate on this precise 10 Hz drive is 0.133 s for 0.2 s (docs/validation.md,
// "The velocity's lag against the IMU": the inertial velocity of the probe pass lags with the late
// positions it follows); the tuner holds what the engine finds, whatever that is.
TEST(GnssTimeOffset, TunerHoldsTheEngineEstimate) {
  const json sc = precise_scenario();
  const imunav::Dataset late = stamped_late(simulate(sc, 12), 0.2);
  imunav::Config base = forward_config(sc);
  base.gnss.estimate_time_offset = true;
  tuning::TuneOptions opt;
  opt.truth_free = true;
  opt.params = {"gyroscope_noise", "accelerometer_noise"};
  opt.max_iterations = 5;
  const tuning::TuneResult r = tuning::tune({late}, base, opt);
  // What the engine finds with the tuner's first-run configuration (gates off, no resets).
  imunav::Config first = tuning::tuning_config(base);
  first.gnss.estimate_time_offset = true;
  first.smoother.enabled = false;
  first.output.rate_hz = 1e-3;
  const engine::FuseSummary s = engine::fuse(late, first, [](const imunav::TrajectoryRow&) {});
  std::printf("held latency %.4f s, the engine's with the start noises %.4f s (%s; true 0.2), %d round(s)\n",
              r.datasets[0].time_offset_s, s.gnss_time_offset_s, s.gnss_time_offset_estimate.status.c_str(), r.rounds);
  ASSERT_EQ(s.gnss_time_offset_estimate.status, "applied");
  if (r.rounds == 1) {  // a second round holds what the engine finds with the first round's noises
    EXPECT_EQ(r.datasets[0].time_offset_s, s.gnss_time_offset_s);
    EXPECT_EQ(r.datasets[0].velocity_lag_s, s.gnss_time_offset_estimate.velocity_lag_s);
  }
  // The latency reported is the one the handed-out noises were tuned under, and the handed-out
  // configuration, run as configured, finds it again (within the tuner's 20 ms). Here round 1's
  // noises make the engine find 0.047 s, round 2 tuned under that, and its noises find 0.116 s
  // again: neither round reproduces what it was tuned under, and the start values are kept.
  EXPECT_GT(r.datasets[0].time_offset_s, 0.05);
  EXPECT_LT(r.datasets[0].time_offset_s, 0.25);
  imunav::Config tuned = tuning::tuning_config(r.config);
  tuned.gnss.estimate_time_offset = true;
  tuned.smoother.enabled = false;
  tuned.output.rate_hz = 1e-3;
  const engine::FuseSummary st = engine::fuse(late, tuned, [](const imunav::TrajectoryRow&) {});
  std::printf("the engine's with the tuned noises %.4f s\n", st.gnss_time_offset_s);
  EXPECT_EQ(st.gnss_time_offset_estimate.status, "applied");
  EXPECT_NEAR(st.gnss_time_offset_s, r.datasets[0].time_offset_s, 0.02);
  EXPECT_TRUE(r.config.gnss.estimate_time_offset);
  EXPECT_EQ(r.config.gnss.time_offset_s, 0.0) << "a dataset's latency is not the output's";
  // Estimation off in the base: nothing held.
  const tuning::TuneResult off = tuning::tune({late}, forward_config(sc), opt);
  EXPECT_EQ(off.datasets[0].time_offset_s, 0.0);
}

// The CLI end to end: imunav tune writes a configuration that imunav fuse and io::load_config take.
TEST(Tune, CommandLineRoundTrip) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "imunav_test_tune";
  fs::remove_all(dir);
  const sim::Scenario sc = sim::scenario_from_json(precise_scenario(), "test_tune", sim::PresetDirs{});
  io::write_dataset(sim::simulate(sc, 5), (dir / "drive").string());
  {
    std::ofstream os(dir / "base.json");
    os << R"({"init": {"heading_source": "course"}, "smoother": {"enabled": false}, "process_noise": {"gyroscope_noise": 0.01, "accelerometer_noise": 1e-5}})";
  }
  const std::string cli = IMUNAV_CLI;
  const std::string tune = cli + " tune " + (dir / "drive").string() + " --config " + (dir / "base.json").string() +
                           " --out " + (dir / "tuned.json").string() +
                           " --truth-free --params gyroscope_noise,accelerometer_noise --prior-decades 3 > " + (dir / "tune.txt").string() +
                           " 2>&1";
  ASSERT_EQ(std::system(tune.c_str()), 0) << tune;
  std::printf("%s", [&] {
    std::ifstream is(dir / "tune.txt");
    return std::string(std::istreambuf_iterator<char>(is), {});
  }().c_str());
  const imunav::Config tuned = io::load_config((dir / "tuned.json").string());  // tuning_report accepted
  EXPECT_EQ(tuned.init.heading_source, "course");  // the base's other keys are kept
  EXPECT_FALSE(tuned.smoother.enabled);
  const double ng = std::sqrt(tuned.process_noise.gyroscope_noise[0] / 100);
  EXPECT_LT(std::abs(std::log(ng / 8.7e-4)), std::log(1.5));
  std::ifstream is(dir / "tuned.json");
  const json j = json::parse(is);
  ASSERT_TRUE(j.contains("tuning_report"));
  const json& rep = j["tuning_report"];
  EXPECT_LT(rep["cost"]["after"].get<double>(), rep["cost"]["before"].get<double>());
  EXPECT_GT(rep["iterations"].get<int>(), 0);
  EXPECT_EQ(rep["cost"]["prior_decades"].get<double>(), 3.0);
  EXPECT_NEAR(rep["identified"]["gyro_noise_density"].get<double>(), ng, 1e-12);
  EXPECT_TRUE(rep["identified"].contains("accel_bias_random_walk"));
  // An object under tuning_report is ignored; anything else is an error.
  EXPECT_NO_THROW(io::config_from_json(json{{"tuning_report", json::object()}}, "x.json"));
  EXPECT_THROW(io::config_from_json(json{{"tuning_report", 1}}, "x.json"), imunav::InputError);
  const std::string fuse = cli + " fuse " + (dir / "drive").string() + " --config " + (dir / "tuned.json").string() +
                           " --out " + (dir / "out").string() + " -q > /dev/null";
  EXPECT_EQ(std::system(fuse.c_str()), 0) << fuse;
  EXPECT_TRUE(fs::exists(dir / "out" / "trajectory.csv"));
  fs::remove_all(dir);
}

}  // namespace

