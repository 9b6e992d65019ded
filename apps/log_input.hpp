// Inputs on the command line: io::open_input() with the CLI's texts and its report of what was
// decoded and skipped (printed to stderr); the --type and --sensor-to-body-rpy options.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "imunav/base/dataset.hpp"
#include "imunav/io/decode_report.hpp"
#include "imunav/io/log_type.hpp"
#include "imunav/io/open_input.hpp"

namespace imunav::cli {

// io::open_input() as the CLI calls it: content of no known type is an InputError saying what is
// expected and naming --type; unless quiet, the decode report of a log and the conversion of an
// IMUnav log, a ULog or a ROS 2 bag go to stderr (events.decoded, events.converted).
io::InputOptions input_options(bool quiet);

// A dataset directory, a Sensor Logger export folder, an IMUnav .BIN / logger CSV, a PX4 ULog or a
// ROS 2 bag decoded exactly as `imunav fuse FILE` does
// (imunav tune, calibrate, allan); anything else is an error naming the path.
imunav::Dataset read_dataset_or_log(const std::string& path, bool quiet);

// "bin" | "csv" | "ulog" | "ros2" | "ubx" | "nmea" | "auto" (unknown); std::invalid_argument otherwise.
io::LogType parse_log_type_option(const std::string& s);

// --ros-topic values "imu=/name", "mag=/name", "gnss=/name" -> io::RosOptions::topics;
// std::invalid_argument naming the option otherwise.
std::map<std::string, std::string> parse_ros_topic_options(const std::vector<std::string>& items);

// "r,p,y" in degrees -> rotation (imunav::rotation_from_rpy_deg); std::invalid_argument naming the option.
Eigen::Matrix3d parse_rpy_option(const std::string& s, const char* option);

// Prints "  problem: <message>" lines and "... and N more".
void print_messages(const io::DecodeReport& report);

}  // namespace imunav::cli
