// Motion aids (config zupt / vehicle / walking) against truth and against plain INS:
//   ZUPT on a simulated stop-and-go walk without GNSS bounds the velocity and position error;
//   vehicle mode (non-holonomic constraint) reduces the GNSS-outage error of car-drive-outages;
//   walking mode keeps the indoor GNSS gap of walk-indoors bounded;
//   on the real rectangle walks (examples/logger, 3.5 m x 4 m) walking mode closes the loop
//   and measures the sides better than plain INS.
// The figures are printed ("[ aids ... ]") for the README. The still and step detectors on
// clean signals are tested in engine/motion_aids.cpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "support/matching_config.hpp"
#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/engine/motion_aids.hpp"
#include "imunav/engine/online_run.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/io/trajectory_writer.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"
#include "support/logs_and_cli.hpp"

namespace {

using imunav::test::matching_config;

namespace fs = std::filesystem;
using namespace imunav;
using Eigen::Vector2d;
using Eigen::Vector3d;

const std::string kRoot = IMUNAV_SOURCE_DIR;
const std::string kScenarios = kRoot + "/configs/scenarios/";

struct FusedRun {
  engine::FuseSummary summary;
  std::vector<imunav::TrajectoryRow> rows;
  std::vector<analysis::EpochError> err;
  double max_h(double t0, double t1) const {
    double m = 0;
    for (const auto& e : err)
      if (e.t > t0 && e.t < t1) m = std::max(m, e.horizontal_m);
    return m;
  }
};

FusedRun fuse_run(const imunav::Dataset& ds, const imunav::Config& cfg) {
  FusedRun r;
  r.summary = engine::fuse(ds, cfg, [&](const imunav::TrajectoryRow& row) { r.rows.push_back(row); });
  analysis::evaluate(r.rows, ds.truth, &r.err);
  return r;
}

// Velocity error (m/s, 3D) of the trajectory row nearest in time to each truth epoch in (t0, t1).
double max_velocity_error(const FusedRun& r, const imunav::Dataset& ds, double t0, double t1) {
  double m = 0;
  std::size_t j = 0;
  for (const imunav::TruthSample& tr : ds.truth) {
    if (!(tr.t > t0 && tr.t < t1)) continue;
    while (j + 1 < r.rows.size() && r.rows[j + 1].t <= tr.t + 1e-9) ++j;
    m = std::max(m, (r.rows[j].v_ned - tr.v_ned).norm());
  }
  return m;
}

using Gaps = std::vector<std::pair<double, double>>;  // GNSS gaps [start, end), s after t0

// The recording without the fixes in the gaps.
imunav::Dataset without_fixes_in(imunav::Dataset ds, double t0, const Gaps& gaps) {
  ds.gnss.erase(std::remove_if(ds.gnss.begin(), ds.gnss.end(),
                               [&](const imunav::GnssSample& g) {
                                 return std::any_of(gaps.begin(), gaps.end(), [&](const auto& w) {
                                   return g.t - t0 >= w.first && g.t - t0 < w.second;
                                 });
                               }),
                ds.gnss.end());
  return ds;
}

// The recording from t on: a start in motion when t is mid-drive.
imunav::Dataset from_time(imunav::Dataset ds, double t) {
  const auto before = [&](const auto& s) { return s.t < t; };
  ds.imu.erase(std::remove_if(ds.imu.begin(), ds.imu.end(), before), ds.imu.end());
  ds.gnss.erase(std::remove_if(ds.gnss.begin(), ds.gnss.end(), before), ds.gnss.end());
  ds.truth.erase(std::remove_if(ds.truth.begin(), ds.truth.end(), before), ds.truth.end());
  return ds;
}

// Horizontal distance travelled along the truth in (t0, t1).
double distance(const imunav::Dataset& ds, double t0, double t1) {
  const earth::LocalFrame frame({ds.truth.front().lat_deg, ds.truth.front().lon_deg, ds.truth.front().alt_m});
  double d = 0;
  bool have = false;
  Vector3d prev;
  for (const imunav::TruthSample& tr : ds.truth) {
    if (!(tr.t > t0 && tr.t < t1)) continue;
    const Vector3d p = frame.to_ned({tr.lat_deg, tr.lon_deg, tr.alt_m});
    if (have) d += (p - prev).head<2>().norm();
    prev = p;
    have = true;
  }
  return d;
}

// ---- ZUPT on a simulated stop-and-go walk without GNSS -----------------------------------------

TEST(MotionAids, ZuptBoundsStopAndGoWithoutGnss) {
  const sim::Scenario sc = sim::scenario_from_json(nlohmann::json::parse(R"({
    "name": "stop-and-go",
    "start": {"lat_deg": 49.2, "lon_deg": 16.6, "alt_m": 250, "utc": "2025-07-01T06:00:00Z", "course_deg": 0},
    "segments": [
      {"hold": {"duration_s": 10}},
      {"walk": {"speed_mps": 1.2, "duration_s": 15, "cadence_hz": 1.8}},
      {"stop": {"duration_s": 1}}, {"hold": {"duration_s": 8}},
      {"walk": {"speed_mps": 1.2, "duration_s": 15, "cadence_hz": 1.8}},
      {"stop": {"duration_s": 1}}, {"hold": {"duration_s": 8}},
      {"walk": {"speed_mps": 1.2, "duration_s": 15, "cadence_hz": 1.8}},
      {"stop": {"duration_s": 1}}, {"hold": {"duration_s": 8}},
      {"walk": {"speed_mps": 1.2, "duration_s": 15, "cadence_hz": 1.8}},
      {"stop": {"duration_s": 1}}, {"hold": {"duration_s": 10}}
    ],
    "imu": {"preset": "mpu6050", "rate_hz": 100},
    "truth_rate_hz": 10
  })"), kScenarios + "stop-and-go.json", sim::scenario_preset_dirs(kScenarios + "walk-indoors.json"));
  const imunav::Dataset ds = sim::simulate(sc, 1);
  imunav::Config cfg = matching_config(sc);
  cfg.init.heading_source = "fixed";
  cfg.init.heading_deg = 0;
  cfg.reference.set = true;  // no GNSS: positions about the true start
  cfg.reference.lat_deg = sc.start.lat_deg;
  cfg.reference.lon_deg = sc.start.lon_deg;
  cfg.reference.alt_m = sc.start.alt_m;
  const FusedRun plain = fuse_run(ds, cfg);
  cfg.zupt.enabled = true;
  const FusedRun zupt = fuse_run(ds, cfg);
  const double T = sc.duration_s();
  const double hold_t0 = T - 8, hold_t1 = T;  // the last hold
  std::printf("[ aids zupt ] stop-and-go %.0f s, MPU-6050, no GNSS: max horizontal error plain INS %.1f m, ZUPT %.2f m; "
              "velocity error in the last hold %.3f vs %.3f m/s; %zu still periods, zupt %zu/%zu fused, zaru %zu fused\n",
              T, plain.max_h(0, T + 1), zupt.max_h(0, T + 1), max_velocity_error(plain, ds, hold_t0, hold_t1),
              max_velocity_error(zupt, ds, hold_t0, hold_t1), zupt.summary.still_periods, zupt.summary.zupt.fused,
              zupt.summary.zupt.input, zupt.summary.zaru.fused);
  EXPECT_EQ(plain.summary.zupt.input, 0u);  // off by default
  EXPECT_EQ(zupt.summary.still_periods, 5u);  // the five holds
  EXPECT_GT(zupt.summary.zupt.fused, 300u);
  EXPECT_EQ(zupt.summary.zupt.gated, 0u);  // no gate by default
  EXPECT_EQ(zupt.summary.zaru.fused, zupt.summary.zupt.fused);
  EXPECT_LT(max_velocity_error(zupt, ds, hold_t0, hold_t1), 0.05);
  EXPECT_GT(max_velocity_error(plain, ds, hold_t0, hold_t1), 1.0);
  EXPECT_LT(zupt.max_h(0, T + 1), 0.1 * plain.max_h(0, T + 1));
}

// ---- Vehicle mode on car-drive-outages ---------------------------------------------------------

// Largest over the outages of (largest horizontal error inside it) / (distance travelled in it).
double worst_outage_percent(const FusedRun& r, const imunav::Dataset& ds, const sim::Scenario& sc, bool print,
                            const char* name, double* worst_m = nullptr) {
  double worst = 0;
  if (worst_m) *worst_m = 0;
  for (const sim::TimeSpan& o : sc.gnss->outages) {
    const double e = r.max_h(o.start_s, o.end_s + 1.0), d = distance(ds, o.start_s, o.end_s);
    if (print) std::printf("[ aids nhc  ]   %-22s outage %3.0f..%3.0f s: %.0f m travelled, max error %.2f m (%.2f %%)\n",
                           name, o.start_s, o.end_s, d, e, 100 * e / d);
    worst = std::max(worst, 100 * e / d);
    if (worst_m) *worst_m = std::max(*worst_m, e);
  }
  return worst;
}

TEST(MotionAids, VehicleModeReducesOutageError) {
  const sim::Scenario sc = sim::load_scenario(kScenarios + "car-drive-outages.json");
  for (std::uint64_t seed : {1, 2}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const imunav::Dataset ds = sim::simulate(sc, seed);
    double pct[2][2], worst_m[2][2];  // [smoothed][vehicle]
    for (int smooth = 0; smooth < 2; ++smooth)
      for (int vehicle = 0; vehicle < 2; ++vehicle) {
        imunav::Config cfg = imunav::test::plain_config();  // as `imunav fuse D [--no-smooth] [--vehicle]`
        cfg.smoother.enabled = smooth == 1;
        cfg.vehicle.enabled = vehicle == 1;
        const FusedRun r = fuse_run(ds, cfg);
        const std::string name = std::string(smooth ? "smoothed" : "forward") + (vehicle ? " + vehicle" : "");
        pct[smooth][vehicle] = worst_outage_percent(r, ds, sc, true, name.c_str(), &worst_m[smooth][vehicle]);
        std::printf("[ aids nhc  ] car-drive-outages seed %llu %-20s: worst outage error %.2f %% of the distance; "
                    "nhc %zu/%zu fused, zupt %zu fused, %zu still periods\n",
                    static_cast<unsigned long long>(seed), name.c_str(), pct[smooth][vehicle], r.summary.nhc.fused,
                    r.summary.nhc.input, r.summary.zupt.fused, r.summary.still_periods);
        if (vehicle) {
          EXPECT_GT(r.summary.nhc.fused, 3000u);
          EXPECT_GE(r.summary.still_periods, 2u);  // the two stops (the start hold is before the alignment)
        }
      }
    // Locked bounds (measured: see the output and README). The forward filter's largest outage
    // error (the 60 s outage) drops by 1.6x (seed 2) to 4.7x (seed 1); the error as a share of
    // the distance is not better in every outage (along-track drift is not observable by the
    // constraint), and the smoother, which already bridges each gap with the fixes after it,
    // gains nothing systematic: both only bounded.
    EXPECT_LT(worst_m[0][1], 0.75 * worst_m[0][0]);
    EXPECT_LT(pct[0][1], 3.0);
    EXPECT_LT(pct[1][1], 0.5);
  }
}

// An outage 7 s after a gentle start (0.5 m/s^2, which a still detector cannot tell from rest
// by |f| and |w| alone): vehicle mode must not make the forward filter worse than plain, as it
// did when ZUPTs during the creep-off held the speed near zero, tilted the attitude to explain
// the acceleration and kept the "still" verdict alive.
TEST(MotionAids, VehicleModeCannotHurtAnEarlyOutage) {
  const nlohmann::json j = nlohmann::json::parse(R"({
    "name": "early-outage", "description": "gentle start, a GNSS outage 7 s after it", "seed": 1,
    "start": {"lat_deg": 48.1372, "lon_deg": 11.5756, "alt_m": 560.0, "utc": "2025-06-01T09:30:00Z", "course_deg": 75},
    "segments": [
      {"hold": {"duration_s": 20}},
      {"accelerate": {"to_speed_mps": 4.0, "duration_s": 8}},
      {"accelerate": {"to_speed_mps": 12.0, "duration_s": 8}},
      {"turn": {"radius_m": 60, "angle_deg": 90, "roll_deg": -1.0}},
      {"cruise": {"duration_s": 20}},
      {"turn": {"radius_m": -80, "angle_deg": 60, "roll_deg": 1.0}},
      {"cruise": {"duration_s": 30}},
      {"stop": {"duration_s": 6}},
      {"hold": {"duration_s": 10}}
    ],
    "imu": {"preset": "adis16505-2", "rate_hz": 200},
    "gnss": {"preset": "neo-m8u", "outages": [{"start_s": 27, "end_s": 57}]},
    "gnss_lever_arm_m": [0.5, 0.0, -1.2],
    "truth_rate_hz": 20
  })");
  const sim::Scenario sc =
      sim::scenario_from_json(j, "early-outage", sim::scenario_preset_dirs(kScenarios + "car-drive-outages.json"));
  for (std::uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const imunav::Dataset ds = sim::simulate(sc, seed);
    double pct[2];
    for (int vehicle = 0; vehicle < 2; ++vehicle) {
      imunav::Config cfg = imunav::test::plain_config();  // as `imunav fuse D --no-smooth [--vehicle]`
      cfg.smoother.enabled = false;
      cfg.vehicle.enabled = vehicle == 1;
      const FusedRun r = fuse_run(ds, cfg);
      pct[vehicle] = worst_outage_percent(r, ds, sc, true, vehicle ? "early, forward + vehicle" : "early, forward");
      if (vehicle) {
        EXPECT_GT(r.summary.nhc.fused, 500u);
      }
    }
    EXPECT_LE(pct[1], pct[0]);
  }
}

