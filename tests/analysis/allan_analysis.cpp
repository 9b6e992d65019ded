// Allan deviation analysis (tuning/allan_analysis.hpp) on simulated static IMUs with known noise
// (sim::ImuErrorModel): the figures read off the curve recover the configured ones within 10 %.
// Two IMUs, because one recording of test length cannot show all three terms cleanly: white noise
// plus bias instability (flicker), and white noise plus bias random walk.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "imunav/sim/sensors.hpp"
#include "imunav/analysis/allan_analysis.hpp"

namespace {

using namespace imunav;

std::vector<imunav::ImuSample> static_imu(const sim::ImuModel& m, double duration_s, std::uint64_t seed) {
  sim::ImuErrorModel e(m, seed);
  const std::size_t n = static_cast<std::size_t>(duration_s * m.rate_hz);
  std::vector<imunav::ImuSample> out(n);
  const Eigen::Vector3d f(0, 0, -9.81), w = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    out[k].t = static_cast<double>(k + 1) / m.rate_hz;
    e.measure(f, w, out[k].f_s, out[k].w_s);
  }
  return out;
}

double rel(double got, double want) { return std::abs(got / want - 1); }

TEST(AllanAnalysis, RecoversNoiseDensityAndBiasInstability) {
  sim::ImuModel m;
  m.rate_hz = 10;
  // White noise falls below the flicker floor B after a few seconds; a weak random walk makes the
  // curve rise again after the floor (the Gauss-Markov sum that realises flicker noise falls
  // beyond its longest correlation time), so that the minimum is the floor: the model curve
  // (sim::model_allan_deviation) has its minimum 1.034 B at tau = 25 s (1.044 B at 100 s).
  const Eigen::Vector3d Bg(1e-4, 1.5e-4, 2e-4), Ba = Eigen::Vector3d::Constant(5e-4);
  m.gyro.noise_density = Bg;                  // rad/s/sqrt(Hz): white = B at tau = 1 s
  m.gyro.bias_instability = Bg;               // rad/s, the ADEV floor
  m.gyro.bias_random_walk = 0.06 * Bg;        // rad/s^2/sqrt(Hz)
  m.accel.noise_density = Ba;
  m.accel.bias_instability = Ba;
  m.accel.bias_random_walk = 0.06 * Ba;
  m.bias_instability_model = sim::BiasInstabilityModel::Flicker;
  m.flicker_min_correlation_s = 1;
  m.bias_instability_correlation_s = 300;
  const analysis::AllanAnalysis a = analysis::analyse_allan(static_imu(m, 20000, 11));
  EXPECT_NEAR(a.rate_hz, 10, 1e-9);
  for (int i = 0; i < 3; ++i) {
    const auto& g = a.gyro[static_cast<std::size_t>(i)];
    const auto& f = a.accel[static_cast<std::size_t>(i)];
    std::printf("axis %d: gyro B %.4g (true %.4g, %+.1f %%) at tau %.0f s, N %+.1f %%; accel B %.4g (true %.4g, %+.1f %%), N %+.1f %%\n",
                i, g.bias_instability, m.gyro.bias_instability[i],
                100 * (g.bias_instability / m.gyro.bias_instability[i] - 1), g.tau_at_minimum_s,
                100 * (g.noise_density / m.gyro.noise_density[i] - 1), f.bias_instability, m.accel.bias_instability[i],
                100 * (f.bias_instability / m.accel.bias_instability[i] - 1),
                100 * (f.noise_density / m.accel.noise_density[i] - 1));
    EXPECT_LT(rel(g.bias_instability, m.gyro.bias_instability[i]), 0.10);
    EXPECT_LT(rel(f.bias_instability, m.accel.bias_instability[i]), 0.10);
    EXPECT_LT(rel(g.noise_density, m.gyro.noise_density[i]), 0.10);
    EXPECT_LT(rel(f.noise_density, m.accel.noise_density[i]), 0.10);
    EXPECT_NEAR(g.bias_instability_coefficient, g.bias_instability / 0.664, 1e-12);
  }
}

