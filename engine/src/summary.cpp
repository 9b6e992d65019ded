// summary.json's content: what was fused, gated or skipped, and the setup it was fused with.
#include "imunav/engine/fuse.hpp"

#include <cmath>

namespace imunav::engine {
namespace {

nlohmann::json counts_json(const StreamCounts& c) {
  return {{"input", c.input},           {"fused", c.fused},
          {"gated", c.gated},           {"failed", c.failed},
          {"below_min_fix", c.below_min_fix}, {"outside_imu_time", c.outside_imu},
          {"before_alignment", c.before_alignment}, {"disabled", c.disabled}, {"excluded", c.excluded}, {"resets", c.resets},
          {"mean_nis", c.fused ? c.nis_sum / static_cast<double>(c.fused) : 0.0}};
}

}  // namespace

nlohmann::json scale_factors_json(const ScaleFactorEstimate& e) {
  const auto v = [](const Eigen::Vector3d& x) { return nlohmann::json::array({x.x(), x.y(), x.z()}); };
  return {{"gyro", v(e.gyro)},
          {"gyro_sigma", v(e.gyro_sigma)},
          {"accel", v(e.accel)},
          {"accel_sigma", v(e.accel_sigma)},
          {"model", "w_meas = (1 + k) w + b, per axis (relative)"}};
}

nlohmann::json summary_to_json(const FuseSummary& s) {
  nlohmann::json j;
  // Without a geodetic reference only its source ("none"): no coordinates to mistake for one.
  if (has_geodetic_reference(s))
    j["reference"] = {{"lat_deg", s.reference.lat_deg}, {"lon_deg", s.reference.lon_deg},
                      {"alt_m", s.reference.alt_m},     {"source", s.reference_source}};
  else
    j["reference"] = {{"source", s.reference_source}};
  j["start_utc"] = s.start_utc;
  j["decimal_year"] = s.decimal_year;
  j["magnetic_model"] = s.magnetic_model;
  j["gnss_time_offset_s"] = s.gnss_time_offset_s;
  {
    const GnssLatencyEstimate& e = s.gnss_time_offset_estimate;
    const auto fin = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
    j["gnss_time_offset_estimate"] = {{"status", e.status},          {"reason", e.reason},
                                      {"value_s", fin(e.value_s)},    {"sigma_s", fin(e.sigma_s)},
                                      {"nll_gain", fin(e.nll_gain)},  {"threshold", fin(e.threshold)},
                                      {"updates", e.updates},         {"gated_at_zero", e.gated_at_zero},
                                      {"gated_at_value", e.gated_at_value}, {"passes", e.passes},
                                      {"window_s", e.window_s},       {"run_time_s", e.run_time_s},
                                      {"velocity", {{"status", e.velocity_status},
                                                    {"value_s", fin(e.velocity_value_s)},
                                                    {"sigma_s", fin(e.velocity_sigma_s)},
                                                    {"gain", fin(e.velocity_gain)},
                                                    {"fixes", e.velocity_fixes},
                                                    {"lag_applied_s", e.velocity_lag_s},
                                                    {"fixes_without_velocity", e.velocity_dropped}}}};
  }
  {
    const GnssCorrelationEstimate& e = s.gnss_correlation_estimate;
    const auto fin = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
    j["gnss_correlation_estimate"] = {{"status", e.status},
                                      {"reason", e.reason},
                                      {"fix_interval_s", fin(e.fix_interval_s)},
                                      {"pairs", e.pairs},
                                      {"lag_s", {fin(e.lag_s[0]), fin(e.lag_s[1])}},
                                      {"ratio", {fin(e.ratio[0]), fin(e.ratio[1])}},
                                      {"ratio_sigma", {fin(e.ratio_sigma[0]), fin(e.ratio_sigma[1])}},
                                      {"correlation_s", fin(e.correlation_s)},
                                      {"noise_scale", e.noise_scale},
                                      {"window_s", e.window_s},
                                      {"run_time_s", e.run_time_s}};
  }
  j["imu_sample_rate_hz"] = s.imu_sample_rate_hz;
  j["gravity_m_s2"] = s.gravity_m_s2;
  j["geomagnetic_field_ned_ut"] = {s.field_ned_ut.x(), s.field_ned_ut.y(), s.field_ned_ut.z()};
  j["declination_deg"] = s.declination_deg;
  const Alignment& a = s.alignment;
  j["alignment"] = {{"t", a.t},
                    {"still", a.still},
                    {"leveling", a.leveling},
                    {"leveling_residual_deg", std::isfinite(a.leveling_residual_deg) ? nlohmann::json(a.leveling_residual_deg) : nlohmann::json(nullptr)},
                    {"roll_deg", a.roll_deg},
                    {"pitch_deg", a.pitch_deg},
                    {"yaw_deg", a.yaw_deg},
                    {"heading_source", a.heading_source},
                    {"course_method", a.course_method},
                    {"heading_known", a.heading_known},
                    {"heading_t", a.heading_t},
                    {"heading_sigma_deg", a.heading_sigma_deg},
                    {"velocity_source", a.velocity_source},
                    {"speed_m_s", a.speed_m_s}};
  const MagJudgement& m = s.mag_judge;
  const auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  j["mag_judge"] = {{"status", m.status},
                    {"noise_scale", m.noise_scale},
                    {"location_known", m.location_known},
                    {"magnitude_ut", num(m.magnitude_ut)},
                    {"wmm_magnitude_ut", num(m.wmm_magnitude_ut)},
                    {"magnitude_spread_pct", num(m.magnitude_spread_pct)},
                    {"inclination_deg", num(m.inclination_deg)},
                    {"wmm_inclination_deg", num(m.wmm_inclination_deg)},
                    {"heading_residual_deg", num(m.heading_residual_deg)},
                    {"bias_fitted", m.bias_fitted},
                    {"bias_ut", {m.bias_ut.x(), m.bias_ut.y(), m.bias_ut.z()}},
                    {"bias_sigma_ut", {m.bias_sigma_ut.x(), m.bias_sigma_ut.y(), m.bias_sigma_ut.z()}},
                    {"windows",
                     {{"magnitude", m.magnitude_windows},
                      {"inclination", m.inclination_windows},
                      {"heading", m.heading_windows}}},
                    {"excluded_s", m.excluded_total_s()},
                    {"excluded_spans", m.excluded_s},
                    {"reasons", m.reasons}};
  const PlatformDecision& p = s.platform;
  const auto vec = [&](const Eigen::Vector3d& v) { return nlohmann::json::array({num(v.x()), num(v.y()), num(v.z())}); };
  j["platform"] = {{"mode", p.mode},
                   {"detected", p.detected},
                   {"source", p.source},
                   {"reason", p.reason},
                   {"reference_pass", p.reference_pass},
                   {"reference_end_t", num(p.reference_end_t)},
                   {"reference_smoothed", p.reference_smoothed},
                   {"vehicle",
                    {{"moving_s", p.vehicle_moving_s},
                     {"lateral_ratio", num(p.lateral_ratio)},
                     {"lateral_allowance", num(p.lateral_allowance)},
                     {"roll_p90_deg", num(p.roll_p90_deg)},
                     {"slow_s", p.slow_s},
                     {"slow_still_fraction", num(p.slow_still_fraction)},
                     {"steep_s", p.steep_s},
                     {"forward_axis_b", vec(p.forward_b)}}},
                   {"walking",
                    {{"moving_s", p.walk_moving_s},
                     {"cadence_fraction", num(p.cadence_fraction)},
                     {"cadence_hz", num(p.cadence_hz)},
                     {"speed_m_s", num(p.walk_speed_m_s)},
                     {"axis_offset_deg", num(p.walk_axis_offset_deg)}}},
                   {"mount", {{"estimated", p.mount_estimated}, {"rpy_deg", vec(p.mount_rpy_deg)}}}};
  j["counts"] = {{"imu",
                  {{"input", s.imu.input},
                   {"used", s.imu.used},
                   {"gaps", s.imu.gaps},
                   {"max_gap_s", s.imu.max_gap_s},
                   {"max_gap_at_t", s.imu.max_gap_at_t},
                   {"saturated", s.imu.saturated}}},
                 {"mag", counts_json(s.mag)},
                 {"gnss_position", counts_json(s.gnss_position)},
                 {"gnss_velocity", counts_json(s.gnss_velocity)},
                 {"zupt", counts_json(s.zupt)},
                 {"zaru", counts_json(s.zaru)},
                 {"nhc", counts_json(s.nhc)},
                 {"steps", counts_json(s.steps)},
                 {"still_periods", s.still_periods},
                 {"filter", {{"covariance_repairs", s.filter.covariance_repairs}}},
                 {"events", {{"recorded", s.events.size()}, {"dropped", s.events_dropped}}}};
  if (s.scale_factors.estimated) j["scale_factors"] = scale_factors_json(s.scale_factors);
  j["output_rows"] = s.output_rows;
  j["run_time_s"] = s.run_time_s;
  j["warnings"] = s.warnings;
  j["verdict"] = {{"status", s.verdict.status}, {"reasons", s.verdict.reasons}};
  return j;
}

}  // namespace imunav::engine