// The same on the bundled real drive (examples/rtk-drive-a: consumer IMU, 1 Hz GNSS with 1.5 m
// noise, RTK truth): GNSS gaps cut into it (seconds after the first IMU sample), one 7 s after
// the car starts, three after a minute of driving. Measured (docs/validation.md): forward worst
// gap 19.2 % plain, 6.2 % --vehicle (13.1 % before the still check); three gaps 73.0 % plain,
// 17.8 % --vehicle; smoothed --vehicle 0.9 % and 0.8 %.
TEST(MotionAids, VehicleModeOnTheRealDriveWithGapsIsNeverWorseThanPlain) {
  const imunav::Dataset full = io::read_dataset(kRoot + "/examples/rtk-drive-a");
  const double t0 = full.imu.front().t;
  const std::vector<Gaps> cases = {{{42, 72}}, {{95, 125}, {150, 180}, {205, 235}}};
  for (const Gaps& gaps : cases) {
    const imunav::Dataset ds = without_fixes_in(full, t0, gaps);
    double worst[2][2] = {};  // [smoothed][vehicle], % of the distance driven in the gap
    for (int smooth = 0; smooth < 2; ++smooth)
      for (int vehicle = 0; vehicle < 2; ++vehicle) {
        imunav::Config cfg = imunav::test::plain_config();
        cfg.smoother.enabled = smooth == 1;
        cfg.vehicle.enabled = vehicle == 1;
        const FusedRun r = fuse_run(ds, cfg);
        for (const auto& [a, b] : gaps)
          worst[smooth][vehicle] =
              std::max(worst[smooth][vehicle], 100 * r.max_h(t0 + a, t0 + b) / distance(ds, t0 + a, t0 + b));
        std::printf("[ aids nhc  ] rtk-drive-a, %zu gap(s), %-20s: worst gap %.1f %% of the distance\n", gaps.size(),
                    (std::string(smooth ? "smoothed" : "forward") + (vehicle ? " + vehicle" : "")).c_str(),
                    worst[smooth][vehicle]);
      }
    EXPECT_LT(worst[0][1], worst[0][0]);
    EXPECT_LT(worst[0][1], 20.0);
    EXPECT_LT(worst[1][1], 2.0);
  }
}

