// The receiver latency the engine estimates by itself (gnss.estimate_time_offset): on a
// simulated drive whose receiver stamps its fixes 0.15 s late the estimate is the latency, it is
// applied and the forward error drops; with an on-time receiver nothing is applied and the run is
// the one without the estimation; at rest the latency cannot be told and is not applied.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/matching_config.hpp"
#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"

namespace {

using namespace imunav;
using imunav::test::matching_config;

const std::string kScenarios = std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/";

struct FusedRun {
  engine::FuseSummary summary;
  std::vector<TrajectoryRow> rows;
  double h_rms = NAN;  // horizontal RMS against the truth
};

FusedRun fuse_run(const imunav::Dataset& ds, const imunav::Config& c) {
  FusedRun r;
  r.summary = engine::fuse(ds, c, [&](const TrajectoryRow& row) { r.rows.push_back(row); });
  r.h_rms = analysis::evaluate(r.rows, ds.truth).horizontal_rms_m;
  return r;
}

// The bundled short town drive (1 Hz receiver, a 25 s outage) with the receiver's latency set.
sim::Scenario drive(double latency_s) {
  sim::Scenario sc = sim::load_scenario(kScenarios + "car-drive-short.json");
  sc.gnss->latency_s = latency_s;
  return sc;
}

void print(const char* what, const FusedRun& on, const FusedRun& off) {
  const engine::GnssLatencyEstimate& e = on.summary.gnss_time_offset_estimate;
  std::printf("[ latency ] %s: %s (%s), estimate %.4f +- %.4f s, gain %.1f (threshold %.1f), %zu updates, %zu passes; "
              "forward horizontal RMS %.3f m, estimation off %.3f m\n",
              what, e.status.c_str(), e.reason.c_str(), e.value_s, e.sigma_s, e.nll_gain, e.threshold, e.updates,
              e.passes, on.h_rms, off.h_rms);
}

TEST(GnssLatency, LateReceiverIsFoundAndApplied) {
  const sim::Scenario sc = drive(0.15);
  const imunav::Dataset ds = sim::simulate(sc, 1);
  const imunav::Config cfg = matching_config(sc);  // forward only, estimation on (the default)
  ASSERT_TRUE(cfg.gnss.estimate_time_offset);
  imunav::Config off = cfg;
  off.gnss.estimate_time_offset = false;
  const FusedRun est = fuse_run(ds, cfg), plain = fuse_run(ds, off);
  print("0.15 s late", est, plain);
  const engine::GnssLatencyEstimate& e = est.summary.gnss_time_offset_estimate;
  EXPECT_EQ(e.status, "applied") << e.reason;
  EXPECT_NEAR(e.value_s, 0.15, 0.03);
  EXPECT_GT(e.sigma_s, 0.0);
  EXPECT_LT(e.sigma_s, 0.03);
  EXPECT_GT(e.nll_gain, e.threshold);
  EXPECT_EQ(est.summary.gnss_time_offset_s, e.value_s);
  EXPECT_EQ(plain.summary.gnss_time_offset_s, 0.0);
  EXPECT_EQ(plain.summary.gnss_time_offset_estimate.status, "off");
  EXPECT_LT(est.h_rms, 0.8 * plain.h_rms) << "the applied latency must make the forward track clearly better";
  // summary.json says what was decided, and the run says so on its warnings (stderr in the CLI).
  const nlohmann::json j = engine::summary_to_json(est.summary);
  EXPECT_EQ(j["gnss_time_offset_estimate"]["status"], "applied");
  EXPECT_EQ(j["gnss_time_offset_s"].get<double>(), e.value_s);
  bool said = false;
  for (const std::string& w : est.summary.warnings)
    said = said || w.find("latency estimated and applied") != std::string::npos;
  EXPECT_TRUE(said);

  // A latency the user gives is known: not estimated.
  imunav::Config known = cfg;
  known.gnss.time_offset_s = 0.15;
  const FusedRun k = fuse_run(ds, known);
  EXPECT_EQ(k.summary.gnss_time_offset_estimate.status, "known");
  EXPECT_EQ(k.summary.gnss_time_offset_s, 0.15);
}

// The phone-grade highway drive with white fixes at 10 Hz, horizontal velocity only, and the
// receiver's latency set: most of it at near constant speed, where a filter fed late position and
// velocity together follows a late but consistent track.
sim::Scenario fast_highway(double latency_s) {
  sim::Scenario sc = sim::load_scenario(kScenarios + "phone-highway-white.json");
  sc.gnss->rate_hz = 10;
  sc.gnss->latency_s = latency_s;
  return sc;
}

TEST(GnssLatency, FastFixesAtNearConstantSpeed) {
  const sim::Scenario sc = fast_highway(0.15);
  const imunav::Dataset ds = sim::simulate(sc, 1);
  const imunav::Config cfg = matching_config(sc);
  imunav::Config off = cfg;
  off.gnss.estimate_time_offset = false;
  const FusedRun est = fuse_run(ds, cfg), plain = fuse_run(ds, off);
  print("10 Hz, 0.15 s late", est, plain);
  const engine::GnssLatencyEstimate& e = est.summary.gnss_time_offset_estimate;
  std::printf("[ latency ] velocity lag %s: %.4f +- %.4f s, gain %.1f, %zu fixes\n", e.velocity_status.c_str(),
              e.velocity_value_s, e.velocity_sigma_s, e.velocity_gain, e.velocity_fixes);
  // The velocity against the IMU sees the latency; the position offset is then searched with
  // the velocity held there, and both end up at one latency (the velocity's own lag is within
  // 3 sigma of the position's, so none is added).
  EXPECT_EQ(e.velocity_status, "significant");
  EXPECT_NEAR(e.velocity_value_s, 0.15, 3 * e.velocity_sigma_s);
  EXPECT_EQ(e.status, "applied") << e.reason;
  EXPECT_NEAR(e.value_s, 0.15, 0.04);
  EXPECT_EQ(e.velocity_lag_s, 0.0);
  EXPECT_LT(est.h_rms, 1.0);
  EXPECT_LT(est.h_rms, 0.3 * plain.h_rms);
}

TEST(GnssLatency, VelocityLaggingItsPositionIsAppliedToTheVelocityOnly) {
  // Positions on time, velocities 0.12 s late (a receiver that smooths its velocity): the same
  // drive simulated twice with the same GNSS errors, positions from one and velocities from the other.
  const sim::Scenario on_time = fast_highway(0.0), late = fast_highway(0.12);
  imunav::Dataset ds = sim::simulate(on_time, 1);
  const imunav::Dataset ds_late = sim::simulate(late, 1);
  // The late run has no fix in its first slot (it would describe a time before the start).
  ASSERT_EQ(ds.gnss.size(), ds_late.gnss.size() + 1);
  ds.gnss.erase(ds.gnss.begin());
  for (std::size_t i = 0; i < ds.gnss.size(); ++i) {
    ASSERT_EQ(ds.gnss[i].t, ds_late.gnss[i].t);
    ds.gnss[i].v_ned = ds_late.gnss[i].v_ned;
  }
  const imunav::Config cfg = matching_config(on_time);
  imunav::Config off = cfg;
  off.gnss.estimate_time_offset = false;
  const FusedRun est = fuse_run(ds, cfg), plain = fuse_run(ds, off);
  print("velocity 0.12 s late", est, plain);
  const engine::GnssLatencyEstimate& e = est.summary.gnss_time_offset_estimate;
  std::printf("[ latency ] velocity lag %s: %.4f +- %.4f s from %zu fixes, applied %.4f s, %zu fixes without "
              "velocity; velocity updates fused %zu, gated %zu (off: %zu, %zu)\n",
              e.velocity_status.c_str(), e.velocity_value_s, e.velocity_sigma_s, e.velocity_fixes, e.velocity_lag_s,
              e.velocity_dropped, est.summary.gnss_velocity.fused, est.summary.gnss_velocity.gated,
              plain.summary.gnss_velocity.fused, plain.summary.gnss_velocity.gated);
  EXPECT_EQ(e.velocity_status, "significant");
  EXPECT_NEAR(e.velocity_value_s, 0.12, 3 * e.velocity_sigma_s);
  EXPECT_NE(e.status, "applied") << "the positions are on time; estimate " << e.value_s;
  EXPECT_EQ(e.velocity_lag_s, e.velocity_value_s);
  // Only the last fixes, within the lag of the end, have no later velocity to interpolate toward.
  EXPECT_LE(e.velocity_dropped, 1 + static_cast<std::size_t>(e.velocity_lag_s / 0.1));
  EXPECT_LT(est.h_rms, plain.h_rms);
  bool said = false;
  for (const std::string& w : est.summary.warnings) said = said || w.find("velocity lag estimated and applied") != std::string::npos;
  EXPECT_TRUE(said);
  const nlohmann::json j = engine::summary_to_json(est.summary);
  EXPECT_EQ(j["gnss_time_offset_estimate"]["velocity"]["lag_applied_s"].get<double>(), e.velocity_lag_s);

  // Given, it is known: the same re-timing without the estimation.
  imunav::Config known = off;
  known.gnss.velocity_lag_s = 0.12;
  const FusedRun k = fuse_run(ds, known);
  EXPECT_EQ(k.summary.gnss_time_offset_estimate.status, "known");
  // A lag longer than the fix interval interpolates between later fixes, not only the next one.
  EXPECT_EQ(k.summary.gnss_time_offset_estimate.velocity_dropped, 2u);
  EXPECT_EQ(k.summary.gnss_velocity.fused + k.summary.gnss_velocity.gated + 2, plain.summary.gnss_velocity.fused + plain.summary.gnss_velocity.gated);
  EXPECT_LT(k.h_rms, plain.h_rms);
}

TEST(GnssLatency, SparseVelocitiesLeaveItToTheJointSearch) {
  // Fixes every 2 s: a 3 s window holds one or two, too few for the velocity's lag; the joint
  // search (position and velocity moved together) decides alone, and says it looked.
  sim::Scenario sc = drive(0.15);
  sc.gnss->rate_hz = 0.5;
  const imunav::Dataset ds = sim::simulate(sc, 1);
  const FusedRun est = fuse_run(ds, matching_config(sc));
  const engine::GnssLatencyEstimate& e = est.summary.gnss_time_offset_estimate;
  std::printf("[ latency ] 0.5 Hz fixes: velocity lag %s; %s (%s), estimate %.4f s\n", e.velocity_status.c_str(),
              e.status.c_str(), e.reason.c_str(), e.value_s);
  EXPECT_EQ(e.velocity_status, "too_few");
  EXPECT_EQ(e.velocity_lag_s, 0.0);
  EXPECT_TRUE(e.status == "applied" || e.status == "not_applied") << e.status;
  EXPECT_GE(e.passes, 6u) << "the probe and the joint search's five grid points";
}

TEST(GnssLatency, OnTimeReceiverIsLeftAlone) {
  const sim::Scenario sc = drive(0.0);
  const imunav::Dataset ds = sim::simulate(sc, 1);
  const imunav::Config cfg = matching_config(sc);
  imunav::Config off = cfg;
  off.gnss.estimate_time_offset = false;
  const FusedRun est = fuse_run(ds, cfg), plain = fuse_run(ds, off);
  print("on time", est, plain);
  const engine::GnssLatencyEstimate& e = est.summary.gnss_time_offset_estimate;
  EXPECT_NE(e.status, "applied") << "estimate " << e.value_s << " s, gain " << e.nll_gain;
  EXPECT_LT(std::abs(e.value_s), 0.03);
  EXPECT_EQ(est.summary.gnss_time_offset_s, 0.0);
  ASSERT_EQ(est.rows.size(), plain.rows.size());
  for (std::size_t i = 0; i < est.rows.size(); ++i)
    ASSERT_EQ(est.rows[i].p_ned, plain.rows[i].p_ned) << "row " << i << ": not applied must be the run without it";
}

TEST(GnssLatency, AtRestItCannotBeTold) {
  // A receiver 0.15 s late on a vehicle that never moves: every latency explains the fixes alike.
  const sim::Scenario sc = sim::scenario_from_json(nlohmann::json::parse(R"({
    "name": "parked",
    "start": {"lat_deg": 48.1372, "lon_deg": 11.5756, "alt_m": 560.0, "utc": "2025-06-01T09:30:00Z", "course_deg": 0},
    "segments": [{"hold": {"duration_s": 120}}],
    "imu": {"preset": "adis16505-2", "rate_hz": 100},
    "gnss": {"preset": "neo-m8u", "latency_s": 0.15},
    "truth_rate_hz": 1
  })"), kScenarios + "parked.json", sim::scenario_preset_dirs(kScenarios + "car-drive-short.json"));
  const imunav::Dataset ds = sim::simulate(sc, 2);
  const imunav::Config cfg = matching_config(sc);
  imunav::Config off = cfg;
  off.gnss.estimate_time_offset = false;
  const FusedRun est = fuse_run(ds, cfg), plain = fuse_run(ds, off);
  print("at rest", est, plain);
  const engine::GnssLatencyEstimate& e = est.summary.gnss_time_offset_estimate;
  EXPECT_EQ(e.status, "not_applied");
  EXPECT_FALSE(e.reason.empty());
  EXPECT_EQ(est.summary.gnss_time_offset_s, 0.0);

  // GNSS off: nothing to estimate from.
  imunav::Config no_gnss = cfg;
  no_gnss.gnss.enabled = false;
  no_gnss.init.heading_source = "fixed";
  EXPECT_EQ(fuse_run(ds, no_gnss).summary.gnss_time_offset_estimate.status, "no_gnss");
}

}  // namespace

