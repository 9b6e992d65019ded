// imunav simulate end to end: the written dataset is a valid contract dataset, the same seed gives
// byte-identical files and another seed other noise, bad scenarios are errors naming the file and
// the key, the bundled example matches its scenario, and fusing a simulated drive with GNSS
// outages gives errors consistent with the filter's own sigmas that grow in the outages and
// recover after them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <stdexcept>

#include <gtest/gtest.h>

#include "support/matching_config.hpp"
#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"

namespace {

using imunav::test::matching_config;

namespace fs = std::filesystem;
using namespace imunav;
using Eigen::Vector3d;

const std::string kRoot = IMUNAV_SOURCE_DIR;
const std::string kShort = kRoot + "/configs/scenarios/car-drive-short.json";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("imunav_test_simulate_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Runs the CLI; returns the exit code, stdout+stderr in `output`.
int run_cli(const std::string& args, std::string& output) {
  static int calls = 0;  // one log per call and process: ctest runs the tests in parallel
  const fs::path log = fs::temp_directory_path() /
                       ("imunav_test_simulate_cli_" + std::to_string(getpid()) + "_" + std::to_string(calls++) + ".log");
  const std::string cmd = std::string(IMUNAV_CLI) + " " + args + " > " + log.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  output = slurp(log);
  fs::remove(log);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// ---- The command ---------------------------------------------------------------------------

TEST(SimulateCli, SameSeedSameBytesOtherSeedOtherNoise) {
  const fs::path a = temp_dir("a"), b = temp_dir("b"), c = temp_dir("c");
  std::string out;
  ASSERT_EQ(run_cli("simulate --scenario " + kShort + " --out " + a.string() + " --seed 5", out), 0) << out;
  EXPECT_NE(out.find("dataset: " + a.string()), std::string::npos) << out;
  ASSERT_EQ(run_cli("simulate --scenario " + kShort + " --out " + b.string() + " --seed 5 -q", out), 0) << out;
  ASSERT_EQ(run_cli("simulate --scenario " + kShort + " --out " + c.string() + " --seed 6 -q", out), 0) << out;
  for (const char* f : {"imu.csv", "gnss.csv", "truth.csv", "dataset.json"}) {
    ASSERT_TRUE(fs::exists(a / f)) << f;
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  }
  EXPECT_FALSE(fs::exists(a / "mag.csv"));  // no magnetometer in this scenario
  EXPECT_NE(slurp(a / "imu.csv"), slurp(c / "imu.csv"));
  EXPECT_NE(slurp(a / "gnss.csv"), slurp(c / "gnss.csv"));
  EXPECT_EQ(slurp(a / "truth.csv"), slurp(c / "truth.csv"));  // the motion has no randomness

  // A valid contract dataset: read back without warnings, with every optional column.
  const imunav::Dataset ds = io::read_dataset(a.string());
  EXPECT_TRUE(ds.warnings.empty()) << ds.warnings.front();
  EXPECT_EQ(ds.info.name, "car-drive-short");
  EXPECT_EQ(ds.info.start_utc, "2025-06-01T09:30:00Z");
  EXPECT_FALSE(ds.info.time_origin.empty());
  ASSERT_EQ(ds.imu.size(), 11998u);
  EXPECT_DOUBLE_EQ(ds.imu.front().t, 0.01);
  ASSERT_EQ(ds.gnss.size(), 119u - 25u);
  for (const auto& g : ds.gnss) {
    EXPECT_FALSE(g.t >= 60 && g.t < 85) << g.t;
    EXPECT_TRUE(g.v_ned.allFinite() && std::isfinite(g.h_acc_m) && std::isfinite(g.s_acc_m_s) && g.fix == 3);
  }
  ASSERT_EQ(ds.truth.size(), 1200u);
  EXPECT_TRUE(ds.truth.front().q_nb.allFinite() && ds.truth.front().v_ned.allFinite());
  EXPECT_EQ(slurp(a / "truth.csv").substr(0, 36), "t,lat,lon,alt,vn,ve,vd,qw,qx,qy,qz\n0");

  // A mounting and a lever arm reach dataset.json; the mag stream appears when configured.
  const fs::path sc = temp_dir("scen") / "mounted.json";
  std::ofstream(sc) << R"({"start": {"lat_deg": 48, "lon_deg": 11, "utc": "2025-06-01T09:30:00Z"},
    "segments": [{"hold": {"duration_s": 5}}], "imu": {"preset": "mpu6050", "rate_hz": 50},
    "mag": {"preset": "lsm303agr", "rate_hz": 10}, "sensor_to_body": {"rpy_deg": [0, 180, 0]},
    "gnss_lever_arm_m": [0.2, 0, -0.5]})";
  // Into the folder of an earlier dataset: refused (exit 4) unless --force, which replaces it.
  EXPECT_EQ(run_cli("simulate --scenario " + sc.string() + " --out " + c.string() + " --sensors " + kRoot +
                        "/configs/sensors -q",
                    out),
            4)
      << out;
  ASSERT_EQ(run_cli("simulate --scenario " + sc.string() + " --out " + c.string() + " --sensors " + kRoot +
                        "/configs/sensors -q --force",
                    out),
            0)
      << out;
  const imunav::Dataset dm = io::read_dataset(c.string());
  EXPECT_FALSE(fs::exists(c / "gnss.csv"));  // the stale one of the earlier run is removed
  EXPECT_EQ(dm.mag.size(), 50u);
  EXPECT_NEAR((dm.info.R_body_sensor * Vector3d::UnitZ() + Vector3d::UnitZ()).norm(), 0, 1e-12);
  EXPECT_EQ(dm.info.gnss_lever_arm_b, Vector3d(0.2, 0, -0.5));
  // Upside-down mounting: the sensor's z reads about +g at rest.
  EXPECT_NEAR(dm.imu[10].f_s.z(), 9.81, 0.3);
}

TEST(SimulateCli, BadScenarioNamesFileAndKey) {
  const fs::path dir = temp_dir("bad");
  const fs::path sc = dir / "drive.json";
  std::ofstream(sc) << R"({"start": {"lat_deg": 48, "lon_deg": 11, "utc": "2025-06-01T09:30:00Z"}, "imu": "adis16505-2",
    "segments": [{"hold": {"duration_s": 1}}, {"accelerate": {"to_speed_mps": 5, "duration_s": 3}},
                 {"cruise": {"duration_s": 2}}, {"turn": {"rate_deg_s": "10", "angle_deg": 90}}]})";
  std::string out;
  EXPECT_EQ(run_cli("simulate --scenario " + sc.string() + " --out " + (dir / "out").string() + " --sensors " + kRoot +
                        "/configs/sensors",
                    out),
            3);  // bad input
  EXPECT_NE(out.find("imunav: error: " + sc.string() + ": segments[3].turn.rate_deg_s: expected a number, got string \"10\""),
            std::string::npos)
      << out;
  EXPECT_FALSE(fs::exists(dir / "out" / "imu.csv"));
  EXPECT_EQ(run_cli("simulate --scenario " + (dir / "missing.json").string() + " --out " + (dir / "out").string(), out), 3);
  EXPECT_NE(out.find("missing.json: cannot open file"), std::string::npos) << out;
}

