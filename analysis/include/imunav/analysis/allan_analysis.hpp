// Allan deviation analysis of a static IMU recording (IEEE Std 952-1997, Annex C), built on
// analysis/allan.hpp (the overlapping Allan deviation itself).
//
// Per axis, the figures read off the overlapping ADEV curve:
//   noise density N (white noise, angle / velocity random walk): the line of slope -1/2 fitted to
//     the first (shortest-tau) run of points left of the minimum whose local slope is -1/2 +-
//     slope_tolerance, read at tau = 1 s (ADEV_white = N / sqrt(tau)); if no point qualifies,
//     the point whose slope is closest to -1/2;
//   bias instability: the minimum of the ADEV over the points averaging at least minimum_clusters
//     (flagged minimum_at_edge when that is the longest such tau: the curve may still fall). `bias_instability` is that floor itself, which is
//     what the simulator's presets (configs/sensors, sim/sensors.hpp: "the Allan-deviation
//     floor B, the datasheet's in-run bias stability") mean by gyro_bias_instability; the IEEE
//     flicker coefficient B = floor / 0.664 (ADEV_flicker = sqrt(2 ln 2 / pi) B) is given as
//     bias_instability_coefficient;
//   bias random walk K (rate random walk): the line of slope +1/2 fitted to the points right of
//     the minimum whose local slope is +1/2 +- slope_tolerance and that average over at least
//     min_clusters independent clusters, read at tau = 3 s (ADEV_rw = K sqrt(tau / 3)); NaN when
//     no point qualifies (the recording is too short to show it), with the upper bound
//     min over tau of ADEV(tau) sqrt(3 / tau).
// The fits weight each point by its number of independent clusters (N - 2m) / m. The samples are
// taken as consecutive at the median rate (gaps are counted, not filled).
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "imunav/base/dataset.hpp"
#include "imunav/analysis/allan.hpp"

namespace imunav::analysis {

struct AllanOptions {
  int per_decade = 10;            // cluster sizes per decade
  double slope_tolerance = 0.15;  // around -1/2 and +1/2
  double min_clusters = 8;        // (N - 2m) / m at least this for the random-walk points
  double minimum_clusters = 30;   // ... and for the points searched for the minimum (about 13 % error)
};

struct AllanAxisFigures {
  std::vector<analysis::AllanPoint> curve;
  double noise_density = NAN;          // units/sqrt(Hz)
  std::size_t noise_points = 0;        // points on the -1/2 fit (0: nearest-slope fallback)
  double bias_instability = NAN;       // units: the ADEV minimum
  double bias_instability_coefficient = NAN;  // units: minimum / 0.664 (IEEE B)
  double tau_at_minimum_s = NAN;
  bool minimum_at_edge = false;        // the minimum is at the longest reliable tau: an upper bound
  double bias_random_walk = NAN;       // units/s/sqrt(Hz) = units/sqrt(s); NaN: not observable
  std::size_t random_walk_points = 0;
  double bias_random_walk_upper_bound = NAN;  // when not observable: ADEV(tau_max) sqrt(3 / tau_max)
};

struct AllanAnalysis {
  double rate_hz = 0, duration_s = 0;
  std::size_t samples = 0, gaps = 0;  // gaps: intervals longer than 1.5 median intervals
  std::array<AllanAxisFigures, 3> gyro, accel;  // rad/s; m/s^2 (sensor axes x, y, z)
};

// Needs at least 100 samples; std::invalid_argument otherwise.
AllanAnalysis analyse_allan(const std::vector<imunav::ImuSample>& imu, const AllanOptions& opt = {});
// The figures of one signal (used by analyse_allan; exposed for tests).
AllanAxisFigures allan_figures(const std::vector<double>& y, double rate_hz, const AllanOptions& opt = {});

// The figures in the simulator's preset key names (an "imu" preset object that
// sim::load_imu_preset accepts): rate_hz, gyro_noise_density, gyro_bias_instability,
// gyro_bias_random_walk (left out when not observable), accel_... as [x, y, z].
nlohmann::json allan_preset_json(const AllanAnalysis& a, const std::string& name, const std::string& source);
// Everything: the curves (tau, adev per axis), the figures with the IEEE coefficient, the fit
// counts and the upper bounds.
nlohmann::json allan_report_json(const AllanAnalysis& a);
// A log-log SVG of the three axes' ADEV of the gyro (gyro = true, rad/s) or the accelerometer
// (m/s^2), with the fitted -1/2 and +1/2 lines dashed and the minimum circled: a standalone
// svg_plot.hpp document.
std::string allan_svg(const AllanAnalysis& a, bool gyro, const std::string& title);

}  // namespace imunav::analysis
