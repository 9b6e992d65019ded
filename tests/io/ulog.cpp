// PX4 ULog: logs written here from the specification (tests/support/ulog_writer.hpp) read back,
// the format's features (nested types, arrays, trailing padding, multi-instance topics, info and
// parameters, logged strings), the problems of real logs (a truncated tail, dropouts, appended
// data, unknown messages, garbage with a sync message after it, bad sizes), the errors (magic,
// incompatible flags, no IMU topic), the mapping to a dataset (units, instance choice, truth not
// independent) and a round trip of simulated sensor data.
#include <gtest/gtest.h>

#include "support/input_error.hpp"
#include "support/logs_and_cli.hpp"
#include "support/ulog_writer.hpp"

#include <imunav/base/files.hpp>
#include <imunav/io/dataset_reader.hpp>
#include <imunav/io/dataset_writer.hpp>
#include <imunav/io/log_type.hpp>
#include <imunav/io/open_input.hpp>
#include <imunav/io/ulog.hpp>
#include <imunav/io/ulog_dataset.hpp>
#include <imunav/sim/scenario.hpp>
#include <imunav/sim/simulate.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

namespace fs = std::filesystem;
using namespace imunav;
using namespace imunav::io;
using namespace imunav::test;
using Eigen::Vector3d;

namespace {

const std::string kShort = std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/car-drive-short.json";

// car-drive-short with a magnetometer, the first `seconds` of it.
const Dataset& simulated() {
  static const Dataset ds = [] {
    nlohmann::json j = nlohmann::json::parse(read_file(kShort));
    j["mag"] = {{"preset", "lsm303agr"}, {"rate_hz", 50}};
    j["sensor_to_body"] = {{"rpy_deg", {0, 0, 90}}};  // the writer rotates to FRD: tested below
    const sim::Scenario sc = sim::scenario_from_json(j, kShort, sim::scenario_preset_dirs(kShort));
    return sim::simulate(sc, 3);
  }();
  return ds;
}

// A log of IMU samples at 100 Hz from t = 1 s, two magnetometers, no GNSS.
UlogWriter small_log(int imu_samples = 20) {
  UlogWriter w;
  px4_formats(w);
  w.add_logged(kImuId, 0, "sensor_combined");
  w.add_logged(kMag0Id, 0, "sensor_mag");
  w.add_logged(kMag1Id, 1, "sensor_mag");
  for (int k = 0; k < imu_samples; ++k) {
    const std::uint64_t us = 1000000 + 10000 * static_cast<std::uint64_t>(k);
    w.data(kImuId, sensor_combined(us, Vector3d(0.1, 0.2, -9.8), Vector3d(0.01, -0.02, 0.03)));
    if (k % 2 == 0) {
      w.data(kMag0Id, sensor_mag(us, Vector3d(2.0, 0.1, 4.0)));  // 447 uT: not the Earth's field
      w.data(kMag1Id, sensor_mag(us, Vector3d(0.2, 0.01, 0.43)));  // 47 uT
    }
  }
  return w;
}

fs::path temp_file(const std::string& name, const std::string& bytes) {
  const fs::path p = fs::temp_directory_path() / ("imunav_test_ulog_" + name);
  write_file_atomic(p.string(), bytes);
  return p;
}

}  // namespace

TEST(Ulog, DetectedByItsMagicAndByTheExtension) {
  const std::string bytes = small_log().bytes;
  EXPECT_TRUE(looks_like_ulog(bytes));
  EXPECT_EQ(detect_log_type(bytes, "x.dat"), LogType::ulog);
  EXPECT_EQ(detect_log_type("garbage", "flight.ULG"), LogType::ulog);  // the reader then names the missing magic
  EXPECT_EQ(log_type_from_option("ulog"), LogType::ulog);
  EXPECT_STREQ(log_type_name(LogType::ulog), "PX4 ULog");
}

