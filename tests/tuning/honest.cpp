// Tuning that pays off on recordings it did not see and keeps the filter's sigmas honest
// (tuning/tune.hpp: the forward objective, the consistency penalties, the plausible bounds,
// validate()):
//  - (simulated consumer drives tuned on seed 1 and validated on seed 2, with truth and
//    truth-free: Tune.TunedOnOneSeedLowersThePositionErrorOnAnother in tune.cpp);
//  - a phone-grade receiver (errors correlated over 30 s): truth-free, the GNSS position scale
//    stays at or above its plausible lower bound (reported), and without the bound it drops;
//  - the bundled real drive (examples/rtk-drive-a): tuned on its first part, validated on the rest;
//  - the motion aids' noises are tunable; imunav tune --validate / --objective end to end;
//  - truth-free, a result whose run as configured changes the engine's own estimates (latency,
//    correlation factor, magnetometer verdict) is not handed out.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "imunav/engine/fuse.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/io/dataset_writer.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"
#include "imunav/tuning/tune.hpp"
#include "support/logs_and_cli.hpp"
#include "tuning/drives.hpp"
#include "support/matching_config.hpp"

namespace {

using namespace imunav;
using namespace imunav::test_tune;

// The likelihood of a receiver whose errors wander slowly prefers fixes far more precise than
// the receiver says; the plausible bounds keep the reported accuracy and say so.
TEST(TuneHonest, PlausibleBoundsHoldTheGnssScaleOfAPhoneGradeReceiver) {
  const imunav::Dataset d = simulate(phone_scenario(), 4);
  imunav::Config start = imunav::test::plain_config();
  start.init.heading_source = "course";
  tuning::TuneOptions opt;
  opt.truth_free = true;
  opt.max_iterations = 15;
  const tuning::TuneResult bounded = tuning::tune({d}, start, opt);
  opt.plausible_bounds = false;
  const tuning::TuneResult wide = tuning::tune({d}, start, opt);
  const double s_bounded = bounded.config.gnss.position_noise_scale, s_wide = wide.config.gnss.position_noise_scale;
  const tuning::Consistency cb = tuning::assess(d, bounded.config, tuning::Objective::forward);
  const tuning::Consistency cw = tuning::assess(d, wide.config, tuning::Objective::forward);
  std::printf("phone-grade receiver, truth-free: position_noise_scale %.3g bounded, %.3g without the bounds\n", s_bounded, s_wide);
  print_consistency("bounded", cb);
  print_consistency("wide", cw);
  EXPECT_GE(s_bounded, 0.5 * 0.999);
  EXPECT_LT(s_wide, s_bounded);
  // Bounded, the sigmas describe the error better than without the bounds.
  EXPECT_LT(std::abs(std::log(cb.error_to_sigma)), std::abs(std::log(cw.error_to_sigma)));
  const bool reported = std::find(bounded.bounds_hit.begin(), bounded.bounds_hit.end(), "gnss.position_noise_scale") !=
                        bounded.bounds_hit.end();
  EXPECT_EQ(reported, std::abs(std::log(s_bounded / 0.5)) < 0.1) << "a bound that was hit is reported";
  for (const auto& p : bounded.params)
    if (p.key == "gnss.position_noise_scale") {
      EXPECT_TRUE(p.plausible_bound);
      EXPECT_EQ(p.lower, 0.5);
      EXPECT_EQ(p.upper, 5.0);
    }
}

// The bundled real drive: a consumer IMU at about 100 Hz and 1 Hz fixes with 1.5 m white noise.
imunav::Dataset part(const imunav::Dataset& d, double t0, double t1) {
  imunav::Dataset p = d;
  auto keep = [&](auto& v) {
    v.erase(std::remove_if(v.begin(), v.end(), [&](const auto& s) { return s.t < t0 || s.t >= t1; }), v.end());
  };
  keep(p.imu);
  keep(p.gnss);
  keep(p.mag);
  keep(p.truth);
  return p;
}

// Tuned on the first part, validated on the rest: the cut is the first truth epoch at or after
// the midpoint where the car stands (truth speed below 0.5 m/s), so that the validation part
// starts at rest as a recording does (cut at the midpoint itself, it starts at 10 m/s and the
// in-motion start's transient, 9.7 m RMS over its first 10 s whatever the noises, dominates the
// score).
TEST(TuneHonest, RealDriveTunedOnTheFirstPartValidatesOnTheRest) {
  const auto t0 = std::chrono::steady_clock::now();
  const imunav::Dataset d = io::read_dataset(std::string(IMUNAV_SOURCE_DIR) + "/examples/rtk-drive-a");
  const double mid = 0.5 * (d.imu.front().t + d.imu.back().t);
  double cut = mid;
  for (const auto& s : d.truth)
    if (s.t >= mid && s.v_ned.head<2>().norm() < 0.5) {
      cut = s.t;
      break;
    }
  const imunav::Dataset first = part(d, -INFINITY, cut), rest = part(d, cut, INFINITY);
  std::printf("rtk-drive-a: tuned on %.1f s, validated on %.1f s\n", first.imu.back().t - first.imu.front().t,
              rest.imu.back().t - rest.imu.front().t);
  const imunav::Config start = imunav::test::plain_config();
  for (const bool truth_free : {false, true}) {
    tuning::TuneOptions opt;
    opt.truth_free = truth_free;
    opt.max_iterations = 15;
    tuning::TuneResult r = tuning::tune({first}, start, opt);
    tuning::validate(r, {rest}, start);
    const tuning::DatasetCost& v = r.validation[0];
    std::printf("%s (%d iterations, %zu runs, %.1f s):\n", truth_free ? "truth-free" : "truth", r.iterations, r.filter_runs,
                seconds_since(t0));
    for (const auto& p : r.params) std::printf("  %s %.4g -> %.4g\n", p.key.c_str(), p.start, p.value);
    print_consistency("first part after", r.datasets[0].after);
    print_consistency("rest before", v.before);
    print_consistency("rest after", v.after);
    const std::string mode = truth_free ? "truth-free" : "truth";
    // Measured (forward): truth-free 1.675 -> 1.660 m; with truth 1.675 -> 1.678 m (the truth
    // cost also weighs the vertical and velocity errors, which went down: 1.93 -> 1.89 m,
    // 0.719 -> 0.703 m/s). Not worse: by at most 1 % of the horizontal RMS.
    EXPECT_LE(v.after.errors.horizontal_rms_m, 1.01 * v.before.errors.horizontal_rms_m) << mode;
    expect_honest(v.after, "rest, " + mode);
  }
}

// Akaike's criterion (TuneOptions::significance): the first half of the real drive (131 s, the
// defaults with the detected vehicle aid as the start) cannot pay for five parameters. The
// optimiser's values lower its objective by about 0.2 (5 needed). Handed out anyway, they made
// the other half worse (measured at 68dd61b: forward 1.280 -> 1.322 m); since the platform
// detection's track is smoothed (2026-12-25) they make it a little better (1.261 -> 1.221 m):
// the criterion is conservative, and what it withholds is not asserted either way. The tuner
// keeps the start values, says why, and still reports where the optimiser ended.
TEST(TuneHonest, WhatTheDataDoNotPayForIsNotHandedOut) {
  const imunav::Dataset d = io::read_dataset(std::string(IMUNAV_SOURCE_DIR) + "/examples/rtk-drive-a");
  const double mid = 0.5 * (d.imu.front().t + d.imu.back().t);
  const imunav::Dataset first = part(d, -INFINITY, mid), rest = part(d, mid, INFINITY);
  const imunav::Config start = io::default_config();
  tuning::TuneOptions opt;
  opt.threads = 2;
  tuning::TuneResult kept = tuning::tune({first}, start, opt);
  opt.significance = 0;
  tuning::TuneResult any = tuning::tune({first}, start, opt);
  tuning::validate(kept, {rest}, start);
  tuning::validate(any, {rest}, start);
  const double gain = kept.objective_before - kept.objective_optimised;
  std::printf("rtk-drive-a first half: objective gain %.3f for %zu parameters; second half %.3f m with the start, "
              "%.3f m with the optimised values\n",
              gain, kept.params.size(), kept.validation[0].after.errors.horizontal_rms_m,
              any.validation[0].after.errors.horizontal_rms_m);
  EXPECT_GT(gain, 0.0);
  EXPECT_LT(gain, static_cast<double>(kept.params.size()));
  EXPECT_TRUE(std::any_of(kept.warnings.begin(), kept.warnings.end(),
                          [](const std::string& w) { return w.find("Akaike") != std::string::npos; }));
  bool moved = false;
  for (std::size_t i = 0; i < kept.params.size(); ++i) {
    EXPECT_EQ(kept.params[i].value, kept.params[i].start) << kept.params[i].key;
    EXPECT_DOUBLE_EQ(any.params[i].value, any.params[i].optimised) << any.params[i].key;
    EXPECT_DOUBLE_EQ(kept.params[i].optimised, any.params[i].optimised) << kept.params[i].key;
    moved = moved || std::abs(std::log(kept.params[i].optimised / kept.params[i].start)) > 0.05;
  }
  EXPECT_TRUE(moved);
  EXPECT_EQ(kept.validation[0].after.errors.horizontal_rms_m, kept.validation[0].before.errors.horizontal_rms_m);
  EXPECT_NE(any.validation[0].after.errors.horizontal_rms_m, kept.validation[0].after.errors.horizontal_rms_m);
}

// The NIS warnings judge the sensors, and a motion aid only when its noises are tuned: a ZUPT's
// mean NIS far below its dof is its conservative noise, not a fault of the filter.
TEST(TuneHonest, ConsistencyWarningsJudgeTheSensorsAndTheTunedAids) {
  tuning::Consistency c;
  c.error_to_sigma = 1.0;
  for (const auto& [stream, ratio] : {std::pair<const char*, double>{"gnss_position", 0.1}, {"zupt", 0.01}, {"nhc", 3.0}}) {
    tuning::StreamConsistency s;
    s.stream = stream;
    s.updates = 100;
    s.dof = 3;
    s.mean_nis = 3 * ratio;
    c.streams.push_back(s);
  }
  const auto names = [](const std::vector<std::string>& w) {
    std::string all;
    for (const auto& x : w) all += x + "\n";
    return all;
  };
  const std::vector<std::string> sensors = tuning::consistency_warnings(c, "d", {"process_noise.gyroscope_noise"});
  EXPECT_EQ(sensors.size(), 1u) << names(sensors);
  EXPECT_NE(names(sensors).find("gnss_position"), std::string::npos);
  const std::vector<std::string> aids =
      tuning::consistency_warnings(c, "d", {"zupt.velocity_noise_m_s", "vehicle.lateral_noise_m_s"});
  EXPECT_EQ(aids.size(), 3u) << names(aids);
  c.error_to_sigma = 0.3;
  EXPECT_EQ(tuning::consistency_warnings(c, "d").size(), 2u);  // and the error-to-sigma ratio
}

TEST(TuneHonest, MotionAidNoisesAreTunable) {
  EXPECT_EQ(tuning::tunable_key("vehicle.lateral_noise_m_s"), "vehicle.lateral_noise_m_s");
  EXPECT_EQ(tuning::tunable_key("velocity_noise_m_s"), "zupt.velocity_noise_m_s");
  EXPECT_EQ(tuning::tunable_key("speed_noise_m_s"), "walking.speed_noise_m_s");
  EXPECT_THROW(tuning::tunable_key("lateral_noise_m_s"), std::invalid_argument);  // vehicle. or walking.
  imunav::Config c = imunav::test::plain_config();
  tuning::set_parameter(c, "walking.vertical_noise_m_s", 0.3);
  EXPECT_EQ(c.walking.vertical_noise_m_s, 0.3);
  EXPECT_EQ(tuning::get_parameter(c, "zupt.rate_noise_rad_s"), c.zupt.rate_noise_rad_s);

  // A car with the vehicle aids: they join the default set, and truth-free tuning moves them.
  const imunav::Dataset d = simulate(consumer_scenario(), 6);
  c.init.heading_source = "mag";
  c.vehicle.enabled = true;
  const std::vector<std::string> k = tuning::default_tune_parameters({d}, c);
  for (const char* key : {"zupt.velocity_noise_m_s", "zupt.rate_noise_rad_s", "vehicle.lateral_noise_m_s",
                          "vehicle.vertical_noise_m_s"})
    EXPECT_NE(std::find(k.begin(), k.end(), key), k.end()) << key;
  tuning::TuneOptions opt;
  opt.truth_free = true;
  opt.max_iterations = 8;
  opt.params = {"vehicle.lateral_noise_m_s", "vehicle.vertical_noise_m_s", "zupt.velocity_noise_m_s"};
  const tuning::TuneResult r = tuning::tune({d}, c, opt);
  std::printf("vehicle aids, truth-free: NLL %.6g -> %.6g\n", r.cost_before, r.cost_after);
  for (const auto& p : r.params) std::printf("  %s %.4g -> %.4g\n", p.key.c_str(), p.start, p.value);
  EXPECT_LT(r.cost_after, r.cost_before);
  bool nhc = false;
  for (const auto& s : r.datasets[0].after.streams) nhc = nhc || s.stream == "nhc";
  EXPECT_TRUE(nhc) << "the NHC's innovations are reported";
}

// imunav tune --objective, --validate: the report holds the objective, the validation datasets'
// errors, sigmas and mean NIS, and the terminal shows them.
TEST(TuneHonest, CommandLineValidation) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "imunav_test_tune_validate";
  fs::remove_all(dir);
  io::write_dataset(simulate(consumer_scenario(), 1), (dir / "a").string());
  io::write_dataset(simulate(consumer_scenario(), 2), (dir / "b").string());
  {
    std::ofstream os(dir / "base.json");
    os << R"({"init": {"heading_source": "mag"}})";
  }
  const std::string common = (dir / "a").string() + " --config " + (dir / "base.json").string() + " --out " +
                             (dir / "tuned.json").string() + " --params gyroscope_noise,accelerometer_noise --max-iterations 3";
  ASSERT_EQ(test::run_cli("tune " + common + " --validate " + (dir / "b").string(), dir / "tune.txt"), 0);
  const std::string text = [&] {
    std::ifstream is(dir / "tune.txt");
    return std::string(std::istreambuf_iterator<char>(is), {});
  }();
  std::printf("%s", text.c_str());
  EXPECT_NE(text.find("validation"), std::string::npos);
  EXPECT_NE(text.find("error/sigma"), std::string::npos);
  EXPECT_NE(text.find("gnss_position NIS"), std::string::npos);
  std::ifstream is(dir / "tuned.json");
  const json j = json::parse(is);
  const json& rep = j["tuning_report"];
  EXPECT_EQ(rep["objective"], "forward");
  ASSERT_EQ(rep["validation"].size(), 1u);
  EXPECT_TRUE(rep["validation"][0]["after"]["errors"].contains("horizontal_rms_m"));
  EXPECT_TRUE(rep["validation"][0]["after"].contains("error_to_sigma"));
  EXPECT_FALSE(rep["validation"][0]["after"]["innovations"].empty());
  EXPECT_TRUE(rep["datasets"][0]["after"].contains("innovations"));
  EXPECT_TRUE(j["smoother"]["enabled"].get<bool>()) << "the base's smoother setting is kept";
  EXPECT_NE(test::run_cli("tune " + common + " --objective backward", dir / "bad.txt"), 0);
  fs::remove_all(dir);
}

}  // namespace