// The online engine's ZUPT takes the host's checks on a still window (Pass::apply_aids): the
// window-mean specific force against the gravity the attitude predicts, and in vehicle mode no
// ZUPT above the aid's minimum speed and the window-mean rate against the gyro-bias state. On
// the bundled real drive the car slows to 1.3 m/s in a turn 10 s after it set off and creeps on
// without vibration; the detector's norms took that for a stop, the ZUPT held the speed at 0.2
// m/s while the car pulled away, and the fixes that followed in the next turn dragged the yaw
// 20 deg off. Measured (online --vehicle, docs/validation.md): whole drive 1.540 -> 1.155 m;
// a 30 s gap 7 s after the start 3.2 -> 1.7 % of the distance (scripts/gap_drift.py; 1.2 % here,
// where the gap and the truth epochs are cut a little differently).
TEST(MotionAids, TheOnlineEngineTakesNoCreepForAStop) {
  const imunav::Dataset full = io::read_dataset(kRoot + "/examples/rtk-drive-a");
  const double t0 = full.imu.front().t;
  imunav::Config cfg = io::default_config();
  cfg.vehicle.enabled = true;
  double whole = 0, early = 0;
  for (int gap = 0; gap < 2; ++gap) {
    imunav::Dataset ds = full;
    if (gap)
      ds.gnss.erase(std::remove_if(ds.gnss.begin(), ds.gnss.end(),
                                   [&](const imunav::GnssSample& g) { return g.t - t0 >= 42 && g.t - t0 < 72; }),
                    ds.gnss.end());
    std::vector<imunav::TrajectoryRow> rows;
    engine::run_online(ds, cfg, {}, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
    std::vector<analysis::EpochError> err;
    const analysis::ErrorStats e = analysis::evaluate(rows, ds.truth, &err);
    if (!gap) {
      whole = e.horizontal_rms_m;
      continue;
    }
    double m = 0;
    for (const auto& x : err)
      if (x.t > t0 + 42 && x.t < t0 + 72) m = std::max(m, x.horizontal_m);
    early = 100 * m / distance(ds, t0 + 42, t0 + 72);
  }
  // Without the vehicle aid, while GNSS aids: the rate check too (1.748 m before it, 1.534 m with it).
  cfg.vehicle.enabled = false;
  std::vector<imunav::TrajectoryRow> rows;
  engine::run_online(full, cfg, {}, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
  const double plain = analysis::evaluate(rows, full.truth).horizontal_rms_m;
  std::printf("[ aids nhc  ] rtk-drive-a online --vehicle: horizontal RMS %.3f m; a 30 s gap 7 s after the start: "
              "worst %.1f %% of the distance; without the vehicle aid %.3f m\n",
              whole, early, plain);
  EXPECT_LT(whole, 1.35);
  EXPECT_LT(early, 2.5);
  EXPECT_LT(plain, 1.65);
}

// rtk-drive-a pulls away smoothly 34 s and 205 s after its start: no vibration and |f| near g,
// so the still detector calls the first two seconds of each still. Without a platform aid (fuse
// --zupt --platform none) a ZUPT each 0.1 s held the speed near 0 while the car reached 1.2 m/s,
// tilting the attitude: 1.994 m horizontal RMS, against 1.524 m without ZUPT. Such a still
// period now also needs the specific-force anchor and the rate check of vehicle mode, and while
// GNSS aids the ZUPT is gated (zupt.aided_gate_probability): 1.369 m (docs/validation.md).
TEST(MotionAids, AZuptWithoutAPlatformAidCannotHideASmoothPullAway) {
  const imunav::Dataset ds = io::read_dataset(kRoot + "/examples/rtk-drive-a");
  const double t0 = ds.imu.front().t;
  imunav::Config cfg = io::default_config();
  cfg.platform.detect = false;
  cfg.smoother.enabled = false;
  cfg.zupt.enabled = true;
  const FusedRun with = fuse_run(ds, cfg);
  cfg.zupt.enabled = false;
  const FusedRun without = fuse_run(ds, cfg);
  const double v_with = std::max(max_velocity_error(with, ds, t0 + 34, t0 + 38), max_velocity_error(with, ds, t0 + 205, t0 + 209));
  const double v_without =
      std::max(max_velocity_error(without, ds, t0 + 34, t0 + 38), max_velocity_error(without, ds, t0 + 205, t0 + 209));
  const double rms_with = analysis::evaluate(with.rows, ds.truth).horizontal_rms_m;
  const double rms_without = analysis::evaluate(without.rows, ds.truth).horizontal_rms_m;
  std::printf("[ aids zupt ] rtk-drive-a forward, no platform aid: with ZUPT %.3f m (%zu ZUPTs, %zu gated), without %.3f m; "
              "largest velocity error while pulling away %.2f / %.2f m/s\n",
              rms_with, with.summary.zupt.fused, with.summary.zupt.gated, rms_without, v_with, v_without);
  EXPECT_EQ(with.summary.platform.mode, "none");
  EXPECT_GT(with.summary.zupt.fused, 350u);  // the stops are still taken (437 before, 404 now)
  EXPECT_LT(rms_with, rms_without);          // the aid does not hurt
  EXPECT_LT(v_with, 0.6);  // 1.26 m/s before (0.66 without ZUPT)
}

// The drive's second half (from its midpoint, the car at 9 m/s) with three 30 s gaps: GNSS covers
// 36 % of it. The platform test reads the direction of the reference pass's velocity in the body;
// in and after the gaps that velocity wanders sideways, and over all samples the car moved
// "sideways" (median lateral share 0.20): no aid, worst gaps 29.6 / 127.7 / 55.8 % of the
// distance. Only samples whose velocity the pass knows to 15 % of the speed count now: vehicle,
// median lateral share 0.057, worst gaps 16.4 / 16.5 / 14.4 % (docs/validation.md). Its
// mounting yaw was then -20.3 deg; with the detection's track smoothed (2026-12-25) -1.0 deg and
// worst gaps 5.6 / 7.3 / 2.3 %.
TEST(MotionAids, TheDrivesSecondHalfWithThreeGapsIsStillACar) {
  const imunav::Dataset full = io::read_dataset(kRoot + "/examples/rtk-drive-a");
  const imunav::Dataset half = from_time(full, 0.5 * (full.imu.front().t + full.imu.back().t));
  const double t0 = half.imu.front().t;
  const Gaps gaps = {{20, 50}, {65, 95}, {100, 130}};
  const imunav::Dataset ds = without_fixes_in(half, t0, gaps);
  imunav::Config cfg = io::default_config();
  cfg.smoother.enabled = false;
  const FusedRun r = fuse_run(ds, cfg);
  double worst = 0;
  for (const auto& [a, b] : gaps) worst = std::max(worst, 100 * r.max_h(t0 + a, t0 + b) / distance(ds, t0 + a, t0 + b));
  std::printf("[ aids nhc  ] rtk-drive-a second half, 3 gaps, forward: platform %s (lateral share %.3f), worst gap %.1f %%\n",
              r.summary.platform.mode.c_str(), r.summary.platform.lateral_ratio, worst);
  EXPECT_EQ(r.summary.platform.mode, "vehicle");
  EXPECT_LT(worst, 10.0);
}

// The same half, whole and with two 30 s gaps (50-80 and 95-125 s): its forward reference pass
// starts in motion and its heading wanders up to 33 deg off for 40 s, then holds 4-9 deg off with
// a sigma of 4 deg, and the mounting estimate took that whole. Measured on this cut before the
// detection's track was the smoothed reference pass's: mounting yaw -4.6 deg, forward 1.275 m;
// with the gaps -5.2 deg and worst gaps 52.9 / 4.9 % (now -0.1 deg, 1.261 m; 0.6 deg, 4.1 / 3.8 %).
// The truth: the RTK velocity in the body frame of the smoothed run without an aid gives a
// mounting yaw of +0.7 deg on the whole drive (+1.1 on this half).
TEST(MotionAids, TheDrivesSecondHalfFindsItsMountingWithAndWithoutGaps) {
  const imunav::Dataset full = io::read_dataset(kRoot + "/examples/rtk-drive-a");
  const imunav::Dataset half = from_time(full, 0.5 * (full.imu.front().t + full.imu.back().t));
  const double t0 = half.imu.front().t;
  const Gaps gaps = {{50, 80}, {95, 125}};
  const imunav::Dataset gapped = without_fixes_in(half, t0, gaps);
  imunav::Config cfg = io::default_config();
  cfg.smoother.enabled = false;
  const FusedRun whole = fuse_run(half, cfg), cut = fuse_run(gapped, cfg);
  double worst = 0;
  for (const auto& [a, b] : gaps) worst = std::max(worst, 100 * cut.max_h(t0 + a, t0 + b) / distance(gapped, t0 + a, t0 + b));
  const double yaw_whole = whole.summary.platform.mount_rpy_deg.z(), yaw_cut = cut.summary.platform.mount_rpy_deg.z();
  std::printf("[ aids nhc  ] rtk-drive-a second half: mounting yaw %.1f deg (%s), horizontal RMS %.3f m; with two gaps "
              "%.1f deg (%s, lateral share %.3f + %.3f allowed), worst gap %.1f %%\n",
              yaw_whole, whole.summary.platform.mode.c_str(), analysis::evaluate(whole.rows, half.truth).horizontal_rms_m,
              yaw_cut, cut.summary.platform.mode.c_str(), cut.summary.platform.lateral_ratio,
              cut.summary.platform.lateral_allowance, worst);
  EXPECT_EQ(whole.summary.platform.mode, "vehicle");
  EXPECT_EQ(cut.summary.platform.mode, "vehicle");
  EXPECT_NEAR(yaw_whole, 0.7, 1.5);
  EXPECT_NEAR(yaw_cut, 0.7, 1.5);
  EXPECT_LT(worst, 8.0);
}

// ---- Walking mode on walk-indoors --------------------------------------------------------------

TEST(MotionAids, WalkingModeBoundsIndoorGap) {
  const sim::Scenario sc = sim::load_scenario(kScenarios + "walk-indoors.json");
  const imunav::Dataset ds = sim::simulate(sc, 1);
  imunav::Config cfg = matching_config(sc);
  const FusedRun plain = fuse_run(ds, cfg);
  cfg.walking.enabled = true;
  const FusedRun walk = fuse_run(ds, cfg);
  const double t0 = 99, t1 = 250, d = distance(ds, t0, t1);
  std::printf("[ aids walk ] walk-indoors GNSS gap %.0f..%.0f s (%.0f m walked): max horizontal error plain INS %.1f m, "
              "walking %.2f m; %zu steps detected, %zu fused, %zu gated; zupt %zu fused\n",
              t0, t1, d, plain.max_h(t0, t1), walk.max_h(t0, t1), walk.summary.steps.input, walk.summary.steps.fused,
              walk.summary.steps.gated, walk.summary.zupt.fused);
  // About 1.75 steps/s over ~290 s of walking.
  EXPECT_GT(walk.summary.steps.input, 400u);
  EXPECT_LT(walk.summary.steps.input, 560u);
  EXPECT_GT(walk.summary.steps.fused, 0.9 * static_cast<double>(walk.summary.steps.input));
  EXPECT_LT(walk.max_h(t0, t1), 0.1 * d);
  EXPECT_LT(walk.max_h(t0, t1), 0.2 * plain.max_h(t0, t1));
  // The aid must not spoil the height: the vertical velocity at the step instant is the gait's
  // bob, not zero (with walking.vertical_noise_m_s = 0.1 the forward vertical RMS was 13.7 m
  // against 10.2 m plain).
  auto vertical_rms = [](const FusedRun& r) {
    double s = 0;
    for (const auto& e : r.err) s += e.vertical_m * e.vertical_m;
    return std::sqrt(s / static_cast<double>(r.err.size()));
  };
  std::printf("[ aids walk ] walk-indoors vertical RMS plain %.2f m, walking %.2f m\n", vertical_rms(plain), vertical_rms(walk));
  EXPECT_LT(vertical_rms(walk), vertical_rms(plain));
}

// ---- Real rectangle walks ----------------------------------------------------------------------

// Douglas-Peucker simplification of a polyline (indices of the kept points).
void douglas_peucker(const std::vector<Vector2d>& p, std::size_t i0, std::size_t i1, double tol,
                     std::vector<std::size_t>& keep) {
  double dmax = 0;
  std::size_t imax = i0;
  const Vector2d a = p[i0], b = p[i1], ab = b - a;
  for (std::size_t i = i0 + 1; i < i1; ++i) {
    const Vector2d ap = p[i] - a;
    const double d = ab.norm() > 1e-9 ? std::abs(ab.x() * ap.y() - ab.y() * ap.x()) / ab.norm() : ap.norm();
    if (d > dmax) {
      dmax = d;
      imax = i;
    }
  }
  if (dmax > tol) {
    douglas_peucker(p, i0, imax, tol, keep);
    keep.push_back(imax);
    douglas_peucker(p, imax, i1, tol, keep);
  }
}

struct LoopShape {
  nlohmann::json summary;    // summary.json of the run
  std::string log;           // what imunav fuse printed
  double closure_m = 0;      // start to end
  double path_m = 0;         // length of the track
  std::vector<double> sides;  // the four longest Douglas-Peucker segments, in track order
};

// The horizontal track, the start-end distance and the sides: Douglas-Peucker with a tolerance
// of 0.25 m, the four longest segments.
LoopShape loop_shape(const std::vector<imunav::TrajectoryRow>& rows) {
  std::vector<Vector2d> p;
  for (const auto& r : rows) p.push_back(r.p_ned.head<2>());
  LoopShape s;
  s.closure_m = (p.back() - p.front()).norm();
  for (std::size_t i = 1; i < p.size(); ++i) s.path_m += (p[i] - p[i - 1]).norm();
  std::vector<std::size_t> keep{0};
  douglas_peucker(p, 0, p.size() - 1, 0.25, keep);
  keep.push_back(p.size() - 1);
  std::vector<std::pair<double, std::size_t>> seg;
  for (std::size_t i = 1; i < keep.size(); ++i) seg.push_back({(p[keep[i]] - p[keep[i - 1]]).norm(), i});
  std::sort(seg.rbegin(), seg.rend());
  seg.resize(std::min<std::size_t>(4, seg.size()));
  std::sort(seg.begin(), seg.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  for (const auto& x : seg) s.sides.push_back(x.first);
  return s;
}

LoopShape fuse_log(const std::string& file, const std::string& mode, int label) {
  const fs::path out = fs::temp_directory_path() / ("imunav_test_motion_aids_" + std::to_string(getpid()) + "_" +
                                                    fs::path(file).stem().string() + "_" + std::to_string(label));
  fs::remove_all(out);
  const std::string args = "fuse " + kRoot + "/examples/logger/" + file + " --out " + out.string() + " " + mode;
  const int rc = test::run_cli(args, out.string() + ".log");
  EXPECT_EQ(rc, 0) << args;
  LoopShape s = rc == 0 ? loop_shape(io::read_trajectory((out / "trajectory.csv").string())) : LoopShape{};
  if (rc == 0) {
    std::ifstream js(out / "summary.json"), lg(out.string() + ".log");
    s.summary = nlohmann::json::parse(js);
    s.log.assign(std::istreambuf_iterator<char>(lg), std::istreambuf_iterator<char>());
  }
  fs::remove_all(out);
  fs::remove(out.string() + ".log");
  return s;
}

TEST(MotionAids, RealRectangleWalksCloseBetterInWalkingMode) {
  double total[3] = {0, 0, 0};
  for (const char* file : {"IMUDATA-ctverecChuze.BIN", "IMUDATA-ctverecChuze2.BIN", "IMUDATA-ctverecChuze3.BIN"}) {
    SCOPED_TRACE(file);
    LoopShape s[3];
    // The magnetometer of these recordings is uncalibrated (75 uT against 50): without it the
    // heading is fixed, which changes neither the loop closure nor the side lengths.
    const char* modes[3] = {"--no-smooth --no-mag", "--no-smooth --no-mag --zupt", "--no-smooth --no-mag --walking"};
    for (int m = 0; m < 3; ++m) {
      s[m] = fuse_log(file, modes[m], m);
      std::string sides;
      char buf[32];
      for (double d : s[m].sides) {
        std::snprintf(buf, sizeof buf, " %.2f", d);
        sides += buf;
      }
      std::printf("[ aids real ] %-26s %-30s start-end %7.2f m, track %7.2f m, sides%s m\n", file, modes[m],
                  s[m].closure_m, s[m].path_m, sides.c_str());
    }
    // Walking mode: the loop closes within 2 m and better than plain INS; ZUPT alone (at the
    // table at the start and end) also better than plain INS. The walking track has four sides
    // of 1 .. 4.5 m (the default Weinberg K underestimates this walker's steps: about 0.5 m
    // instead of about 0.7 m).
    // The counts: in summary.json and on stderr.
    EXPECT_EQ(s[0].summary["counts"]["zupt"]["input"], 0);
    EXPECT_GT(s[1].summary["counts"]["zupt"]["fused"].get<int>(), 5);
    EXPECT_GE(s[1].summary["counts"]["still_periods"].get<int>(), 1);  // the table (ctverecChuze2 ends walking)
    EXPECT_GT(s[2].summary["counts"]["steps"]["input"].get<int>(), 12);
    EXPECT_GT(s[2].summary["counts"]["steps"]["fused"].get<int>(), 12);
    EXPECT_NE(s[2].log.find("steps"), std::string::npos) << s[2].log;
    EXPECT_NE(s[1].log.find("still periods detected"), std::string::npos) << s[1].log;
    EXPECT_LT(s[2].closure_m, 2.0);
    EXPECT_LT(s[2].closure_m, s[0].closure_m);
    EXPECT_LT(s[1].closure_m, s[0].closure_m);
    ASSERT_EQ(s[2].sides.size(), 4u);
    for (double d : s[2].sides) {
      EXPECT_GT(d, 1.0);
      EXPECT_LT(d, 4.5);
    }
    total[0] += s[0].closure_m;
    total[2] += s[2].closure_m;
  }
  EXPECT_LT(total[2], 0.2 * total[0]);  // summed over the three walks
}

}  // namespace