// The bundled example is car-drive-short.json with seed 1 (row counts and truth; the noise may
// differ in the last bits with another libm).
TEST(SimulateExample, BundledCopyMatchesItsScenario) {
  const fs::path ex = kRoot + "/examples/sim-drive";
  ASSERT_TRUE(fs::exists(ex / "imu.csv"));
  std::uintmax_t bytes = 0;
  for (const auto& e : fs::directory_iterator(ex)) bytes += fs::file_size(e.path());
  EXPECT_LT(bytes, 3u * 1024 * 1024);
  const imunav::Dataset shipped = io::read_dataset(ex.string());
  const imunav::Dataset fresh = sim::simulate(sim::load_scenario(kShort), 1);
  ASSERT_EQ(shipped.imu.size(), fresh.imu.size());
  ASSERT_EQ(shipped.gnss.size(), fresh.gnss.size());
  ASSERT_EQ(shipped.truth.size(), fresh.truth.size());
  double d = 0;
  for (std::size_t i = 0; i < fresh.truth.size(); ++i)
    d = std::max({d, std::abs(shipped.truth[i].lat_deg - fresh.truth[i].lat_deg),
                  std::abs(shipped.truth[i].lon_deg - fresh.truth[i].lon_deg)});
  EXPECT_LT(d, 1e-9);
  for (std::size_t i = 0; i < fresh.imu.size(); i += 997)
    EXPECT_LT((shipped.imu[i].w_s - fresh.imu[i].w_s).norm(), 1e-9) << i;
}

// ---- Fusion of a simulated drive ----------------------------------------------------------------

