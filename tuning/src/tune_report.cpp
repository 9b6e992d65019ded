// The tuned configuration file of imunav tune: the configuration with its tuning_report
// (identified sensor figures, costs, parameters, the datasets' and the validation datasets'
// errors, error-to-sigma ratios and mean NIS before / after, warnings).
#include "imunav/tuning/tune.hpp"

#include <cmath>

#include "imunav/io/config_loader.hpp"

namespace imunav::tuning {
namespace {

using nlohmann::json;

json value_json(const Eigen::Vector3d& v) {
  if (v[0] == v[1] && v[1] == v[2]) return v[0];
  return json::array({v[0], v[1], v[2]});
}

json consistency_json(const Consistency& c, bool has_truth) {
  json j;
  if (has_truth) {
    j["errors"] = analysis::error_stats_to_json(c.errors);
    j["error_to_sigma"] = std::isfinite(c.error_to_sigma) ? json(c.error_to_sigma) : json(nullptr);
  }
  json s = json::array();
  for (const StreamConsistency& x : c.streams)
    s.push_back({{"stream", x.stream}, {"updates", x.updates}, {"dof", x.dof}, {"mean_nis", x.mean_nis}, {"nis_ratio", x.nis_ratio()}});
  j["innovations"] = s;
  return j;
}

json datasets_json(const std::vector<DatasetCost>& v, const std::string& cost_kind, bool costs) {
  json ds = json::array();
  for (const auto& d : v) {
    json x = {{"name", d.name}};
    if (costs) {
      x["cost_before"] = d.cost_before;
      x["cost_after"] = d.cost_after;
      x[cost_kind == "nll" ? "updates" : "residuals"] = d.updates;
      x["held"] = {{"gnss_time_offset_s", d.time_offset_s},
                   {"gnss_velocity_lag_s", d.velocity_lag_s},
                   {"gnss_correlation_noise_scale", d.correlation_noise_scale}};
    }
    x["before"] = consistency_json(d.before, d.has_truth);
    x["after"] = consistency_json(d.after, d.has_truth);
    ds.push_back(x);
  }
  return ds;
}

}  // namespace

nlohmann::json identified_sensor_figures(const imunav::Config& c, double fs) {
  const imunav::ProcessNoiseConfig& p = c.process_noise;
  json j;
  j["imu_sample_rate_hz"] = fs;
  j["gyro_noise_density"] = value_json((p.gyroscope_noise / fs).cwiseSqrt());
  j["accel_noise_density"] = value_json((p.accelerometer_noise / fs).cwiseSqrt());
  j["gyro_bias_random_walk"] = value_json((p.gyroscope_bias_noise * fs).cwiseSqrt());
  j["accel_bias_random_walk"] = value_json((p.accelerometer_bias_noise * fs).cwiseSqrt());
  j["mag_noise_ut"] = c.mag.noise_ut;
  j["gnss_position_noise_scale"] = c.gnss.position_noise_scale;
  j["gnss_velocity_noise_scale"] = c.gnss.velocity_noise_scale;
  j["units"] = {{"gyro_noise_density", "rad/s/sqrt(Hz)"},
                {"accel_noise_density", "m/s^2/sqrt(Hz)"},
                {"gyro_bias_random_walk", "rad/s^2/sqrt(Hz)"},
                {"accel_bias_random_walk", "m/s^3/sqrt(Hz)"},
                {"mag_noise_ut", "uT"}};
  return j;
}

nlohmann::json tuned_config_json(const TuneResult& r) {
  json j = io::config_to_json(r.config);
  json rep;
  rep["identified"] = identified_sensor_figures(r.config, r.imu_sample_rate_hz);
  rep["cost"] = {{"kind", r.cost_kind},
                 {"meaning", r.cost_kind == "nll" ? "sum over datasets of ln det S + r^T S^-1 r over the fused updates of the sensors and of the aids whose noises are tuned (GNSS and magnetometer gates off)"
                                                  : "0.5 * sum of squared weighted per-epoch errors against truth.csv (GNSS and magnetometer gates off)"},
                 {"before", r.cost_before},
                 {"after", r.cost_after},
                 {"objective_meaning", "what the optimiser lowers: the scaled cost plus the consistency penalties and the prior"},
                 {"objective_before", r.objective_before},
                 {"objective_after", r.objective_after},
                 {"objective_optimised", r.objective_optimised},
                 {"prior_decades", r.prior_decades},
                 {"prior_cost", r.prior_cost}};
  rep["objective"] = to_string(r.objective);
  rep["iterations"] = r.iterations;
  rep["rounds"] = r.rounds;
  rep["filter_runs"] = r.filter_runs;
  rep["termination"] = r.termination;
  rep["run_time_s"] = r.run_time_s;
  json ps = json::array();
  for (const auto& p : r.params)
    ps.push_back({{"key", p.key}, {"unit", p.unit}, {"start", p.start}, {"value", p.value}, {"optimised", p.optimised}, {"lower", p.lower},
                  {"upper", p.upper}, {"at_bound", p.at_bound}, {"plausible_bound", p.plausible_bound}});
  rep["parameters"] = ps;
  rep["bounds_hit"] = r.bounds_hit;
  // before / after: the start and the tuned configuration, output of the objective (assess()).
  rep["datasets"] = datasets_json(r.datasets, r.cost_kind, true);
  if (!r.validation.empty()) rep["validation"] = datasets_json(r.validation, r.cost_kind, false);
  rep["warnings"] = r.warnings;
  j["tuning_report"] = rep;
  return j;
}

}  // namespace imunav::tuning