TEST(Ulog, FormatsSubscriptionsAndData) {
  UlogWriter w(123456);
  w.info("char[3] sys_name", "PX4");
  w.info("int32_t time_ref_utc", Packer().put(std::int32_t{-3600}).b);
  w.parameter("EKF2_MAG_TYPE", 1.0f);
  w.message('M', std::string("\x00\x0A", 2) + "char[1] xy" + "z");  // a multi-info message: read, not used
  // A nested type used before it is defined, an array of it, and trailing padding.
  w.format("wrapper:uint64_t timestamp;vec[2] v;int16_t[3] k;uint8_t[5] _padding0;");
  w.format("vec:float x;double y;");
  w.add_logged(7, 0, "wrapper");
  w.add_logged(9, 3, "wrapper");
  Packer p;
  p.put(std::uint64_t{5000}).put(1.5f).put(2.25).put(-1.0f).put(-2.5).put(std::int16_t{-7}).put(std::int16_t{8}).put(std::int16_t{9});
  w.data(7, p.b);                          // the padding is not logged
  w.data(9, p.b + std::string(5, '\0'));   // or logged: both are the format
  w.logging('6', 4000, "armed");
  const UlogLog log = parse_ulog(w.bytes, "nested.ulg");
  EXPECT_EQ(log.report.problems, 0u) << all_messages(log.report);
  EXPECT_EQ(log.version, 1);
  EXPECT_EQ(log.start_us, 123456u);
  EXPECT_EQ(log.info_text("sys_name"), "PX4");
  EXPECT_EQ(log.parameters.at("EKF2_MAG_TYPE"), 1.0);
  ASSERT_EQ(log.logged.size(), 1u);
  EXPECT_EQ(log.logged[0].text, "armed");
  EXPECT_EQ(log.logged[0].timestamp_us, 4000u);
  const int f = log.format_index.at("wrapper");
  EXPECT_EQ(log.formats[f].size, 8u + 2 * 12 + 6 + 5);
  EXPECT_EQ(log.formats[f].trailing_pad, 5u);
  const auto subs = log.topic("wrapper");
  ASSERT_EQ(subs.size(), 2u);
  EXPECT_EQ(subs[1]->multi_id, 3);
  for (const UlogSubscription* s : subs) {
    ASSERT_EQ(s->samples.size(), 1u);
    const UlogSample& x = s->samples[0];
    EXPECT_EQ(x.timestamp_us, 5000u);
    EXPECT_EQ(log.value(x, log.field(f, "k"), 2), 9.0);
    EXPECT_EQ(log.value(x, log.field(f, "k"), 0), -7.0);
    EXPECT_TRUE(std::isnan(log.value(x, log.field(f, "k"), 3)));  // past the array
  }
  const UlogField& v = log.formats[f].fields[1];
  EXPECT_EQ(v.array, 2u);
  EXPECT_EQ(v.size, 24u);
  const int vec = log.format_index.at("vec");
  EXPECT_EQ(log.formats[vec].fields[1].offset, 4u);  // packed: no alignment
  EXPECT_FALSE(log.field(f, "v").found());           // a nested field is not a value
  EXPECT_FALSE(log.field(f, "nope").found());
  EXPECT_EQ(log.report.by_type.at('D'), 2u);
  EXPECT_EQ(log.report.by_type.at('M'), 1u);
}

TEST(Ulog, ShortTimestampsAreUnwrapped) {
  UlogWriter w;
  w.format("t16:uint16_t timestamp;float x;");
  w.add_logged(0, 0, "t16");
  for (std::uint16_t t : {65000, 65500, 200, 900}) w.data(0, Packer().put(t).put(1.0f).b);
  const UlogLog log = parse_ulog(w.bytes, "t16.ulg");
  const auto& s = log.topic("t16").front()->samples;
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[2].timestamp_us, 65536u + 200u);
  EXPECT_EQ(s[3].timestamp_us, 65536u + 900u);
}

TEST(Ulog, TruncatedTailKeepsTheCompleteMessagesAndSaysWhere) {
  const UlogWriter w = small_log();
  const UlogLog full = parse_ulog(w.bytes, "full.ulg");
  const std::size_t last = full.subscriptions[0].samples.back().message_offset;  // the IMU message is last
  ASSERT_GT(last, 0u);
  for (std::size_t cut = last + 1; cut < w.bytes.size(); cut += 7) {
    SCOPED_TRACE(cut);
    const UlogLog log = parse_ulog(w.bytes.substr(0, cut), "cut.ulg");
    EXPECT_EQ(log.topic("sensor_combined").front()->samples.size(), 19u);
    EXPECT_EQ(log.report.truncated_at, last);
    EXPECT_EQ(log.report.truncated_bytes, cut - last);
    EXPECT_TRUE(mentions(log.report, "cut.ulg: byte " + std::to_string(last), "cut short by the end of the file"))
        << all_messages(log.report);
    const Dataset ds = ulog_to_dataset(log);
    EXPECT_EQ(ds.imu.size(), 19u);
  }
}

