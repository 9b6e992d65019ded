// Device logs on the command line (imunav decode, imunav fuse FILE): detection, decoding and the
// report of what was decoded and skipped (printed to stderr).
#pragma once

#include <string>

#include "imunav/base/dataset.hpp"
#include "imunav/io/imunav_log.hpp"
#include "imunav/io/log_type.hpp"

namespace imunav::cli {

// Reads `path` and tells its type (`forced` unless unknown). Throws InputError for an empty file
// or one of no known type.
io::LogType log_type_of(const std::string& path, const std::string& bytes, io::LogType forced = io::LogType::unknown);

// "bin" | "csv" | "ubx" | "nmea" | "auto" (unknown); std::invalid_argument otherwise.
io::LogType parse_log_type_option(const std::string& s);

// "r,p,y" in degrees -> rotation (imunav::rotation_from_rpy_deg); std::invalid_argument naming the option.
Eigen::Matrix3d parse_rpy_option(const std::string& s, const char* option);

// Decodes an IMUnav .BIN or logger CSV and prints the decode report (unless quiet).
io::ImunavLog decode_imunav(const std::string& path, const std::string& bytes, io::LogType type, bool quiet);

// imunav_to_dataset() with its conversion counts and warnings printed (unless quiet).
imunav::Dataset imunav_dataset(const io::ImunavLog& log, const io::ImunavOptions& options, bool quiet);

// Prints "  problem: <message>" lines and "... and N more".
void print_messages(const io::DecodeReport& report);

}  // namespace imunav::cli
