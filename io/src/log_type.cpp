#include <imunav/io/log_type.hpp>

#include <imunav/io/imunav_log.hpp>
#include <imunav/io/nmea.hpp>
#include <imunav/io/ros2_bag.hpp>
#include <imunav/io/ubx.hpp>
#include <imunav/io/ulog.hpp>

#include <cctype>
#include <filesystem>

namespace imunav::io {

const char* log_type_name(LogType t) {
  switch (t) {
    case LogType::imunav_bin: return "IMUnav .BIN";
    case LogType::imunav_csv: return "IMUnav logger CSV";
    case LogType::ubx: return "UBX";
    case LogType::nmea: return "NMEA 0183";
    case LogType::ulog: return "PX4 ULog";
    case LogType::phone: return "Sensor Logger CSV export";
    case LogType::ros2_bag: return "ROS 2 bag";
    default: return "unknown";
  }
}

namespace {

// A complete UBX frame with a valid checksum somewhere in `head` (a receiver's mixed output may
// start with NMEA text; the UBX reader keeps that text too).
bool has_ubx_frame(std::string_view head) {
  const auto* p = reinterpret_cast<const unsigned char*>(head.data());
  int tries = 0;
  for (std::size_t s = head.find("\xB5\x62"); s != std::string_view::npos && tries++ < 16;
       s = head.find("\xB5\x62", s + 1)) {
    if (s + 8 > head.size()) return false;
    const std::size_t len = static_cast<std::size_t>(p[s + 4] | (p[s + 5] << 8));
    if (s + 8 + len > head.size()) continue;
    unsigned a = 0, b = 0;
    for (std::size_t i = s + 2; i < s + 6 + len; ++i) {
      a = (a + p[i]) & 0xFF;
      b = (b + a) & 0xFF;
    }
    if (a == p[s + 6 + len] && b == p[s + 7 + len]) return true;
  }
  return false;
}

}  // namespace

LogType detect_log_type(std::string_view head, const std::string& path) {
  if (looks_like_ulog(head)) return LogType::ulog;
  if (looks_like_sqlite(head)) return LogType::ros2_bag;
  if (looks_like_imunav_csv(head)) return LogType::imunav_csv;
  if (looks_like_ubx(head)) return LogType::ubx;
  if (looks_like_imunav_bin(head)) return LogType::imunav_bin;
  if (has_ubx_frame(head)) return LogType::ubx;
  if (looks_like_nmea(head)) return LogType::nmea;
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (head.empty()) return LogType::unknown;
  if (ext == ".ulg") return LogType::ulog;
  if (ext == ".bin") return LogType::imunav_bin;
  if (ext == ".ubx" && head.find("\xB5\x62") != std::string_view::npos) return LogType::ubx;
  if ((ext == ".nmea" || ext == ".nma" || ext == ".gps" || ext == ".txt" || ext == ".log") &&
      head.find('$') != std::string_view::npos)
    return LogType::nmea;
  return LogType::unknown;
}

std::optional<LogType> log_type_from_option(const std::string& name) {
  if (name == "auto" || name.empty()) return LogType::unknown;
  if (name == "bin") return LogType::imunav_bin;
  if (name == "csv") return LogType::imunav_csv;
  if (name == "ubx") return LogType::ubx;
  if (name == "nmea") return LogType::nmea;
  if (name == "ulog") return LogType::ulog;
  if (name == "ros2") return LogType::ros2_bag;
  return std::nullopt;
}

}  // namespace imunav::io
