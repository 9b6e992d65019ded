// Which kind of device log a file is: decided by its content, with the file extension as a hint
// only where the content is not conclusive (e.g. a .BIN whose first record is damaged).
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace imunav::io {

// phone: a folder, not a file (a Sensor Logger CSV export, phone_dataset.hpp): never told by
// detect_log_type(), open_input() tells it by the folder's files.
enum class LogType { unknown, imunav_bin, imunav_csv, ubx, nmea, ulog, phone, ros2_bag };

// "IMUnav .BIN", "IMUnav logger CSV", "UBX", "NMEA 0183", "PX4 ULog", "Sensor Logger CSV export",
// "ROS 2 bag", "unknown".
const char* log_type_name(LogType t);

// `head`: the first bytes of the file (a few kB are enough); `path`: for the extension.
// Content: the ULog magic bytes 'ULog' 01 12 35 at the start; the SQLite 3 header "SQLite format 3\0"
// (a ROS 2 bag's .db3: its rosbag2 tables are checked when it is read); the logger CSV header; UBX sync bytes 0xB5 0x62 at the start, or a complete UBX frame
// with a valid checksum anywhere in `head` (mixed UBX + NMEA output); '$' + address + ',';
// a first 160-byte record ending in the padding word 0xA5A5A5A5. Hints (content inconclusive):
// .ulg -> PX4 ULog, .bin -> IMUnav .BIN, .ubx -> UBX (if a sync pair appears), .nmea / .nma / .gps / .txt / .log -> NMEA
// (if a '$' appears).
LogType detect_log_type(std::string_view head, const std::string& path);

// A type forced by name (imunav decode --type, Python's decode(type=)): "bin", "csv", "ubx",
// "nmea", "ulog", "ros2"; "auto" or "" -> unknown (told by the content); nullopt for any other name.
std::optional<LogType> log_type_from_option(const std::string& name);

}  // namespace imunav::io
