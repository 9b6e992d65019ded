#include <imunav/io/open_input.hpp>

#include <imunav/base/error.hpp>
#include <imunav/base/files.hpp>
#include <imunav/io/dataset_reader.hpp>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string_view>
#include <utility>

namespace imunav::io {
namespace {

[[noreturn]] void file_error(const std::string& path, const std::string& message) {
  throw InputError(path, 0, "", message, FieldKind::none);
}

void notify(const InputEvent& event, const OpenedInput& in, const InputOptions& options) {
  if (event) event(in, options);
}

bool is_recording(LogType t) {
  return t == LogType::imunav_bin || t == LogType::imunav_csv || t == LogType::ulog || t == LogType::phone ||
         t == LogType::ros2_bag;
}

// The first bytes of a file (a ROS 2 bag's .db3 is not read whole: SQLite reads what it needs).
std::string file_head(const std::string& path, std::size_t n) {
  std::ifstream is(path, std::ios::binary);
  std::string head(n, '\0');
  is.read(head.data(), static_cast<std::streamsize>(n));
  head.resize(static_cast<std::size_t>(is.gcount()));
  return head;
}

// The log type of `bytes` (forced, or told by the content), or the error of a file of no known
// type / no IMU data where a recording was asked for.
LogType log_type(const std::string& path, const std::string& bytes, const InputOptions& options) {
  if (bytes.empty()) file_error(path, "file is empty");
  const InputMessages& m = options.messages;
  const LogType t = options.type != LogType::unknown
                        ? options.type
                        : detect_log_type(std::string_view(bytes).substr(0, 1 << 16), path);
  if (t == LogType::unknown) {
    if (!m.unknown_type.empty()) file_error(path, m.unknown_type);
    file_error(path, "not a known device log; " + m.takes);
  }
  if (options.take == InputTake::recording && !is_recording(t))
    throw std::invalid_argument(path + ": a " + std::string(log_type_name(t)) + " file has no IMU data; " + m.takes);
  return t;
}

}  // namespace

OpenedInput open_input(const std::string& path, const InputOptions& options) {
  namespace fs = std::filesystem;
  OpenedInput in;
  in.path = path;
  if (is_phone_export(path)) {  // a folder: told by its files, decoded like a log
    if (options.type != LogType::unknown && options.type != LogType::phone)
      throw std::invalid_argument(path + ": a Sensor Logger export folder; a type is forced for files only");
    in.type = LogType::phone;
    notify(options.events.type_known, in, options);
    in.phone = read_phone_export(path);
    notify(options.events.decoded, in, options);
    if (options.take == InputTake::recording || options.make_dataset) make_input_dataset(in, options);
    return in;
  }
  // A ROS 2 bag: a bag directory, or a .db3 file (SQLite's magic, or --type ros2).
  const bool bag_dir = is_ros2_bag_dir(path);
  if (bag_dir || (fs::is_regular_file(path) && (options.type == LogType::ros2_bag ||
                                                (options.type == LogType::unknown && looks_like_sqlite(file_head(path, 16)))))) {
    in.type = LogType::ros2_bag;
    notify(options.events.type_known, in, options);
    in.ros2 = read_ros2_bag(path);
    notify(options.events.decoded, in, options);
    if (options.take == InputTake::recording || options.make_dataset) make_input_dataset(in, options);
    return in;
  }
  if (options.take == InputTake::recording) {
    if (fs::is_directory(path)) {
      in.dataset = read_dataset(path);
      return in;
    }
    if (!fs::is_regular_file(path)) file_error(path, "no such dataset directory or log file");
  }
  std::string bytes = read_file(path);
  in.type = log_type(path, bytes, options);
  notify(options.events.type_known, in, options);
  switch (in.type) {
    case LogType::imunav_bin:
    case LogType::imunav_csv:
      in.imunav = in.type == LogType::imunav_bin ? parse_imunav_bin(bytes, path) : parse_imunav_csv(bytes, path);
      notify(options.events.decoded, in, options);
      if (in.imunav.records.empty()) file_error(path, "no usable records");
      if (options.take == InputTake::recording || options.make_dataset) make_input_dataset(in, options);
      break;
    case LogType::ulog:
      in.ulog = parse_ulog(std::move(bytes), path);
      notify(options.events.decoded, in, options);
      if (options.take == InputTake::recording || options.make_dataset) make_input_dataset(in, options);
      break;
    case LogType::ubx:
      in.ubx = parse_ubx(bytes, path);
      in.ubx_gnss = ubx_to_gnss(in.ubx, in.ubx_dropped);
      notify(options.events.decoded, in, options);
      break;
    default:
      in.nmea = parse_nmea(bytes, path, options.nmea);
      in.nmea_gnss = nmea_to_gnss(in.nmea, options.nmea);
      notify(options.events.decoded, in, options);
      break;
  }
  return in;
}

void make_input_dataset(OpenedInput& in, const InputOptions& options) {
  in.dataset = in.type == LogType::ulog       ? ulog_to_dataset(in.ulog, options.ulog, &in.ulog_conversion)
               : in.type == LogType::phone    ? phone_to_dataset(in.phone, options.phone, &in.phone_conversion)
               : in.type == LogType::ros2_bag ? ros2_to_dataset(in.ros2, options.ros2, &in.ros2_conversion)
                                              : imunav_to_dataset(in.imunav, options.imunav, &in.conversion);
  notify(options.events.converted, in, options);
  if (in.dataset.imu.size() < 2) file_error(in.path, "fewer than two IMU samples decoded");
  if (in.dataset.dir.empty()) in.dataset.dir = in.path;
}

}  // namespace imunav::io
