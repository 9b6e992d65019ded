// The fuzz entry points: one function per target, each taking a byte buffer. The libFuzzer
// targets (fuzz_*.cpp) call them, and tests/io/fuzz_regressions.cpp replays saved inputs
// through them without libFuzzer. Besides "no crash, no sanitizer report", each checks an
// invariant and traps when it breaks:
//   imunav_bin  .BIN -> logger CSV text -> parse again gives the same records without problems;
//               the dataset texts of the converted dataset can be written.
//   ubx / nmea  every decoded row is a valid contract gnss row (the written gnss.csv reads back).
//   ulog        parse_ulog and ulog_to_dataset throw nothing but InputError; the dataset's streams
//               are strictly increasing in time and its texts can be written.
//   phone       the input split at 0x1E bytes into the files of a Sensor Logger export (Gyroscope,
//               TotalAcceleration, Magnetometer, Location, Metadata, Accelerometer, Gravity; an empty
//               part: no such file): parse_phone_export and phone_to_dataset throw nothing but
//               InputError; the streams are strictly increasing, the values finite, the texts written.
//   ros2        CDR messages framed as [topic byte][uint16 LE length][bytes] into a bag of an Imu,
//               a MagneticField, a NavSatFix and an Odometry topic (the reference placed on the
//               fixes when it fits): decoding throws nothing but CdrError (each
//               counted as a bad message, naming its topic and index), ros2_to_dataset nothing
//               but InputError; the dataset's streams are strictly increasing and its texts can
//               be written.
//   csv         parse_csv and the logger-CSV reader throw nothing but InputError.
//   config      JSON text -> config_from_json throws nothing but InputError.
#pragma once

#include <imunav/io/config_loader.hpp>
#include <imunav/io/csv.hpp>
#include <imunav/io/dataset_writer.hpp>
#include <imunav/base/error.hpp>
#include <imunav/io/imunav_log.hpp>
#include <imunav/io/nmea.hpp>
#include <imunav/io/phone_dataset.hpp>
#include <imunav/io/ros2_bag.hpp>
#include <imunav/io/ros2_dataset.hpp>
#include <imunav/io/ubx.hpp>
#include <imunav/io/ulog.hpp>
#include <imunav/io/ulog_dataset.hpp>

#include <imunav/base/strict_json.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <algorithm>
#include <map>
#include <string>
#include <string_view>