TEST(Ulog, DropoutsAreCountedAndTheGapWarned) {
  UlogWriter w;
  px4_formats(w);
  w.add_logged(0, 0, "sensor_combined");
  for (int k = 0; k < 100; ++k) {
    if (k >= 50 && k < 60) {  // lost
      if (k == 50) w.dropout(100);
      continue;
    }
    w.data(0, sensor_combined(1000000 + 10000 * static_cast<std::uint64_t>(k), Vector3d(0, 0, -9.8), Vector3d::Zero()));
  }
  const UlogLog log = parse_ulog(w.bytes, "drop.ulg");
  EXPECT_EQ(log.report.dropouts, 1u);
  EXPECT_EQ(log.report.dropout_ms, 100u);
  ASSERT_EQ(log.dropouts.size(), 1u);
  EXPECT_EQ(log.dropouts[0].after_us, 1490000u);
  UlogConversion c;
  const Dataset ds = ulog_to_dataset(log, {}, &c);
  EXPECT_EQ(ds.imu.size(), 90u);
  EXPECT_EQ(c.imu_gaps, 1u);
  EXPECT_NEAR(c.largest_imu_gap_s, 0.11, 1e-9);
  EXPECT_NEAR(c.largest_imu_gap_t, 1.49, 1e-9);
  std::string all;
  for (const auto& x : ds.warnings) all += x + "\n";
  EXPECT_NE(all.find("drop.ulg: 1 dropout of logged messages, 100 ms lost"), std::string::npos) << all;
  EXPECT_NE(all.find("1 gap in the IMU stream"), std::string::npos) << all;
}

TEST(Ulog, AppendedDataIsReadAfterACutMessage) {
  UlogWriter w = small_log(10);
  const std::size_t complete = w.bytes.size();
  w.data(kImuId, sensor_combined(2000000, Vector3d(0, 0, -9.8), Vector3d::Zero()));
  w.bytes.resize(w.bytes.size() - 5);  // the logger stopped inside this message
  w.start_appended();
  w.data(kImuId, sensor_combined(3000000, Vector3d(0, 0, -9.8), Vector3d::Zero()));
  const UlogLog log = parse_ulog(w.bytes, "app.ulg");
  EXPECT_EQ(log.report.appended_runs, 1u);
  EXPECT_EQ(log.report.truncated_at, complete);
  EXPECT_TRUE(mentions(log.report, "app.ulg: byte " + std::to_string(complete), "where appended data starts"))
      << all_messages(log.report);
  const auto& s = log.topic("sensor_combined").front()->samples;
  ASSERT_EQ(s.size(), 11u);
  EXPECT_EQ(s.back().timestamp_us, 3000000u);
}

TEST(Ulog, UnknownMessagesGarbageAndBadSizesAreSkippedAndReported) {
  UlogWriter w = small_log(4);
  w.message('X', "future");                 // unknown type: ignored, as the specification says
  const std::size_t bad_size = w.bytes.size();
  w.data(kImuId, "\x01\x02\x03");            // too short for sensor_combined
  const std::size_t unknown_id = w.bytes.size();
  w.data(42, "abc");                          // no subscription
  const std::size_t garbage = w.bytes.size();
  w.bytes += std::string("\xff\xff\x01garbage\x00\x11", 12);
  w.sync();
  w.data(kImuId, sensor_combined(1100000, Vector3d(0, 0, -9.8), Vector3d::Zero()));
  const UlogLog log = parse_ulog(w.bytes, "mixed.ulg");
  EXPECT_EQ(log.report.unknown_types, 1u);
  EXPECT_EQ(log.report.resyncs, 1u);
  EXPECT_EQ(log.report.garbage_bytes, 12u);
  EXPECT_EQ(log.report.sync_messages, 1u);
  EXPECT_TRUE(mentions(log.report, "message 'X': unknown message type"));
  EXPECT_TRUE(mentions(log.report, "byte " + std::to_string(bad_size), "'sensor_combined' data of 3 bytes"))
      << all_messages(log.report);
  EXPECT_TRUE(mentions(log.report, "byte " + std::to_string(unknown_id), "msg_id 42 has no subscription"));
  EXPECT_TRUE(mentions(log.report, "byte " + std::to_string(garbage), "framing lost"));
  EXPECT_EQ(log.topic("sensor_combined").front()->samples.size(), 5u);  // the one after the sync is kept
}

