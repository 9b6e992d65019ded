// imunav decode: device logs (IMUnav .BIN / logger CSV, PX4 ULog, ROS 2 bag, UBX, NMEA) and Sensor
// Logger export folders to CSV files or a dataset.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>
#include <stdexcept>

#include "commands.hpp"
#include "log_input.hpp"
#include "imunav/io/csv.hpp"
#include "imunav/io/dataset_writer.hpp"
#include "imunav/io/output_dir.hpp"
#include "imunav/base/error.hpp"
#include "imunav/io/nmea.hpp"
#include "imunav/io/ubx.hpp"
#include "imunav/io/calibration.hpp"

namespace imunav::cli {
namespace {

struct DecodeArgs {
  std::string file, out, dataset, type = "auto", imu = "adis", rpy, calibration;
  std::vector<std::string> ros_topics;  // --ros-topic imu=/name ...
  bool allow_no_checksum = false, quiet = false, force = false;
  double uere = 2.5;
};

// The logger CSV of the records (--out), written before the conversion to a dataset (--dataset),
// which may still fail.
int write_imunav(const DecodeArgs& a, io::OpenedInput& in, io::InputOptions options) {
  if (!a.out.empty()) {
    io::check_output_file(a.out, a.force);
    io::write_imunav_csv(in.imunav, a.out);
    std::printf("logger CSV: %s (%zu records)\n", a.out.c_str(), in.imunav.records.size());
  }
  if (!a.dataset.empty()) {
    options.imunav.imu = a.imu == "mpu" ? io::ImunavImu::mpu : io::ImunavImu::adis;
    if (!a.rpy.empty()) options.imunav.R_body_sensor = parse_rpy_option(a.rpy, "--sensor-to-body-rpy");
    io::make_input_dataset(in, options);
    imunav::Dataset& ds = in.dataset;
    if (!a.calibration.empty()) io::apply_calibration(ds, io::load_calibration(a.calibration));
    const io::OutputDir out_dir(a.dataset, io::OutputKind::dataset, a.force);  // removed again if nothing is written
    io::write_dataset(ds, a.dataset);
    std::printf("dataset: %s (imu.csv %zu rows, mag.csv %zu rows, gnss.csv %zu rows, dataset.json)\n", a.dataset.c_str(),
                ds.imu.size(), ds.mag.size(), ds.gnss.size());
  }
  return 0;
}

// A ULog or a phone export to a dataset (--dataset); neither has a CSV layout of its own for --out.
int write_ulog(const DecodeArgs& a, io::OpenedInput& in, io::InputOptions options) {
  if (!a.out.empty())
    throw std::invalid_argument(std::string("--out: a ") + io::log_type_name(in.type) +
                                " has no logger CSV layout; write a dataset with --dataset DIR");
  if (a.dataset.empty()) return 0;
  if (!a.rpy.empty())
    (in.type == io::LogType::phone      ? options.phone.R_body_sensor
     : in.type == io::LogType::ros2_bag ? options.ros2.R_body_sensor
                                        : options.ulog.R_body_sensor) = parse_rpy_option(a.rpy, "--sensor-to-body-rpy");
  io::make_input_dataset(in, options);
  imunav::Dataset& ds = in.dataset;
  if (!a.calibration.empty()) io::apply_calibration(ds, io::load_calibration(a.calibration));
  const io::OutputDir out_dir(a.dataset, io::OutputKind::dataset, a.force);  // removed again if nothing is written
  io::write_dataset(ds, a.dataset);
  std::printf("dataset: %s (imu.csv %zu rows, mag.csv %zu rows, gnss.csv %zu rows, %sdataset.json)\n", a.dataset.c_str(),
              ds.imu.size(), ds.mag.size(), ds.gnss.size(),
              ds.truth.empty() ? "" : ("truth.csv " + std::to_string(ds.truth.size()) + " rows (not independent), ").c_str());
  return 0;
}

// A ROS 2 bag to a dataset (--dataset); like a ULog it has no CSV layout of its own for --out.
int write_gnss(const DecodeArgs& a, const std::vector<imunav::GnssSample>& rows) {
  if (!a.dataset.empty())
    throw std::invalid_argument(a.file + ": a GNSS log has no IMU data, so it cannot make a dataset (--dataset); "
                                "write its gnss.csv with --out and put it into a dataset directory");
  if (rows.empty()) throw imunav::InputError(a.file, 0, "", "no GNSS epochs decoded", imunav::FieldKind::none);
  if (!a.out.empty()) {
    io::check_output_file(a.out, a.force);
    io::write_gnss_csv(rows, a.out);
    std::printf("gnss.csv: %s (%zu rows)\n", a.out.c_str(), rows.size());
  }
  return 0;
}

bool is_imunav(io::LogType t) { return t == io::LogType::imunav_bin || t == io::LogType::imunav_csv; }

int run_decode(const DecodeArgs& a) {
  io::InputOptions options = input_options(a.quiet);
  options.take = io::InputTake::device_log;
  options.type = parse_log_type_option(a.type);
  options.make_dataset = false;  // after the logger CSV (write_imunav)
  options.nmea.allow_missing_checksum = a.allow_no_checksum;
  options.nmea.uere_m = a.uere;
  options.ros2.topics = parse_ros_topic_options(a.ros_topics);
  options.events.type_known = [&a](const io::OpenedInput& in, const io::InputOptions&) {
    const bool imunav = is_imunav(in.type), ros2 = in.type == io::LogType::ros2_bag;
    // A dataset only, no --out.
    const bool ulog = in.type == io::LogType::ulog || in.type == io::LogType::phone || ros2;
    if (!imunav && a.imu != "adis")
      throw std::invalid_argument("--imu applies to IMUnav logs only (" + a.file + " is " + io::log_type_name(in.type) + ")");
    if (!imunav && !ulog && !a.rpy.empty())
      throw std::invalid_argument("--sensor-to-body-rpy applies to IMUnav logs, ULogs, ROS 2 bags and phone exports only (" +
                                  a.file + " is " +
                                  io::log_type_name(in.type) + ")");
    if (ulog && !a.out.empty())
      throw std::invalid_argument(std::string("--out: a ") + io::log_type_name(in.type) +
                                  " has no logger CSV layout; write a dataset with --dataset DIR");
    if (!ros2 && !a.ros_topics.empty())
      throw std::invalid_argument("--ros-topic applies to ROS 2 bags only (" + a.file + " is " + io::log_type_name(in.type) + ")");
    if (a.out.empty() && a.dataset.empty() && !a.quiet)
      std::fprintf(stderr, "(nothing written: give %s)\n",
                   ulog ? "--dataset DIR" : imunav ? "--out FILE and/or --dataset DIR" : "--out FILE");
  };
  io::OpenedInput in = io::open_input(a.file, options);
  if (is_imunav(in.type)) return write_imunav(a, in, options);
  if (in.type == io::LogType::ulog || in.type == io::LogType::phone || in.type == io::LogType::ros2_bag)
    return write_ulog(a, in, options);
  return write_gnss(a, in.type == io::LogType::ubx ? in.ubx_gnss : in.nmea_gnss.rows);
}

}  // namespace

void add_decode_command(CLI::App& app, Commands& out) {
  auto args = std::make_shared<DecodeArgs>();
  auto* cmd = app.add_subcommand(
      "decode",
      "decode a device log: IMUnav .BIN / logger CSV -> logger CSV (--out) or dataset (--dataset); PX4 ULog, ROS 2 "
      "bag or a Sensor Logger export folder -> dataset (--dataset); UBX / NMEA -> gnss.csv (--out)");
  cmd->add_option("FILE", args->file,
                  "IMUnav .BIN or logger .csv, PX4 ULog (.ulg), ROS 2 bag (directory or .db3), UBX (.ubx) or NMEA 0183 text "
                  "(the type is told by content), or a Sensor Logger CSV export folder (told by its files)")
      ->required();
  cmd->add_option("--out", args->out, "IMUnav: the logger CSV layout; UBX / NMEA: a contract gnss.csv");
  cmd->add_option("--dataset", args->dataset,
                  "IMUnav / ULog / ROS 2 bag / phone export: write a contract dataset directory (imu.csv, mag.csv, gnss.csv, dataset.json; a ULog's "
                  "vehicle_global_position, a ROS 2 bag's Odometry placed on the GNSS fixes, as truth.csv)");
  cmd->add_option("--type", args->type, "auto (default), bin, csv, ulog, ros2, ubx or nmea")
      ->check(CLI::IsMember({"auto", "bin", "csv", "ulog", "ros2", "ubx", "nmea"}));
  cmd->add_option("--ros-topic", args->ros_topics,
                  "ROS 2 bag: the topic of a stream, imu=NAME, mag=NAME, gnss=NAME or reference=NAME (an Odometry as truth.csv; repeatable; default: chosen by "
                  "message type, docs/ros2.md)");
  cmd->add_option("--imu", args->imu, "IMUnav dataset: IMU samples from the adis (ADIS16505, default) or mpu (MPU6050) block")
      ->check(CLI::IsMember({"adis", "mpu"}));
  cmd->add_option("--sensor-to-body-rpy", args->rpy,
                  "IMUnav / ULog / ROS 2 / phone dataset: sensor_to_body as roll,pitch,yaw in degrees (IMUnav and phone default "
                  "180,0,90: x_body = y_sensor, y_body = x_sensor, z_body = -z_sensor; ULog default 0,0,0: PX4 logs FRD; "
                  "ROS 2 default 0,0,0 after the FLU -> FRD flip)");
  cmd->add_option("--calibration", args->calibration,
                  "IMUnav / ULog / ROS 2 dataset: apply a sensor calibration from 'imunav calibrate' to the samples written");
  cmd->add_flag("--force", args->force, "replace an existing --out file or the dataset files of an existing --dataset folder");
  cmd->add_flag("--allow-no-checksum", args->allow_no_checksum, "NMEA: accept sentences without *hh");
  cmd->add_option("--uere", args->uere, "NMEA: h_acc = HDOP * UERE (m, default 2.5)")->check(CLI::PositiveNumber);
  cmd->add_flag("-q,--quiet", args->quiet, "no report on stderr");
  out.push_back({cmd, [args] { return run_decode(*args); }});
}

}  // namespace imunav::cli