namespace {

// The forward start-up on a second thread while the latency is searched (second_thread): used
// when no delay is applied, discarded when one is. Either way the run is the one-thread run: the
// same rows, counts and decisions.
TEST(GnssLatency, TheStartUpBesideTheSearchIsTheOneThreadRun) {
  for (const double latency : {0.0, 0.15}) {
    SCOPED_TRACE("latency " + std::to_string(latency));
    const sim::Scenario sc = drive(latency);
    const imunav::Dataset ds = sim::simulate(sc, 1);
    imunav::Config one = matching_config(sc);
    one.second_thread = false;
    imunav::Config two = one;
    two.second_thread = true;
    const FusedRun a = fuse_run(ds, one), b = fuse_run(ds, two);
    EXPECT_EQ(b.summary.gnss_time_offset_estimate.status, latency > 0 ? "applied" : "not_applied");
    EXPECT_EQ(a.summary.gnss_time_offset_estimate.value_s, b.summary.gnss_time_offset_estimate.value_s);
    EXPECT_EQ(a.summary.gnss_position.fused, b.summary.gnss_position.fused);
    EXPECT_EQ(a.summary.warnings, b.summary.warnings);
    EXPECT_EQ(a.summary.platform.mode, b.summary.platform.mode);
    ASSERT_EQ(a.rows.size(), b.rows.size());
    ASSERT_GT(a.rows.size(), 1000u);
    for (std::size_t i = 0; i < a.rows.size(); ++i) {
      ASSERT_EQ(a.rows[i].p_ned, b.rows[i].p_ned) << "row " << i;
      ASSERT_EQ(a.rows[i].q_nb, b.rows[i].q_nb) << "row " << i;
      ASSERT_EQ(a.rows[i].sigma_p, b.rows[i].sigma_p) << "row " << i;
    }
  }
}

}  // namespace