TEST(Ulog, BadFormatsSkipTheirTopics) {
  UlogWriter w;
  w.format("loop_a:uint64_t timestamp;loop_b b;");
  w.format("loop_b:loop_a a;");
  w.format("missing:uint64_t timestamp;nowhere n;");
  w.format("no_time:float x;");
  w.format("broken:uint64_t timestamp;float[x] y;");
  w.add_logged(0, 0, "loop_a");
  w.add_logged(1, 0, "missing");
  w.add_logged(2, 0, "no_time");
  w.add_logged(3, 0, "not_defined");
  w.data(0, std::string(8, '\0'));
  const UlogLog log = parse_ulog(w.bytes, "formats.ulg");
  EXPECT_TRUE(mentions(log.report, "circular nesting")) << all_messages(log.report);
  EXPECT_TRUE(mentions(log.report, "unknown type 'nowhere'"));
  EXPECT_TRUE(mentions(log.report, "'no_time'", "no scalar unsigned 'timestamp'"));
  EXPECT_TRUE(mentions(log.report, "'not_defined'", "no format of that name"));
  EXPECT_TRUE(mentions(log.report, "malformed field 'float[x] y'"));
  EXPECT_TRUE(log.topic("loop_a").empty());
  const std::string e = error_of([&] { ulog_to_dataset(log); });
  EXPECT_NE(e.find("formats.ulg: no IMU topic: neither sensor_combined nor sensor_gyro with sensor_accel is logged "
                   "(topics: loop_a, missing, no_time, not_defined)"),
            std::string::npos)
      << e;
}

TEST(Ulog, FileErrorsNameTheFileAndTheByte) {
  EXPECT_EQ(error_of([] { parse_ulog("ULog", "tiny.ulg"); }),
            "tiny.ulg: byte 0: 4 byte(s), shorter than the 16-byte ULog header");
  EXPECT_EQ(error_of([] { parse_ulog(std::string(64, 'x'), "x.ulg"); }),
            "x.ulg: byte 0: not a ULog file (the magic bytes 'ULog' 01 12 35 are missing)");
  UlogWriter w;
  w.bytes[w.flags_at + 3 + 8] = 0x02;  // an incompatible flag this reader does not know
  px4_formats(w);
  const std::string e = error_of([&] { parse_ulog(w.bytes, "new.ulg"); });
  EXPECT_NE(e.find("new.ulg: byte 16: flag bits: unknown incompatible flag bits set (02 00 00 00 00 00 00 00)"),
            std::string::npos)
      << e;
  EXPECT_EQ(error_of([] { parse_ulog(UlogWriter(0, false).bytes, "empty.ulg"); }),
            "empty.ulg: byte 16: no message after the header");
  // Through open_input: a .ulg of no IMU topic is bad input naming it.
  UlogWriter g;
  px4_formats(g);
  g.add_logged(0, 0, "sensor_gps");
  const fs::path p = temp_file("gps_only.ulg", g.bytes);
  const std::string o = error_of([&] { open_input(p.string()); });
  EXPECT_NE(o.find(p.string() + ": no IMU topic"), std::string::npos) << o;
}

TEST(Ulog, MagInstanceThatFitsTheEarthsFieldIsTaken) {
  UlogConversion c;
  const Dataset ds = ulog_to_dataset(parse_ulog(small_log().bytes, "mags.ulg"), {}, &c);
  EXPECT_EQ(c.mag_topic, "sensor_mag");
  EXPECT_EQ(c.mag_instance, 1);
  ASSERT_EQ(c.mag_candidates.size(), 2u);
  EXPECT_EQ(c.mag_candidates[0].find("sensor_mag 0: 10 samples, median |m| 447.3 uT"), 0u) << c.mag_candidates[0];
  EXPECT_NE(c.mag_candidates[1].find("(taken)"), std::string::npos) << c.mag_candidates[1];
  ASSERT_EQ(ds.mag.size(), 10u);
  EXPECT_NEAR(ds.mag[0].m_s.x(), 20.0, 1e-5);  // gauss x 100 = uT
  EXPECT_NEAR(ds.mag[0].m_s.z(), 43.0, 1e-5);
  EXPECT_EQ(c.unused_topics, std::vector<std::string>{"sensor_mag 0 (10 messages)"});
}