TEST(AllanAnalysis, RecoversNoiseDensityAndRandomWalk) {
  sim::ImuModel m;
  m.rate_hz = 10;
  // The white noise and the random walk cross at tau = sqrt(3) N / K = 17 s.
  m.gyro.noise_density = Eigen::Vector3d(1e-3, 2e-3, 5e-4);
  m.gyro.bias_random_walk = Eigen::Vector3d(1e-4, 2e-4, 5e-5);  // rad/s^2/sqrt(Hz)
  m.accel.noise_density = Eigen::Vector3d::Constant(3e-3);
  m.accel.bias_random_walk = Eigen::Vector3d::Constant(3e-4);
  const analysis::AllanAnalysis a = analysis::analyse_allan(static_imu(m, 40000, 12));
  for (int i = 0; i < 3; ++i) {
    const auto& g = a.gyro[static_cast<std::size_t>(i)];
    const auto& f = a.accel[static_cast<std::size_t>(i)];
    std::printf("axis %d: gyro N %.4g (%+.1f %%) K %.4g (%+.1f %%, %zu points); accel N %.4g (%+.1f %%) K %.4g (%+.1f %%)\n", i,
                g.noise_density, 100 * (g.noise_density / m.gyro.noise_density[i] - 1), g.bias_random_walk,
                100 * (g.bias_random_walk / m.gyro.bias_random_walk[i] - 1), g.random_walk_points, f.noise_density,
                100 * (f.noise_density / m.accel.noise_density[i] - 1), f.bias_random_walk,
                100 * (f.bias_random_walk / m.accel.bias_random_walk[i] - 1));
    EXPECT_LT(rel(g.noise_density, m.gyro.noise_density[i]), 0.10);
    EXPECT_LT(rel(g.bias_random_walk, m.gyro.bias_random_walk[i]), 0.10);
    EXPECT_LT(rel(f.noise_density, m.accel.noise_density[i]), 0.10);
    EXPECT_LT(rel(f.bias_random_walk, m.accel.bias_random_walk[i]), 0.10);
  }
  // The preset JSON carries the simulator's key names; the report the curves.
  const nlohmann::json j = analysis::allan_preset_json(a, "sim", "test");
  EXPECT_EQ(j["type"], "imu");
  EXPECT_EQ(j["gyro_noise_density"].size(), 3u);
  EXPECT_TRUE(j.contains("accel_bias_random_walk"));
  const nlohmann::json r = analysis::allan_report_json(a);
  EXPECT_EQ(r["gyro"]["curve"]["tau_s"].size(), a.gyro[0].curve.size());
}

