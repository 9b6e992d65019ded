// A multicopter flight through the engine with the default configuration
// (configs/scenarios/multicopter.json: 30 s of hover, yaw spins in place, forward, sideways and
// crabbed flight; MPU-6050 at 250 Hz, a calibrated magnetometer at 2 Hz, u-blox at 5 Hz). The
// heading is never the course there, and a hover gives the in-motion alignment nothing but
// GNSS velocity jitter: the alignment must wait for real motion (it used to take a random
// heading after 25 s of hover, and the run was 46 deg off in yaw RMS smoothed, 59 deg forward),
// the magnetometer judge must then find the calibrated magnetometer usable, and the heading
// must stay within the 2 deg that the onboard EKF of a drone holds.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/open_input.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"
#include "support/ulog_writer.hpp"
#include "support/yaw_errors.hpp"

namespace {

using namespace imunav;

const std::string kScenario = std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/multicopter.json";
// The flight's first motion: hover 30 s, a 120 deg spin (6 s), hover 5 s, the nose tips down (2 s).
constexpr double kFirstTranslation_s = 43.0;

struct FlightRun {
  engine::FuseSummary summary;
  analysis::ErrorStats stats;
  double yaw_rms_deg = 0, yaw_max_deg = 0;  // after the first 5 s
  double within_3_sigma = 0;                // share of epochs with |yaw error| <= 3 sigma_yaw
};

FlightRun fly(int seed, bool smooth, const std::string& scenario = kScenario, bool vehicle = false) {
  const imunav::Dataset ds = sim::simulate(sim::load_scenario(scenario), seed);
  imunav::Config c = io::default_config();
  c.vehicle.enabled = vehicle;
  c.smoother.enabled = smooth;
  std::vector<imunav::TrajectoryRow> rows;
  FlightRun r;
  r.summary = engine::fuse(ds, c, [&](const imunav::TrajectoryRow& row) { rows.push_back(row); });
  std::vector<analysis::EpochError> per_epoch;
  r.stats = analysis::evaluate(rows, ds.truth, &per_epoch);
  const double from_t = rows.front().t + 5.0;
  const test::YawErrors y = test::yaw_errors(per_epoch, from_t);
  r.yaw_rms_deg = y.rms_deg;
  r.yaw_max_deg = y.max_deg;
  std::size_t inside = 0, row = 0;
  for (const analysis::EpochError& e : per_epoch) {
    if (e.t < from_t) continue;
    while (row + 1 < rows.size() && rows[row + 1].t <= e.t) ++row;
    inside += std::abs(e.yaw_deg) <= 3.0 * rows[row].sigma_rpy_deg.z();
  }
  r.within_3_sigma = static_cast<double>(inside) / static_cast<double>(y.epochs);
  std::printf("[ multicopter ] seed %d %-8s aligned at %.1f s (%s), magnetometer %s; yaw RMS %.2f deg, max %.2f deg, "
              "%.1f %% within 3 sigma; horizontal RMS %.3f m\n",
              seed, smooth ? "smoothed" : "forward", r.summary.alignment.heading_t,
              r.summary.alignment.heading_source.c_str(), r.summary.mag_judge.status.c_str(), r.yaw_rms_deg,
              r.yaw_max_deg, 100 * r.within_3_sigma, r.stats.horizontal_rms_m);
  return r;
}

void expect_good_heading(const FlightRun& r, double max_deg) {
  EXPECT_EQ(r.summary.alignment.heading_source, "course");
  EXPECT_GE(r.summary.alignment.heading_t, kFirstTranslation_s);  // not in the hover
  EXPECT_EQ(r.summary.mag_judge.status, "used");
  EXPECT_EQ(r.summary.mag.fused, r.summary.mag.input);
  EXPECT_EQ(r.summary.verdict.status, "ok");
  EXPECT_LT(r.yaw_rms_deg, 1.5);
  EXPECT_LT(r.yaw_max_deg, max_deg);
  EXPECT_GT(r.within_3_sigma, 0.95);
  EXPECT_LT(r.stats.horizontal_rms_m, 0.5);
}

TEST(MulticopterFlight, SmoothedHeadingWithin2DegreesOnTwoSeeds) {
  for (int seed : {1, 2}) {
    SCOPED_TRACE(seed);
    expect_good_heading(fly(seed, true), 2.0);
  }
}

TEST(MulticopterFlight, ForwardHeadingWithin2DegreesRmsOnTwoSeeds) {
  for (int seed : {1, 2}) {
    SCOPED_TRACE(seed);
    expect_good_heading(fly(seed, false), 5.0);
  }
}

// The same flight as a PX4 log (tests/support/ulog_writer.hpp: sensor_combined, the
// magnetometer as two instances of which the reader must take the real one, sensor_gps, and the
// reference as vehicle_global_position + vehicle_attitude, what EKF2 logs) read from the .ulg
// and fused with the defaults: the PX4 targets of the input issue, attitude within 2 deg and
// position within 1 m of the log's reference.
// A mission flown nose first (configs/scenarios/multicopter-mission.json) moves like a car: no
// lateral velocity, little roll, still on the ground. Its vertical take-off and landing tell it
// from one, and the land vehicle's constraint stays off. Measured on seed 1: forward yaw RMS
// 0.76 deg without it, 1.05 deg with it forced (the constraint's vertical row is wrong while the
// nose tilts with the acceleration), vertical RMS 0.26 against 0.30 m.
TEST(MulticopterMission, IsNoLandVehicleAndHoldsItsHeading) {
  const std::string mission = std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/multicopter-mission.json";
  const FlightRun r = fly(1, false, mission);
  const FlightRun forced = fly(1, false, mission, true);
  const FlightRun smoothed = fly(1, true, mission), smoothed_forced = fly(1, true, mission, true);  // printed only
  std::printf("mission: platform %s (%s)\n", r.summary.platform.mode.c_str(), r.summary.platform.reason.c_str());
  for (const auto& [name, run] : {std::pair<const char*, const FlightRun*>{"forward", &r}, {"forward, vehicle aid forced", &forced},
                                  {"smoothed", &smoothed}, {"smoothed, vehicle aid forced", &smoothed_forced}})
    std::printf("  %-28s yaw RMS %.2f max %.2f deg, horizontal RMS %.3f m, vertical RMS %.3f m\n", name, run->yaw_rms_deg,
                run->yaw_max_deg, run->stats.horizontal_rms_m, run->stats.vertical_rms_m);
  EXPECT_EQ(r.summary.platform.mode, "none");
  EXPECT_GT(r.summary.platform.steep_s, 20.0);  // 2 x 20 s of climb and descent at 55 deg
  EXPECT_LT(r.summary.platform.lateral_ratio, 0.05);  // what the car test alone would have passed
  EXPECT_LT(r.yaw_rms_deg, 2.0);
  EXPECT_LT(r.yaw_rms_deg, forced.yaw_rms_deg);
}

TEST(MulticopterFlight, FromAPx4LogWithinTheOnboardTargets) {
  const imunav::Dataset sim = sim::simulate(sim::load_scenario(kScenario), 1);
  constexpr double kBoot = 35.0;  // the autopilot booted 35 s before the flight's start
  const std::string path = (std::filesystem::temp_directory_path() / "imunav_test_multicopter.ulg").string();
  {
    std::ofstream f(path, std::ios::binary);
    f << test::ulog_from_dataset(sim, kBoot);
  }
  const io::OpenedInput in = io::open_input(path);
  std::filesystem::remove(path);
  ASSERT_EQ(in.type, io::LogType::ulog);
  const imunav::Dataset& ds = in.dataset;
  ASSERT_FALSE(ds.truth.empty());
  for (bool smooth : {true, false}) {
    imunav::Config c = io::default_config();
    c.smoother.enabled = smooth;
    std::vector<imunav::TrajectoryRow> rows;
    const engine::FuseSummary s = engine::fuse(ds, c, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
    std::vector<analysis::EpochError> per;
    const analysis::ErrorStats e = analysis::evaluate(rows, ds.truth, &per);
    const double yaw_rms = test::yaw_errors(per, rows.front().t + 5.0).rms_deg;
    std::printf("[ multicopter ] from the .ulg, %s: attitude RMS %.2f deg, yaw RMS %.2f deg (after 5 s), horizontal RMS "
                "%.3f m, magnetometer %s\n",
                smooth ? "smoothed" : "forward", e.attitude_rms_deg, yaw_rms, e.horizontal_rms_m, s.mag_judge.status.c_str());
    SCOPED_TRACE(smooth ? "smoothed" : "forward");
    EXPECT_EQ(s.mag_judge.status, "used");
    EXPECT_LT(yaw_rms, 2.0);
    EXPECT_LT(e.attitude_rms_deg, 2.0);
    EXPECT_LT(e.horizontal_rms_m, 1.0);
  }
}

}  // namespace
