// ROS 2 bags: bags written here from the specifications (tests/support/ros2_bag_writer.hpp: the
// sqlite3 tables of rosbag2 and the CDR of the sensor messages) read back: each message type, the
// FLU -> FRD and tesla -> uT mapping, big-endian CDR, messages cut short or corrupt (named by
// file, topic and index), unknown types and Odometry skipped and reported, a bag of two .db3
// files, the topic choice and its override, and the errors (not SQLite, not a bag, MCAP).
#include <gtest/gtest.h>

#include "support/input_error.hpp"
#include "support/logs_and_cli.hpp"
#include "support/ros2_bag_writer.hpp"

#include <imunav/base/error.hpp>
#include <imunav/base/files.hpp>
#include <imunav/io/log_type.hpp>
#include <imunav/io/open_input.hpp>
#include <imunav/io/ros2_bag.hpp>
#include <imunav/io/ros2_dataset.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using namespace imunav;
using namespace imunav::io;
using namespace imunav::test;
using Eigen::Vector3d;

// The InputError of `expr` names `a` and says `b`.
#define EXPECT_INPUT_ERROR(expr, a, b)                                  \
  do {                                                                  \
    const std::string e_ = imunav::test::error_of([&] { (void)(expr); }); \
    EXPECT_NE(e_.find(a), std::string::npos) << e_;                     \
    EXPECT_NE(e_.find(b), std::string::npos) << e_;                     \
  } while (0)