namespace imunav::fuzz {

inline void check(bool ok) {
  if (!ok) __builtin_trap();
}

inline std::string_view view(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// A gnss.csv text must read back with the contract's column rules (InputError is a bug here).
inline void check_gnss_rows(const std::vector<imunav::GnssSample>& rows) {
  const std::string text = io::gnss_csv_text(rows);
  const io::CsvTable t = io::parse_csv(text, "gnss.csv", {"t", "lat", "lon", "alt"},
                                       {"h_acc", "v_acc", "vn", "ve", "vd", "s_acc", "fix"});
  check(t.rows() == rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    check(rows[i].lat_deg >= -90 && rows[i].lat_deg <= 90 && rows[i].lon_deg >= -180 && rows[i].lon_deg <= 180);
    check(i == 0 || rows[i].t > rows[i - 1].t);
    check(t.col("t")[i] == rows[i].t && t.col("lat")[i] == rows[i].lat_deg);
  }
}

// A decoded recording: two IMU samples or more, every stream strictly increasing in time, and
// every text of it can be written.
inline int check_dataset(const imunav::Dataset& ds) {
  check(ds.imu.size() >= 2);
  for (std::size_t i = 1; i < ds.imu.size(); ++i) check(ds.imu[i].t > ds.imu[i - 1].t);
  for (std::size_t i = 1; i < ds.mag.size(); ++i) check(ds.mag[i].t > ds.mag[i - 1].t);
  for (std::size_t i = 1; i < ds.truth.size(); ++i) check(ds.truth[i].t > ds.truth[i - 1].t);
  (void)io::imu_csv_text(ds.imu);
  (void)io::mag_csv_text(ds.mag);
  check_gnss_rows(ds.gnss);
  (void)io::truth_csv_text(ds.truth);
  (void)io::dataset_json_text(ds.info);
  return 0;
}

inline int imunav_bin(const std::uint8_t* data, std::size_t size) {
  io::ImunavLog log;
  try {
    log = io::parse_imunav_bin(view(data, size), "fuzz.BIN");
  } catch (const imunav::InputError&) {
    return 0;  // empty input
  }
  check(log.records.size() <= size / io::kImunavRecordSize);
  const std::string text = io::imunav_csv_text(log);
  const io::ImunavLog back = io::parse_imunav_csv(text, "fuzz.csv");
  check(back.report.problems == 0);
  check(back.records.size() == log.records.size());
  for (std::size_t i = 0; i < log.records.size(); ++i) check(io::same_imunav_record(log.records[i], back.records[i]));
  for (const io::ImunavImu imu : {io::ImunavImu::adis, io::ImunavImu::mpu}) {
    io::ImunavOptions opt;
    opt.imu = imu;
    const imunav::Dataset ds = io::imunav_to_dataset(log, opt);
    for (std::size_t i = 1; i < ds.imu.size(); ++i) check(ds.imu[i].t > ds.imu[i - 1].t);
    (void)io::imu_csv_text(ds.imu);
    (void)io::mag_csv_text(ds.mag);
    check_gnss_rows(ds.gnss);
    (void)io::dataset_json_text(ds.info);
  }
  return 0;
}

inline int ubx(const std::uint8_t* data, std::size_t size) {
  io::UbxLog log;
  try {
    log = io::parse_ubx(view(data, size), "fuzz.ubx");
  } catch (const imunav::InputError&) {
    return 0;
  }
  io::DecodeReport rep;
  check_gnss_rows(io::ubx_to_gnss(log, rep));
  if (!log.nmea.empty()) check_gnss_rows(io::nmea_to_gnss(io::parse_nmea(log.nmea, "fuzz.nmea")).rows);
  return 0;
}

inline int ulog(const std::uint8_t* data, std::size_t size) {
  io::UlogLog log;
  try {
    log = io::parse_ulog(std::string(view(data, size)), "fuzz.ulg");
  } catch (const imunav::InputError&) {
    return 0;  // not a ULog, unknown incompatible flags, nothing after the header
  }
  check(log.report.data_messages <= size / 5);
  imunav::Dataset ds;
  try {
    ds = io::ulog_to_dataset(log);
  } catch (const imunav::InputError&) {
    return 0;  // no IMU topic
  }
  return check_dataset(ds);
}

inline int phone(const std::uint8_t* data, std::size_t size) {
  static const char* const names[] = {"Gyroscope.csv", "TotalAcceleration.csv", "Magnetometer.csv", "Location.csv",
                                      "Metadata.csv",  "Accelerometer.csv",     "Gravity.csv"};
  std::map<std::string, std::string> files;
  const std::string_view text = view(data, size);
  std::size_t pos = 0;
  for (const char* name : names) {
    if (pos > text.size()) break;
    const std::size_t end = std::min(text.find('\x1e', pos), text.size());
    if (end > pos) files[name] = std::string(text.substr(pos, end - pos));
    pos = end + 1;
  }
  imunav::Dataset ds;
  try {
    ds = io::phone_to_dataset(io::parse_phone_export(files, "fuzz"));
  } catch (const imunav::InputError&) {
    return 0;  // not an export, a bad cell, no overlap of the gyroscope and the accelerometer
  }
  for (const imunav::ImuSample& x : ds.imu) check(x.f_s.allFinite() && x.w_s.allFinite());
  return check_dataset(ds);
}

inline int ros2(const std::uint8_t* data, std::size_t size) {
  const std::string_view in = view(data, size);
  // Each decoder on the whole input: a CdrError or a message, nothing else.
  try {
    (void)io::decode_ros_imu(in);
  } catch (const io::CdrError&) {
  }
  try {
    (void)io::decode_ros_magnetic_field(in);
  } catch (const io::CdrError&) {
  }
  try {
    (void)io::decode_ros_nav_sat_fix(in);
  } catch (const io::CdrError&) {
  }
  try {
    (void)io::decode_ros_odometry(in);
  } catch (const io::CdrError&) {
  }
  io::RosBag bag;
  bag.path = "fuzz.db3";
  const char* types[] = {"sensor_msgs/msg/Imu", "sensor_msgs/msg/MagneticField", "sensor_msgs/msg/NavSatFix",
                         "nav_msgs/msg/Odometry"};
  const char* names[] = {"/imu", "/mag", "/fix", "/odom"};
  for (int k = 0; k < 4; ++k) {
    io::RosTopic t;
    t.name = names[k];
    t.type = types[k];
    t.serialization_format = "cdr";
    t.kind = io::ros_type_of(t.type);
    bag.topics.push_back(t);
  }
  std::size_t at = 0, n = 0;
  while (at + 3 <= size) {
    const std::size_t topic = data[at] % 4;
    const std::size_t len = std::min<std::size_t>(data[at + 1] | (data[at + 2] << 8), size - at - 3);
    io::add_ros2_message(bag, topic, 1000000000LL * static_cast<long long>(n), in.substr(at + 3, len), "fuzz.db3");
    ++bag.topics[topic].messages;
    at += 3 + len;
    ++n;
  }
  check(bag.report.decoded + bag.report.bad_messages == n);
  check(bag.report.bad_messages == 0 || !bag.report.messages.empty());
  imunav::Dataset ds;
  try {
    ds = io::ros2_to_dataset(bag);
  } catch (const imunav::InputError&) {
    return 0;  // fewer than two usable IMU samples
  }
  return check_dataset(ds);
}

inline int nmea(const std::uint8_t* data, std::size_t size) {
  for (const bool lax : {false, true}) {
    io::NmeaOptions opt;
    opt.allow_missing_checksum = lax;
    try {
      const io::NmeaLog log = io::parse_nmea(view(data, size), "fuzz.nmea", opt);
      check_gnss_rows(io::nmea_to_gnss(log, opt).rows);
    } catch (const imunav::InputError&) {
      check(size == 0);
    }
  }
  return 0;
}

inline int csv(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = view(data, size);
  try {
    (void)io::parse_csv(text, "fuzz.csv", {"t", "lat", "lon", "alt"}, {"h_acc", "v_acc", "vn", "ve", "vd", "s_acc", "fix"});
  } catch (const imunav::InputError&) {
  }
  io::CsvOptions lax;
  lax.required_must_have_values = false;
  try {
    (void)io::parse_csv(text, "fuzz.csv", {"t"}, {"ax", "ay", "az"}, lax);
  } catch (const imunav::InputError&) {
  }
  try {
    const io::ImunavLog log = io::parse_imunav_csv(text, "fuzz.csv");
    check(io::parse_imunav_csv(io::imunav_csv_text(log), "again.csv").records.size() == log.records.size());
  } catch (const imunav::InputError&) {
  }
  return 0;
}

inline int config(const std::uint8_t* data, std::size_t size) {
  try {
    const nlohmann::json j = strict_json::parse_json_text(std::string(view(data, size)), "fuzz.json");
    (void)io::config_from_json(j, "fuzz.json");
  } catch (const imunav::InputError&) {
  }
  return 0;
}

}  // namespace imunav::fuzz
