// Sensor calibration: the correction model, its JSON file, and its application to a dataset.
//
// Every sensor triad is corrected in its own (sensor) axes, before the sensor-to-body rotation:
//   f_corrected = M_a (f - b_a)     accelerometer (m/s^2)
//   w_corrected = M_g (w - b_g)     gyroscope (rad/s)
//   m_corrected = M_m (m - b_m)     magnetometer (uT): b_m hard iron, M_m the inverse soft iron
// A calibration file (written by `imunav calibrate`, read by `imunav fuse --calibration`) is one
// JSON object with any of the sections "accel", "gyro", "mag", each
//   {"matrix": [[3], [3], [3]] (default identity), "bias": [3] (default 0), "report": {...}}
// where "report" (what the fit found: residuals, segments, ...) is informational and ignored when
// reading, as are the top-level "type" and "source" strings. Anything else is an error naming the
// key (strict, as the run configuration).
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "imunav/base/dataset.hpp"

namespace imunav::io {

struct TriadCorrection {
  Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();  // M
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();        // b
  nlohmann::json report = nlohmann::json::object();      // informational

  Eigen::Vector3d apply(const Eigen::Vector3d& raw) const { return matrix * (raw - bias); }
  // The raw reading that the correction maps to `corrected` (M must be invertible).
  Eigen::Vector3d invert(const Eigen::Vector3d& corrected) const;
};

struct Calibration {
  std::optional<TriadCorrection> accel, gyro, mag;
  std::string source;  // what it was computed from (informational)
};

// Corrects every IMU and magnetometer sample of `data` in place with the sections present.
// Adds one line to data.warnings saying what was applied.
void apply_calibration(imunav::Dataset& data, const Calibration& cal);

nlohmann::json calibration_to_json(const Calibration& cal);
// Strict parse; `source_name` is used in messages. Throws imunav::InputError naming the key.
Calibration calibration_from_json(const nlohmann::json& j, const std::string& source_name);
// Reads a calibration file (JSON syntax errors name the line); throws imunav::InputError.
Calibration load_calibration(const std::string& path);
// Writes calibration_to_json() (2-space indent) to `path` atomically; std::runtime_error on failure.
void save_calibration(const Calibration& cal, const std::string& path);

}  // namespace imunav::io
