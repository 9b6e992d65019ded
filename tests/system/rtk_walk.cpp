// The real handheld walk (examples/rtk-walk): GNSS thinned to 1 Hz with 10 s gaps, fused, and
// scored against the RTK reference; compared with straight-line interpolation across the gaps.
// The bounds lock the measured figures (README "Measured") with a margin: a change that makes
// the fusion worse fails here.
#include <gtest/gtest.h>

#include <cstdio>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/engine/gnss_outages.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/earth/earth.hpp"

namespace {

using namespace imunav;

const imunav::Dataset& walk() {
  static const imunav::Dataset d = io::read_dataset(std::string(IMUNAV_SOURCE_DIR) + "/examples/rtk-walk");
  return d;
}

struct FuseRun {
  engine::FuseSummary summary;
  std::vector<imunav::TrajectoryRow> rows;
};

imunav::Config forward_config() {
  imunav::Config c = io::default_config();
  c.smoother.enabled = false;
  return c;
}

FuseRun fuse(const imunav::Dataset& d, const imunav::Config& c = forward_config()) {
  FuseRun r;
  r.summary = engine::fuse(d, c, [&](const imunav::TrajectoryRow& row) { r.rows.push_back(row); });
  return r;
}

// 1 Hz GNSS, 10 s gaps every 30 s starting 30 s after the first fix (the walk starts moving
// at about 11 s; the heading is aligned from the course before the first gap).
engine::ThinnedGnss thinned() { return engine::thin_gnss(walk().gnss, 1.0, 10.0, 30.0, 30.0); }

double baseline_rms_in_gaps(const engine::ThinnedGnss& th, double* max_out) {
  const auto& truth = walk().truth;
  const earth::LocalFrame frame({truth.front().lat_deg, truth.front().lon_deg, truth.front().alt_m});
  double s2 = 0, mx = 0;
  int n = 0;
  for (const auto& ref : truth) {
    bool in = false;
    for (const auto& w : th.gaps) in = in || w.contains(ref.t);
    double lat, lon, alt;
    if (!in || !engine::interpolate_gnss(th.gnss, ref.t, lat, lon, alt)) continue;
    const Eigen::Vector3d d = frame.to_ned({lat, lon, alt}) - frame.to_ned({ref.lat_deg, ref.lon_deg, ref.alt_m});
    const double h = std::hypot(d.x(), d.y());
    s2 += h * h;
    mx = std::max(mx, h);
    ++n;
  }
  *max_out = mx;
  return std::sqrt(s2 / n);
}

TEST(RtkWalk, FullRateGnssFollowsTheRtkReference) {
  const FuseRun r = fuse(walk());
  const analysis::ErrorStats e = analysis::evaluate(r.rows, walk().truth);
  std::printf("full 4 Hz GNSS: horizontal RMS %.3f m, max %.3f m, vertical RMS %.3f m (%zu epochs)\n",
              e.horizontal_rms_m, e.horizontal_max_m, e.vertical_rms_m, e.epochs);
  EXPECT_EQ(r.rows.size(), walk().imu.size());
  EXPECT_GT(e.epochs, 500u);
  EXPECT_LT(e.horizontal_rms_m, 0.15);
  EXPECT_LT(e.vertical_rms_m, 0.10);
  // RTK fixes (h_acc 1.4 cm) at 4 Hz in 180-degree turns within 2 s: a few may be gated and
  // end in a divergence reset with the default process noise; almost all must be fused.
  EXPECT_GT(r.summary.gnss_position.fused, 0.98 * r.summary.gnss_position.input);
  EXPECT_LE(r.summary.gnss_position.resets, 2u);
}

TEST(RtkWalk, BridgesTenSecondGapsInOneHertzGnss) {
  const engine::ThinnedGnss th = thinned();
  ASSERT_GE(th.gaps.size(), 3u);
  imunav::Dataset d = walk();
  d.gnss = th.gnss;
  const FuseRun r = fuse(d);
  auto in_gap = [&](double t) {
    for (const auto& w : th.gaps)
      if (w.contains(t)) return true;
    return false;
  };
  const analysis::ErrorStats all = analysis::evaluate(r.rows, walk().truth);
  const analysis::ErrorStats gaps = analysis::evaluate(r.rows, walk().truth, nullptr, in_gap);
  double base_max = 0;
  const double base_rms = baseline_rms_in_gaps(th, &base_max);
  std::printf("1 Hz GNSS with %zu gaps of 10 s: overall horizontal RMS %.3f m; in the gaps RMS %.3f m, max %.3f m "
              "(%zu epochs); straight-line interpolation in the gaps RMS %.3f m, max %.3f m\n",
              th.gaps.size(), all.horizontal_rms_m, gaps.horizontal_rms_m, gaps.horizontal_max_m, gaps.epochs,
              base_rms, base_max);
  EXPECT_GT(gaps.epochs, 100u);
  // Regression bounds (measured: see README); the trajectory must stay a usable walk.
  EXPECT_LT(all.horizontal_rms_m, 1.5);
  EXPECT_LT(gaps.horizontal_rms_m, 2.5);
  EXPECT_LT(gaps.horizontal_max_m, 6.0);
  EXPECT_EQ(r.summary.gnss_position.gated, 0u);
}

TEST(RtkWalk, GateRejectsAFiftyMetreOutlierAndTheTrajectoryDoesNotJump) {
  imunav::Dataset clean = walk();
  clean.gnss = thinned().gnss;
  // 50 m north on one fix in the middle of the walk, outside the gaps.
  const std::size_t k = clean.gnss.size() / 2;
  imunav::Dataset bad = clean, worse = clean;
  bad.gnss[k].lat_deg += 50.0 / 111'000.0;
  worse.gnss[k].lat_deg += 500.0 / 111'000.0;
  // The delays the clean run estimated, held for all three: this is about the gate, and the
  // estimates (a few milliseconds apart with the outlier gated in their passes) would move the
  // forward track in the 10 s gaps by metres on their own.
  const FuseRun a = fuse(clean);
  imunav::Config held = forward_config();
  held.gnss.estimate_time_offset = false;
  held.gnss.time_offset_s = a.summary.gnss_time_offset_s;
  held.gnss.velocity_lag_s = a.summary.gnss_time_offset_estimate.velocity_lag_s;
  const FuseRun b = fuse(bad, held), c = fuse(worse, held);
  const FuseRun a_held = fuse(clean, held);
  ASSERT_EQ(a_held.rows.size(), a.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); i += 101)
    ASSERT_EQ(a_held.rows[i].p_ned, a.rows[i].p_ned) << "the held delays are the clean run's";
  EXPECT_EQ(b.summary.gnss_position.gated, a.summary.gnss_position.gated + 1);
  EXPECT_EQ(b.summary.gnss_position.resets, 0u);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  // Gated means the position had no influence at all: a 500 m outlier gives the same run ...
  double dev_worse = 0, dev_clean = 0;
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    dev_worse = std::max(dev_worse, (b.rows[i].p_ned - c.rows[i].p_ned).norm());
    dev_clean = std::max(dev_clean, (a.rows[i].p_ned - b.rows[i].p_ned).head<2>().norm());
  }
  EXPECT_EQ(dev_worse, 0.0);
  // ... and it stays within decimetres of the clean run (one 1 Hz position less), far from 50 m.
  std::printf("50 m outlier: gated; largest horizontal deviation from the clean run %.3f m\n", dev_clean);
  EXPECT_LT(dev_clean, 0.25);
}

}  // namespace

