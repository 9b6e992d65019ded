// Reliability under faults and bad input: simulated faults on a 5-minute car drive (ADIS16505-2
// at 100 Hz, NEO-M8U at 1 Hz, magnetometer where the case needs one), each with a measured
// bound (printed), the fault reports (summary counts, the event list, events.csv), IMU time
// stamps that repeat or go backwards, covariance repair, and what --out writes.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "support/matching_config.hpp"
#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/io/dataset_writer.hpp"
#include "imunav/io/trajectory_writer.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"

namespace {

using imunav::test::matching_config;

namespace fs = std::filesystem;
using namespace imunav;
using Eigen::Vector3d;

const std::string kRoot = IMUNAV_SOURCE_DIR;
constexpr double kDeg = M_PI / 180.0;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("imunav_test_faults_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// 290 s: still, town, a long straight, turns, stop. Turns fall inside the long outage.
sim::Scenario drive(bool with_mag) {
  nlohmann::json j = nlohmann::json::parse(R"({
    "name": "faults-drive",
    "start": {"lat_deg": 48.1372, "lon_deg": 11.5756, "alt_m": 560.0, "utc": "2025-06-01T09:30:00Z", "course_deg": 30},
    "segments": [
      {"hold": {"duration_s": 15}},
      {"accelerate": {"to_speed_mps": 14, "duration_s": 10}},
      {"cruise": {"duration_s": 20}},
      {"turn": {"radius_m": 50, "angle_deg": 90, "roll_deg": -1.5}},
      {"accelerate": {"to_speed_mps": 18, "duration_s": 6}},
      {"cruise": {"duration_s": 40}},
      {"turn": {"radius_m": -150, "angle_deg": 60}},
      {"cruise": {"duration_s": 40}},
      {"turn": {"radius_m": 60, "angle_deg": 90, "roll_deg": -1.5}},
      {"cruise": {"duration_s": 50}},
      {"turn": {"radius_m": -100, "angle_deg": 45}},
      {"cruise": {"duration_s": 25}},
      {"stop": {"duration_s": 8}},
      {"hold": {"duration_s": 10}}
    ],
    "imu": {"preset": "adis16505-2", "rate_hz": 100},
    "gnss": {"preset": "neo-m8u"},
    "truth_rate_hz": 10
  })");
  if (with_mag) j["mag"] = nlohmann::json::parse(R"({"preset": "lsm303agr", "rate_hz": 10})");
  return sim::scenario_from_json(j, kRoot + "/configs/scenarios/faults-drive.json",
                                    sim::scenario_preset_dirs(kRoot + "/configs/scenarios/car-drive-short.json"));
}

struct FaultRun {
  engine::FuseSummary summary;
  analysis::ErrorStats stats;
  std::vector<double> t, e_h;           // per truth epoch (evaluate(): trajectory interpolated)
  std::vector<double> t_yaw, e_yaw_deg;  // per truth epoch: |yaw error| of the row at or before it
  double at(double when) const {
    const auto it = std::lower_bound(t.begin(), t.end(), when - 1e-9);
    return e_h[std::min<std::size_t>(static_cast<std::size_t>(it - t.begin()), t.size() - 1)];
  }
  static double max_between(const std::vector<double>& tt, const std::vector<double>& v, double a, double b) {
    double m = 0;
    for (std::size_t i = 0; i < tt.size(); ++i)
      if (tt[i] >= a && tt[i] < b) m = std::max(m, v[i]);
    return m;
  }
  double max_error(double a, double b) const { return max_between(t, e_h, a, b); }
  double max_yaw_error(double a, double b) const { return max_between(t_yaw, e_yaw_deg, a, b); }
};

double wrap_deg(double d) { return std::remainder(d, 360.0); }

FaultRun fuse_and_score(const imunav::Dataset& ds, const imunav::Config& cfg) {
  FaultRun out;
  std::vector<imunav::TrajectoryRow> rows;
  out.summary = engine::fuse(ds, cfg, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
  std::vector<analysis::EpochError> per_epoch;  // trajectory interpolated to the truth epochs
  out.stats = analysis::evaluate(rows, ds.truth, &per_epoch);
  for (const analysis::EpochError& e : per_epoch) {
    out.t.push_back(e.t);
    out.e_h.push_back(e.horizontal_m);
  }
  std::size_t j = 0;
  for (const imunav::TruthSample& tr : ds.truth) {
    if (tr.t < rows.front().t || tr.t > rows.back().t) continue;
    while (j + 1 < rows.size() && rows[j + 1].t <= tr.t + 1e-9) ++j;
    const imunav::TrajectoryRow& r = rows[j];
    const Eigen::Quaterniond q(tr.q_nb(0), tr.q_nb(1), tr.q_nb(2), tr.q_nb(3));
    const double yaw_true = std::atan2(2 * (q.w() * q.z() + q.x() * q.y()), 1 - 2 * (q.y() * q.y() + q.z() * q.z()));
    out.t_yaw.push_back(tr.t);
    out.e_yaw_deg.push_back(std::abs(wrap_deg(r.rpy_deg.z() - yaw_true / kDeg)));
  }
  return out;
}

void print(const char* name, const FaultRun& r) {
  std::printf("[ faults   ] %-22s horizontal RMS %.2f m, p95 %.2f m, max %.2f m; attitude RMS %.2f deg; gnss gated %zu, "
              "resets %zu; mag fused %zu gated %zu; events %zu\n",
              name, r.stats.horizontal_rms_m, r.stats.horizontal_p95_m, r.stats.horizontal_max_m, r.stats.attitude_rms_deg,
              r.summary.gnss_position.gated, r.summary.gnss_position.resets, r.summary.mag.fused, r.summary.mag.gated,
              r.summary.events.size());
}

std::size_t count_events(const engine::FuseSummary& s, engine::EventStream st, engine::EventKind k) {
  return static_cast<std::size_t>(std::count_if(s.events.begin(), s.events.end(),
                                                [&](const engine::FuseEvent& e) { return e.stream == st && e.kind == k; }));
}

// The clean run, shared by the cases that compare against it.
const FaultRun& clean_run() {
  static const FaultRun r = [] {
    const sim::Scenario sc = drive(false);
    return fuse_and_score(sim::simulate(sc, 1), matching_config(sc));
  }();
  return r;
}

// ---- GNSS ------------------------------------------------------------------------------------

TEST(FaultsGnss, CleanRunIsTheReference) {
  const FaultRun& r = clean_run();
  print("clean", r);
  EXPECT_TRUE(r.summary.alignment.heading_known);
  EXPECT_EQ(r.summary.gnss_position.resets, 0u);
  EXPECT_EQ(r.summary.filter.covariance_repairs, 0u);
  EXPECT_LT(r.stats.horizontal_rms_m, 2.0);
}

TEST(FaultsGnss, LongOutageBoundedAndRecovers) {
  sim::Scenario sc = drive(false);
  sc.gnss->outages = {{100, 220}};
  const imunav::Dataset ds = sim::simulate(sc, 1);
  imunav::Config cfg = matching_config(sc);
  const FaultRun r = fuse_and_score(ds, cfg);
  print("outage 120 s", r);
  const double e0 = r.at(99.9), e1 = r.at(219.9), e2 = r.at(240);
  std::printf("[ faults   ]   outage 100 .. 220 s: error %.2f m at its start, %.2f m at its end, %.2f m 20 s after\n", e0,
              e1, e2);
  EXPECT_LT(e1, 150.0);  // free inertial over 120 s with a tactical-grade MEMS IMU
  EXPECT_LT(e2, 5.0);    // recovered within 20 s
  EXPECT_GT(e1, e2);
  EXPECT_EQ(r.summary.filter.covariance_repairs, 0u);
  // The smoother bridges the outage far better than the forward filter.
  cfg.smoother.enabled = true;
  const FaultRun s = fuse_and_score(ds, cfg);
  print("outage 120 s smoothed", s);
  std::printf("[ faults   ]   smoothed: max error inside the outage %.2f m, 20 s after %.2f m\n",
              s.max_error(100, 220), s.at(240));
  EXPECT_LT(s.max_error(100, 220), e1);
  EXPECT_LT(s.at(240), 5.0);
}

TEST(FaultsGnss, OutliersAreGatedAndCostLittle) {
  sim::Scenario sc = drive(false);
  sc.gnss->outlier_probability = 0.05;
  sc.gnss->outlier_min_m = 20;
  sc.gnss->outlier_max_m = 200;
  sim::SimulationReport rep;
  const imunav::Dataset ds = sim::simulate(sc, 1, &rep);
  const FaultRun r = fuse_and_score(ds, matching_config(sc));
  const FaultRun& c = clean_run();
  print("outliers 5 %", r);
  std::printf("[ faults   ]   %zu outliers written; horizontal RMS %.3f m against %.3f m clean (%+.1f %%)\n",
              rep.gnss_outlier_t.size(), r.stats.horizontal_rms_m, c.stats.horizontal_rms_m,
              100 * (r.stats.horizontal_rms_m / c.stats.horizontal_rms_m - 1));
  ASSERT_GE(rep.gnss_outlier_t.size(), 5u);
  EXPECT_GE(r.summary.gnss_position.gated, rep.gnss_outlier_t.size() * 9 / 10);
  EXPECT_EQ(r.summary.gnss_position.resets, 0u);
  EXPECT_LT(r.stats.horizontal_rms_m, 1.2 * c.stats.horizontal_rms_m);
  // Every gated update is an event, with its NIS above the gate.
  EXPECT_EQ(count_events(r.summary, engine::EventStream::GnssPosition, engine::EventKind::Gated),
            r.summary.gnss_position.gated);
  for (const engine::FuseEvent& e : r.summary.events) {
    if (e.kind == engine::EventKind::Gated) {
      EXPECT_GT(e.value, 11.3);  // chi2(3) at 0.99
    }
  }
}

TEST(FaultsGnss, OptimisticReceiverDoesNotDiverge) {
  sim::Scenario sc = drive(false);
  sc.gnss->horizontal_sigma_m = 3.0;
  sc.gnss->vertical_sigma_m = 5.0;
  sc.gnss->reported_h_acc_m = 0.5;
  sc.gnss->reported_v_acc_m = 0.8;
  const FaultRun r = fuse_and_score(sim::simulate(sc, 1), matching_config(sc));
  print("optimistic h_acc", r);
  EXPECT_LT(r.stats.horizontal_rms_m, 5.0);
  EXPECT_LT(r.stats.horizontal_max_m, 15.0);
  EXPECT_EQ(count_events(r.summary, engine::EventStream::GnssPosition, engine::EventKind::Reset),
            r.summary.gnss_position.resets);
  EXPECT_EQ(r.summary.filter.covariance_repairs, 0u);
}

TEST(FaultsGnss, ReacquisitionJumpBoundedAndRecovers) {
  sim::Scenario sc = drive(false);
  sc.gnss->outages = {{100, 130}};
  imunav::Dataset ds = sim::simulate(sc, 1);
  // After the outage the receiver reports 15 m north of the truth for 20 s.
  const double dlat = 15.0 / 6371000.0 / kDeg;
  std::size_t shifted = 0;
  for (imunav::GnssSample& g : ds.gnss)
    if (g.t >= 130 && g.t < 150) {
      g.lat_deg += dlat;
      ++shifted;
    }
  const FaultRun r = fuse_and_score(ds, matching_config(sc));
  print("jump 15 m for 20 s", r);
  const double peak = r.max_error(130, 150), after = r.at(175);
  std::printf("[ faults   ]   %zu shifted fixes: max error while shifted %.2f m, 25 s after %.2f m; gated %zu, resets %zu\n",
              shifted, peak, after, r.summary.gnss_position.gated, r.summary.gnss_position.resets);
  EXPECT_EQ(shifted, 20u);
  EXPECT_LT(peak, 20.0);
  EXPECT_LT(after, 5.0);
}

// ---- Magnetometer ----------------------------------------------------------------------------

TEST(FaultsMag, SteelDisturbanceIsGatedAndHeadingHolds) {
  sim::Scenario sc = drive(true);
  const sim::Scenario clean_sc = sc;
  sc.mag->disturbances = {{150, 160, Vector3d(30, -30, 28.3), false}};  // |offset| = 51 uT, NED
  const imunav::Config cfg = matching_config(sc);
  const FaultRun c = fuse_and_score(sim::simulate(clean_sc, 1), cfg);
  const FaultRun r = fuse_and_score(sim::simulate(sc, 1), cfg);
  print("mag clean", c);
  print("mag 50 uT for 10 s", r);
  const double yaw_in = r.max_yaw_error(150, 160), yaw_after = r.max_yaw_error(160, 200);
  const double yaw_clean = c.max_yaw_error(150, 200);
  const std::size_t gated_extra = r.summary.mag.gated - std::min(r.summary.mag.gated, c.summary.mag.gated);
  std::printf("[ faults   ]   yaw error: max %.2f deg in the episode, %.2f deg in the 40 s after (clean %.2f deg); "
              "%zu more mag updates gated than clean, %zu not fused where the judge found the field off the model "
              "(of 100 in the episode)\n",
              yaw_in, yaw_after, yaw_clean, gated_extra, r.summary.mag.excluded);
  // The episode's samples are not fused: the judge cuts its windows out (their magnitude is far
  // off), the gate takes what is left.
  EXPECT_GE(gated_extra + r.summary.mag.excluded, 80u);
  EXPECT_EQ(c.summary.mag.excluded, 0u);
  ASSERT_FALSE(r.summary.mag_judge.excluded_s.empty());
  EXPECT_LT(r.summary.mag_judge.excluded_s.front()[0], 152.0);
  EXPECT_GT(r.summary.mag_judge.excluded_s.back()[1], 158.0);
  EXPECT_LT(r.summary.mag_judge.excluded_total_s(), 16.0);  // the episode and its windows' edges, nothing else
  EXPECT_EQ(count_events(r.summary, engine::EventStream::Mag, engine::EventKind::Gated), r.summary.mag.gated);
  EXPECT_LT(yaw_in, 3.0);
  EXPECT_LT(yaw_after, 3.0);
  EXPECT_LT(r.stats.horizontal_rms_m, 1.2 * c.stats.horizontal_rms_m);
}

TEST(FaultsMag, NoMagnetometerFusesFine) {
  const FaultRun& r = clean_run();  // the drive has no magnetometer
  EXPECT_EQ(r.summary.mag.input, 0u);
  EXPECT_EQ(r.summary.alignment.heading_source, "course");
  EXPECT_LT(r.stats.horizontal_rms_m, 2.0);
  EXPECT_LT(r.stats.attitude_rms_deg, 2.0);
}

// ---- IMU -------------------------------------------------------------------------------------

TEST(FaultsImu, MissingSamplesAreCountedAndBridged) {
  const sim::Scenario sc = drive(false);
  imunav::Dataset ds = sim::simulate(sc, 1);
  // Gaps of 0.05, 0.3 and 1.0 s (in motion).
  auto drop = [&](double a, double b) {
    ds.imu.erase(std::remove_if(ds.imu.begin(), ds.imu.end(), [&](const imunav::ImuSample& s) { return s.t > a && s.t < b; }),
                 ds.imu.end());
  };
  drop(60.0, 60.055);
  drop(120.0, 120.305);
  drop(180.0, 181.005);
  const FaultRun r = fuse_and_score(ds, matching_config(sc));
  const FaultRun& c = clean_run();
  print("imu gaps", r);
  std::printf("[ faults   ]   %zu gaps, max %.3f s at %.2f s; horizontal RMS %.3f m (clean %.3f m), max error after the "
              "1 s gap %.2f m\n",
              r.summary.imu.gaps, r.summary.imu.max_gap_s, r.summary.imu.max_gap_at_t, r.stats.horizontal_rms_m,
              c.stats.horizontal_rms_m, r.max_error(180, 190));
  EXPECT_EQ(r.summary.imu.gaps, 3u);
  EXPECT_NEAR(r.summary.imu.max_gap_s, 1.01, 0.011);
  EXPECT_NEAR(r.summary.imu.max_gap_at_t, 180.0, 0.011);
  EXPECT_EQ(count_events(r.summary, engine::EventStream::Imu, engine::EventKind::ImuGap), 3u);
  EXPECT_LT(r.stats.horizontal_rms_m, 1.2 * c.stats.horizontal_rms_m);
  EXPECT_LT(r.max_error(180, 190), 5.0);
  bool warned = false;
  for (const std::string& w : r.summary.warnings) warned = warned || w.find("IMU gap") != std::string::npos;
  EXPECT_TRUE(warned);
}

// A gyro that clips at 0.25 rad/s (the drive's sharpest turn needs 0.28): the clipped samples are
// counted with imu.saturation_gyro_rad_s, reported as events and in a warning; the run survives.
TEST(FaultsImu, SaturatedSamplesAreCounted) {
  const sim::Scenario sc = drive(false);
  imunav::Dataset ds = sim::simulate(sc, 1);
  const double range = 0.25;
  std::size_t clipped = 0;
  for (imunav::ImuSample& s : ds.imu) {
    const Vector3d w = s.w_s.cwiseMax(-range).cwiseMin(range);
    clipped += (w - s.w_s).norm() > 0;
    s.w_s = w;
  }
  imunav::Config cfg = io::config_from_json(nlohmann::json::parse(R"({"imu": {"saturation_gyro_rad_s": 0.25}})"), "test");
  EXPECT_EQ(cfg.imu.saturation_gyro_rad_s, 0.25);
  EXPECT_EQ(cfg.imu.saturation_accel_m_s2, 0.0);
  const imunav::Config m = matching_config(sc);
  cfg.process_noise = m.process_noise;
  cfg.init = m.init;
  cfg.imu_sample_rate_hz = m.imu_sample_rate_hz;
  cfg.platform = m.platform;
  cfg.smoother.enabled = false;
  const FaultRun r = fuse_and_score(ds, cfg);
  print("gyro clipped", r);
  std::printf("[ faults   ]   %zu samples clipped at %.2f rad/s, %zu counted saturated; horizontal max %.2f m\n", clipped,
              range, r.summary.imu.saturated, r.stats.horizontal_max_m);
  ASSERT_GT(clipped, 50u);
  EXPECT_EQ(r.summary.imu.saturated, clipped);
  EXPECT_EQ(count_events(r.summary, engine::EventStream::Imu, engine::EventKind::Saturated), clipped);
  bool warned = false;
  for (const std::string& w : r.summary.warnings) warned = warned || w.find("sensor range") != std::string::npos;
  EXPECT_TRUE(warned);
  EXPECT_LT(r.stats.horizontal_max_m, 15.0);
  // Without a configured range nothing is checked.
  EXPECT_EQ(fuse_and_score(ds, m).summary.imu.saturated, 0u);
}

// A dataset on disk whose imu.csv gets line `line` (1-based, the header is line 1) replaced.
std::string read_with_imu_line(const std::string& name, std::size_t line,
                               const std::function<std::string(const std::string&, const std::string&)>& edit) {
  const fs::path d = temp_dir(name);
  const sim::Scenario sc = sim::scenario_from_json(nlohmann::json::parse(R"({
    "start": {"lat_deg": 48.1, "lon_deg": 11.5, "utc": "2025-06-01T09:30:00Z"},
    "segments": [{"hold": {"duration_s": 2}}], "imu": {"preset": "adis16505-2", "rate_hz": 100}})"),
      kRoot + "/configs/scenarios/x.json", sim::scenario_preset_dirs(kRoot + "/configs/scenarios/car-drive-short.json"));
  io::write_dataset(sim::simulate(sc, 1), d.string());
  std::ifstream in(d / "imu.csv");
  std::vector<std::string> lines;
  for (std::string s; std::getline(in, s);) lines.push_back(s);
  in.close();
  EXPECT_GT(lines.size(), line);
  lines[line - 1] = edit(lines[line - 1], lines[line - 2]);
  std::ofstream out(d / "imu.csv");
  for (const std::string& s : lines) out << s << "\n";
  out.close();
  try {
    io::read_dataset(d.string());
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

TEST(FaultsImu, RepeatedOrBackwardTimeIsAnErrorNamingFileLineColumn) {
  auto stamp = [](const std::string& s) { return s.substr(0, s.find(',')); };
  auto rest = [](const std::string& s) { return s.substr(s.find(',')); };
  const std::string dup =
      read_with_imu_line("dup", 50, [&](const std::string& cur, const std::string& prev) { return stamp(prev) + rest(cur); });
  std::printf("[ faults   ] repeated stamp: %s\n", dup.c_str());
  EXPECT_NE(dup.find("imu.csv:50:"), std::string::npos) << dup;
  EXPECT_NE(dup.find("'t'"), std::string::npos) << dup;
  EXPECT_NE(dup.find("time repeats"), std::string::npos) << dup;
  const std::string back = read_with_imu_line("back", 80, [&](const std::string&, const std::string& prev) {
    return "0.005" + rest(prev);
  });
  std::printf("[ faults   ] backward stamp: %s\n", back.c_str());
  EXPECT_NE(back.find("imu.csv:80:"), std::string::npos) << back;
  EXPECT_NE(back.find("'t'"), std::string::npos) << back;
  EXPECT_NE(back.find("time goes backwards"), std::string::npos) << back;
}

// ---- Filter integrity ------------------------------------------------------------------------

TEST(FaultsFilter, CovarianceRepair) {
  Eigen::Matrix<double, 21, 21> P = Eigen::Matrix<double, 21, 21>::Identity() * 1e-4;
  EXPECT_FALSE(engine::repair_covariance(P));  // a good covariance is left alone
  P(3, 4) = P(4, 3) = 2e-4;                    // indefinite: eigenvalue -1e-4
  EXPECT_TRUE(engine::repair_covariance(P));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 21, 21>> es(P);
  EXPECT_GE(es.eigenvalues().minCoeff(), -1e-15);
  EXPECT_FALSE(engine::repair_covariance(P));
  EXPECT_TRUE(P.isApprox(P.transpose()));
  P(7, 7) = NAN;
  P(2, 9) = INFINITY;
  P(5, 5) = -1;
  EXPECT_TRUE(engine::repair_covariance(P));
  EXPECT_TRUE(P.allFinite());
  for (int i = 0; i < 21; ++i) EXPECT_GT(P(i, i), 0.0) << i;
  EXPECT_FALSE(engine::repair_covariance(P));
}

// ---- What --out writes -----------------------------------------------------------------------

TEST(FaultsOutput, OutWritesOnlyItsThreeFilesAndEventsCsv) {
  sim::Scenario sc = drive(false);
  sc.gnss->outlier_probability = 0.05;
  sc.gnss->outlier_min_m = 20;
  sc.gnss->outlier_max_m = 200;
  const imunav::Dataset ds = sim::simulate(sc, 1);
  const fs::path parent = temp_dir("out");
  const fs::path out = parent / "run";
  imunav::Config cfg = matching_config(sc);
  cfg.smoother.enabled = true;
  const engine::FuseSummary s = engine::fuse_dataset_to_directory(ds, "sim", cfg, out.string());
  std::set<std::string> names, in_parent;
  for (const auto& e : fs::recursive_directory_iterator(out)) names.insert(e.path().lexically_relative(out).string());
  for (const auto& e : fs::directory_iterator(parent)) in_parent.insert(e.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"events.csv", "innovations.csv", "summary.json", "trajectory.csv",
                                           "trajectory.geojson", "trajectory.kml"}));
  EXPECT_EQ(in_parent, (std::set<std::string>{"run"}));

  // events.csv: one row per event, the gated ones with their NIS; summary.json counts them.
  std::ifstream in(out / "events.csv");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "t,sensor,event,nis");
  std::size_t rows = 0, gated = 0;
  for (std::string line; std::getline(in, line); ++rows) gated += line.find(",gnss_position,gated,") != std::string::npos;
  EXPECT_EQ(rows, s.events.size());
  EXPECT_EQ(gated, s.gnss_position.gated);
  EXPECT_GT(gated, 0u);
  std::ifstream js(out / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  EXPECT_EQ(j["counts"]["events"]["recorded"], s.events.size());
  EXPECT_EQ(j["counts"]["events"]["dropped"], 0);
  EXPECT_EQ(j["counts"]["filter"]["covariance_repairs"], 0);
  EXPECT_EQ(j["counts"]["gnss_position"]["gated"], gated);
}

TEST(FaultsOutput, InterruptedWriterLeavesNoTrajectory) {
  const fs::path d = temp_dir("interrupted");
  const std::string path = (d / "trajectory.csv").string();
  {
    io::TrajectoryWriter w(path, false);
    imunav::TrajectoryRow r;
    for (int i = 0; i < 1000; ++i) {
      r.t = i * 0.01;
      w.write(r);
    }
    // destroyed without close(): as if an exception unwound the run
  }
  EXPECT_FALSE(fs::exists(path));
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(d)) {
    ++files;
    ADD_FAILURE() << "left behind: " << e.path();
  }
  EXPECT_EQ(files, 0u);
}

}  // namespace