namespace {

constexpr std::int32_t kBase = 1700000000;  // 2023-11-14T22:13:20Z
constexpr double kT0 = kBase;

fs::path temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("imunav_test_ros2_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// IMU at 100 Hz (at rest, FLU: +9.81 on z, a turn about z), mag at 50 Hz, fixes at 1 Hz, an
// Odometry and an Image topic; `little`: the CDR byte order.
void write_small_bag(const std::string& file, bool little = true, int n = 200) {
  BagWriter w(file);
  const int imu = w.topic("/imu/data", "sensor_msgs/msg/Imu");
  const int mag = w.topic("/imu/mag", "sensor_msgs/msg/MagneticField");
  const int fix = w.topic("/fix", "sensor_msgs/msg/NavSatFix");
  const int odom = w.topic("/odom", "nav_msgs/msg/Odometry");
  const int img = w.topic("/camera/image_raw", "sensor_msgs/msg/Image");
  for (int k = 0; k < n; ++k) {
    const double t = 0.01 * k;
    w.write(imu, ns(t + 0.001, kBase), imu_cdr(stamp(t, kBase), Vector3d(0.01, 0.02, 0.3), Vector3d(0.1, 0.2, 9.81), "imu_link", little));
    if (k % 2 == 0) w.write(mag, ns(t + 0.001, kBase), mag_cdr(stamp(t, kBase), Vector3d(20e-6, 1e-6, -40e-6), "imu_link", little));
    if (k % 100 == 0) {
      w.write(fix, ns(t + 0.05, kBase), navsatfix_cdr(stamp(t, kBase), 50.1 + 1e-6 * k, 14.4, 300.5, 4.0, 9.0, 0, 2, little));
      w.write(odom, ns(t, kBase), odometry_cdr(stamp(t, kBase), Vector3d(k * 0.1, 0, 0)));
      w.write(img, ns(t, kBase), std::string(64, 'x'));
    }
  }
}

}  // namespace

TEST(Ros2Bag, DetectedBySqliteMagicAndAsADirectory) {
  const fs::path d = temp_dir("detect");
  write_small_bag((d / "b_0.db3").string());
  const std::string head = read_file((d / "b_0.db3").string()).substr(0, 4096);
  EXPECT_TRUE(looks_like_sqlite(head));
  EXPECT_EQ(detect_log_type(head, "whatever"), LogType::ros2_bag);
  EXPECT_EQ(log_type_from_option("ros2"), LogType::ros2_bag);
  EXPECT_STREQ(log_type_name(LogType::ros2_bag), "ROS 2 bag");
  EXPECT_FALSE(is_ros2_bag_dir(d.string()));  // a folder that holds a .db3 file
  write_bag_metadata(d, {"b_0.db3"});
  EXPECT_TRUE(is_ros2_bag_dir(d.string()));
  fs::remove(d / "metadata.yaml");
  fs::rename(d / "b_0.db3", d / "imunav_test_ros2_detect_0.db3");  // rosbag2's name for the first file
  EXPECT_TRUE(is_ros2_bag_dir(d.string()));
  EXPECT_TRUE(is_ros2_bag_dir(d.string() + "/"));
  EXPECT_FALSE(is_ros2_bag_dir(temp_dir("empty").string()));
  EXPECT_FALSE(is_ros2_bag_dir((d / "imunav_test_ros2_detect_0.db3").string()));
}

TEST(Ros2Bag, EachMessageTypeReadBackAndMappedToFrd) {
  const fs::path d = temp_dir("types");
  const std::string file = (d / "types_0.db3").string();
  write_small_bag(file);
  const RosBag bag = read_ros2_bag(file);
  EXPECT_EQ(bag.report.problems, 0u) << all_messages(bag.report);
  EXPECT_EQ(bag.ros_distro, "jazzy");
  EXPECT_EQ(bag.report.files, 1u);
  EXPECT_EQ(bag.report.total_messages, 200u + 100u + 2u + 2u + 2u);
  EXPECT_EQ(bag.report.other_messages, 2u);  // the Image messages: not read
  const RosTopic* odom = bag.topic("/odom");
  ASSERT_NE(odom, nullptr);
  ASSERT_EQ(odom->odom.size(), 2u);
  EXPECT_EQ(odom->odom[1].position, Vector3d(10, 0, 0));
  EXPECT_EQ(odom->odom[1].orientation[3], 1.0);
  EXPECT_EQ(odom->odom[1].header.frame_id, "odom");
  EXPECT_EQ(odom->odom[1].child_frame_id, "base_link");
  const RosTopic* imu = bag.topic("/imu/data");
  ASSERT_NE(imu, nullptr);
  ASSERT_EQ(imu->imu.size(), 200u);
  EXPECT_EQ(imu->imu[5].header.sec, 1700000000);
  EXPECT_EQ(imu->imu[5].header.nanosec, 50000000u);
  EXPECT_EQ(imu->imu[5].header.frame_id, "imu_link");
  EXPECT_EQ(imu->imu[5].index, 5u);
  EXPECT_EQ(imu->imu[5].receive_ns, ns(0.051, kBase));
  EXPECT_EQ(imu->imu[5].angular_velocity, Vector3d(0.01, 0.02, 0.3));
  EXPECT_EQ(imu->imu[5].linear_acceleration, Vector3d(0.1, 0.2, 9.81));
  EXPECT_EQ(imu->imu[5].orientation[3], 1.0);
  EXPECT_EQ(imu->imu[5].orientation_covariance[0], -1.0);
  const RosTopic* fix = bag.topic("/fix");
  ASSERT_EQ(fix->fix.size(), 2u);
  EXPECT_EQ(fix->fix[1].latitude, 50.1 + 1e-4);
  EXPECT_EQ(fix->fix[1].altitude, 300.5);
  EXPECT_EQ(fix->fix[1].service, 1);
  EXPECT_EQ(fix->fix[1].position_covariance[8], 9.0);
  EXPECT_EQ(fix->fix[1].position_covariance_type, 2);

  RosConversion c;
  const Dataset ds = ros2_to_dataset(bag, {}, &c);
  ASSERT_EQ(ds.imu.size(), 200u);
  EXPECT_NEAR(ds.imu[0].t, kT0, 1e-6);
  EXPECT_NEAR(ds.imu[1].t - ds.imu[0].t, 0.01, 1e-6);
  // REP-103 FLU -> FRD: (x, -y, -z); specific force at rest -9.81 on z down.
  EXPECT_EQ(ds.imu[3].f_s, Vector3d(0.1, -0.2, -9.81));
  EXPECT_EQ(ds.imu[3].w_s, Vector3d(0.01, -0.02, -0.3));
  ASSERT_EQ(ds.mag.size(), 100u);
  EXPECT_NEAR((ds.mag[0].m_s - Vector3d(20, -1, 40)).norm(), 0, 1e-9);  // tesla -> uT
  ASSERT_EQ(ds.gnss.size(), 2u);
  EXPECT_EQ(ds.gnss[0].fix, 3);
  EXPECT_DOUBLE_EQ(ds.gnss[0].h_acc_m, 2.0);
  EXPECT_DOUBLE_EQ(ds.gnss[0].v_acc_m, 3.0);
  EXPECT_TRUE(std::isnan(ds.gnss[0].v_ned.x()));
  EXPECT_EQ(c.imu_topic, "/imu/data");
  EXPECT_EQ(c.mag_topic, "/imu/mag");
  EXPECT_EQ(c.gnss_topic, "/fix");
  EXPECT_EQ(ds.info.start_utc, "2023-11-14T22:13:20Z");
  EXPECT_TRUE(ds.info.R_body_sensor.isIdentity());
  EXPECT_TRUE(ds.truth.empty());
  ASSERT_EQ(c.unused_topics.size(), 2u);
  // Two GNSS fixes cannot place the odometry's frame on the Earth.
  EXPECT_NE(c.unused_topics[0].find("/odom (nav_msgs/msg/Odometry, 2 messages): not used as the reference: only 2 GNSS fix(es) "
                                    "within its time span"), std::string::npos)
      << c.unused_topics[0];
  EXPECT_EQ(c.unused_topics[1], "/camera/image_raw (sensor_msgs/msg/Image, 2 messages)");
  EXPECT_TRUE(ds.warnings.empty()) << ds.warnings.front();
}

TEST(Ros2Bag, BigEndianCdrGivesTheSameSamples) {
  const fs::path d = temp_dir("endian");
  write_small_bag((d / "le.db3").string(), true);
  write_small_bag((d / "be.db3").string(), false);
  const Dataset le = ros2_to_dataset(read_ros2_bag((d / "le.db3").string()));
  const RosBag be_bag = read_ros2_bag((d / "be.db3").string());
  EXPECT_EQ(be_bag.report.problems, 0u) << all_messages(be_bag.report);
  const Dataset be = ros2_to_dataset(be_bag);
  ASSERT_EQ(le.imu.size(), be.imu.size());
  for (std::size_t i = 0; i < le.imu.size(); ++i) {
    EXPECT_EQ(le.imu[i].t, be.imu[i].t);
    EXPECT_EQ(le.imu[i].f_s, be.imu[i].f_s);
    EXPECT_EQ(le.imu[i].w_s, be.imu[i].w_s);
  }
  ASSERT_EQ(be.mag.size(), le.mag.size());
  EXPECT_EQ(be.mag[7].m_s, le.mag[7].m_s);
  ASSERT_EQ(be.gnss.size(), 2u);
  EXPECT_EQ(be.gnss[1].lat_deg, le.gnss[1].lat_deg);
  EXPECT_EQ(be.gnss[1].h_acc_m, le.gnss[1].h_acc_m);
}

TEST(Ros2Bag, CdrAlignmentCountsFromTheEndOfTheEncapsulationHeader) {
  // header: sec (4) nanosec (4) frame_id "ab" (4 + 3) -> byte 15 after the header; the first
  // float64 (orientation.x) is aligned to 16, i.e. byte 20 of the message.
  const std::string m = imu_cdr(stamp(1.5), Vector3d(1, 2, 3), Vector3d(4, 5, 6), "ab");
  EXPECT_EQ(m.size(), 4u + 16 + 4 * 8 + 9 * 8 + 3 * 8 + 9 * 8 + 3 * 8 + 9 * 8);
  double x;
  std::memcpy(&x, m.data() + 4 + 16 + 32 + 72, 8);
  EXPECT_EQ(x, 1.0);  // angular_velocity.x
  const RosImu r = decode_ros_imu(m);
  EXPECT_EQ(r.header.frame_id, "ab");
  EXPECT_EQ(r.angular_velocity, Vector3d(1, 2, 3));
  EXPECT_EQ(r.linear_acceleration, Vector3d(4, 5, 6));
}

TEST(Ros2Bag, TruncatedAndCorruptMessagesAreNamedByTopicAndIndexAndSkipped) {
  const fs::path d = temp_dir("corrupt");
  const std::string file = (d / "corrupt.db3").string();
  {
    BagWriter w(file);
    const int imu = w.topic("/imu", "sensor_msgs/msg/Imu");
    const int fix = w.topic("/fix", "sensor_msgs/msg/NavSatFix");
    for (int k = 0; k < 10; ++k) {
      std::string m = imu_cdr(stamp(0.01 * k, kBase), Vector3d(0, 0, 0.1), Vector3d(0, 0, 9.8));
      if (k == 3) m.resize(m.size() - 5);        // cut short
      if (k == 5) m[1] = '\x03';                 // PL_CDR_LE: not plain CDR
      if (k == 7) m[15] = '\x7F';                // frame_id length far past the end
      w.write(imu, ns(0.01 * k, kBase), m);
    }
    w.write(fix, ns(0, kBase), std::string("\x00\x01", 2));  // shorter than the encapsulation header
  }
  const RosBag bag = read_ros2_bag(file);
  EXPECT_EQ(bag.report.bad_messages, 4u);
  EXPECT_EQ(bag.topic("/imu")->imu.size(), 7u);
  EXPECT_EQ(bag.topic("/imu")->bad, 3u);
  EXPECT_TRUE(mentions(bag.report, "corrupt.db3: topic '/imu' (sensor_msgs/msg/Imu) message 3 (receive time 1700000000.030000000 s)",
                       "field 'linear_acceleration_covariance': needs 8 byte(s)"))
      << all_messages(bag.report);
  EXPECT_TRUE(mentions(bag.report, "message 5", "encapsulation 00 03 is not plain CDR")) << all_messages(bag.report);
  EXPECT_TRUE(mentions(bag.report, "message 7", "field 'header.frame_id'")) << all_messages(bag.report);
  EXPECT_TRUE(mentions(bag.report, "topic '/fix' (sensor_msgs/msg/NavSatFix) message 0", "shorter than the 4-byte CDR"))
      << all_messages(bag.report);
  const Dataset ds = ros2_to_dataset(bag);
  EXPECT_EQ(ds.imu.size(), 7u);
  EXPECT_TRUE(ds.gnss.empty());
}

TEST(Ros2Bag, UnknownTypesAndOtherFormatsAreSkippedAndReported) {
  const fs::path d = temp_dir("unknown");
  const std::string file = (d / "u.db3").string();
  {
    BagWriter w(file);
    const int imu = w.topic("/imu", "sensor_msgs/msg/Imu");
    const int js = w.topic("/imu_json", "sensor_msgs/msg/Imu", "json");
    const int tf = w.topic("/tf", "tf2_msgs/msg/TFMessage");
    for (int k = 0; k < 5; ++k) {
      w.write(imu, ns(k, kBase), imu_cdr(stamp(k, kBase), Vector3d::Zero(), Vector3d(0, 0, 9.8)));
      w.write(js, ns(k, kBase), "{}");
      w.write(tf, ns(k, kBase), "tf");
    }
  }
  const RosBag bag = read_ros2_bag(file);
  EXPECT_EQ(bag.report.skipped_topics, 1u);
  EXPECT_EQ(bag.report.other_messages, 10u);
  EXPECT_EQ(bag.report.decoded, 5u);
  EXPECT_TRUE(mentions(bag.report, "topic '/imu_json' (sensor_msgs/msg/Imu): serialization format 'json', not cdr"));
  RosConversion c;
  (void)ros2_to_dataset(bag, {}, &c);
  EXPECT_EQ(c.imu_topic, "/imu");
  ASSERT_EQ(c.unused_topics.size(), 2u);
  EXPECT_EQ(c.unused_topics[0], "/imu_json (sensor_msgs/msg/Imu, 5 messages): not chosen");
  EXPECT_EQ(c.unused_topics[1], "/tf (tf2_msgs/msg/TFMessage, 5 messages)");
}

TEST(Ros2Bag, ABagDirectoryOfTwoFilesIsReadInOrder) {
  const fs::path d = temp_dir("split");
  for (int f = 0; f < 2; ++f) {
    BagWriter w((d / ("split_" + std::to_string(f) + ".db3")).string());
    const int imu = w.topic("/imu", "sensor_msgs/msg/Imu");
    for (int k = 0; k < 50; ++k) {
      const double t = 0.01 * (50 * f + k);
      w.write(imu, ns(t, kBase), imu_cdr(stamp(t, kBase), Vector3d(f, 0, 0), Vector3d(0, 0, 9.8)));
    }
  }
  write_bag_metadata(d, {"split_0.db3", "split_1.db3"});
  const OpenedInput in = open_input(d.string());
  EXPECT_EQ(in.type, LogType::ros2_bag);
  EXPECT_EQ(in.ros2.report.files, 2u);
  ASSERT_EQ(in.ros2.files.size(), 2u);
  EXPECT_EQ(fs::path(in.ros2.files[1]).filename(), "split_1.db3");
  ASSERT_EQ(in.dataset.imu.size(), 100u);
  EXPECT_EQ(in.ros2.topic("/imu")->imu[60].index, 60u);  // indices run on over the files
  for (std::size_t i = 1; i < in.dataset.imu.size(); ++i) EXPECT_GT(in.dataset.imu[i].t, in.dataset.imu[i - 1].t);
  EXPECT_EQ(in.dataset.imu[49].w_s.x(), 0.0);
  EXPECT_EQ(in.dataset.imu[50].w_s.x(), 1.0);
  EXPECT_EQ(in.ros2_conversion.out_of_order, 0u);

  // Older rosbag2 lists the paths with the bag's name in front; without metadata.yaml the
  // .db3 files are taken in the order of their split number.
  write_bag_metadata(d, {"split/split_0.db3", "split/split_1.db3"});
  EXPECT_EQ(read_ros2_bag(d.string()).report.files, 2u);
  fs::remove(d / "metadata.yaml");
  EXPECT_EQ(read_ros2_bag(d.string()).topic("/imu")->imu.size(), 100u);
  // A listed file that is missing is an error naming metadata.yaml.
  write_bag_metadata(d, {"split_0.db3", "split_2.db3"});
  EXPECT_INPUT_ERROR(read_ros2_bag(d.string()), "metadata.yaml", "relative_file_paths lists 'split_2.db3'");
}

TEST(Ros2Bag, ZeroStampsFallBackToTheReceiveTimeAndMisorderIsSorted) {
  const fs::path d = temp_dir("stamps");
  const std::string file = (d / "s.db3").string();
  {
    BagWriter w(file);
    const int imu = w.topic("/imu", "sensor_msgs/msg/Imu");
    const int ned = w.topic("/imu_ned", "sensor_msgs/msg/Imu");
    for (int k = 0; k < 10; ++k) {
      const double t = 0.01 * k;
      const Stamp at = k == 4 ? Stamp{} : stamp(k == 6 ? t + 0.015 : t, kBase);  // k = 6 stamped after k = 7
      w.write(imu, ns(t + 0.003, kBase), imu_cdr(at, Vector3d::Zero(), Vector3d(0, 0, 9.8)));
      if (k < 3) w.write(ned, ns(t, kBase), imu_cdr(stamp(t, kBase), Vector3d(0, 0, 0.2), Vector3d(0, 0, -9.8), "imu_link_ned"));
    }
  }
  RosConversion c;
  const Dataset ds = ros2_to_dataset(read_ros2_bag(file), {}, &c);
  ASSERT_EQ(ds.imu.size(), 10u);
  EXPECT_EQ(c.receive_time_used, 1u);
  EXPECT_NEAR(ds.imu[4].t, kT0 + 0.043, 1e-6);
  EXPECT_EQ(c.out_of_order, 1u);
  EXPECT_NEAR(ds.imu[6].t, kT0 + 0.07, 1e-6);
  EXPECT_NEAR(ds.imu[7].t, kT0 + 0.075, 1e-6);
  bool said = false;
  for (const auto& w : ds.warnings) said = said || w.find("1 message with a zero header stamp: the receive time used") != std::string::npos;
  EXPECT_TRUE(said);

  // A frame named *_ned is FRD already (REP-145): not flipped.
  RosOptions o;
  o.topics["imu"] = "/imu_ned";
  const Dataset n = ros2_to_dataset(read_ros2_bag(file), o, &c);
  EXPECT_TRUE(c.imu_ned);
  EXPECT_EQ(n.imu[0].f_s, Vector3d(0, 0, -9.8));
  EXPECT_EQ(n.imu[0].w_s, Vector3d(0, 0, 0.2));
}

TEST(Ros2Bag, TopicsChosenByTypeAndOverridable) {
  const fs::path d = temp_dir("choice");
  const std::string file = (d / "c.db3").string();
  {
    BagWriter w(file);
    const int a = w.topic("/imu/raw", "sensor_msgs/msg/Imu");
    const int b = w.topic("/imu/data", "sensor_msgs/msg/Imu");
    const int m1 = w.topic("/mag/raw", "sensor_msgs/msg/MagneticField");
    const int m2 = w.topic("/mag/calibrated", "sensor_msgs/msg/MagneticField");
    const int g1 = w.topic("/fix", "sensor_msgs/msg/NavSatFix");
    const int g2 = w.topic("/fix/nofix", "sensor_msgs/msg/NavSatFix");
    for (int k = 0; k < 40; ++k) {
      const double t = 0.01 * k;
      if (k % 2 == 0) w.write(a, ns(t, kBase), imu_cdr(stamp(t, kBase), Vector3d(1, 0, 0), Vector3d(0, 0, 9.8)));
      w.write(b, ns(t, kBase), imu_cdr(stamp(t, kBase), Vector3d(2, 0, 0), Vector3d(0, 0, 9.8)));
      w.write(m1, ns(t, kBase), mag_cdr(stamp(t, kBase), Vector3d(200e-6, 0, 400e-6)));  // 447 uT: not the Earth's field
      w.write(m2, ns(t, kBase), mag_cdr(stamp(t, kBase), Vector3d(20e-6, 0, 40e-6)));
      if (k % 10 == 0) {
        w.write(g1, ns(t, kBase), navsatfix_cdr(stamp(t, kBase), 50, 14, 300, 1, 1, 1, 0));
        w.write(g2, ns(t, kBase), navsatfix_cdr(stamp(t, kBase), 50, 14, 300, 1, 1, -1));
        w.write(g2, ns(t + 0.001, kBase), navsatfix_cdr(stamp(t + 0.001, kBase), 50, 14, 300, 1, 1, -1));
      }
    }
  }
  const RosBag bag = read_ros2_bag(file);
  RosConversion c;
  Dataset ds = ros2_to_dataset(bag, {}, &c);
  EXPECT_EQ(c.imu_topic, "/imu/data");  // the most messages
  EXPECT_EQ(c.mag_topic, "/mag/calibrated");  // the Earth's field
  EXPECT_EQ(c.gnss_topic, "/fix");  // the most fixes (the other has more messages, none a fix)
  ASSERT_EQ(ds.gnss.size(), 4u);
  EXPECT_EQ(ds.gnss[0].fix, 4);  // SBAS
  EXPECT_TRUE(std::isnan(ds.gnss[0].h_acc_m));  // covariance type unknown
  std::string cands;
  for (const auto& s : c.candidates) cands += s + "\n";
  EXPECT_NE(cands.find("imu /imu/data: 40 messages (taken)"), std::string::npos) << cands;
  EXPECT_NE(cands.find("imu /imu/raw: 20 messages\n"), std::string::npos) << cands;
  EXPECT_NE(cands.find("magnetometer /mag/raw: 40 samples, median |m| 447.2 uT"), std::string::npos) << cands;
  EXPECT_NE(cands.find("magnetometer /mag/calibrated: 40 samples, median |m| 44.7 uT, spread 0.0 % (taken)"), std::string::npos) << cands;

  RosOptions o;
  o.topics = {{"imu", "/imu/raw"}, {"mag", "/mag/raw"}, {"gnss", "/fix/nofix"}};
  ds = ros2_to_dataset(bag, o, &c);
  EXPECT_EQ(c.imu_topic, "/imu/raw");
  EXPECT_EQ(ds.imu.size(), 20u);
  EXPECT_EQ(c.mag_topic, "/mag/raw");
  EXPECT_EQ(c.gnss_topic, "/fix/nofix");
  EXPECT_TRUE(ds.gnss.empty());
  EXPECT_EQ(c.gnss_no_fix, 8u);
  bool warned = false;
  for (const auto& w : ds.warnings) warned = warned || w.find("outside the Earth's 22-67 uT") != std::string::npos;
  EXPECT_TRUE(warned);

  o.topics = {{"imu", "/nothere"}};
  EXPECT_INPUT_ERROR(ros2_to_dataset(bag, o), "c.db3", "topic '/nothere' (given for imu) is not in the bag");
  o.topics = {{"imu", "/fix"}};
  EXPECT_INPUT_ERROR(ros2_to_dataset(bag, o), "c.db3", "is a sensor_msgs/msg/NavSatFix, not a sensor_msgs/msg/Imu");
}

TEST(Ros2Bag, ErrorsNameTheFile) {
  const fs::path d = temp_dir("errors");
  const fs::path junk = d / "junk.db3";
  write_file_atomic(junk.string(), "not a database at all, just text that is long enough");
  EXPECT_INPUT_ERROR(read_ros2_bag(junk.string()), "junk.db3", "not an SQLite 3 database");
  const fs::path other = d / "other.db3";
  {
    sqlite3* db = nullptr;
    sqlite3_open(other.string().c_str(), &db);
    sqlite3_exec(db, "CREATE TABLE things(a INTEGER);", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  EXPECT_INPUT_ERROR(read_ros2_bag(other.string()), "other.db3", "not a rosbag2 bag: it has no 'topics' and 'messages' tables (tables: things)");
  const fs::path noimu = d / "noimu.db3";
  {
    BagWriter w(noimu.string());
    const int f = w.topic("/fix", "sensor_msgs/msg/NavSatFix");
    w.write(f, 1, navsatfix_cdr(stamp(1), 50, 14, 300, 1, 1));
  }
  EXPECT_INPUT_ERROR(ros2_to_dataset(read_ros2_bag(noimu.string())), "noimu.db3",
                     "no IMU topic: no topic of type sensor_msgs/msg/Imu (topics: /fix (sensor_msgs/msg/NavSatFix))");
  EXPECT_INPUT_ERROR(open_input(noimu.string()), "noimu.db3", "no IMU topic");

  const fs::path mcap = temp_dir("mcap");
  write_bag_metadata(mcap, {"mcap_0.mcap"}, "mcap");
  write_file_atomic((mcap / "mcap_0.mcap").string(), "\x89MCAP0\r\n");
  EXPECT_TRUE(is_ros2_bag_dir(mcap.string()));
  EXPECT_INPUT_ERROR(open_input(mcap.string()), "metadata.yaml", "storage_identifier 'mcap': only sqlite3 (.db3) bags are read");
  const fs::path zstd = temp_dir("zstd");
  write_bag_metadata(zstd, {"zstd_0.db3.zstd"}, "sqlite3", "zstd");
  EXPECT_INPUT_ERROR(read_ros2_bag(zstd.string()), "metadata.yaml", "compression_format 'zstd'");
}

TEST(Ros2Bag, OpenInputTakesADb3FileAndForcedType) {
  const fs::path d = temp_dir("open");
  const std::string file = (d / "drive.db3").string();
  write_small_bag(file);
  const OpenedInput in = open_input(file);
  EXPECT_EQ(in.type, LogType::ros2_bag);
  EXPECT_EQ(in.dataset.imu.size(), 200u);
  EXPECT_EQ(in.dataset.info.name, "drive");
  InputOptions o;
  o.take = InputTake::device_log;
  o.type = LogType::ros2_bag;
  o.make_dataset = false;
  const OpenedInput dec = open_input(file, o);
  EXPECT_EQ(dec.type, LogType::ros2_bag);
  EXPECT_TRUE(dec.dataset.imu.empty());
  EXPECT_EQ(dec.ros2.report.decoded, 304u);  // 200 IMU, 100 magnetometer, 2 fixes, 2 odometry
}

// An Odometry that stands still while the fixes scatter about it: its heading against the GNSS
// cannot be found, so it is not placed, and the reason is listed with the unused topic.
TEST(Ros2Bag, AnOdometryTooShortForItsHeadingIsNotPlaced) {
  const fs::path d = temp_dir("odom_still");
  const std::string file = (d / "still_0.db3").string();
  {
    BagWriter w(file);
    const int imu = w.topic("/imu/data", "sensor_msgs/msg/Imu");
    const int fix = w.topic("/fix", "sensor_msgs/msg/NavSatFix");
    const int odom = w.topic("/odom", "nav_msgs/msg/Odometry");
    for (int k = 0; k <= 3000; ++k) {
      const double t = 0.01 * k;
      w.write(imu, ns(t, kBase), imu_cdr(stamp(t, kBase), Vector3d::Zero(), Vector3d(0, 0, 9.81)));
      if (k % 10 == 0) w.write(odom, ns(t, kBase), odometry_cdr(stamp(t, kBase), Vector3d(0.01 * std::sin(t), 0, 0)));
      if (k % 100 == 0)  // +-1 m about the point, 1 m accuracy
        w.write(fix, ns(t, kBase), navsatfix_cdr(stamp(t, kBase), 50.1 + 9e-6 * std::sin(1.7 * k), 14.4 + 1.4e-5 * std::cos(2.3 * k),
                                                 300, 1.0, 4.0));
    }
  }
  RosConversion c;
  const Dataset ds = ros2_to_dataset(read_ros2_bag(file), {}, &c);
  EXPECT_TRUE(ds.truth.empty());
  EXPECT_TRUE(c.reference_topic.empty());
  ASSERT_EQ(c.unused_topics.size(), 1u);
  EXPECT_NE(c.unused_topics[0].find("not used as the reference: its track spans 0.0 m RMS about its middle: too short to give its "
                                    "heading to 1 deg against 31 GNSS fixes"), std::string::npos)
      << c.unused_topics[0];
  // Named, a type other than Odometry is an error naming both.
  RosOptions o;
  o.topics["reference"] = "/fix";
  EXPECT_NE(error_of([&] { ros2_to_dataset(read_ros2_bag(file), o); }).find("topic '/fix' (given for reference) is a sensor_msgs/msg/NavSatFix, not a nav_msgs/msg/Odometry"),
            std::string::npos);
}
