// The magnetometer judge in whole runs: the simulated 10-minute car drive with four GNSS outages
// (configs/scenarios/car-drive-mag.json, ADIS16505-2 at 200 Hz, NEO-M8U at 1 Hz, LSM303AGR at
// 50 Hz) with the default configuration, smoothed, and yaw errors against truth. A calibrated
// magnetometer and one with a large hard iron are used (the hard iron fitted); a soft iron and a
// field rotated off the World Magnetic Model (a phone in a car) are switched off, with the
// warning, the verdict reason and the summary's mag_judge, and the heading stays that of --no-mag.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"
#include "support/matching_config.hpp"
#include "support/yaw_errors.hpp"

namespace {

using namespace imunav;
using Eigen::Vector3d;

const std::string kScenario = std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/car-drive-mag.json";

struct DriveRun {
  engine::FuseSummary summary;
  analysis::ErrorStats stats;
  double yaw_rms_deg = 0, yaw_max_deg = 0;
};

DriveRun fuse(const imunav::Dataset& ds, bool mag, bool smooth = true) {
  imunav::Config c = imunav::test::plain_config();
  c.mag.enabled = mag;
  c.smoother.enabled = smooth;
  std::vector<imunav::TrajectoryRow> rows;
  DriveRun r;
  r.summary = engine::fuse(ds, c, [&](const imunav::TrajectoryRow& row) { rows.push_back(row); });
  std::vector<analysis::EpochError> per_epoch;
  r.stats = analysis::evaluate(rows, ds.truth, &per_epoch);
  const test::YawErrors y = test::yaw_errors(per_epoch);
  r.yaw_rms_deg = y.rms_deg;
  r.yaw_max_deg = y.max_deg;
  return r;
}

void print(const char* name, const DriveRun& r) {
  const engine::MagJudgement& j = r.summary.mag_judge;
  std::printf("[ mag judge ] %-22s %-10s |m| %.1f uT (WMM %.1f), spread %.1f %%, inclination %.1f deg (WMM %.1f), "
              "heading residual %.2f deg; yaw RMS %.2f deg, max %.2f deg; horizontal RMS %.3f m\n",
              name, j.status.c_str(), j.magnitude_ut, j.wmm_magnitude_ut, j.magnitude_spread_pct, j.inclination_deg,
              j.wmm_inclination_deg, j.heading_residual_deg, r.yaw_rms_deg, r.yaw_max_deg, r.stats.horizontal_rms_m);
}

bool any_mentions(const std::vector<std::string>& v, const std::string& text) {
  for (const std::string& s : v)
    if (s.find(text) != std::string::npos) return true;
  return false;
}

const DriveRun& no_mag_run() {
  static const DriveRun r = [] {
    const DriveRun x = fuse(sim::simulate(sim::load_scenario(kScenario), 1), false);
    print("--no-mag", x);
    return x;
  }();
  return r;
}

// A bad magnetometer is switched off: warning, verdict reason, summary, the --no-mag heading.
void expect_disabled(const DriveRun& r) {
  const engine::MagJudgement& j = r.summary.mag_judge;
  EXPECT_EQ(j.status, "disabled");
  EXPECT_FALSE(j.reasons.empty());
  EXPECT_EQ(r.summary.mag.fused, 0u);
  EXPECT_EQ(r.summary.mag.disabled, r.summary.mag.input);
  EXPECT_TRUE(any_mentions(r.summary.warnings, "magnetometer judged unusable and not fused: " + j.reasons.front()));
  EXPECT_TRUE(any_mentions(r.summary.verdict.reasons, "magnetometer judged unusable"));
  EXPECT_NE(r.summary.verdict.status, "ok");
  const nlohmann::json js = engine::summary_to_json(r.summary)["mag_judge"];
  EXPECT_EQ(js["status"], "disabled");
  for (const char* key : {"magnitude_ut", "wmm_magnitude_ut", "inclination_deg", "wmm_inclination_deg",
                          "heading_residual_deg", "magnitude_spread_pct"})
    EXPECT_TRUE(js[key].is_number()) << key;
  EXPECT_EQ(js["reasons"].size(), j.reasons.size());
  const DriveRun& ref = no_mag_run();
  EXPECT_NEAR(r.yaw_rms_deg, ref.yaw_rms_deg, 0.02);
  EXPECT_NEAR(r.stats.horizontal_rms_m, ref.stats.horizontal_rms_m, 0.01);
}

TEST(MagJudgeDrive, ACalibratedMagnetometerIsUsedAndHoldsTheHeading) {
  const DriveRun r = fuse(sim::simulate(sim::load_scenario(kScenario), 1), true);
  print("calibrated", r);
  const engine::MagJudgement& j = r.summary.mag_judge;
  EXPECT_EQ(j.status, "used");
  EXPECT_TRUE(j.reasons.empty());
  EXPECT_NEAR(j.magnitude_ut, j.wmm_magnitude_ut, 0.5);
  EXPECT_NEAR(j.inclination_deg, j.wmm_inclination_deg, 0.5);
  EXPECT_LT(j.heading_residual_deg, 1.0);
  EXPECT_TRUE(j.bias_fitted);
  EXPECT_LT((j.bias_ut - Vector3d(0.4, -0.3, 0.3)).norm(), 0.3);  // the scenario's residual hard iron
  EXPECT_GT(r.summary.mag.fused, 29000u);
  EXPECT_FALSE(any_mentions(r.summary.verdict.reasons, "magnetometer"));
  EXPECT_FALSE(any_mentions(r.summary.warnings, "magnetometer"));
  // The heading against truth: small, and better than without the magnetometer.
  EXPECT_LT(r.yaw_rms_deg, 0.2);
  EXPECT_LT(r.yaw_max_deg, 0.5);
  EXPECT_LT(r.yaw_rms_deg, no_mag_run().yaw_rms_deg);
  EXPECT_LT(r.stats.horizontal_rms_m, no_mag_run().stats.horizontal_rms_m);
}

TEST(MagJudgeDrive, ALargeHardIronIsFittedAndTheMagnetometerUsed) {
  sim::Scenario sc = sim::load_scenario(kScenario);
  sc.mag->hard_iron_ut = Vector3d(10, -25, -45);  // 53 uT: the raw field is far from the model's
  const DriveRun r = fuse(sim::simulate(sc, 1), true);
  print("hard iron 53 uT", r);
  const engine::MagJudgement& j = r.summary.mag_judge;
  EXPECT_EQ(j.status, "used");
  EXPECT_LT((j.bias_ut - sc.mag->hard_iron_ut).norm(), 0.3);
  EXPECT_LT(r.yaw_rms_deg, 0.2);
  EXPECT_LT(r.yaw_rms_deg, no_mag_run().yaw_rms_deg);
}

// The judge's fit given as configuration (mag.bias_ut / mag.bias_sigma_ut, the judge off: what the
// tuner holds per dataset) is the judged run: the same trajectory, the bias not judged again.
TEST(MagJudgeDrive, AFittedHardIronGivenAsConfigurationIsTheJudgedRun) {
  sim::Scenario sc = sim::load_scenario(kScenario);
  sc.mag->hard_iron_ut = Vector3d(10, -25, -45);
  const imunav::Dataset ds = sim::simulate(sc, 1);
  imunav::Config c = imunav::test::plain_config();
  std::vector<imunav::TrajectoryRow> judged, given;
  const engine::FuseSummary s = engine::fuse(ds, c, [&](const imunav::TrajectoryRow& r) { judged.push_back(r); });
  ASSERT_EQ(s.mag_judge.status, "used");
  ASSERT_TRUE(s.mag_judge.bias_fitted);
  c.mag.judge = false;
  c.mag.bias_ut = s.mag_judge.bias_ut;
  c.mag.bias_sigma_ut = s.mag_judge.bias_sigma_ut;
  const engine::FuseSummary g = engine::fuse(ds, c, [&](const imunav::TrajectoryRow& r) { given.push_back(r); });
  EXPECT_EQ(g.mag_judge.status, "not_judged");
  ASSERT_EQ(judged.size(), given.size());
  double worst = 0;
  for (std::size_t i = 0; i < judged.size(); ++i) worst = std::max(worst, (judged[i].p_ned - given[i].p_ned).norm());
  EXPECT_LT(worst, 1e-9);
  EXPECT_EQ(g.mag.fused, s.mag.fused);
  // Without the bias the unjudged run starts the bias at 0 and steers a worse heading.
  c.mag.bias_sigma_ut.setZero();
  std::vector<imunav::TrajectoryRow> plain;
  engine::fuse(ds, c, [&](const imunav::TrajectoryRow& r) { plain.push_back(r); });
  double worst_plain = 0;
  for (std::size_t i = 0; i < judged.size() && i < plain.size(); ++i)
    worst_plain = std::max(worst_plain, (judged[i].p_ned - plain[i].p_ned).norm());
  EXPECT_GT(worst_plain, 1e-3);
}

TEST(MagJudgeDrive, ASoftIronIsSwitchedOff) {
  sim::Scenario sc = sim::load_scenario(kScenario);
  sc.mag->soft_iron << 1.3, 0.25, 0, 0.25, 0.75, 0, 0, 0, 1.0;
  const DriveRun r = fuse(sim::simulate(sc, 1), true);
  print("soft iron", r);
  expect_disabled(r);
  EXPECT_GT(r.summary.mag_judge.heading_residual_deg, 5.0);
}

TEST(MagJudgeDrive, AFieldRotatedOffTheModelIsSwitchedOff) {
  sim::Scenario sc = sim::load_scenario(kScenario);
  // The phone in a car: (23, -25, -25) uT measured against (23, 5, 42) uT of the model.
  sc.mag->disturbances = {{0, 1e9, Vector3d(0, -30, -67), false}};
  const DriveRun r = fuse(sim::simulate(sc, 1), true);
  print("field rotated off WMM", r);
  expect_disabled(r);
}

// The magnetometer's bias steps: for the first minute it reads 8 uT less along a body axis than
// after (a motor current switched on at take-off, a device moved in the car). The judge fits the
// bias of the rest of the drive; over that minute the field is 13 % off the model, which the
// field and bias states would absorb into the heading (before the cut: forward yaw RMS 3.5 deg
// and 21 m, smoothed 1.6 deg and 2.1 m). Those windows are cut out.
TEST(MagJudgeDrive, AMinuteWithTheBiasSteppedIsNotFused) {
  const imunav::Dataset clean = sim::simulate(sim::load_scenario(kScenario), 1);
  imunav::Dataset ds = clean;
  const double t_step = ds.mag.front().t + 60.0;
  std::size_t stepped = 0;
  for (imunav::MagSample& m : ds.mag)
    if (m.t < t_step) {
      m.m_s -= 8.0 * Vector3d(0.6, -0.4, 0.7).normalized();
      ++stepped;
    }
  for (const bool smooth : {false, true}) {
    const DriveRun r = fuse(ds, true, smooth), c = fuse(clean, true, smooth), n = fuse(clean, false, smooth);
    print(smooth ? "bias stepped, smoothed" : "bias stepped, forward", r);
    const engine::MagJudgement& j = r.summary.mag_judge;
    std::printf("[ mag judge ]   %zu samples not fused over %.1f s (%zu stepped); yaw RMS %.2f deg, horizontal RMS "
                "%.3f m against %.2f deg, %.3f m calibrated, %.2f deg, %.3f m without the magnetometer\n",
                r.summary.mag.excluded, j.excluded_total_s(), stepped, r.yaw_rms_deg, r.stats.horizontal_rms_m,
                c.yaw_rms_deg, c.stats.horizontal_rms_m, n.yaw_rms_deg, n.stats.horizontal_rms_m);
    EXPECT_EQ(j.status, "used");
    ASSERT_EQ(j.excluded_s.size(), 1u);
    EXPECT_LE(j.excluded_s.front()[0], ds.mag.front().t);
    EXPECT_NEAR(j.excluded_s.front()[1], t_step, 2.5);  // to a window
    EXPECT_NEAR(static_cast<double>(r.summary.mag.excluded), static_cast<double>(stepped), 125.0);
    EXPECT_TRUE(any_mentions(r.summary.warnings, "magnetometer not fused over"));
    EXPECT_EQ(c.summary.mag.excluded, 0u);
    // Forward, the first minute has the heading of a run without the magnetometer; the rest, and
    // the smoothed run throughout, that of the calibrated one.
    EXPECT_LT(r.yaw_rms_deg, smooth ? c.yaw_rms_deg + 0.1 : n.yaw_rms_deg);
    EXPECT_LT(r.stats.horizontal_rms_m, 1.05 * c.stats.horizontal_rms_m);
  }
}

}  // namespace
