#include "log_input.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "imunav/io/dataset_reader.hpp"
#include "imunav/base/error.hpp"

namespace imunav::cli {

io::LogType log_type_of(const std::string& path, const std::string& bytes, io::LogType forced) {
  if (bytes.empty()) throw imunav::InputError(path, 0, "", "file is empty", imunav::FieldKind::none);
  if (forced != io::LogType::unknown) return forced;
  const io::LogType t = io::detect_log_type(std::string_view(bytes).substr(0, 1 << 16), path);
  if (t == io::LogType::unknown)
    throw imunav::InputError(path, 0, "",
                         "not a known device log: expected an IMUnav .BIN (160-byte records ending in A5 A5 A5 A5), "
                         "an IMUnav logger CSV (header adisAccelX,...), UBX (starting with B5 62) or NMEA ('$' sentences); "
                         "force a type with --type",
                         imunav::FieldKind::none);
  return t;
}

io::LogType parse_log_type_option(const std::string& s) {
  if (s == "auto" || s.empty()) return io::LogType::unknown;
  if (s == "bin") return io::LogType::imunav_bin;
  if (s == "csv") return io::LogType::imunav_csv;
  if (s == "ubx") return io::LogType::ubx;
  if (s == "nmea") return io::LogType::nmea;
  throw std::invalid_argument("--type: expected auto, bin, csv, ubx or nmea, got '" + s + "'");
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

io::ImunavLog decode_imunav(const std::string& path, const std::string& bytes, io::LogType type, bool quiet) {
  io::ImunavLog log = type == io::LogType::imunav_bin ? io::parse_imunav_bin(bytes, path) : io::parse_imunav_csv(bytes, path);
  if (!quiet) {
    std::size_t blocks[io::kImunavBlocks] = {};
    for (const auto& r : log.records)
      for (std::size_t b = 0; b < io::kImunavBlocks; ++b) blocks[b] += r.present[b] ? 1 : 0;
    const io::ImunavReport& rep = log.report;
    std::fprintf(stderr, "%s: %s, %zu records (blocks: adis %zu, mag %zu, mpu %zu, gnss %zu)\n", path.c_str(),
                 io::log_type_name(type), log.records.size(), blocks[0], blocks[1], blocks[2], blocks[3]);
    std::fprintf(stderr,
                 "  skipped: %zu bad record(s), %zu rejected block(s) (adis %zu, mag %zu, mpu %zu, gnss %zu), "
                 "%zu garbage byte(s), %zu truncated byte(s) at the end\n",
                 rep.bad_records, rep.rejected_total(), rep.rejected_blocks[0], rep.rejected_blocks[1],
                 rep.rejected_blocks[2], rep.rejected_blocks[3], rep.garbage_bytes, rep.truncated_bytes);
    print_messages(rep);
  }
  if (log.records.empty()) throw imunav::InputError(path, 0, "", "no usable records", imunav::FieldKind::none);
  return log;
}

imunav::Dataset imunav_dataset(const io::ImunavLog& log, const io::ImunavOptions& options, bool quiet) {
  io::ImunavConversion c;
  imunav::Dataset ds = io::imunav_to_dataset(log, options, &c);
  if (!quiet) {
    std::fprintf(stderr,
                 "  dataset: %zu IMU samples (%s), %zu magnetometer samples, %zu GNSS 3D fixes, t = %.4f .. %.4f s\n",
                 c.imu_samples, options.imu == io::ImunavImu::mpu ? "MPU6050" : "ADIS16505", c.mag_samples,
                 c.gnss_fixes, c.t_first, c.t_last);
    std::fprintf(stderr, "  counter: %zu wrap-around(s), %zu gap(s), %llu missing sample(s)", c.wraps, c.gaps,
                 static_cast<unsigned long long>(c.missing_samples));
    if (c.gaps)
      std::fprintf(stderr, ", largest %llu before record %zu (%u -> %u)", static_cast<unsigned long long>(c.largest_gap),
                   c.largest_gap_record, c.largest_gap_from, c.largest_gap_to);
    std::fprintf(stderr, "\n");
    for (const auto& w : ds.warnings) std::fprintf(stderr, "  warning: %s\n", w.c_str());
  }
  if (ds.imu.size() < 2) throw imunav::InputError(log.path, 0, "", "fewer than two IMU samples decoded", imunav::FieldKind::none);
  return ds;
}

}  // namespace imunav::cli
