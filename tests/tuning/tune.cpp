// Noise tuning (tuning/tune.hpp) on simulated drives with known sensors (sim/simulate.hpp):
//  - truth-free tuning (negative log-likelihood of the innovations) recovers the gyro and
//    accelerometer noise densities within a factor of 1.5 from starting values 10x off;
//  - tuning against the reference on one seed lowers the position error on another seed compared
//    with the untuned defaults; the prior keeps it from over-fitting one recording;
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

namespace {

using namespace imunav;
using nlohmann::json;

// A 100 s drive with turns, speed changes and a climb: the excitation that makes the IMU noises
// visible in the innovations.
json drive_segments() {
  return json::array({
      {{"hold", {{"duration_s", 5}}}},
      {{"accelerate", {{"to_speed_mps", 10}, {"duration_s", 5}}}},
      {{"turn", {{"radius_m", 40}, {"angle_deg", 90}, {"roll_deg", -3}}}},
      {{"cruise", {{"duration_s", 4}}}},
      {{"turn", {{"rate_deg_s", -12}, {"angle_deg", 120}, {"roll_deg", 3}}}},
      {{"accelerate", {{"to_speed_mps", 15}, {"duration_s", 5}}}},
      {{"climb", {{"angle_deg", 4}, {"duration_s", 8}}}},
      {{"turn", {{"radius_m", 60}, {"angle_deg", 180}, {"roll_deg", -4}}}},
      {{"accelerate", {{"to_speed_mps", 8}, {"duration_s", 5}}}},
      {{"turn", {{"rate_deg_s", 15}, {"angle_deg", 150}, {"roll_deg", 3}}}},
      {{"cruise", {{"duration_s", 4}}}},
      {{"stop", {{"duration_s", 5}}}},
      {{"hold", {{"duration_s", 4}}}},
  });
}

json start() {
  return {{"lat_deg", 48.1372}, {"lon_deg", 11.5756}, {"alt_m", 560.0}, {"utc", "2025-06-01T09:30:00Z"}, {"course_deg", 30}};
}

// Consumer-grade IMU errors: white noise, bias random walk, turn-on bias; nothing the filter does
// not model (no scale factor, misalignment or quantisation).
json imu_model() {
  return {{"rate_hz", 100},
          {"gyro_noise_density", 8.7e-4},   // 0.05 deg/s/sqrt(Hz)
          {"gyro_bias_random_walk", 1e-5},
          {"gyro_turn_on_bias", 0.002},
          {"accel_noise_density", 4e-3},    // 400 ug/sqrt(Hz)
          {"accel_bias_random_walk", 1e-4},
          {"accel_turn_on_bias", 0.05}};
}

// Precise receiver (RTK grade) at 10 Hz and a quiet magnetometer: the innovations resolve the
// IMU noise (truth-free identification).
json precise_scenario() {
  return {{"name", "tune-precise"},
          {"start", start()},
          {"segments", drive_segments()},
          {"imu", imu_model()},
          {"gnss", {{"rate_hz", 10}, {"horizontal_sigma_m", 0.01}, {"vertical_sigma_m", 0.02},
                    {"velocity_sigma_m_s", 0.005}, {"velocity", true}, {"fix", 3}}},
          {"truth_rate_hz", 10}};
}

// A consumer receiver at 1 Hz (2 m) with one outage: what tuning against a reference improves.
json consumer_scenario() {
  return {{"name", "tune-consumer"},
          {"start", start()},
          {"segments", drive_segments()},
          {"imu", imu_model()},
          {"gnss", {{"rate_hz", 1}, {"horizontal_sigma_m", 2.0}, {"vertical_sigma_m", 3.0},
                    {"velocity_sigma_m_s", 0.1}, {"velocity", true}, {"fix", 3},
                    {"outages", json::array({{{"start_s", 45}, {"end_s", 60}}})}}},
          {"mag", {{"rate_hz", 50}, {"noise_ut", 0.5}, {"hard_iron_ut", {2.0, -1.0, 3.0}}}},
          {"truth_rate_hz", 10}};
}

imunav::Dataset simulate(const json& scenario, std::uint64_t seed) {
  const sim::Scenario sc = sim::scenario_from_json(scenario, "test_tune", sim::PresetDirs{});
  imunav::Dataset d = sim::simulate(sc, seed);
  d.info.name = sc.name + "-seed" + std::to_string(seed);
  return d;
}

// The filter configuration that matches the simulated sensors (sim::matching_process_noise).
imunav::Config matching_config(const json& scenario, double mag_noise) {
  const sim::Scenario sc = sim::scenario_from_json(scenario, "test_tune", sim::PresetDirs{});
  const fusion::ProcessNoise<double> q = sim::matching_process_noise(sc.imu);
  imunav::Config c = io::default_config();
  c.imu_sample_rate_hz = sc.imu.rate_hz;
  c.process_noise.gyroscope_noise = q.gyroscope_noise;
  c.process_noise.accelerometer_noise = q.accelerometer_noise;
  c.process_noise.gyroscope_bias_noise = q.gyroscope_bias_noise;
  c.process_noise.accelerometer_bias_noise = q.accelerometer_bias_noise;
  c.process_noise.geomagnetic_vector_noise.setConstant(1e-10);
  c.process_noise.magnetometer_bias_noise.setConstant(1e-10);
  c.mag.noise_ut = mag_noise;
  return c;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void print_iteration(const tuning::TuneIteration& it) {
  std::printf("    iter %2d cost %.8g", it.iteration, it.cost);
  for (double v : it.values) std::printf(" %.4g", v);
  std::printf("\n");
}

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
  imunav::Config defaults = io::default_config();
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

  // The same without the reference: the innovations alone also improve on the defaults.
  tuning::TuneOptions tf = opt;
  tf.truth_free = true;
  const tuning::TuneResult f = tuning::tune({train}, defaults, tf);
  const analysis::ErrorStats after_tf = tuning::truth_errors(test, f.config);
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
  imunav::Config defaults = io::default_config();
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
  EXPECT_THROW(tuning::tunable_key("gyro_noise"), std::invalid_argument);
  imunav::Config c = io::default_config();
  c.process_noise.accelerometer_noise = Eigen::Vector3d(1, 2, 4);
  EXPECT_NEAR(tuning::get_parameter(c, "process_noise.accelerometer_noise"), 2.0, 1e-12);  // geometric mean
  tuning::set_parameter(c, "process_noise.accelerometer_noise", 4.0);                     // ratios kept
  EXPECT_NEAR(c.process_noise.accelerometer_noise[0], 2.0, 1e-12);
  EXPECT_NEAR(c.process_noise.accelerometer_noise[2], 8.0, 1e-12);
  tuning::set_parameter(c, "gnss.velocity_noise_scale", 2.5);
  EXPECT_EQ(c.gnss.velocity_noise_scale, 2.5);
  // The default set follows the data: no magnetometer, GNSS with reported accuracies.
  const imunav::Dataset d = simulate(precise_scenario(), 3);
  const std::vector<std::string> k = tuning::default_tune_parameters({d}, io::default_config());
  EXPECT_EQ(k, (std::vector<std::string>{"process_noise.gyroscope_noise", "process_noise.accelerometer_noise",
                                          "process_noise.gyroscope_bias_noise", "process_noise.accelerometer_bias_noise",
                                          "gnss.position_noise_scale", "gnss.velocity_noise_scale"}));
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