// vehicle_magnetometer (calibrated, body frame) is taken over sensor_mag (raw, board frame),
// and the raw one alone is taken with a warning that says what it is.
TEST(Ulog, CalibratedVehicleMagnetometerIsPreferred) {
  UlogWriter w = small_log(0);
  const std::uint16_t kVehicleMagId = 9;
  w.add_logged(kVehicleMagId, 0, "vehicle_magnetometer");
  for (int k = 0; k < 20; ++k) {
    const std::uint64_t us = 1000000 + 10000 * static_cast<std::uint64_t>(k);
    w.data(kImuId, sensor_combined(us, Vector3d(0.1, 0.2, -9.8), Vector3d(0.01, -0.02, 0.03)));
    w.data(kMag1Id, sensor_mag(us, Vector3d(0.3, 0.02, 0.4)));
    w.data(kVehicleMagId, vehicle_magnetometer(us, Vector3d(0.2, -0.01, 0.43)));
  }
  UlogConversion c;
  const Dataset ds = ulog_to_dataset(parse_ulog(w.bytes, "both.ulg"), {}, &c);
  EXPECT_EQ(c.mag_topic, "vehicle_magnetometer");
  ASSERT_EQ(ds.mag.size(), 20u);
  EXPECT_NEAR(ds.mag[0].m_s.y(), -1.0, 1e-5);
  for (const std::string& warning : ds.warnings) EXPECT_EQ(warning.find("sensor_mag"), std::string::npos) << warning;

  UlogConversion raw;
  const Dataset only_raw = ulog_to_dataset(parse_ulog(small_log().bytes, "raw.ulg"), {}, &raw);
  EXPECT_EQ(raw.mag_topic, "sensor_mag");
  bool warned = false;
  for (const std::string& warning : only_raw.warnings)
    warned |= warning.find("raw.ulg: no vehicle_magnetometer: the magnetometer is sensor_mag 1, uncalibrated") == 0;
  EXPECT_TRUE(warned);
}

TEST(Ulog, RawSensorsWhenSensorCombinedIsMissing) {
  UlogWriter w;
  const char* fmt = ":uint64_t timestamp;uint64_t timestamp_sample;uint32_t device_id;float x;float y;float z;float temperature;";
  w.format(std::string("sensor_accel") + fmt);
  w.format(std::string("sensor_gyro") + fmt);
  w.add_logged(0, 0, "sensor_accel");
  w.add_logged(1, 0, "sensor_gyro");
  for (int k = 0; k <= 10; ++k) {
    const std::uint64_t us = 2000000 + 4000 * static_cast<std::uint64_t>(k);
    w.data(0, Packer().put(us).put(us).put(std::uint32_t{1}).put(0.0f).put(static_cast<float>(k)).put(-9.8f).put(30.0f).b);
    w.data(1, Packer().put(us + 1000).put(us + 1000).put(std::uint32_t{2}).put(0.1f).put(0.2f).put(0.3f).put(30.0f).b);
  }
  UlogConversion c;
  const Dataset ds = ulog_to_dataset(parse_ulog(w.bytes, "raw.ulg"), {}, &c);
  EXPECT_EQ(c.imu_topic, "sensor_gyro + sensor_accel");
  ASSERT_EQ(ds.imu.size(), 10u);  // the last gyro sample is after the last accelerometer one
  EXPECT_NEAR(ds.imu[0].t, 2.001, 1e-12);
  EXPECT_NEAR(ds.imu[0].f_s.y(), 0.25, 1e-6);  // interpolated to the gyro's time
  EXPECT_NEAR(ds.imu[0].w_s.z(), 0.3, 1e-6);
  EXPECT_EQ(c.imu_dropped, 1u);
  ASSERT_FALSE(ds.warnings.empty());
  EXPECT_NE(ds.warnings[0].find("without PX4's calibration"), std::string::npos);
}

