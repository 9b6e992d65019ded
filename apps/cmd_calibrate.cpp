// imunav calibrate accel|mag|scale: the logger's calibration procedures (tuning/calibrate.hpp) and
// the IMU scale factors estimated from a drive (engine/scale_estimate.hpp).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>

#include "commands.hpp"
#include "log_input.hpp"
#include "imunav/earth/earth.hpp"
#include "imunav/earth/magnetic.hpp"
#include "imunav/engine/scale_estimate.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/tuning/calibrate.hpp"

namespace imunav::cli {
namespace {

struct CalibrateArgs {
  std::string input, out, field = "fit", config_path, calibration;
  double gravity = 0, window = 0.5, min_duration = 1.0, accel_threshold = 0, gyro_threshold = 0, n_sigma = 3.0;
  bool no_full = false, quiet = false;
};

// The mean of the dataset's GNSS fixes, if any.
bool mean_fix(const imunav::Dataset& d, earth::Geodetic& g) {
  double lat = 0, lon = 0, alt = 0;
  std::size_t n = 0;
  for (const auto& s : d.gnss)
    if (s.fix < 0 || s.fix >= 3) {
      lat += s.lat_deg;
      lon += s.lon_deg;
      alt += s.alt_m;
      ++n;
    }
  if (!n) return false;
  g = {lat / n, lon / n, alt / n};
  return true;
}

// Sections already in `path` are kept unless replaced now.
io::Calibration merge_existing(const std::string& path, io::Calibration now, bool quiet) {
  if (!std::filesystem::exists(path)) return now;
  io::Calibration old;
  try {
    old = io::load_calibration(path);
  } catch (const std::exception& e) {
    throw std::invalid_argument(path + " exists and is not a calibration file (" + e.what() + "); not overwritten");
  }
  if (!now.accel) now.accel = old.accel;
  if (!now.gyro) now.gyro = old.gyro;
  if (!now.mag) now.mag = old.mag;
  if (!quiet) std::fprintf(stderr, "%s exists: its other sections are kept\n", path.c_str());
  return now;
}

void v3(const char* name, const Eigen::Vector3d& v, const char* unit) {
  std::printf("  %-6s [% .6g, % .6g, % .6g] %s\n", name, v[0], v[1], v[2], unit);
}
void m3(const char* name, const Eigen::Matrix3d& M) {
  for (int r = 0; r < 3; ++r)
    std::printf("  %-6s [% .8f, % .8f, % .8f]\n", r == 0 ? name : "", M(r, 0), M(r, 1), M(r, 2));
}

int run_accel(const CalibrateArgs& a) {
  const imunav::Dataset d = read_dataset_or_log(a.input, a.quiet);
  tuning::StaticDetectionOptions so;
  so.window_s = a.window;
  so.min_duration_s = a.min_duration;
  so.accel_threshold_m_s2 = a.accel_threshold;
  so.gyro_threshold_rad_s = a.gyro_threshold;
  const tuning::StaticDetection det = tuning::detect_static_segments(d.imu, so);
  tuning::AccelCalibrationOptions ao;
  ao.try_full = !a.no_full;
  std::string gsrc = "given";
  earth::Geodetic at;
  if (a.gravity > 0) {
    ao.gravity_m_s2 = a.gravity;
  } else if (mean_fix(d, at)) {
    ao.gravity_m_s2 = earth::tangent_gravity(at).g0;
    gsrc = "WGS84 normal gravity at the mean GNSS fix";
  } else {
    ao.gravity_m_s2 = 9.80665;
    gsrc = "standard gravity (no GNSS fix; give --gravity for the local value)";
  }
  std::printf("%s: %zu IMU samples, %zu static segment(s) (thresholds: accel %.4g m/s^2, gyro %.4g rad/s)\n",
              a.input.c_str(), d.imu.size(), det.segments.size(), det.accel_threshold_m_s2, det.gyro_threshold_rad_s);
  for (const auto& s : det.segments)
    std::printf("  %8.2f .. %8.2f s  %6zu samples  mean f [% .4f, % .4f, % .4f]  |f| %.4f\n", s.t_start, s.t_end,
                s.samples(), s.mean_f[0], s.mean_f[1], s.mean_f[2], s.mean_f.norm());
  const tuning::AccelCalibrationResult r = tuning::calibrate_accel(det.segments, ao);
  io::Calibration cal;
  cal.source = a.input;
  cal.accel = r.accel;
  cal.accel->report["gravity_source"] = gsrc;
  cal.accel->report["thresholds"] = {{"accel_m_s2", det.accel_threshold_m_s2}, {"gyro_rad_s", det.gyro_threshold_rad_s}};
  cal.gyro = r.gyro;
  io::save_calibration(merge_existing(a.out, cal, a.quiet), a.out);
  std::printf("gravity %.5f m/s^2 (%s)\n", ao.gravity_m_s2, gsrc.c_str());
  std::printf("model: %s\n", r.message.c_str());
  std::printf("RMS of |f| - g over the poses: %.5f m/s^2 before, %.6f m/s^2 after (gain/offset %.6f%s)\n",
              r.rms_before_m_s2, r.rms_after_m_s2, r.rms_gain_offset_m_s2,
              r.full_fitted ? (", full " + std::to_string(r.rms_full_m_s2)).c_str() : "");
  m3("M", r.accel.matrix);
  v3("bias", r.accel.bias, "m/s^2");
  v3("gyro", r.gyro.bias, "rad/s (bias, mean over the static segments)");
  std::printf("calibration: %s\n", a.out.c_str());
  return 0;
}

int run_mag(const CalibrateArgs& a) {
  const imunav::Dataset d = read_dataset_or_log(a.input, a.quiet);
  if (d.mag.empty()) throw std::invalid_argument(a.input + ": no magnetometer samples");
  tuning::MagCalibrationOptions mo;
  std::string fsrc = "the volume-equivalent radius of the raw ellipsoid";
  if (a.field == "wmm") {
    earth::Geodetic at;
    if (!mean_fix(d, at) || d.info.start_utc.empty())
      throw std::invalid_argument("--field wmm needs GNSS fixes and a start_utc in the dataset");
    const earth::MagneticField wmm;
    mo.field_ut = wmm.field_ned_ut(at, earth::decimal_year_from_iso8601(d.info.start_utc)).norm();
    fsrc = "WMM2025 at the mean GNSS fix";
  } else if (a.field != "fit") {
    std::size_t used = 0;
    try {
      mo.field_ut = std::stod(a.field, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != a.field.size() || !(mo.field_ut > 0))
      throw std::invalid_argument("--field: expected fit, wmm or a magnitude in uT, got '" + a.field + "'");
    fsrc = "given";
  }
  const tuning::MagCalibrationResult r = tuning::calibrate_mag(d.mag, mo);
  io::Calibration cal;
  cal.source = a.input;
  cal.mag = r.mag;
  cal.mag->report["field_source"] = fsrc;
  io::save_calibration(merge_existing(a.out, cal, a.quiet), a.out);
  std::printf("%s: %zu magnetometer samples (%zu used for the fit), field %.3f uT (%s)\n", a.input.c_str(), r.samples,
              r.used, r.field_ut, fsrc.c_str());
  std::printf("field magnitude: before %.3f +- %.3f uT, after %.3f +- %.3f uT (std %.2f %% -> %.2f %% of the mean)\n",
              r.mean_before_ut, r.std_before_ut, r.mean_after_ut, r.std_after_ut, 100 * r.std_before_ut / r.mean_before_ut,
              100 * r.std_after_ut / r.mean_after_ut);
  m3("M", r.mag.matrix);
  v3("hard", r.mag.bias, "uT (hard iron)");
  std::printf("calibration: %s\n", a.out.c_str());
  return 0;
}

// The scale factors of a drive with GNSS. A calibration given with --calibration is applied first
// and composed into the result (M = M_scale M_given, the given bias kept); an --out file whose
// accelerometer or gyro section would be replaced must be that file (nothing is lost silently).
int run_scale(const CalibrateArgs& a) {
  imunav::Dataset d = read_dataset_or_log(a.input, a.quiet);
  const imunav::Config config = a.config_path.empty() ? io::default_config() : io::load_config(a.config_path);
  io::Calibration given;
  if (!a.calibration.empty()) {
    given = io::load_calibration(a.calibration);
    io::apply_calibration(d, given);
  }
  io::Calibration old;  // an --out file that exists: its magnetometer section is kept
  if (a.calibration.empty() && std::filesystem::exists(a.out)) {
    try {
      old = io::load_calibration(a.out);
    } catch (const std::exception& e) {
      throw std::invalid_argument(a.out + " exists and is not a calibration file (" + e.what() + "); not overwritten");
    }
    if (old.accel || old.gyro)
      throw std::invalid_argument(a.out + " already has an accelerometer or gyroscope section, which this would replace: "
                                  "give it as --calibration " + a.out + " to estimate on top of it and compose the two, "
                                  "or write to another file");
  }
  engine::ScaleEstimateOptions o;
  o.n_sigma = a.n_sigma;
  if (!a.quiet) std::fprintf(stderr, "estimating the IMU scale factors (a forward fuse with the scale-factor states)\n");
  const engine::ScaleEstimate e = engine::estimate_imu_scale(d, config, o);
  for (const std::string& w : e.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::printf("%s: %.1f s; platform aid %s, GNSS latency %.3f s, correlation factor %.3g, magnetometer %s\n", a.input.c_str(),
              e.duration_s, e.platform.c_str(), e.gnss_time_offset_s, e.gnss_correlation_noise_scale,
              e.mag_used ? "used" : "not used");
  std::printf("forward run: %zu GNSS positions fused, %zu gated, %zu position reset(s)\n", e.gnss_fused, e.gnss_gated,
              e.position_resets);
  auto section = [&](const char* name, const engine::ScaleAxisEstimate (&axes)[3], const Eigen::Matrix3d& M,
                     const std::optional<io::TriadCorrection>& before) {
    io::TriadCorrection t;
    nlohmann::json rep = nlohmann::json::array();
    for (int i = 0; i < 3; ++i) {
      std::printf("  %-5s %c: %+8.3f %% +- %.3f %%  %s\n", name, "xyz"[i], 100 * axes[i].k, 100 * axes[i].sigma,
                  axes[i].corrected ? "corrected" : "not significant: left alone");
      rep.push_back({{"axis", std::string(1, "xyz"[i])}, {"scale_error", axes[i].k}, {"sigma", axes[i].sigma},
                     {"corrected", axes[i].corrected}});
    }
    t.matrix = before ? Eigen::Matrix3d(M * before->matrix) : M;
    if (before) t.bias = before->bias;
    t.report = {{"method", "IMU scale-factor states (batch engine forward, body axes FRD; w_meas = (1 + k) w + b)"},
                {"n_sigma", a.n_sigma}, {"axes", rep}, {"composed_with", a.calibration.empty() ? "" : a.calibration}};
    return t;
  };
  io::Calibration cal = given;
  if (!cal.mag) cal.mag = old.mag;
  cal.source = a.input;
  cal.gyro = section("gyro", e.gyro, e.gyro_matrix, given.gyro);
  cal.accel = section("accel", e.accel, e.accel_matrix, given.accel);
  if (!e.any_gyro() && !e.any_accel())
    std::printf("no scale error stands out of its uncertainty (%.3g sigma): the calibration corrects nothing\n", a.n_sigma);
  io::save_calibration(cal, a.out);
  std::printf("calibration: %s (imunav fuse --calibration %s)\n", a.out.c_str(), a.out.c_str());
  return 0;
}

}  // namespace

void add_calibrate_command(CLI::App& app, Commands& out) {
  auto* cmd = app.add_subcommand(
      "calibrate", "sensor calibration: accelerometer six-position / full model, magnetometer ellipsoid, IMU scale factors from a drive");
  cmd->require_subcommand(1);
  const char* input_help = "dataset directory (imu.csv, mag.csv) or an IMUnav .BIN / logger CSV";
  const char* out_help = "calibration JSON (for 'imunav fuse --calibration'); sections already in it are kept";

  auto acc = std::make_shared<CalibrateArgs>();
  auto* ca = cmd->add_subcommand(
      "accel", "per-axis gain and offset (and misalignment when the poses allow it) from static poses; gyro bias");
  ca->add_option("INPUT", acc->input, input_help)->required();
  ca->add_option("--out", acc->out, out_help)->required();
  ca->add_option("--gravity", acc->gravity, "local gravity in m/s^2 (default: normal gravity at the GNSS fixes, else 9.80665)")
      ->check(CLI::PositiveNumber);
  ca->add_option("--window", acc->window, "moving-variance window in s (default 0.5)")->check(CLI::PositiveNumber);
  ca->add_option("--min-duration", acc->min_duration, "shortest static segment in s (default 1)")->check(CLI::PositiveNumber);
  ca->add_option("--accel-threshold", acc->accel_threshold, "static if the moving accel std is below this (m/s^2; default auto)")
      ->check(CLI::NonNegativeNumber);
  ca->add_option("--gyro-threshold", acc->gyro_threshold, "static if the moving gyro std is below this (rad/s; default auto)")
      ->check(CLI::NonNegativeNumber);
  ca->add_flag("--no-full", acc->no_full, "gain and offset only (no misalignment)");
  ca->add_flag("-q,--quiet", acc->quiet, "no decode report on stderr");
  out.push_back({ca, [acc] { return run_accel(*acc); }});

  auto mag = std::make_shared<CalibrateArgs>();
  auto* cm = cmd->add_subcommand("mag", "hard and soft iron by an ellipsoid fit; field magnitude spread before and after");
  cm->add_option("INPUT", mag->input, input_help)->required();
  cm->add_option("--out", mag->out, out_help)->required();
  cm->add_option("--field", mag->field,
                 "corrected field magnitude: fit (the raw ellipsoid's volume-equivalent radius, default), wmm (WMM2025 at "
                 "the GNSS fixes) or a value in uT");
  cm->add_flag("-q,--quiet", mag->quiet, "no decode report on stderr");
  out.push_back({cm, [mag] { return run_mag(*mag); }});

  auto sc = std::make_shared<CalibrateArgs>();
  auto* cs = cmd->add_subcommand(
      "scale", "gyroscope and accelerometer scale factors per axis from a drive with GNSS (the scale-factor states)");
  cs->add_option("INPUT", sc->input, "recording with GNSS (dataset directory, logger .BIN, ULog, ROS 2 bag, phone export)")
      ->required();
  cs->add_option("--out", sc->out, "calibration JSON (for 'imunav fuse --calibration'); its magnetometer section is kept")
      ->required();
  cs->add_option("--config", sc->config_path, "JSON configuration (the defaults otherwise)");
  cs->add_option("--calibration", sc->calibration,
                 "a calibration applied first (imunav calibrate accel, say); the result is composed with it");
  cs->add_option("--n-sigma", sc->n_sigma, "an axis is corrected when its estimate exceeds this many sigmas (default 3)")
      ->check(CLI::PositiveNumber);
  cs->add_flag("-q,--quiet", sc->quiet, "no decode report or progress on stderr");
  out.push_back({cs, [sc] { return run_scale(*sc); }});
}

}  // namespace imunav::cli