// A filter configuration that matches the simulated sensors: insfilterMARG process noises from
// the IMU model (GyroscopeNoise = N_g^2 fs, GyroscopeBiasNoise = K_g^2 / fs plus the bias
// instability's share, ...), the IMU rate, the sensors' own turn-on bias sigmas. The forward
// filter only (no smoother): its error must grow in an outage and its sigmas must cover it.
struct FusionErrors {
  std::vector<double> t, e_h, sigma_h;  // per truth epoch: horizontal error and its 1-sigma (RSS of n, e)
  double inside_3sigma = 0;             // fraction with |dn| <= 3 sigma_n and |de| <= 3 sigma_e
  analysis::ErrorStats stats;
  engine::FuseSummary summary;
  std::size_t index(double when) const {  // the first truth epoch at or after `when`
    const auto it = std::lower_bound(t.begin(), t.end(), when - 1e-9);
    EXPECT_NE(it, t.end()) << when;
    return std::min(static_cast<std::size_t>(it - t.begin()), t.size() - 1);
  }
  double at(double when) const { return e_h[index(when)]; }
  double sigma_at(double when) const { return sigma_h[index(when)]; }
};

FusionErrors fuse_and_score(const imunav::Dataset& ds, const imunav::Config& cfg) {
  FusionErrors out;
  std::vector<imunav::TrajectoryRow> rows;
  out.summary = engine::fuse(ds, cfg, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
  out.stats = analysis::evaluate(rows, ds.truth);
  const earth::LocalFrame frame({ds.truth.front().lat_deg, ds.truth.front().lon_deg, ds.truth.front().alt_m});
  std::size_t j = 0, inside = 0;
  for (const imunav::TruthSample& tr : ds.truth) {
    if (tr.t < rows.front().t || tr.t > rows.back().t) continue;
    while (j + 1 < rows.size() && rows[j + 1].t <= tr.t + 1e-9) ++j;
    const imunav::TrajectoryRow& r = rows[j];  // the row at (or just before) the truth epoch
    const Vector3d d = frame.to_ned({r.lat, r.lon, r.alt}) - frame.to_ned({tr.lat_deg, tr.lon_deg, tr.alt_m});
    out.t.push_back(tr.t);
    out.e_h.push_back(std::hypot(d.x(), d.y()));
    out.sigma_h.push_back(std::hypot(r.sigma_p.x(), r.sigma_p.y()));
    inside += std::abs(d.x()) <= 3 * r.sigma_p.x() && std::abs(d.y()) <= 3 * r.sigma_p.y();
  }
  out.inside_3sigma = static_cast<double>(inside) / static_cast<double>(out.t.size());
  return out;
}

// The bundled short drive (one 25 s outage, 60 .. 85 s) and a 4-minute drive with two 30 s outages
// over three seeds, and the 10-minute car-drive-outages.json (15, 30, 60, 25 s) once: > 90 % of the epochs inside 3 sigma (measured: see the output), the
// error at the end of each outage larger than at its start and than 20 s after it.
TEST(SimulateFusion, ErrorsMatchSigmasAndOutagesRecover) {
  struct Case {
    std::string name;
    sim::Scenario sc;
  };
  std::vector<Case> cases;
  cases.push_back({"car-drive-short", sim::load_scenario(kShort)});
  cases.push_back({"drive-4min", sim::scenario_from_json(nlohmann::json::parse(R"({
    "name": "drive-4min",
    "start": {"lat_deg": 45.0, "lon_deg": 7.6, "alt_m": 250, "utc": "2025-07-01T06:00:00Z", "course_deg": -40},
    "segments": [
      {"hold": {"duration_s": 15}},
      {"accelerate": {"to_speed_mps": 14, "duration_s": 10}},
      {"cruise": {"duration_s": 15}},
      {"turn": {"radius_m": 50, "angle_deg": 90, "roll_deg": -1.5}},
      {"accelerate": {"to_speed_mps": 20, "duration_s": 8}},
      {"cruise": {"duration_s": 30}},
      {"turn": {"radius_m": -150, "angle_deg": 60}},
      {"cruise": {"duration_s": 25}},
      {"stop": {"duration_s": 8}},
      {"hold": {"duration_s": 8}},
      {"accelerate": {"to_speed_mps": 15, "duration_s": 10}},
      {"turn": {"radius_m": 40, "angle_deg": 120, "roll_deg": -2}},
      {"cruise": {"duration_s": 40}},
      {"stop": {"duration_s": 8}},
      {"hold": {"duration_s": 10}}
    ],
    "imu": {"preset": "adis16505-2", "rate_hz": 100},
    "gnss": {"preset": "neo-m8u", "outages": [{"start_s": 70, "end_s": 100}, {"start_s": 150, "end_s": 180}]},
    "truth_rate_hz": 10
  })"), kRoot + "/configs/scenarios/drive-4min.json", sim::scenario_preset_dirs(kShort))});

  cases.push_back({"car-drive-outages", sim::load_scenario(kRoot + "/configs/scenarios/car-drive-outages.json")});

  for (const Case& c : cases) {
    const imunav::Config cfg = matching_config(c.sc);
    const std::vector<sim::TimeSpan>& outages = c.sc.gnss->outages;
    const std::vector<std::uint64_t> seeds = c.name == "car-drive-outages" ? std::vector<std::uint64_t>{1}
                                                                           : std::vector<std::uint64_t>{1, 2, 3};
    for (std::uint64_t seed : seeds) {
      SCOPED_TRACE(c.name + " seed " + std::to_string(seed));
      const imunav::Dataset ds = sim::simulate(c.sc, seed);
      const FusionErrors f = fuse_and_score(ds, cfg);
      std::printf("[ fusion   ] %-16s seed %llu: %zu epochs, horizontal RMS %.2f m, p95 %.2f m, max %.2f m, vertical RMS "
                  "%.2f m, velocity RMS %.3f m/s, attitude RMS %.3f deg; inside 3 sigma %.1f %%; heading %s at %.1f s\n",
                  c.name.c_str(), static_cast<unsigned long long>(seed), f.stats.epochs, f.stats.horizontal_rms_m,
                  f.stats.horizontal_p95_m, f.stats.horizontal_max_m, f.stats.vertical_rms_m, f.stats.velocity_rms_m_s,
                  f.stats.attitude_rms_deg, 100 * f.inside_3sigma, f.summary.alignment.heading_source.c_str(),
                  f.summary.alignment.heading_t);
      EXPECT_EQ(f.summary.gnss_position.resets, 0u);
      EXPECT_TRUE(f.summary.alignment.heading_known);
      EXPECT_GT(f.inside_3sigma, 0.90);
      for (const sim::TimeSpan& o : outages) {
        const double e0 = f.at(o.start_s - 0.1), e1 = f.at(o.end_s - 0.1), e2 = f.at(o.end_s + 20);
        const double s0 = f.sigma_at(o.start_s - 0.1), s1 = f.sigma_at(o.end_s - 0.1), s2 = f.sigma_at(o.end_s + 20);
        std::printf("[ outage   ]   %3.0f .. %3.0f s: error %.2f -> %.2f m at its end -> %.2f m 20 s later "
                    "(1-sigma %.2f -> %.2f -> %.2f m)\n",
                    o.start_s, o.end_s, e0, e1, e2, s0, s1, s2);
        EXPECT_GT(s1, 1.5 * s0);
        EXPECT_LT(s2, s1);
        EXPECT_GT(e1, e2);
      }
    }
  }
}

}  // namespace

// ---- The smoother's interval form -------------------------------------------------------------

// The RTS smoother over intervals between updates and rows (fusion/rts.hpp) gives what the
// per-sub-step recursion gives, on the simulated short drive (magnetometer, GNSS, an outage)
// with rows at every IMU epoch (no interval longer than a sub-step apart from the updates' split)
// and at 10 Hz (intervals of many sub-steps), over several replayed segments.
namespace {

// The same with the scale-factor states (imu.scale_factor_states: interval transitions with
// their six columns, the 27-state backward step).
TEST(SmootherIntervals, EqualThePerSampleRecursion) {
  const sim::Scenario sc = sim::load_scenario(kShort);
  const imunav::Dataset ds = sim::simulate(sc, 1);
  for (const bool scale_factors : {false, true}) {
    for (const double rate : {0.0, 10.0}) {
      imunav::Config per_sample = matching_config(sc);
      per_sample.imu.scale_factor_states = scale_factors;
      per_sample.smoother.enabled = true;
      per_sample.smoother.checkpoint_samples = 1500;
      per_sample.output.rate_hz = rate;
      per_sample.smoother.merge_intervals = false;
      imunav::Config interval = per_sample;
      interval.smoother.merge_intervals = true;
      std::vector<imunav::TrajectoryRow> a, b;
      engine::fuse(ds, per_sample, [&](const imunav::TrajectoryRow& r) { a.push_back(r); });
      engine::fuse(ds, interval, [&](const imunav::TrajectoryRow& r) { b.push_back(r); });
      ASSERT_EQ(a.size(), b.size());
      ASSERT_GT(a.size(), 100u);
      double dp = 0, dv = 0, da = 0, ds_p = 0, ds_v = 0, ds_a = 0, dbias = 0;
      for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a[i].t, b[i].t);
        dp = std::max(dp, (a[i].p_ned - b[i].p_ned).cwiseAbs().maxCoeff());
        dv = std::max(dv, (a[i].v_ned - b[i].v_ned).cwiseAbs().maxCoeff());
        da = std::max(da, std::min((a[i].q_nb - b[i].q_nb).cwiseAbs().maxCoeff(), (a[i].q_nb + b[i].q_nb).cwiseAbs().maxCoeff()));
        ds_p = std::max(ds_p, ((a[i].sigma_p - b[i].sigma_p).array() / a[i].sigma_p.array()).abs().maxCoeff());
        ds_v = std::max(ds_v, ((a[i].sigma_v - b[i].sigma_v).array() / a[i].sigma_v.array()).abs().maxCoeff());
        ds_a = std::max(ds_a, ((a[i].sigma_rpy_deg - b[i].sigma_rpy_deg).array() / a[i].sigma_rpy_deg.array()).abs().maxCoeff());
        dbias = std::max(dbias, (a[i].b_g - b[i].b_g).cwiseAbs().maxCoeff() + (a[i].b_a - b[i].b_a).cwiseAbs().maxCoeff());
      }
      std::printf("%s, rate %g Hz, %zu rows: max |dp| %.3g m, |dv| %.3g m/s, |dq| %.3g, sigma rel p %.3g v %.3g att %.3g, "
                  "bias %.3g\n",
                  scale_factors ? "27 states" : "21 states", rate, a.size(), dp, dv, da, ds_p, ds_v, ds_a, dbias);
      EXPECT_LT(dp, 1e-7);
      EXPECT_LT(dv, 1e-9);
      EXPECT_LT(da, 1e-10);
      EXPECT_LT(ds_p, 1e-8);
      EXPECT_LT(ds_v, 1e-8);
      EXPECT_LT(ds_a, 1e-8);
      EXPECT_LT(dbias, 1e-10);
    }
  }
}

// The replay of the next segment on a second thread (second_thread) changes when the
// work is done, not what: the rows are the sequential smoother's, bit for bit, over many segments
// (the last one short), and the row count is that of the forward run.
// The smoothed configuration of a scenario, over segments of `checkpoint` samples.
imunav::Config smoothed_over(const sim::Scenario& sc, int checkpoint) {
  imunav::Config c = matching_config(sc);
  c.smoother.enabled = true;
  c.smoother.checkpoint_samples = checkpoint;
  return c;
}

TEST(SmootherIntervals, TheReplayThreadGivesTheSequentialRowsExactly) {
  const sim::Scenario sc = sim::load_scenario(kShort);
  const imunav::Dataset ds = sim::simulate(sc, 2);
  imunav::Config sequential = smoothed_over(sc, 777);
  sequential.output.rate_hz = 10;
  sequential.second_thread = false;
  imunav::Config threaded = sequential;
  threaded.second_thread = true;
  imunav::Config forward = sequential;
  forward.smoother.enabled = false;
  std::vector<imunav::TrajectoryRow> a, b, f;
  engine::fuse(ds, sequential, [&](const imunav::TrajectoryRow& r) { a.push_back(r); });
  engine::fuse(ds, threaded, [&](const imunav::TrajectoryRow& r) { b.push_back(r); });
  engine::fuse(ds, forward, [&](const imunav::TrajectoryRow& r) { f.push_back(r); });
  ASSERT_GT(ds.imu.size(), 10u * 777u);
  ASSERT_EQ(a.size(), f.size());
  ASSERT_EQ(a.size(), b.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].t != b[i].t || a[i].p_ned != b[i].p_ned || a[i].v_ned != b[i].v_ned || a[i].q_nb != b[i].q_nb ||
        a[i].sigma_p != b[i].sigma_p || a[i].sigma_rpy_deg != b[i].sigma_rpy_deg)
      ++differ;
  }
  EXPECT_EQ(differ, 0u);
}

// An exception on the smoothing side (here from the progress callback) reaches the caller, and
// the replaying thread stops instead of waiting for a buffer that is never freed.
TEST(SmootherIntervals, AnExceptionWhileSmoothingStopsTheReplayThread) {
  const sim::Scenario sc = sim::load_scenario(kShort);
  const imunav::Dataset ds = sim::simulate(sc, 2);
  imunav::Config c = smoothed_over(sc, 500);
  c.second_thread = true;
  int calls_after = 0;
  const auto progress = [&](double f) {
    if (f > 0.6) {
      ++calls_after;
      throw std::runtime_error("stopped by the caller");
    }
  };
  EXPECT_THROW(engine::fuse(ds, c, [](const imunav::TrajectoryRow&) {}, progress), std::runtime_error);
  EXPECT_EQ(calls_after, 1);
}

}  // namespace
