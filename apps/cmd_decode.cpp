// imunav decode: device logs (IMUnav .BIN / logger CSV, UBX, NMEA) to CSV files or a dataset.
#include <cstdio>
#include <memory>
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
  bool allow_no_checksum = false, quiet = false, force = false;
  double uere = 2.5;
};

int run_imunav(const DecodeArgs& a, const std::string& bytes, io::LogType type) {
  const io::ImunavLog log = decode_imunav(a.file, bytes, type, a.quiet);
  if (!a.out.empty()) {
    io::check_output_file(a.out, a.force);
    io::write_imunav_csv(log, a.out);
    std::printf("logger CSV: %s (%zu records)\n", a.out.c_str(), log.records.size());
  }
  if (!a.dataset.empty()) {
    io::ImunavOptions opt;
    opt.imu = a.imu == "mpu" ? io::ImunavImu::mpu : io::ImunavImu::adis;
    if (!a.rpy.empty()) opt.R_body_sensor = parse_rpy_option(a.rpy, "--sensor-to-body-rpy");
    imunav::Dataset ds = imunav_dataset(log, opt, a.quiet);
    if (!a.calibration.empty()) io::apply_calibration(ds, io::load_calibration(a.calibration));
    io::prepare_output_dir(a.dataset, io::OutputKind::dataset, a.force);
    io::write_dataset(ds, a.dataset);
    std::printf("dataset: %s (imu.csv %zu rows, mag.csv %zu rows, gnss.csv %zu rows, dataset.json)\n", a.dataset.c_str(),
                ds.imu.size(), ds.mag.size(), ds.gnss.size());
  }
  return 0;
}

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

int decode_ubx(const DecodeArgs& a, const std::string& bytes) {
  const io::UbxLog log = io::parse_ubx(bytes, a.file);
  io::DecodeReport conv;
  const std::vector<imunav::GnssSample> rows = io::ubx_to_gnss(log, conv);
  if (!a.quiet) {
    const io::UbxReport& r = log.report;
    std::fprintf(stderr, "%s: UBX, %zu valid frames, %zu NAV-PVT -> %zu gnss rows (t = iTOW / 1000, GPS time of week)\n",
                 a.file.c_str(), r.frames, r.nav_pvt, rows.size());
    std::string skipped;
    for (const auto& [key, n] : r.skipped)
      skipped += (skipped.empty() ? "" : ", ") + io::ubx_message_name(static_cast<std::uint8_t>(key >> 8),
                                                                     static_cast<std::uint8_t>(key & 0xFF)) +
                 " " + std::to_string(n);
    std::fprintf(stderr, "  skipped messages: %s\n", skipped.empty() ? "none" : skipped.c_str());
    if (r.nmea_sentences) std::fprintf(stderr, "  NMEA sentences between frames: %zu (skipped)\n", r.nmea_sentences);
    std::fprintf(stderr, "  problems: %zu bad checksum(s), %zu bad length(s), %zu truncated frame(s), %zu garbage byte(s), %zu epoch(s) dropped\n",
                 r.bad_checksum, r.bad_length, r.truncated, r.garbage_bytes, conv.problems);
    print_messages(r);
    print_messages(conv);
  }
  return write_gnss(a, rows);
}

int decode_nmea(const DecodeArgs& a, const std::string& bytes) {
  io::NmeaOptions opt;
  opt.allow_missing_checksum = a.allow_no_checksum;
  opt.uere_m = a.uere;
  const io::NmeaLog log = io::parse_nmea(bytes, a.file, opt);
  const io::NmeaGnss g = io::nmea_to_gnss(log, opt);
  if (!a.quiet) {
    const io::NmeaReport& r = log.report;
    std::fprintf(stderr, "%s: NMEA 0183, %zu lines, %zu sentences used, %zu epochs -> %zu gnss rows\n", a.file.c_str(),
                 r.lines, r.sentences, log.epochs.size(), g.rows.size());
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
  return write_gnss(a, g.rows);
}

int run_decode(const DecodeArgs& a) {
  const std::string bytes = imunav::read_file(a.file);
  const io::LogType type = log_type_of(a.file, bytes, parse_log_type_option(a.type));
  const bool imunav = type == io::LogType::imunav_bin || type == io::LogType::imunav_csv;
  if (!imunav && (a.imu != "adis" || !a.rpy.empty()))
    throw std::invalid_argument("--imu and --sensor-to-body-rpy apply to IMUnav logs only (" + a.file + " is " +
                                io::log_type_name(type) + ")");
  if (a.out.empty() && a.dataset.empty() && !a.quiet)
    std::fprintf(stderr, "(nothing written: give --out FILE%s)\n", imunav ? " and/or --dataset DIR" : "");
  if (imunav) return run_imunav(a, bytes, type);
  if (type == io::LogType::ubx) return decode_ubx(a, bytes);
  return decode_nmea(a, bytes);
}

}  // namespace

void add_decode_command(CLI::App& app, Commands& out) {
  auto args = std::make_shared<DecodeArgs>();
  auto* cmd = app.add_subcommand(
      "decode",
      "decode a device log: IMUnav .BIN / logger CSV -> logger CSV (--out) or dataset (--dataset); UBX / NMEA -> gnss.csv (--out)");
  cmd->add_option("FILE", args->file, "IMUnav .BIN or logger .csv, UBX (.ubx) or NMEA 0183 text; the type is told by content")
      ->required();
  cmd->add_option("--out", args->out, "IMUnav: the logger CSV layout; UBX / NMEA: a contract gnss.csv");
  cmd->add_option("--dataset", args->dataset, "IMUnav: write a contract dataset directory (imu.csv, mag.csv, gnss.csv, dataset.json)");
  cmd->add_option("--type", args->type, "auto (default), bin, csv, ubx or nmea")
      ->check(CLI::IsMember({"auto", "bin", "csv", "ubx", "nmea"}));
  cmd->add_option("--imu", args->imu, "IMUnav dataset: IMU samples from the adis (ADIS16505, default) or mpu (MPU6050) block")
      ->check(CLI::IsMember({"adis", "mpu"}));
  cmd->add_option("--sensor-to-body-rpy", args->rpy,
                  "IMUnav dataset: sensor_to_body as roll,pitch,yaw in degrees (default 180,0,90: x_body = y_sensor, "
                  "y_body = x_sensor, z_body = -z_sensor)");
  cmd->add_option("--calibration", args->calibration,
                  "IMUnav dataset: apply a sensor calibration from 'imunav calibrate' to the samples written");
  cmd->add_flag("--force", args->force, "replace an existing --out file or the dataset files of an existing --dataset folder");
  cmd->add_flag("--allow-no-checksum", args->allow_no_checksum, "NMEA: accept sentences without *hh");
  cmd->add_option("--uere", args->uere, "NMEA: h_acc = HDOP * UERE (m, default 2.5)")->check(CLI::PositiveNumber);
  cmd->add_flag("-q,--quiet", args->quiet, "no report on stderr");
  out.push_back({cmd, [args] { return run_decode(*args); }});
}

}  // namespace imunav::cli