// Simulated samples -> ULog -> reader -> the same samples (float32 where PX4 logs float32).
TEST(Ulog, RoundTripOfSimulatedSensorData) {
  const Dataset& sim = simulated();
  const double boot = 12.5;
  for (const bool new_gps : {true, false}) {
    SCOPED_TRACE(new_gps ? "sensor_gps" : "vehicle_gps_position");
    const std::string bytes = ulog_from_dataset(sim, boot, new_gps);
    UlogConversion c;
    const UlogLog log = parse_ulog(bytes, "sim.ulg");
    EXPECT_EQ(log.report.problems, 0u) << all_messages(log.report);
    const Dataset ds = ulog_to_dataset(log, {}, &c);
    EXPECT_EQ(c.mag_instance, 1);
    EXPECT_TRUE(ds.info.R_body_sensor.isIdentity());
    const Eigen::Matrix3d& R = sim.info.R_body_sensor;
    ASSERT_EQ(ds.imu.size(), sim.imu.size());
    for (std::size_t i = 0; i < ds.imu.size(); ++i) {
      ASSERT_NEAR(ds.imu[i].t, sim.imu[i].t + boot, 1e-6);
      ASSERT_LT((ds.imu[i].f_s - R * sim.imu[i].f_s).norm(), 1e-5 * 20);
      ASSERT_LT((ds.imu[i].w_s - R * sim.imu[i].w_s).norm(), 1e-7 * 10);
    }
    ASSERT_EQ(ds.mag.size(), sim.mag.size());
    for (std::size_t i = 0; i < ds.mag.size(); ++i) ASSERT_LT((ds.mag[i].m_s - R * sim.mag[i].m_s).norm(), 1e-4);
    ASSERT_EQ(ds.gnss.size(), sim.gnss.size());
    for (std::size_t i = 0; i < ds.gnss.size(); ++i) {
      const GnssSample &a = ds.gnss[i], &b = sim.gnss[i];
      ASSERT_NEAR(a.t, b.t + boot, 1e-6);
      ASSERT_NEAR(a.lat_deg, b.lat_deg, new_gps ? 1e-12 : 6e-8);
      ASSERT_NEAR(a.lon_deg, b.lon_deg, new_gps ? 1e-12 : 6e-8);
      ASSERT_NEAR(a.alt_m, b.alt_m, new_gps ? 1e-9 : 6e-4);
      ASSERT_NEAR(a.h_acc_m, b.h_acc_m, 1e-6);
      ASSERT_NEAR(a.v_acc_m, b.v_acc_m, 1e-6);
      ASSERT_NEAR(a.s_acc_m_s, b.s_acc_m_s, 1e-6);
      ASSERT_LT((a.v_ned - b.v_ned).norm(), 1e-5);
      ASSERT_EQ(a.fix, 3);
    }
    EXPECT_EQ(ds.info.start_utc, "2025-06-01T09:30:01Z");  // the first fix is 1 s after the simulated start
    ASSERT_EQ(ds.truth.size(), sim.truth.size());
    for (std::size_t i = 0; i < ds.truth.size(); ++i) {
      ASSERT_NEAR(ds.truth[i].lat_deg, sim.truth[i].lat_deg, 1e-12);
      ASSERT_NEAR(ds.truth[i].alt_m, sim.truth[i].alt_m, 1e-3);
      ASSERT_LT((ds.truth[i].q_nb - sim.truth[i].q_nb).norm(), 1e-6);
    }
    EXPECT_FALSE(ds.info.truth_independent);
    EXPECT_EQ(ds.info.truth_source, "vehicle_global_position + vehicle_attitude: PX4's own EKF2 estimate from the same sensors");
    EXPECT_NE(ds.info.description.find("PX4 ULog sim.ulg (PX4 SITL_TEST)"), std::string::npos) << ds.info.description;
    EXPECT_EQ(c.gnss_no_fix + c.gnss_dropped + c.imu_dropped + c.mag_dropped + c.truth_dropped, 0u);
  }
}

