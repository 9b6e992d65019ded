#include "log_input.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "imunav/base/rpy_and_dates.hpp"

namespace imunav::cli {
namespace {

void print_imunav(const io::OpenedInput& in) {
  const io::ImunavLog& log = in.imunav;
  std::size_t blocks[io::kImunavBlocks] = {};
  for (const auto& r : log.records)
    for (std::size_t b = 0; b < io::kImunavBlocks; ++b) blocks[b] += r.present[b] ? 1 : 0;
  const io::ImunavReport& rep = log.report;
  std::fprintf(stderr, "%s: %s, %zu records (blocks: adis %zu, mag %zu, mpu %zu, gnss %zu)\n", in.path.c_str(),
               io::log_type_name(in.type), log.records.size(), blocks[0], blocks[1], blocks[2], blocks[3]);
  std::fprintf(stderr,
               "  skipped: %zu bad record(s), %zu rejected block(s) (adis %zu, mag %zu, mpu %zu, gnss %zu), "
               "%zu garbage byte(s), %zu truncated byte(s) at the end\n",
               rep.bad_records, rep.rejected_total(), rep.rejected_blocks[0], rep.rejected_blocks[1],
               rep.rejected_blocks[2], rep.rejected_blocks[3], rep.garbage_bytes, rep.truncated_bytes);
  print_messages(rep);
}

void print_ubx(const io::OpenedInput& in) {
  const io::UbxReport& r = in.ubx.report;
  std::fprintf(stderr, "%s: UBX, %zu valid frames, %zu NAV-PVT -> %zu gnss rows (t = iTOW / 1000, GPS time of week)\n",
               in.path.c_str(), r.frames, r.nav_pvt, in.ubx_gnss.size());
  std::string skipped;
  for (const auto& [key, n] : r.skipped)
    skipped += (skipped.empty() ? "" : ", ") + io::ubx_message_name(static_cast<std::uint8_t>(key >> 8),
                                                                   static_cast<std::uint8_t>(key & 0xFF)) +
               " " + std::to_string(n);
  std::fprintf(stderr, "  skipped messages: %s\n", skipped.empty() ? "none" : skipped.c_str());
  if (r.nmea_sentences) std::fprintf(stderr, "  NMEA sentences between frames: %zu (skipped)\n", r.nmea_sentences);
  std::fprintf(stderr, "  problems: %zu bad checksum(s), %zu bad length(s), %zu truncated frame(s), %zu garbage byte(s), %zu epoch(s) dropped\n",
               r.bad_checksum, r.bad_length, r.truncated, r.garbage_bytes, in.ubx_dropped.problems);
  print_messages(r);
  print_messages(in.ubx_dropped);
}

void print_nmea(const io::OpenedInput& in, const io::NmeaOptions& opt) {
  const io::NmeaReport& r = in.nmea.report;
  const io::NmeaGnss& g = in.nmea_gnss;
  std::fprintf(stderr, "%s: NMEA 0183, %zu lines, %zu sentences used, %zu epochs -> %zu gnss rows\n", in.path.c_str(),
               r.lines, r.sentences, in.nmea.epochs.size(), g.rows.size());
  std::fprintf(stderr, "  t: %s; h_acc = HDOP * %.3g m\n", g.time_origin.c_str(), opt.uere_m);
  std::string skipped;
  for (const auto& [type, n] : r.skipped) skipped += (skipped.empty() ? "" : ", ") + type + " " + std::to_string(n);
  std::fprintf(stderr, "  skipped sentences: %s\n", skipped.empty() ? "none" : skipped.c_str());
  std::fprintf(stderr,
               "  problems: %zu bad checksum(s), %zu without checksum%s, %zu malformed, %zu not sentences, %zu untimed\n",
               r.bad_checksum, r.missing_checksum, opt.allow_missing_checksum ? " (accepted)" : " (rejected)", r.malformed,
               r.not_sentences, r.untimed);
  print_messages(r);
  for (const auto& w : g.warnings) std::fprintf(stderr, "  warning: %s\n", w.c_str());
}

void print_ulog(const io::OpenedInput& in) {
  const io::UlogLog& log = in.ulog;
  const io::UlogReport& r = log.report;
  std::string types;
  for (const auto& [t, n] : r.by_type) types += (types.empty() ? "" : ", ") + std::string(1, t) + " " + std::to_string(n);
  std::fprintf(stderr, "%s: PX4 ULog version %u, %zu messages (%s), %zu formats, %zu subscriptions, %zu data messages\n",
               in.path.c_str(), static_cast<unsigned>(log.version), r.messages, types.c_str(), log.formats.size(),
               log.subscriptions.size(), r.data_messages);
  std::fprintf(stderr,
               "  skipped: %zu message(s) (%zu of unknown type), %zu resync(s) over %zu garbage byte(s), "
               "%zu truncated byte(s)%s\n",
               r.skipped_messages, r.unknown_types, r.resyncs, r.garbage_bytes, r.truncated_bytes,
               r.truncated_at ? (" at byte " + std::to_string(r.truncated_at)).c_str() : "");
  std::fprintf(stderr, "  dropouts: %zu (%llu ms lost); appended data runs: %zu; logged strings: %zu\n", r.dropouts,
               static_cast<unsigned long long>(r.dropout_ms), r.appended_runs, log.logged.size());
  print_messages(r);
}

void print_ulog_conversion(const io::OpenedInput& in) {
  const io::UlogConversion& c = in.ulog_conversion;
  std::fprintf(stderr, "  dataset: %zu IMU samples (%s), %zu magnetometer samples%s, %zu GNSS fixes%s, %zu reference samples%s, "
               "t = %.4f .. %.4f s\n",
               c.imu_samples, c.imu_topic.c_str(), c.mag_samples,
               c.mag_topic.empty() ? "" : (" (" + c.mag_topic + " " + std::to_string(c.mag_instance) + ")").c_str(),
               c.gnss_fixes, c.gnss_topic.empty() ? "" : (" (" + c.gnss_topic + ")").c_str(), c.truth_samples,
               c.truth_topic.empty() ? "" : (" (" + c.truth_topic + ", not independent)").c_str(), c.t_first, c.t_last);
  for (const auto& m : c.mag_candidates) std::fprintf(stderr, "  magnetometer: %s\n", m.c_str());
  std::string unused;
  for (const auto& u : c.unused_topics) unused += (unused.empty() ? "" : ", ") + u;
  std::fprintf(stderr, "  topics not used: %s\n", unused.empty() ? "none" : unused.c_str());
  for (const auto& w : in.dataset.warnings) std::fprintf(stderr, "  warning: %s\n", w.c_str());
}

void print_phone(const io::OpenedInput& in) {
  const io::PhoneExport& ex = in.phone;
  const auto meta = [&](const char* key) {
    const auto it = ex.metadata.find(key);
    return it == ex.metadata.end() ? std::string() : it->second;
  };
  std::string files;
  for (const io::PhoneStream* s : {&ex.gyro, &ex.total_accel, &ex.user_accel, &ex.gravity, &ex.mag})
    if (s->present()) files += (files.empty() ? "" : ", ") + s->file + " " + std::to_string(s->time_ns.size()) + " rows";
  if (!ex.location.file.empty()) files += ", " + ex.location.file + " " + std::to_string(ex.location.time_ns.size()) + " rows";
  const std::string platform = meta("platform");
  std::fprintf(stderr, "%s: Sensor Logger CSV export (%s%s%s): %s\n", in.path.c_str(),
               platform.empty() ? "no Metadata.csv" : platform.c_str(), meta("device name").empty() ? "" : (", " + meta("device name")).c_str(),
               meta("appVersion").empty() ? "" : (", app " + meta("appVersion")).c_str(), files.c_str());
  std::string unused;
  for (const auto& f : ex.unused_files) unused += (unused.empty() ? "" : ", ") + f;
  std::fprintf(stderr, "  files not used: %s\n", unused.empty() ? "none" : unused.c_str());
}

void print_phone_conversion(const io::OpenedInput& in) {
  const io::PhoneConversion& c = in.phone_conversion;
  std::fprintf(stderr,
               "  dataset: %zu IMU samples (the gyroscope's times, %.1f Hz; %s at %.1f Hz interpolated to them), "
               "%zu magnetometer samples (%.1f Hz), %zu GNSS fixes (%zu with velocity), t = %.4f .. %.4f s from %s\n",
               c.imu_samples, c.gyro.rate_hz, c.accel_source.c_str(), c.accel.rate_hz, c.mag_samples, c.mag.rate_hz,
               c.gnss_fixes, c.gnss_velocities, c.t_first, c.t_last, c.start_utc.c_str());
  if (c.gnss_fixes)
    std::fprintf(stderr, "  GNSS: median horizontalAccuracy %.2f m (68 %% radius) -> h_acc %.2f m (1-sigma per axis)\n",
                 c.median_h_acc_radius_m, io::sigma_of_radius68(c.median_h_acc_radius_m));
  const auto rows = [](const char* what, const io::PhoneConversion::Stream& s) {
    if (s.rows) std::fprintf(stderr, "  %s: %zu rows, %zu used, skipped %zu with an empty cell, %zu not later than the previous\n",
                             what, s.rows, s.used, s.empty, s.not_later);
  };
  rows("gyroscope", c.gyro);
  rows("accelerometer", c.accel);
  rows("gravity", c.gravity);
  rows("magnetometer", c.mag);
  rows("location", c.location);
  std::fprintf(stderr, "  IMU: skipped %zu gyroscope rows outside the accelerometer's time span, %zu inside its gaps",
               c.imu_outside_accel, c.imu_in_accel_gap);
  if (c.gravity.rows)
    std::fprintf(stderr, "; %zu accelerometer rows outside the gravity's time span, %zu inside its gaps", c.accel_outside_gravity,
                 c.accel_in_gravity_gap);
  std::fprintf(stderr, "\n");
  if (c.location.rows)
    std::fprintf(stderr, "  GNSS: skipped %zu rows without a valid position; %zu without horizontalAccuracy; %zu without velocity\n",
                 c.gnss_invalid, c.gnss_no_h_acc, c.gnss_no_velocity);
  print_messages(c.report);
  for (const auto& w : in.dataset.warnings) std::fprintf(stderr, "  warning: %s\n", w.c_str());
}

void print_ros2(const io::OpenedInput& in) {
  const io::RosBag& bag = in.ros2;
  const io::RosBagReport& r = bag.report;
  std::fprintf(stderr, "%s: ROS 2 bag (sqlite3%s), %zu file(s), %zu topics, %zu messages, %zu sensor messages decoded\n",
               in.path.c_str(), bag.ros_distro.empty() ? "" : (", " + bag.ros_distro).c_str(), r.files, bag.topics.size(),
               r.total_messages, r.decoded);
  std::fprintf(stderr, "  skipped: %zu undecodable message(s), %zu topic(s) not in cdr; %zu message(s) of other types not read\n",
               r.bad_messages, r.skipped_topics, r.other_messages);
  print_messages(r);
}

void print_ros2_conversion(const io::OpenedInput& in) {
  const io::RosConversion& c = in.ros2_conversion;
  std::fprintf(stderr, "  dataset: %zu IMU samples (%s, frame '%s'%s), %zu magnetometer samples%s, %zu GNSS fixes%s, t = %.4f .. %.4f s\n",
               c.imu_samples, c.imu_topic.c_str(), c.imu_frame.c_str(), c.imu_ned ? ", taken as FRD" : ", FLU -> FRD",
               c.mag_samples, c.mag_topic.empty() ? "" : (" (" + c.mag_topic + ")").c_str(), c.gnss_fixes,
               c.gnss_topic.empty() ? "" : (" (" + c.gnss_topic + ")").c_str(), c.t_first, c.t_last);
  for (const auto& m : c.candidates) std::fprintf(stderr, "  topic: %s\n", m.c_str());
  for (const auto& u : c.unused_topics) std::fprintf(stderr, "  not used: %s\n", u.c_str());
  for (const auto& w : in.dataset.warnings) std::fprintf(stderr, "  warning: %s\n", w.c_str());
}

void print_decoded(const io::OpenedInput& in, const io::InputOptions& options) {
  if (in.type == io::LogType::phone) print_phone(in);
  else if (in.type == io::LogType::ros2_bag) print_ros2(in);
  else if (in.type == io::LogType::ulog) print_ulog(in);
  else if (in.type == io::LogType::ubx) print_ubx(in);
  else if (in.type == io::LogType::nmea) print_nmea(in, options.nmea);
  else print_imunav(in);
}

void print_conversion(const io::OpenedInput& in, const io::InputOptions& options) {
  if (in.type == io::LogType::ulog) return print_ulog_conversion(in);
  if (in.type == io::LogType::phone) return print_phone_conversion(in);
  if (in.type == io::LogType::ros2_bag) return print_ros2_conversion(in);
  const io::ImunavConversion& c = in.conversion;
  std::fprintf(stderr,
               "  dataset: %zu IMU samples (%s), %zu magnetometer samples, %zu GNSS 3D fixes, t = %.4f .. %.4f s\n",
               c.imu_samples, options.imunav.imu == io::ImunavImu::mpu ? "MPU6050" : "ADIS16505", c.mag_samples,
               c.gnss_fixes, c.t_first, c.t_last);
  std::fprintf(stderr, "  counter: %zu wrap-around(s), %zu gap(s), %llu missing sample(s)", c.wraps, c.gaps,
               static_cast<unsigned long long>(c.missing_samples));
  if (c.gaps)
    std::fprintf(stderr, ", largest %llu before record %zu (%u -> %u)", static_cast<unsigned long long>(c.largest_gap),
                 c.largest_gap_record, c.largest_gap_from, c.largest_gap_to);
  std::fprintf(stderr, "\n");
  for (const auto& w : in.dataset.warnings) std::fprintf(stderr, "  warning: %s\n", w.c_str());
}

}  // namespace

io::InputOptions input_options(bool quiet) {
  io::InputOptions o;
  o.messages.unknown_type =
      "not a known device log: expected an IMUnav .BIN (160-byte records ending in A5 A5 A5 A5), "
      "an IMUnav logger CSV (header adisAccelX,...), a PX4 ULog (starting with 'ULog' 01 12 35), "
      "a ROS 2 bag (a directory with metadata.yaml, or a .db3 file starting with 'SQLite format 3'), "
      "UBX (starting with B5 62) or NMEA ('$' sentences); "
      "force a type with --type";
  if (!quiet) {
    o.events.decoded = print_decoded;
    o.events.converted = print_conversion;
  }
  return o;
}

imunav::Dataset read_dataset_or_log(const std::string& path, bool quiet) {
  return io::open_input(path, input_options(quiet)).dataset;
}

io::LogType parse_log_type_option(const std::string& s) {
  if (const std::optional<io::LogType> t = io::log_type_from_option(s)) return *t;
  throw std::invalid_argument("--type: expected auto, bin, csv, ulog, ros2, ubx or nmea, got '" + s + "'");
}

std::map<std::string, std::string> parse_ros_topic_options(const std::vector<std::string>& items) {
  std::map<std::string, std::string> out;
  for (const std::string& item : items) {
    const std::size_t eq = item.find('=');
    const std::string key = item.substr(0, eq);
    if (eq == std::string::npos || eq + 1 >= item.size() || (key != "imu" && key != "mag" && key != "gnss" && key != "reference"))
      throw std::invalid_argument("--ros-topic: expected imu=NAME, mag=NAME, gnss=NAME or reference=NAME, got '" + item + "'");
    out[key] = item.substr(eq + 1);
  }
  return out;
}

Eigen::Matrix3d parse_rpy_option(const std::string& s, const char* option) {
  double v[3];
  std::size_t pos = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t comma = s.find(',', pos);
    const std::string part = s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    std::size_t used = 0;
    try {
      v[k] = std::stod(part, &used);
    } catch (const std::exception&) {
      used = std::string::npos;
    }
    if (used != part.size() || part.empty() || !std::isfinite(v[k]) || (k < 2) != (comma != std::string::npos))
      throw std::invalid_argument(std::string(option) + ": expected three angles in degrees 'roll,pitch,yaw', got '" + s + "'");
    pos = comma + 1;
  }
  return imunav::rotation_from_rpy_deg(v[0], v[1], v[2]);
}

void print_messages(const io::DecodeReport& report) {
  for (const auto& m : report.messages) std::fprintf(stderr, "  problem: %s\n", m.c_str());
  if (report.messages_left_off() > 0)
    std::fprintf(stderr, "  ... and %zu more problem(s)\n", report.messages_left_off());
}

}  // namespace imunav::cli
