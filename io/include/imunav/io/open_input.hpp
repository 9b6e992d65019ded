// Any input of the tools, opened one way: a dataset directory, a phone's Sensor Logger CSV export
// folder (phone_dataset.hpp), a ROS 2 bag (a directory or a .db3 file, ros2_bag.hpp), or a device
// log (IMUnav .BIN / logger CSV, PX4 ULog, UBX, NMEA 0183) whose type is told by its content
// (log_type.hpp), decoded, and an IMUnav log, a ULog, a ROS 2 bag or a phone export made a
// dataset. The CLI (fuse, decode, tune, calibrate, allan), engine::read_recording
// (imunav batch; Python's fuse, read_recording, tune) and Python's decode() open their inputs here;
// they differ in what they take (InputOptions::take), in the texts of two errors (InputMessages)
// and in what they show of the decoding (InputEvents: the CLI prints its report there).
#pragma once

#include <imunav/base/dataset.hpp>
#include <imunav/io/decode_report.hpp>
#include <imunav/io/imunav_log.hpp>
#include <imunav/io/log_type.hpp>
#include <imunav/io/nmea.hpp>
#include <imunav/io/phone_dataset.hpp>
#include <imunav/io/ros2_bag.hpp>
#include <imunav/io/ros2_dataset.hpp>
#include <imunav/io/ubx.hpp>
#include <imunav/io/ulog.hpp>
#include <imunav/io/ulog_dataset.hpp>

#include <functional>
#include <string>
#include <vector>

namespace imunav::io {

// What was read and decoded; the members of other types stay empty.
struct OpenedInput {
  std::string path;
  LogType type = LogType::unknown;  // unknown: a dataset directory; phone: a Sensor Logger export folder
  Dataset dataset;                  // the directory's, or the IMUnav log's (unless make_dataset is false)
  // IMUnav .BIN / logger CSV: the records with the decoder's report, and what the conversion did.
  ImunavLog imunav;
  ImunavConversion conversion;
  // PX4 ULog: the messages with the reader's report, and what the conversion took and dropped.
  UlogLog ulog;
  UlogConversion ulog_conversion;
  // Sensor Logger export: the files as read, and what the conversion took and skipped.
  PhoneExport phone;
  PhoneConversion phone_conversion;
  // ROS 2 bag: the decoded sensor messages with the reader's report, and the topics taken.
  RosBag ros2;
  RosConversion ros2_conversion;
  // UBX: the frames and the gnss rows of ubx_to_gnss(), with the epochs it dropped.
  UbxLog ubx;
  std::vector<GnssSample> ubx_gnss;
  DecodeReport ubx_dropped;
  // NMEA 0183: the epochs and their gnss rows.
  NmeaLog nmea;
  NmeaGnss nmea_gnss;
};

struct InputOptions;
using InputEvent = std::function<void(const OpenedInput&, const InputOptions&)>;

// Where a caller may look at (or report) the input as it is opened; each may be empty.
struct InputEvents {
  InputEvent type_known;  // the type is told (a log file only), nothing is decoded yet
  InputEvent decoded;     // a log is decoded; an IMUnav log not yet checked for usable records
  InputEvent converted;   // an IMUnav log, a ULog or a phone export is made a dataset, not yet checked for two IMU samples
};

// The texts of the errors that differ between the front ends; the defaults are the library's.
struct InputMessages {
  // Content of no known type: empty: std::invalid_argument "<path>: not a known device log; <takes>";
  // else InputError(path, message).
  std::string unknown_type;
  // The end of the errors for a recording that is not one ("<path>: a UBX file has no IMU data; <takes>").
  std::string takes =
      "give a dataset directory, a Sensor Logger export folder, an IMUnav .BIN / logger CSV, a PX4 ULog or a ROS 2 bag";
};

// What open_input() takes: a recording (a dataset directory, or an IMUnav log made a dataset; a
// GNSS-only log and a path that is neither a directory nor a file are errors; an IMUnav log or a
// PX4 ULog is made a dataset) or any device log
// file, decoded (imunav decode).
enum class InputTake { recording, device_log };

struct InputOptions {
  InputTake take = InputTake::recording;
  LogType type = LogType::unknown;  // a forced type; unknown: told by the content
  bool make_dataset = true;         // device_log: also make an IMUnav log a dataset
  ImunavOptions imunav;             // how an IMUnav log becomes a dataset
  UlogOptions ulog;                 // how a ULog becomes a dataset
  PhoneOptions phone;               // how a phone export becomes a dataset
  RosOptions ros2;                  // how a ROS 2 bag becomes a dataset
  NmeaOptions nmea;
  InputMessages messages;
  InputEvents events;
};

// Opens `path`. A Sensor Logger export folder (is_phone_export(); a forced type is an error):
// read_phone_export(), then made a dataset as a log is. A ROS 2 bag (a directory
// is_ros2_bag_dir() accepts, or a file starting with SQLite's magic or forced with
// LogType::ros2_bag): read_ros2_bag(), made a dataset like a ULog. Another directory:
// io::read_dataset() (a recording only). A file: read whole; InputError if it is
// empty; the type forced or told by detect_log_type() on its first 64 KiB, an error if unknown (and,
// for a recording, if it is a GNSS-only log); decoded; an IMUnav log with no usable records is an
// InputError; made a dataset by make_input_dataset() (a ULog with no IMU topic is an InputError
// there). Every error names the path.
OpenedInput open_input(const std::string& path, const InputOptions& options = {});

// The last step of open_input() for an IMUnav log, a ULog, a ROS 2 bag or a phone export (for a
// caller that writes the decoded records first): in.dataset = imunav_to_dataset(in.imunav,
// options.imunav, &in.conversion) (or ulog_to_dataset(in.ulog, options.ulog, &in.ulog_conversion),
// ros2_to_dataset(in.ros2, options.ros2, &in.ros2_conversion), or phone_to_dataset(in.phone,
// options.phone, &in.phone_conversion)), then events.converted, then
// InputError unless there are two IMU samples; dataset.dir = in.path when empty.
void make_input_dataset(OpenedInput& in, const InputOptions& options);

}  // namespace imunav::io
