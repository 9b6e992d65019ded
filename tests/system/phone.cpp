// A simulated handheld walk written as a Sensor Logger export (tests/support/phone_export.hpp:
// the gyroscope and the accelerometer as two 100 Hz streams half a sample apart, the phone's axes,
// horizontalAccuracy as the 68 % radius) and fused from the folder with the default
// configuration: no failure, and the position within the fixes' reported accuracy; the CLI fuses
// and decodes the folder, and imunav batch finds it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/fuse_scored.hpp"
#include "support/logs_and_cli.hpp"
#include "support/phone_export.hpp"
#include "imunav/analysis/evaluate.hpp"
#include "imunav/base/files.hpp"
#include "imunav/engine/batch.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/io/open_input.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"

namespace {

namespace fs = std::filesystem;
using namespace imunav;

const std::string kWalk = std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/walk-indoors.json";

// walk-indoors' sensors outdoors for 2.3 min: MPU-6050 at 200 Hz (two 100 Hz phone streams),
// the magnetometer calibrated as a phone's is, fixes at 1 Hz without outages.
sim::Scenario phone_walk() {
  nlohmann::json j = nlohmann::json::parse(read_file(kWalk));
  j["name"] = "phone-walk";
  j["start"]["utc"] = "2025-06-10T06:13:20Z";
  j["segments"] = nlohmann::json::parse(R"([
    {"hold": {"duration_s": 12}},
    {"walk": {"speed_mps": 1.3, "duration_s": 40, "cadence_hz": 1.8}},
    {"turn": {"rate_deg_s": 45, "angle_deg": 90}},
    {"walk": {"speed_mps": 1.2, "duration_s": 30, "cadence_hz": 1.75}},
    {"turn": {"rate_deg_s": -45, "angle_deg": 90}},
    {"walk": {"speed_mps": 1.4, "duration_s": 40, "cadence_hz": 1.85}},
    {"stop": {"duration_s": 2}},
    {"hold": {"duration_s": 8}}])");
  j["imu"] = {{"preset", "mpu6050"}, {"rate_hz", 200}};
  j["mag"] = {{"preset", "lsm303agr"}, {"rate_hz", 50}, {"hard_iron_ut", {0.3, -0.2, 0.4}}};  // the phone's calibration's residual
  j["gnss"] = "neo-m8u";
  return sim::scenario_from_json(j, kWalk, sim::scenario_preset_dirs(kWalk));
}

}  // namespace

TEST(PhoneSystem, SimulatedWalkFromASensorLoggerFolderStaysWithinTheFixAccuracy) {
  const sim::Scenario sc = phone_walk();
  const Dataset sim = sim::simulate(sc, 1);
  const fs::path root = fs::temp_directory_path() / "imunav_test_phone_walks";  // for imunav batch
  const fs::path dir = root / "2025-06-10_06-13-20";
  test::write_phone_export(dir, test::phone_export_of(sim));

  const io::OpenedInput in = io::open_input(dir.string());
  ASSERT_EQ(in.type, io::LogType::phone);
  EXPECT_LE(in.phone_conversion.report.problems, 1u);  // the gyroscope's last row may be after the accelerometer's
  EXPECT_NEAR(in.phone_conversion.gyro.rate_hz, 100, 0.5);
  EXPECT_EQ(in.dataset.gnss.size(), sim.gnss.size());
  EXPECT_TRUE(in.dataset.warnings.empty()) << in.dataset.warnings.front();

  // The truth on the export's clock: t = 0 is the same second.
  const Config c = io::default_config();
  engine::FuseSummary s;
  const analysis::ErrorStats e = test::fuse_and_score(in.dataset, c, sim.truth, &s);
  EXPECT_EQ(s.verdict.status, "ok") << (s.verdict.reasons.empty() ? "" : s.verdict.reasons.front());
  double radius = 0;  // the median horizontalAccuracy the phone would report (68 %)
  std::vector<double> r;
  for (const GnssSample& g : sim.gnss) r.push_back(g.h_acc_m * test::kRadiusPerSigma68);
  std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
  radius = r[r.size() / 2];
  std::printf("[ phone    ] %zu IMU samples, %zu fixes (median horizontalAccuracy %.2f m): horizontal RMS %.3f m, "
              "95 %% %.3f m, max %.3f m, vertical RMS %.3f m over %zu epochs; verdict %s\n",
              in.dataset.imu.size(), in.dataset.gnss.size(), radius, e.horizontal_rms_m, e.horizontal_p95_m,
              e.horizontal_max_m, e.vertical_rms_m, e.epochs, s.verdict.status.c_str());
  for (const auto& why : s.verdict.reasons) std::printf("[ phone    ] verdict: %s\n", why.c_str());
  // The simulated dataset itself (FRD, one 200 Hz stream) fused the same way.
  const analysis::ErrorStats d = test::fuse_and_score(sim, c, sim.truth);
  std::printf("[ phone    ] the simulated dataset fused directly: horizontal RMS %.3f m, 95 %% %.3f m, vertical RMS %.3f m\n",
              d.horizontal_rms_m, d.horizontal_p95_m, d.vertical_rms_m);
  EXPECT_GT(e.epochs, 10000u);
  EXPECT_NEAR(e.horizontal_rms_m, d.horizontal_rms_m, 0.05 + 0.1 * d.horizontal_rms_m);  // nothing lost in the export
  EXPECT_LT(e.horizontal_p95_m, radius);  // within the reported accuracy of the fixes
  EXPECT_LT(e.horizontal_rms_m, radius / test::kRadiusPerSigma68);

  // The CLI: fuse the folder, decode it into a dataset, and imunav batch finds it.
  const fs::path out = fs::temp_directory_path() / "imunav_test_phone_run";
  const fs::path ds_dir = fs::temp_directory_path() / "imunav_test_phone_decoded";
  const fs::path log = fs::temp_directory_path() / "imunav_test_phone_system.log";
  fs::remove_all(out);
  fs::remove_all(ds_dir);
  ASSERT_EQ(test::run_cli("fuse " + dir.string() + " --no-smooth --out " + out.string(), log), 0) << read_file(log.string());
  std::string text = read_file(log.string());
  EXPECT_NE(text.find("Sensor Logger CSV export (android, Test, Phone, app 1.40.0)"), std::string::npos) << text;
  EXPECT_TRUE(fs::exists(out / "trajectory.csv"));
  ASSERT_EQ(test::run_cli("decode " + dir.string() + " --dataset " + ds_dir.string(), log), 0) << read_file(log.string());
  const Dataset back = io::read_dataset(ds_dir.string());
  EXPECT_TRUE(back.warnings.empty());
  EXPECT_EQ(back.imu.size(), in.dataset.imu.size());
  EXPECT_EQ(back.info.start_utc, "2025-06-10T06:13:20Z");
  EXPECT_TRUE(back.info.R_body_sensor.isApprox(io::phone_axes_to_frd(), 1e-9));
  EXPECT_NE(test::run_cli("decode " + dir.string() + " --out x.csv", log), 0);
  EXPECT_NE(read_file(log.string()).find("--out: a Sensor Logger CSV export has no logger CSV layout"), std::string::npos)
      << read_file(log.string());
  const std::vector<engine::BatchInput> found = engine::find_batch_inputs({root.string()});
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(fs::path(found[0].path), dir);
  EXPECT_EQ(engine::batch_output_names(found), std::vector<std::string>{"2025-06-10_06-13-20"});
  fs::remove_all(root);
  fs::remove_all(out);
  fs::remove_all(ds_dir);
}
