// A simulated drive written as a ROS 2 bag (tests/support/ros2_bag_writer.hpp: /imu/data and
// /imu/mag in REP-103 FLU axes, /gnss/fix NavSatFix with a diagonal covariance; two .db3 files
// and metadata.yaml) and fused from the bag directory: the error against the simulated truth is
// that of fusing the simulated dataset itself without GNSS velocity (NavSatFix has none), and the
// CLI fuses and decodes the bag; imunav batch finds bag directories and .db3 files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <GeographicLib/LocalCartesian.hpp>
#include <nlohmann/json.hpp>

#include "support/fuse_scored.hpp"
#include "support/logs_and_cli.hpp"
#include "support/matching_config.hpp"
#include "support/ros2_bag_writer.hpp"
#include "imunav/analysis/evaluate.hpp"
#include "imunav/base/files.hpp"
#include "imunav/engine/batch.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/io/open_input.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"

namespace {

namespace fs = std::filesystem;
using namespace imunav;

const std::string kShort = std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/car-drive-short.json";
constexpr std::int32_t kBase = 1748770200;  // the drive starts at 2025-06-01T09:30:00Z (ROS time)

sim::Scenario scenario() {
  nlohmann::json j = nlohmann::json::parse(read_file(kShort));
  j["name"] = "car-drive-ros2";
  j["mag"] = {{"preset", "lsm303agr"}, {"rate_hz", 50}};
  return sim::scenario_from_json(j, kShort, sim::scenario_preset_dirs(kShort));
}

using test::fuse_and_score;

TEST(Ros2System, SimulatedDriveFusedFromABagMatchesTheSimulatedTruth) {
  const sim::Scenario sc = scenario();
  const Dataset sim = sim::simulate(sc, 1);
  const fs::path bag = fs::temp_directory_path() / "imunav_test_ros2_drive";
  test::bag_from_dataset(sim, bag, kBase, 2);
  std::uintmax_t bytes = 0;
  for (const auto& e : fs::directory_iterator(bag)) bytes += e.file_size();
  std::printf("[ ros2     ] %s: %.1f kB in 2 .db3 files for %zu IMU samples\n", bag.filename().c_str(),
              static_cast<double>(bytes) / 1024, sim.imu.size());

  const io::OpenedInput in = io::open_input(bag.string());
  ASSERT_EQ(in.type, io::LogType::ros2_bag);
  EXPECT_EQ(in.ros2.report.problems, 0u) << test::all_messages(in.ros2.report);
  EXPECT_EQ(in.ros2.report.files, 2u);
  const Dataset& ds = in.dataset;
  ASSERT_EQ(ds.imu.size(), sim.imu.size());
  EXPECT_EQ(ds.mag.size(), sim.mag.size());
  EXPECT_EQ(ds.gnss.size(), sim.gnss.size());
  EXPECT_TRUE(ds.warnings.empty()) << ds.warnings.front();
  EXPECT_EQ(ds.info.start_utc, "2025-06-01T09:30:00Z");
  // The samples are the simulated ones in the body frame (FLU written, FRD read back).
  const Eigen::Matrix3d& R = sim.info.R_body_sensor;
  EXPECT_LT((ds.imu[100].f_s - R * sim.imu[100].f_s).norm(), 1e-12);
  EXPECT_LT((ds.imu[100].w_s - R * sim.imu[100].w_s).norm(), 1e-12);
  EXPECT_NEAR(ds.imu[100].t - kBase, sim.imu[100].t, 1e-6);

  // The reference: the bag's t is ROS time; NavSatFix has no velocity, so the direct fuse drops it too.
  std::vector<TruthSample> truth = sim.truth;
  for (TruthSample& r : truth) r.t += kBase;
  Dataset direct_ds = sim;
  for (GnssSample& g : direct_ds.gnss) {
    g.v_ned.setConstant(NAN);
    g.s_acc_m_s = NAN;
  }
  const Config c = test::matching_config(sc);
  const analysis::ErrorStats from_bag = fuse_and_score(ds, c, truth);
  const analysis::ErrorStats direct = fuse_and_score(direct_ds, c, sim.truth);
  std::printf("[ ros2     ] from the bag: horizontal RMS %.3f m, max %.3f m, vertical RMS %.3f m (%zu epochs); "
              "the simulated dataset without GNSS velocity fused directly: %.3f, %.3f, %.3f m\n",
              from_bag.horizontal_rms_m, from_bag.horizontal_max_m, from_bag.vertical_rms_m, from_bag.epochs,
              direct.horizontal_rms_m, direct.horizontal_max_m, direct.vertical_rms_m);
  EXPECT_GT(from_bag.epochs, 1000u);
  EXPECT_LT(from_bag.horizontal_rms_m, 4.0);  // without GNSS velocity: 1.8 m here (the ULog drive with it: 0.8 m)
  EXPECT_LT(from_bag.vertical_rms_m, 4.0);
  EXPECT_NEAR(from_bag.horizontal_rms_m, direct.horizontal_rms_m, 0.02 + 0.02 * direct.horizontal_rms_m);
  EXPECT_NEAR(from_bag.vertical_rms_m, direct.vertical_rms_m, 0.02 + 0.02 * direct.vertical_rms_m);

  // The CLI: fuse the bag directory, and decode it into a dataset.
  const fs::path out = fs::temp_directory_path() / "imunav_test_ros2_run";
  const fs::path dir = fs::temp_directory_path() / "imunav_test_ros2_dataset";
  const fs::path log = fs::temp_directory_path() / "imunav_test_ros2_system.log";
  fs::remove_all(out);
  fs::remove_all(dir);
  ASSERT_EQ(test::run_cli("fuse " + bag.string() + " --no-smooth --out " + out.string(), log), 0) << read_file(log.string());
  std::string text = read_file(log.string());
  EXPECT_NE(text.find("ROS 2 bag (sqlite3, jazzy), 2 file(s), 3 topics"), std::string::npos) << text;
  EXPECT_NE(text.find("topic: imu /imu/data"), std::string::npos) << text;
  EXPECT_TRUE(fs::exists(out / "trajectory.csv"));
  ASSERT_EQ(test::run_cli("decode " + bag.string() + " --dataset " + dir.string() + " --ros-topic gnss=/gnss/fix", log), 0)
      << read_file(log.string());
  const Dataset back = io::read_dataset(dir.string());
  EXPECT_TRUE(back.warnings.empty());
  EXPECT_EQ(back.imu.size(), sim.imu.size());
  EXPECT_EQ(back.gnss.size(), sim.gnss.size());
  EXPECT_EQ(back.info.start_utc, ds.info.start_utc);
  // Options that do not fit.
  EXPECT_NE(test::run_cli("decode " + bag.string() + " --out x.csv", log), 0);
  EXPECT_NE(read_file(log.string()).find("a ROS 2 bag has no logger CSV layout"), std::string::npos) << read_file(log.string());
  EXPECT_NE(test::run_cli("decode " + bag.string() + " --dataset " + dir.string() + " --force --ros-topic camera=/x", log), 0);
  EXPECT_NE(read_file(log.string()).find("--ros-topic: expected imu=NAME"), std::string::npos) << read_file(log.string());
  EXPECT_EQ(test::run_cli("fuse " + bag.string() + " --no-smooth --force --out " + out.string() + " --ros-topic imu=/gnss/fix", log), 3);
  EXPECT_NE(read_file(log.string()).find("is a sensor_msgs/msg/NavSatFix, not a sensor_msgs/msg/Imu"), std::string::npos)
      << read_file(log.string());

  // imunav batch: a bag directory is one recording (not searched for .db3 files), a lone .db3 another.
  const fs::path root = fs::temp_directory_path() / "imunav_test_ros2_batch";
  fs::remove_all(root);
  fs::create_directories(root);
  fs::copy(bag, root / "drive", fs::copy_options::recursive);
  fs::copy_file(bag / "imunav_test_ros2_drive_0.db3", root / "single.db3");
  const std::vector<engine::BatchInput> inputs = engine::find_batch_inputs({root.string()}, "");
  ASSERT_EQ(inputs.size(), 2u);
  EXPECT_EQ(fs::path(inputs[0].path).filename(), "drive");
  EXPECT_EQ(fs::path(inputs[1].path).filename(), "single.db3");
  EXPECT_NEAR(static_cast<double>(io::open_input(inputs[1].path).dataset.imu.size()), sim.imu.size() / 2.0, 2.0);
  fs::remove_all(root);
  fs::remove_all(bag);
}

// An Odometry topic (robot_localization's /odometry/filtered, say) in a local frame turned 35 deg
// from east-north-up and shifted: placed on the GNSS fixes it is the simulated truth again, to
// the fixes' noise over their number; an odometry with a 5 % scale error cannot be placed.
TEST(Ros2System, AnOdometryPlacedOnTheGnssFixesIsTheTruthNotIndependent) {
  const sim::Scenario sc = scenario();
  const Dataset sim = sim::simulate(sc, 2);
  const fs::path bag = fs::temp_directory_path() / "imunav_test_ros2_odometry";
  test::OdometryTopic odom;
  odom.psi_deg = 35;
  odom.origin = Eigen::Vector3d(120, -40, 2);
  odom.stride = 2;
  test::bag_from_dataset(sim, bag, kBase, 1, &odom);

  io::OpenedInput in = io::open_input(bag.string());
  const Dataset& ds = in.dataset;
  const io::RosConversion& c = in.ros2_conversion;
  EXPECT_EQ(c.reference_topic, "/odometry/filtered");
  EXPECT_FALSE(ds.info.truth_independent);
  EXPECT_NE(ds.info.truth_source.find("placed on the Earth by a fit to the GNSS fixes of /gnss/fix"), std::string::npos)
      << ds.info.truth_source;
  EXPECT_NEAR(c.reference_psi_deg, 35.0, 0.3);
  EXPECT_EQ(c.reference_fixes, sim.gnss.size());
  ASSERT_EQ(ds.truth.size(), (sim.truth.size() + 1) / 2);
  // The child frame is base_link, the IMU's imu_link: said, and taken as the same.
  ASSERT_EQ(ds.warnings.size(), 1u);
  EXPECT_NE(ds.warnings[0].find("the reference is the pose of 'base_link', the IMU's frame is 'imu_link'"), std::string::npos);

  std::vector<TruthSample> truth = sim.truth;
  for (TruthSample& r : truth) r.t += kBase;
  const GeographicLib::LocalCartesian enu(truth[0].lat_deg, truth[0].lon_deg, truth[0].alt_m);
  double h2 = 0, v2 = 0, vel = 0, att = 0;
  for (std::size_t k = 0; k < ds.truth.size(); ++k) {
    const TruthSample &a = ds.truth[k], &b = truth[2 * k];
    ASSERT_NEAR(a.t, b.t, 1e-6);
    double xa, ya, za, xb, yb, zb;
    enu.Forward(a.lat_deg, a.lon_deg, a.alt_m, xa, ya, za);
    enu.Forward(b.lat_deg, b.lon_deg, b.alt_m, xb, yb, zb);
    h2 += ((xa - xb) * (xa - xb) + (ya - yb) * (ya - yb)) / ds.truth.size();
    v2 += (za - zb) * (za - zb) / ds.truth.size();
    vel = std::max(vel, (a.v_ned - b.v_ned).norm());
    const Eigen::Quaterniond qa(a.q_nb[0], a.q_nb[1], a.q_nb[2], a.q_nb[3]), qb(b.q_nb[0], b.q_nb[1], b.q_nb[2], b.q_nb[3]);
    att = std::max(att, qa.angularDistance(qb) * 180 / M_PI);
  }
  std::printf("[ ros2     ] odometry placed on %zu fixes: rotated %.3f deg (35 made), residual %.2f m; against the truth "
              "%.3f m RMS horizontal, %.3f m vertical, velocity %.4f m/s, attitude %.3f deg at most\n",
              c.reference_fixes, c.reference_psi_deg, c.reference_rms_m, std::sqrt(h2), std::sqrt(v2), vel, att);
  // The fit's error is the fixes' noise averaged over their number: the residual / sqrt(n).
  const double averaged = c.reference_rms_m / std::sqrt(static_cast<double>(c.reference_fixes));
  EXPECT_LT(std::sqrt(h2), 2 * averaged);
  EXPECT_LT(std::sqrt(v2), 2 * averaged);
  EXPECT_LT(vel, 0.1);  // the rotation's error times the speed
  EXPECT_LT(att, 0.3);

  // The CLI writes it as truth.csv, marked not independent; fuse scores against it and says so.
  const fs::path dir = fs::temp_directory_path() / "imunav_test_ros2_odometry_dataset";
  const fs::path log = fs::temp_directory_path() / "imunav_test_ros2_odometry.log";
  fs::remove_all(dir);
  ASSERT_EQ(test::run_cli("decode " + bag.string() + " --dataset " + dir.string(), log), 0) << read_file(log.string());
  std::string text = read_file(log.string());
  EXPECT_NE(text.find("topic: reference /odometry/filtered"), std::string::npos) << text;
  EXPECT_NE(text.find("(taken)"), std::string::npos) << text;
  const Dataset back = io::read_dataset(dir.string());
  ASSERT_EQ(back.truth.size(), ds.truth.size());
  EXPECT_FALSE(back.info.truth_independent);
  EXPECT_NEAR(back.truth[10].lat_deg, ds.truth[10].lat_deg, 1e-8);
  EXPECT_TRUE(back.truth[10].q_nb.allFinite());
  EXPECT_TRUE(back.truth[10].v_ned.allFinite());

  // A 5 % scale error: the rigid fit leaves more than 3 x the fixes' accuracy; no truth, said.
  odom.scale = 1.05;
  test::bag_from_dataset(sim, bag, kBase, 1, &odom);
  in = io::open_input(bag.string());
  EXPECT_TRUE(in.dataset.truth.empty());
  EXPECT_TRUE(in.ros2_conversion.reference_topic.empty());
  ASSERT_FALSE(in.ros2_conversion.unused_topics.empty());
  EXPECT_NE(in.ros2_conversion.unused_topics.back().find("/odometry/filtered (nav_msgs/msg/Odometry, "), std::string::npos);
  EXPECT_NE(in.ros2_conversion.unused_topics.back().find("not used as the reference: the best fit to"), std::string::npos)
      << in.ros2_conversion.unused_topics.back();
  // Named, it is still not placed: a warning says why.
  io::InputOptions named;
  named.ros2.topics["reference"] = "/odometry/filtered";
  in = io::open_input(bag.string(), named);
  EXPECT_TRUE(in.dataset.truth.empty());
  ASSERT_FALSE(in.dataset.warnings.empty());
  EXPECT_NE(in.dataset.warnings.back().find("/odometry/filtered: not used as the reference: the best fit"), std::string::npos)
      << in.dataset.warnings.back();

  // Only the first 5 s of the drive: 5 fixes are too few to place it.
  odom.scale = 1;
  odom.span_s = 5;
  test::bag_from_dataset(sim, bag, kBase, 1, &odom);
  in = io::open_input(bag.string());
  EXPECT_TRUE(in.dataset.truth.empty());
  EXPECT_NE(in.ros2_conversion.unused_topics.back().find("not used as the reference: only 5 GNSS fix(es) within its time span"),
            std::string::npos)
      << in.ros2_conversion.unused_topics.back();
  fs::remove_all(bag);
  fs::remove_all(dir);
}

}  // namespace