TEST(Ulog, TruthNotIndependentSurvivesDatasetJson) {
  DatasetInfo info;
  info.truth_source = "vehicle_global_position";
  info.truth_independent = false;
  const std::string json = dataset_json_text(info);
  EXPECT_NE(json.find("\"truth_source\": \"vehicle_global_position\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"truth_independent\": false"), std::string::npos) << json;
  EXPECT_EQ(dataset_json_text(DatasetInfo{}).find("truth_"), std::string::npos);  // unchanged when not said
  const fs::path dir = fs::temp_directory_path() / "imunav_test_ulog_json";
  fs::remove_all(dir);
  Dataset ds;
  ds.info = info;
  ds.imu = {ImuSample{0, {0, 0, -9.8}, {0, 0, 0}}, ImuSample{1, {0, 0, -9.8}, {0, 0, 0}}};
  write_dataset(ds, dir.string());
  const Dataset back = read_dataset(dir.string());
  EXPECT_TRUE(back.warnings.empty());
  EXPECT_EQ(back.info.truth_source, "vehicle_global_position");
  EXPECT_FALSE(back.info.truth_independent);
  write_file_atomic((dir / "dataset.json").string(), R"({"truth_independent": "no"})");
  EXPECT_NE(error_of([&] { read_dataset(dir.string()); }).find("key 'truth_independent': expected true or false"),
            std::string::npos);
}

// Random corruption: every result is a log read with problems reported, or an InputError.
TEST(Ulog, RandomCorruptionGivesInputErrorsOrReports) {
  const std::string seed = small_log(40).bytes;
  std::mt19937 rng(7);
  std::size_t errors = 0;
  for (int k = 0; k < 3000; ++k) {
    std::string m = seed;
    for (int f = 0, n = 1 + static_cast<int>(rng() % 6); f < n; ++f) {
      const std::size_t at = rng() % m.size();
      switch (rng() % 3) {
        case 0: m[at] = static_cast<char>(rng()); break;
        case 1: m.erase(at, 1 + rng() % 16); break;
        default: m.insert(at, m.substr(rng() % m.size(), 1 + rng() % 16)); break;
      }
    }
    try {
      const UlogLog log = parse_ulog(m, "fuzz.ulg");
      const Dataset ds = ulog_to_dataset(log);
      for (std::size_t i = 1; i < ds.imu.size(); ++i) ASSERT_GT(ds.imu[i].t, ds.imu[i - 1].t);
      (void)imu_csv_text(ds.imu);
      (void)mag_csv_text(ds.mag);
    } catch (const InputError& e) {
      ++errors;
      ASSERT_EQ(std::string(e.what()).rfind("fuzz.ulg: ", 0), 0u) << e.what();
    }
  }
  EXPECT_GT(errors, 0u);
}

TEST(Ulog, DecodeCliWritesADatasetAndReportsWhatItSkipped) {
  UlogWriter w = small_log(30);
  w.message('X', "?");
  w.data(kImuId, sensor_combined(9000000, Vector3d::Zero(), Vector3d::Zero()));
  w.bytes.resize(w.bytes.size() - 3);
  const fs::path in = temp_file("cli.ulg", w.bytes);
  const fs::path out = fs::temp_directory_path() / "imunav_test_ulog_cli_ds";
  fs::remove_all(out);
  const fs::path log = fs::temp_directory_path() / "imunav_test_ulog_cli.log";
  ASSERT_EQ(run_cli("decode " + in.string() + " --dataset " + out.string(), log), 0) << read_file(log.string());
  const std::string text = read_file(log.string());
  EXPECT_NE(text.find(in.string() + ": PX4 ULog version 1, "), std::string::npos) << text;
  EXPECT_NE(text.find("skipped: 1 message(s) (1 of unknown type), 0 resync(s) over 0 garbage byte(s), 50 truncated byte(s) at byte "),
            std::string::npos) << text;
  EXPECT_NE(text.find("magnetometer: sensor_mag 1: 15 samples, median |m| 47.4 uT, spread 0.0 % (taken)"), std::string::npos) << text;
  EXPECT_NE(text.find("dataset: " + out.string() + " (imu.csv 30 rows, mag.csv 15 rows"), std::string::npos) << text;
  const Dataset ds = read_dataset(out.string());
  EXPECT_EQ(ds.imu.size(), 30u);
  EXPECT_EQ(run_cli("decode " + in.string() + " --out x.csv", log), 2) << read_file(log.string());
  EXPECT_NE(read_file(log.string()).find("a PX4 ULog has no logger CSV layout"), std::string::npos);
}