TEST(AllanAnalysis, ShortRecordingHasNoRandomWalkButAnUpperBound) {
  sim::ImuModel m;
  m.rate_hz = 100;
  m.gyro.noise_density = Eigen::Vector3d::Constant(1e-3);
  m.accel.noise_density = Eigen::Vector3d::Constant(1e-3);
  const analysis::AllanAnalysis a = analysis::analyse_allan(static_imu(m, 60, 13));
  EXPECT_LT(rel(a.gyro[0].noise_density, 1e-3), 0.10);
  EXPECT_TRUE(std::isnan(a.gyro[0].bias_random_walk));
  EXPECT_TRUE(std::isfinite(a.gyro[0].bias_random_walk_upper_bound));
  EXPECT_TRUE(a.gyro[0].minimum_at_edge);  // white noise only: the curve falls to the end
  const nlohmann::json j = analysis::allan_preset_json(a, "short", "test");
  EXPECT_FALSE(j.contains("gyro_bias_random_walk"));  // not observable: left out (the preset default 0)
  const std::string svg = analysis::allan_svg(a, true, "gyro <test>");
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("<path d=\"M"), std::string::npos);  // the curves
  EXPECT_NE(svg.find("gyro &lt;test&gt;"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_THROW(analysis::analyse_allan(static_imu(m, 0.5, 1)), std::invalid_argument);
}

// The CLI on a dataset directory: allan.json loads as an imu preset, the SVGs are written.
TEST(AllanAnalysis, CommandLine) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "imunav_test_allan";
  fs::remove_all(dir);
  fs::create_directories(dir / "static");
  sim::ImuModel m;
  m.rate_hz = 100;
  m.gyro.noise_density = Eigen::Vector3d::Constant(1e-3);
  m.accel.noise_density = Eigen::Vector3d::Constant(2e-3);
  {
    std::ofstream os(dir / "static" / "imu.csv");
    os.precision(17);
    os << "t,ax,ay,az,gx,gy,gz\n";
    for (const auto& s : static_imu(m, 120, 3))
      os << s.t << "," << s.f_s[0] << "," << s.f_s[1] << "," << s.f_s[2] << "," << s.w_s[0] << "," << s.w_s[1] << ","
         << s.w_s[2] << "\n";
  }
  const std::string cmd = std::string(IMUNAV_CLI) + " allan " + (dir / "static").string() + " --out " +
                          (dir / "out").string() + " > " + (dir / "log.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  for (const char* f : {"allan.json", "allan_report.json", "allan_gyro.svg", "allan_accel.svg"})
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  const sim::ImuModel p = sim::load_imu_preset((dir / "out" / "allan.json").string());
  EXPECT_LT(rel(p.gyro.noise_density[0], 1e-3), 0.10);
  EXPECT_LT(rel(p.accel.noise_density[2], 2e-3), 0.10);
  EXPECT_NEAR(p.rate_hz, 100, 1e-6);
  fs::remove_all(dir);
}

// The logger's static recording is picked up in its last second: the whole file draws the
// "not static" warning, the still window (--to 20) does not, and its gyro z white noise is the
// datasheet's order (ADIS16505-2: 5.9e-5 rad/s/sqrt(Hz)) instead of inflated by the motion.
TEST(AllanAnalysis, WindowOfTheStaticLoggerRecording) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "imunav_test_allan_window";
  fs::remove_all(dir);
  const std::string bin = std::string(IMUNAV_SOURCE_DIR) + "/examples/logger/IMUDATA-tiltedStationary.BIN";
  auto run = [&](const std::string& extra, const std::string& out, int want_status = 0) {
    const std::string cmd = std::string(IMUNAV_CLI) + " allan " + bin + " -q --out " + (dir / out).string() + extra +
                            " > " + (dir / (out + ".txt")).string() + " 2>&1";
    fs::create_directories(dir);
    const int status = std::system(cmd.c_str());
    EXPECT_EQ(status != 0, want_status != 0) << cmd;
    std::ifstream is(dir / (out + ".txt"));
    return std::string(std::istreambuf_iterator<char>(is), {});
  };
  const std::string whole = run("", "whole");
  const std::string still = run(" --to 20", "still");
  EXPECT_NE(whole.find("warning: not static"), std::string::npos) << whole;
  EXPECT_EQ(still.find("warning: not static"), std::string::npos) << still;
  const sim::ImuModel w = sim::load_imu_preset((dir / "whole" / "allan.json").string());
  const sim::ImuModel s = sim::load_imu_preset((dir / "still" / "allan.json").string());
  std::printf("gyro z white noise: whole file %.3g, still 20 s %.3g rad/s/sqrt(Hz)\n", w.gyro.noise_density[2],
              s.gyro.noise_density[2]);
  EXPECT_GT(s.gyro.noise_density[2], 2e-5);
  EXPECT_LT(s.gyro.noise_density[2], 1.2e-4);
  EXPECT_GT(w.gyro.noise_density[2], 2 * s.gyro.noise_density[2]);
  EXPECT_NE(run(" --from 30", "empty", 1).find("fewer than two IMU samples"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
