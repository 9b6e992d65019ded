// The run verdict (engine/verdict.hpp) from the counts of a run: each rule on its own, and the
// worst reason first.
#include <gtest/gtest.h>

#include "imunav/engine/verdict.hpp"

namespace {

using imunav::engine::EventStream;
using imunav::engine::FuseSummary;
using imunav::engine::Innovation;
using imunav::engine::judge_run;
using imunav::engine::RunHealth;

// A clean run: a fix every second over [0, 100] s, all fused.
FuseSummary clean_run() {
  FuseSummary s;
  for (int k = 0; k <= 100; ++k) s.innovations.push_back(Innovation{double(k), EventStream::GnssPosition, 3.0, 3, false});
  s.gnss_position.input = s.gnss_position.fused = 101;
  s.mag.input = s.mag.fused = 1000;
  return s;
}
RunHealth clean_health() { return RunHealth{0.0, 100.0, 3.0, 0}; }

bool mentions(const imunav::engine::Verdict& v, const std::string& text) {
  for (const auto& r : v.reasons)
    if (r.find(text) != std::string::npos) return true;
  return false;
}

TEST(Verdict, ACleanRunIsOk) {
  const auto v = judge_run(clean_run(), clean_health());
  EXPECT_EQ(v.status, "ok");
  EXPECT_TRUE(v.reasons.empty());
  EXPECT_NEAR(imunav::engine::gnss_coverage(clean_run(), 0, 100), 1.0, 1e-12);
}

TEST(Verdict, MostFixesRejectedIsAFailure) {
  FuseSummary s = clean_run();
  s.gnss_position.fused = 40;
  s.gnss_position.gated = 61;
  const auto v = judge_run(s, clean_health());
  EXPECT_EQ(v.status, "failed");
  EXPECT_TRUE(mentions(v, "60 % of the GNSS position updates were rejected by the gate (61 of 101)")) << v.reasons[0];
  s.gnss_position.fused = 85;
  s.gnss_position.gated = 16;
  EXPECT_EQ(judge_run(s, clean_health()).status, "degraded");
}

TEST(Verdict, NonFiniteStateOrUnboundedSigmaFails) {
  RunHealth h = clean_health();
  h.nonfinite_cells = 12;
  EXPECT_EQ(judge_run(clean_run(), h).status, "failed");
  h = clean_health();
  h.max_sigma_h_m = 5e4;
  const auto v = judge_run(clean_run(), h);
  EXPECT_EQ(v.status, "failed");
  EXPECT_TRUE(mentions(v, "50 km"));
  h.max_sigma_h_m = 300;
  EXPECT_EQ(judge_run(clean_run(), h).status, "degraded");
}

TEST(Verdict, NoGnssOrPartialCoverageIsDegraded) {
  FuseSummary s;
  s.mag.input = s.mag.fused = 100;
  auto v = judge_run(s, clean_health());
  EXPECT_EQ(v.status, "degraded");
  EXPECT_TRUE(mentions(v, "dead reckoning only"));
  s = clean_run();
  s.innovations.resize(51);  // fixes over [0, 50] s only
  s.gnss_position.fused = 51;
  EXPECT_NEAR(imunav::engine::gnss_coverage(s, 0, 100), 51.5 / 100, 1e-9);
  v = judge_run(s, clean_health());
  EXPECT_EQ(v.status, "degraded");
  EXPECT_TRUE(mentions(v, "GNSS covered 52 % of the recording"));
}

// No GNSS fix and no configured reference: positions relative to the start, never "ok"; a
// configured reference is a geodetic one.
TEST(Verdict, NoGeodeticReferenceIsDegraded) {
  FuseSummary s = clean_run();
  s.reference_source = "none";
  const auto v = judge_run(s, clean_health());
  EXPECT_EQ(v.status, "degraded");
  EXPECT_TRUE(mentions(v, "no GNSS fix: no geodetic reference; position is relative to the start"));
  s.reference_source = "config";
  EXPECT_EQ(judge_run(s, clean_health()).status, "ok");
  EXPECT_TRUE(imunav::engine::has_geodetic_reference(s));
}

TEST(Verdict, ResetsDegradeAndManyResetsFail) {
  FuseSummary s = clean_run();
  s.gnss_position.resets = 1;
  EXPECT_EQ(judge_run(s, clean_health()).status, "degraded");
  s.gnss_position.resets = 4;
  const auto v = judge_run(s, clean_health());
  EXPECT_EQ(v.status, "failed");
  // The failure reasons come before the degradations.
  s.filter.covariance_repairs = 2;
  const auto w = judge_run(s, clean_health());
  ASSERT_EQ(w.reasons.size(), 2u);
  EXPECT_NE(w.reasons[0].find("divergence resets"), std::string::npos);
  EXPECT_NE(w.reasons[1].find("covariance repairs"), std::string::npos);
}

TEST(Verdict, AMagnetometerJudgedUnusableOrDeweightedDegradesTheRun) {
  FuseSummary s = clean_run();
  s.mag_judge.status = "disabled";
  s.mag_judge.reasons = {"field inclination 30.0 deg against 64.4 deg of the World Magnetic Model (34.4 deg off)"};
  auto v = judge_run(s, clean_health());
  EXPECT_EQ(v.status, "degraded");
  EXPECT_TRUE(mentions(v, "magnetometer judged unusable and not fused (field inclination 30.0 deg"));
  s.mag_judge.status = "deweighted";
  v = judge_run(s, clean_health());
  EXPECT_EQ(v.status, "degraded");
  EXPECT_TRUE(mentions(v, "magnetometer de-weighted (field inclination"));
  s.mag_judge.status = "used";
  EXPECT_EQ(judge_run(s, clean_health()).status, "ok");
}

}  // namespace