namespace {

// The core is frame-agnostic: running the filter in ENU (gravity, GNSS and field rotated in,
// outputs rotated back) gives the NED trajectory.
TEST(RtkWalk, EnuNavigationFrameGivesTheSameTrajectory) {
  imunav::Dataset d = walk();
  d.gnss = thinned().gnss;
  imunav::Config enu = forward_config();
  enu.frame = "ENU";
  const FuseRun a = fuse(d), b = fuse(d, enu);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  double dp = 0, dq = 0;
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    dp = std::max(dp, (a.rows[i].p_ned - b.rows[i].p_ned).norm());
    dq = std::max(dq, std::min((a.rows[i].q_nb - b.rows[i].q_nb).norm(), (a.rows[i].q_nb + b.rows[i].q_nb).norm()));
  }
  EXPECT_LT(dp, 1e-6);
  EXPECT_LT(dq, 1e-8);
  EXPECT_EQ(a.summary.gnss_position.fused, b.summary.gnss_position.fused);
}

}  // namespace

namespace {

// The Rauch-Tung-Striebel smoother uses the fixes after each gap as well as those before it.
TEST(RtkWalk, SmootherBridgesTheGapsFarBetterThanTheForwardFilter) {
  const engine::ThinnedGnss th = thinned();
  imunav::Dataset d = walk();
  d.gnss = th.gnss;
  imunav::Config fwd_cfg = io::default_config(), smooth_cfg = io::default_config();
  fwd_cfg.smoother.enabled = false;
  smooth_cfg.smoother.enabled = true;
  smooth_cfg.smoother.checkpoint_samples = 1000;  // several replayed segments
  const FuseRun f = fuse(d, fwd_cfg), s = fuse(d, smooth_cfg);
  ASSERT_EQ(f.rows.size(), s.rows.size());
  for (std::size_t i = 0; i < s.rows.size(); i += 997) EXPECT_EQ(f.rows[i].t, s.rows[i].t);
  auto in_gap = [&](double t) {
    for (const auto& w : th.gaps)
      if (w.contains(t)) return true;
    return false;
  };
  const analysis::ErrorStats ef = analysis::evaluate(f.rows, walk().truth, nullptr, in_gap);
  const analysis::ErrorStats es = analysis::evaluate(s.rows, walk().truth, nullptr, in_gap);
  const analysis::ErrorStats all = analysis::evaluate(s.rows, walk().truth);
  std::printf("smoothed, 1 Hz GNSS with 10 s gaps: overall horizontal RMS %.3f m, max %.3f m; in the gaps RMS %.3f m, "
              "max %.3f m (forward: %.3f m, %.3f m)\n",
              all.horizontal_rms_m, all.horizontal_max_m, es.horizontal_rms_m, es.horizontal_max_m, ef.horizontal_rms_m,
              ef.horizontal_max_m);
  EXPECT_LT(es.horizontal_rms_m, 0.5 * ef.horizontal_rms_m);
  EXPECT_LT(es.horizontal_max_m, 0.5 * ef.horizontal_max_m);
  EXPECT_LT(all.horizontal_rms_m, 0.3);
  // The smoothed sigmas are never larger than the forward ones.
  int larger = 0;
  for (std::size_t i = 0; i < s.rows.size(); ++i) larger += s.rows[i].sigma_p.x() > f.rows[i].sigma_p.x() * 1.0001 ? 1 : 0;
  EXPECT_EQ(larger, 0);
}

}  // namespace