namespace {

// Run as configured, each configuration aligns its own heading; the tuner freezes the heading
// while it tunes. On this simulated 10-minute drive (no magnetometer: the in-motion alignment)
// the tuned noises moved the heading, the second round with the new heading ended at 12x the
// start's horizontal error, and was handed out. Whatever the rounds do, the result must not be
// clearly worse than the start on the data it was tuned on.
TEST(TuneHonest, NeverHandsOutAResultClearlyWorseThanTheStart) {
  const sim::Scenario sc = sim::load_scenario(std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/car-drive-outages.json");
  const imunav::Dataset d = sim::simulate(sc, 1);
  imunav::Config start = io::default_config();
  start.smoother.enabled = false;
  tuning::TuneOptions opt;
  const tuning::TuneResult r = tuning::tune({d}, start, opt);
  const double before = r.datasets[0].before.errors.horizontal_rms_m, after = r.datasets[0].after.errors.horizontal_rms_m;
  std::printf("car-drive-outages, forward truth tuning: %d round(s), horizontal RMS %.3f -> %.3f m\n", r.rounds, before, after);
  for (const std::string& w : r.warnings) std::printf("  warning: %s\n", w.c_str());
  EXPECT_LE(after, 1.1 * before);
}

// Tuned on the 10-minute drive (seed 1, forward truth tuning from the defaults), validated on the
// next seed: the target of the tuning issue, forward <= 0.85 x the default's error there with
// honest sigmas. It used to keep the defaults: round 1's noises (a stiff filter with a precise
// velocity) made the still phase before the heading alignment diverge when run as configured
// (engine/src/updates.cpp, thaw_yaw), so the tuner found them worse than the start (22.6 m
// against 1.66 m) and handed out nothing.
TEST(TuneHonest, TunedOnTheTenMinuteDriveLowersTheForwardErrorOnTheNextSeed) {
  const sim::Scenario sc = sim::load_scenario(std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/car-drive-outages.json");
  const imunav::Dataset d1 = sim::simulate(sc, 1), d2 = sim::simulate(sc, 2);
  imunav::Config start = io::default_config();
  start.smoother.enabled = false;
  tuning::TuneResult r = tuning::tune({d1}, start, tuning::TuneOptions{});
  tuning::validate(r, {d2}, start);
  const tuning::DatasetCost& v = r.validation.at(0);
  std::printf("car-drive-outages, forward truth tuning on seed 1: %.3f -> %.3f m; seed 2: %.3f -> %.3f m, error / sigma "
              "%.2f -> %.2f\n",
              r.datasets[0].before.errors.horizontal_rms_m, r.datasets[0].after.errors.horizontal_rms_m,
              v.before.errors.horizontal_rms_m, v.after.errors.horizontal_rms_m, v.before.error_to_sigma,
              v.after.error_to_sigma);
  for (const std::string& w : r.warnings) std::printf("  warning: %s\n", w.c_str());
  EXPECT_LE(v.after.errors.horizontal_rms_m, 0.85 * v.before.errors.horizontal_rms_m);
  EXPECT_GE(v.after.error_to_sigma, 0.7);
  EXPECT_LE(v.after.error_to_sigma, 1.5);
}

// The tuner holds the engine's own estimates (GNSS latency, correlation factor, magnetometer
// verdict) at what the start configuration finds while it tunes, and hands out a configuration
// that estimates them again. On the simulated phone-grade highway drive (10 Hz fixes 0.15 s late
// with correlated errors, an uncalibrated magnetometer) truth-free tuning ended at noises with
// which, run as configured, the latency estimate no longer applied (0.133 -> 0 s), the correlation
// factor fell from 14 to 6.7 and the magnetometer was switched off: forward horizontal RMS 0.84 ->
// 3.79 m and RMS error / RMS sigma 0.86 -> 9.3 on its own data (docs/validation.md). Whatever the
// tuner does, what it hands out must decide as the start does and not be worse; the first 200 s
// of that drive (where the correlation factor moved 14 -> 5.7 with the tuned noises).
TEST(TuneHonest, TruthFreeNeverHandsOutNoisesThatChangeTheEnginesOwnEstimates) {
  const sim::Scenario sc = sim::load_scenario(std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/phone-highway.json");
  imunav::Dataset d = sim::simulate(sc, 1);
  const double t_end = d.imu.front().t + 200;
  auto cut = [&](auto& v) { v.erase(std::remove_if(v.begin(), v.end(), [&](const auto& s) { return s.t >= t_end; }), v.end()); };
  cut(d.imu);
  cut(d.gnss);
  cut(d.mag);
  cut(d.truth);
  imunav::Config start = io::default_config();
  start.smoother.enabled = false;
  tuning::TuneOptions opt;
  opt.truth_free = true;
  const tuning::TuneResult r = tuning::tune({d}, start, opt);
  for (const std::string& w : r.warnings) std::printf("  warning: %s\n", w.c_str());
  auto run = [&](const imunav::Config& c, analysis::ErrorStats& e) {
    std::vector<TrajectoryRow> rows;
    imunav::Config f = c;
    f.output.rate_hz = 0;
    const engine::FuseSummary s = engine::fuse(d, f, [&](const TrajectoryRow& row) { rows.push_back(row); });
    e = analysis::evaluate(rows, d.truth);
    return s;
  };
  analysis::ErrorStats e0, e1;
  const engine::FuseSummary s0 = run(start, e0), s1 = run(r.config, e1);
  const auto factor = [](const engine::FuseSummary& s) {
    return s.gnss_correlation_estimate.status == "applied" ? s.gnss_correlation_estimate.noise_scale : 1.0;
  };
  std::printf("phone-highway (200 s), truth-free: latency %.3f / %.3f s, correlation factor %.3g / %.3g, magnetometer "
              "%s / %s, horizontal RMS %.3f / %.3f m (start / handed out)\n",
              s0.gnss_time_offset_s, s1.gnss_time_offset_s, factor(s0), factor(s1), s0.mag_judge.status.c_str(),
              s1.mag_judge.status.c_str(), e0.horizontal_rms_m, e1.horizontal_rms_m);
  EXPECT_NEAR(s1.gnss_time_offset_s, s0.gnss_time_offset_s, 0.02);
  EXPECT_LT(std::abs(std::log(factor(s1) / factor(s0))), std::log(1.5));
  EXPECT_EQ(s1.mag_judge.status, s0.mag_judge.status);
  EXPECT_LE(e1.horizontal_rms_m, 1.1 * e0.horizontal_rms_m);
}

}  // namespace
