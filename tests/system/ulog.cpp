// A simulated drive written as a PX4 ULog (tests/support/ulog_writer.hpp: sensor_combined,
// two sensor_mag instances, sensor_gps, vehicle_global_position + vehicle_attitude) and fused
// from the .ulg file: the error against the simulated truth is that of fusing the simulated
// dataset itself (the log holds float32 samples and microsecond stamps), and the CLI fuses and
// decodes the file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/fuse_scored.hpp"
#include "support/logs_and_cli.hpp"
#include "support/matching_config.hpp"
#include "support/ulog_writer.hpp"
#include "imunav/analysis/evaluate.hpp"
#include "imunav/base/files.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/io/open_input.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"

namespace {

namespace fs = std::filesystem;
using namespace imunav;

const std::string kShort = std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/car-drive-short.json";
constexpr double kBoot = 20.0;  // the autopilot booted 20 s before the simulated start

sim::Scenario scenario() {
  nlohmann::json j = nlohmann::json::parse(read_file(kShort));
  j["name"] = "car-drive-ulog";
  j["mag"] = {{"preset", "lsm303agr"}, {"rate_hz", 50}};
  return sim::scenario_from_json(j, kShort, sim::scenario_preset_dirs(kShort));
}

using test::fuse_and_score;

TEST(UlogSystem, SimulatedDriveFusedFromAUlogMatchesTheSimulatedTruth) {
  const sim::Scenario sc = scenario();
  const Dataset sim = sim::simulate(sc, 1);
  const fs::path file = fs::temp_directory_path() / "imunav_test_ulog_drive.ulg";
  write_file_atomic(file.string(), test::ulog_from_dataset(sim, kBoot));
  std::printf("[ ulog     ] %s: %.1f kB for %zu IMU samples\n", file.filename().c_str(),
              static_cast<double>(fs::file_size(file)) / 1024, sim.imu.size());

  const io::OpenedInput in = io::open_input(file.string());
  ASSERT_EQ(in.type, io::LogType::ulog);
  EXPECT_EQ(in.ulog.report.problems, 0u);
  const Dataset& ds = in.dataset;
  EXPECT_EQ(ds.imu.size(), sim.imu.size());
  EXPECT_EQ(ds.gnss.size(), sim.gnss.size());
  EXPECT_EQ(in.ulog_conversion.mag_instance, 1);
  EXPECT_FALSE(ds.info.truth_independent);

  std::vector<TruthSample> truth = sim.truth;  // the independent one, on the log's clock
  for (TruthSample& r : truth) r.t += kBoot;
  const Config c = test::matching_config(sc);
  const analysis::ErrorStats from_log = fuse_and_score(ds, c, truth);
  const analysis::ErrorStats direct = fuse_and_score(sim, c, sim.truth);
  std::printf("[ ulog     ] from the .ulg: horizontal RMS %.3f m, max %.3f m, vertical RMS %.3f m (%zu epochs); "
              "the simulated dataset fused directly: %.3f, %.3f, %.3f m\n",
              from_log.horizontal_rms_m, from_log.horizontal_max_m, from_log.vertical_rms_m, from_log.epochs,
              direct.horizontal_rms_m, direct.horizontal_max_m, direct.vertical_rms_m);
  EXPECT_GT(from_log.epochs, 1000u);
  EXPECT_LT(from_log.horizontal_rms_m, 2.0);
  EXPECT_LT(from_log.vertical_rms_m, 2.0);
  EXPECT_NEAR(from_log.horizontal_rms_m, direct.horizontal_rms_m, 0.02 + 0.02 * direct.horizontal_rms_m);
  EXPECT_NEAR(from_log.vertical_rms_m, direct.vertical_rms_m, 0.02 + 0.02 * direct.vertical_rms_m);

  // The CLI: fuse the file (scored against the log's own reference, said to be not independent)
  // and decode it into a dataset with truth.csv.
  const fs::path out = fs::temp_directory_path() / "imunav_test_ulog_run";
  const fs::path dir = fs::temp_directory_path() / "imunav_test_ulog_dataset";
  const fs::path log = fs::temp_directory_path() / "imunav_test_ulog_system.log";
  fs::remove_all(out);
  fs::remove_all(dir);
  ASSERT_EQ(test::run_cli("fuse " + file.string() + " --no-smooth --out " + out.string(), log), 0) << read_file(log.string());
  const std::string text = read_file(log.string());
  EXPECT_NE(text.find("PX4 ULog version 1"), std::string::npos) << text;
  EXPECT_NE(text.find("error against the log's reference (not independent: vehicle_global_position + vehicle_attitude"),
            std::string::npos)
      << text;
  EXPECT_TRUE(fs::exists(out / "trajectory.csv"));
  ASSERT_EQ(test::run_cli("decode " + file.string() + " --dataset " + dir.string(), log), 0) << read_file(log.string());
  const Dataset back = io::read_dataset(dir.string());
  EXPECT_TRUE(back.warnings.empty());
  EXPECT_EQ(back.truth.size(), sim.truth.size());
  EXPECT_FALSE(back.info.truth_independent);
  EXPECT_EQ(back.info.start_utc, ds.info.start_utc);
  fs::remove(file);
}

}  // namespace
