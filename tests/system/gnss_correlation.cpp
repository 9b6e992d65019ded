// GNSS position errors correlated over many fixes (gnss.estimate_correlation): on the simulated
// phone-grade highway drive (10 Hz fixes, errors Gauss-Markov over 20 s, honest h_acc) the
// filter that takes every fix as independent reports sigmas far below its errors; the engine
// finds the correlation from the fixes themselves, says so, raises the position noise, and the
// forward error / sigma is back near 1. With white fixes at 1 Hz nothing is applied and the run
// is the one without the estimation.
#include <algorithm>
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

namespace {

using namespace imunav;

const std::string kScenarios = std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/";

struct FusedRun {
  engine::FuseSummary summary;
  std::vector<TrajectoryRow> rows;
  double h_rms = NAN;
  double ratio_n = NAN, ratio_e = NAN, ratio_h = NAN;  // RMS error / RMS sigma
};

FusedRun fuse_run(const imunav::Dataset& ds, const imunav::Config& c) {
  FusedRun r;
  r.summary = engine::fuse(ds, c, [&](const TrajectoryRow& row) { r.rows.push_back(row); });
  std::vector<analysis::EpochError> per;
  r.h_rms = analysis::evaluate(r.rows, ds.truth, &per).horizontal_rms_m;
  double en = 0, ee = 0, sn = 0, se = 0;
  for (const analysis::EpochError& e : per) {
    const auto it = std::lower_bound(r.rows.begin(), r.rows.end(), e.t,
                                     [](const TrajectoryRow& row, double t) { return row.t < t; });
    if (it == r.rows.end() || !e.dp_n.allFinite()) continue;
    en += e.dp_n.x() * e.dp_n.x();
    ee += e.dp_n.y() * e.dp_n.y();
    sn += it->sigma_p.x() * it->sigma_p.x();
    se += it->sigma_p.y() * it->sigma_p.y();
  }
  r.ratio_n = std::sqrt(en / sn);
  r.ratio_e = std::sqrt(ee / se);
  r.ratio_h = std::sqrt((en + ee) / (sn + se));
  return r;
}

// The defaults (platform detection, latency estimation on), forward, a row at every IMU sample.
imunav::Config forward_defaults() {
  imunav::Config c = io::default_config();
  c.smoother.enabled = false;
  c.output.rate_hz = 0;
  return c;
}

void print(const char* what, const FusedRun& on, const FusedRun& off) {
  const engine::GnssCorrelationEstimate& e = on.summary.gnss_correlation_estimate;
  std::printf("[ correlation ] %s: %s (%s), ratio %.4f at %.2f s, %.4f at %.2f s, T %.1f s, noise x %.2f; forward "
              "horizontal RMS %.3f m, error/sigma N %.2f E %.2f; estimation off: %.3f m, N %.2f E %.2f\n",
              what, e.status.c_str(), e.reason.c_str(), e.ratio[0], e.lag_s[0], e.ratio[1], e.lag_s[1],
              e.correlation_s, e.noise_scale, on.h_rms, on.ratio_n, on.ratio_e, off.h_rms, off.ratio_n, off.ratio_e);
}

TEST(GnssCorrelation, CorrelatedTenHertzFixesAreFoundAndTheSigmasFollowTheErrors) {
  const sim::Scenario sc = sim::load_scenario(kScenarios + "phone-highway.json");
  ASSERT_EQ(sc.gnss->rate_hz, 10);
  ASSERT_EQ(sc.gnss->correlation_s, 20);
  const imunav::Dataset ds = sim::simulate(sc, 1);
  const imunav::Config on = forward_defaults();
  ASSERT_TRUE(on.gnss.estimate_correlation);
  imunav::Config off = on;
  off.gnss.estimate_correlation = false;
  const FusedRun est = fuse_run(ds, on), plain = fuse_run(ds, off);
  print("10 Hz, correlated over 20 s", est, plain);
  // Without it the sigmas are several times too small (the issue).
  EXPECT_GT(plain.ratio_h, 3.0);
  const engine::GnssCorrelationEstimate& e = est.summary.gnss_correlation_estimate;
  EXPECT_EQ(e.status, "applied") << e.reason;
  EXPECT_GT(e.correlation_s, 10.0);
  EXPECT_LT(e.correlation_s, 40.0);
  EXPECT_GT(e.noise_scale, 5.0);
  EXPECT_NEAR(e.fix_interval_s, 0.1, 1e-6);
  EXPECT_EQ(plain.summary.gnss_correlation_estimate.status, "off");
  // Forward, horizontal: the sigmas follow the errors, per axis too, and the track is not worse.
  EXPECT_GT(est.ratio_h, 0.7);
  EXPECT_LT(est.ratio_h, 1.5);
  EXPECT_GT(est.ratio_n, 0.7);
  EXPECT_LT(est.ratio_n, 1.5);
  EXPECT_GT(est.ratio_e, 0.7);
  EXPECT_LT(est.ratio_e, 1.5);
  EXPECT_LT(est.h_rms, plain.h_rms);
  // summary.json says what was decided, and the run says so on its warnings.
  const nlohmann::json j = engine::summary_to_json(est.summary);
  EXPECT_EQ(j["gnss_correlation_estimate"]["status"], "applied");
  EXPECT_EQ(j["gnss_correlation_estimate"]["noise_scale"].get<double>(), e.noise_scale);
  bool said = false;
  for (const std::string& w : est.summary.warnings) said = said || w.find("GNSS position errors correlated") != std::string::npos;
  EXPECT_TRUE(said);

  // The factor given (gnss.correlation_noise_scale, with the delays the run applied) is known, not
  // estimated, and gives the same trajectory.
  imunav::Config given = on;
  given.gnss.correlation_noise_scale = e.noise_scale;
  given.gnss.time_offset_s = est.summary.gnss_time_offset_s;
  given.gnss.velocity_lag_s = est.summary.gnss_time_offset_estimate.velocity_lag_s;
  given.gnss.estimate_time_offset = false;
  const FusedRun k = fuse_run(ds, given);
  EXPECT_EQ(k.summary.gnss_correlation_estimate.status, "known");
  EXPECT_EQ(k.summary.gnss_correlation_estimate.noise_scale, e.noise_scale);
  ASSERT_EQ(k.rows.size(), est.rows.size());
  for (std::size_t i = 0; i < k.rows.size(); i += 97) ASSERT_EQ(k.rows[i].p_ned, est.rows[i].p_ned) << "row " << i;
}

TEST(GnssCorrelation, WhiteOneHertzFixesAreLeftAlone) {
  const sim::Scenario sc = sim::load_scenario(kScenarios + "phone-highway-white.json");
  ASSERT_EQ(sc.gnss->rate_hz, 1);
  ASSERT_EQ(sc.gnss->correlation_s, 0);
  const imunav::Dataset ds = sim::simulate(sc, 1);
  const imunav::Config on = forward_defaults();
  imunav::Config off = on;
  off.gnss.estimate_correlation = false;
  const FusedRun est = fuse_run(ds, on), plain = fuse_run(ds, off);
  print("1 Hz, white", est, plain);
  const engine::GnssCorrelationEstimate& e = est.summary.gnss_correlation_estimate;
  EXPECT_EQ(e.status, "not_applied");
  EXPECT_NE(e.reason.find("white"), std::string::npos) << e.reason;
  EXPECT_EQ(e.noise_scale, 1.0);
  EXPECT_GT(e.ratio[0], 0.7);
  // Nothing applied: the same trajectory as without the estimation.
  ASSERT_EQ(est.rows.size(), plain.rows.size());
  for (std::size_t i = 0; i < est.rows.size(); i += 97) {
    EXPECT_EQ(est.rows[i].p_ned, plain.rows[i].p_ned) << "row " << i;
    EXPECT_EQ(est.rows[i].sigma_p, plain.rows[i].sigma_p) << "row " << i;
  }
  for (const std::string& w : est.summary.warnings) EXPECT_EQ(w.find("GNSS position errors correlated"), std::string::npos);
}

}  // namespace
