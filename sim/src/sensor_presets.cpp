// Sensor models from JSON: presets (configs/sensors/*.json) and scenario entries with overrides.
#include <cstdlib>
#include <filesystem>

#include <Eigen/LU>

#include "imunav/sim/sensors.hpp"
#include "imunav/base/strict_json.hpp"

#ifndef IMUNAV_DEFAULT_SENSOR_DIR
#error "IMUNAV_DEFAULT_SENSOR_DIR must be defined by the build (see sim/CMakeLists.txt)"
#endif

namespace imunav::sim {

namespace {

namespace fs = std::filesystem;
using strict_json::Bounds;
using strict_json::ObjectReader;
using nlohmann::json;

void read_meta(ObjectReader& r, const char* type, std::string& name, std::string& description, std::string& datasheet,
               std::string& notes) {
  if (const auto t = r.opt_string("type"); t && *t != type)
    r.fail_key("type", std::string("this is a \"") + *t + "\" preset where a \"" + type + "\" is expected");
  if (auto v = r.opt_string("name")) name = *v;
  if (auto v = r.opt_string("description")) description = *v;
  if (auto v = r.opt_text("datasheet")) datasheet = *v;
  if (auto v = r.opt_text("notes")) notes = *v;
}

void read_triad(ObjectReader& r, const std::string& p, const char* range_key, const char* lsb_key, TriadModel& t) {
  if (auto v = r.opt_axes(p + "noise_density", strict_json::non_negative())) t.noise_density = *v;
  if (auto v = r.opt_axes(p + "bias_instability", strict_json::non_negative())) t.bias_instability = *v;
  if (auto v = r.opt_axes(p + "bias_random_walk", strict_json::non_negative())) t.bias_random_walk = *v;
  if (auto v = r.opt_axes(p + "turn_on_bias", strict_json::non_negative())) t.turn_on_bias = *v;
  if (auto v = r.opt_axes(p + "bias")) t.bias = *v;
  if (auto v = r.opt_axes(p + "scale_factor_ppm", strict_json::closed(-1e5, 1e5))) t.scale_factor_ppm = *v;
  const std::string mis = p + "misalignment_rad";
  if (const json* v = r.get(mis)) {
    if (v->is_number()) {
      const double a = strict_json::read_number(*v, r.source(), r.key_path(mis), strict_json::closed(-0.1, 0.1));
      t.misalignment = Eigen::Matrix3d::Constant(a);
      t.misalignment.diagonal().setZero();
    } else if (v->is_array() && v->size() == 3 && (*v)[0].is_array()) {
      const json wrapped = json::object({{mis, *v}});
      ObjectReader tmp(wrapped, r.source(), r.path());
      const Eigen::Matrix3d m = *tmp.opt_matrix3(mis);
      for (int i = 0; i < 3; ++i)
        if (m(i, i) != 0) r.fail_key(mis, "the diagonal must be 0 (scale errors go to " + p + "scale_factor_ppm)");
      if (m.cwiseAbs().maxCoeff() > 0.1) r.fail_key(mis, "small angles only: every element must be in [-0.1, 0.1] rad");
      t.misalignment = m;
    } else {
      r.fail_key(mis, "expected a number (every off-diagonal element) or a 3x3 matrix with a zero diagonal, got " +
                          strict_json::describe(*v));
    }
  }
  if (auto v = r.opt_axes(range_key, strict_json::positive())) t.range = *v;
  if (auto v = r.opt_axes(lsb_key, strict_json::non_negative())) t.lsb = *v;
}

void read_imu(ObjectReader& r, ImuModel& m) {
  read_meta(r, "imu", m.name, m.description, m.datasheet, m.notes);
  m.rate_hz = r.number("rate_hz", m.rate_hz, strict_json::positive());
  read_triad(r, "gyro_", "gyro_range_rad_s", "gyro_lsb_rad_s", m.gyro);
  read_triad(r, "accel_", "accel_range_m_s2", "accel_lsb_m_s2", m.accel);
  if (auto v = r.opt_string("bias_instability_model")) {
    if (*v == "gauss_markov") m.bias_instability_model = BiasInstabilityModel::GaussMarkov;
    else if (*v == "flicker") m.bias_instability_model = BiasInstabilityModel::Flicker;
    else r.fail_key("bias_instability_model", "expected \"gauss_markov\" or \"flicker\", got \"" + *v + "\"");
  }
  m.bias_instability_correlation_s = r.number("bias_instability_correlation_s", m.bias_instability_correlation_s, strict_json::positive());
  m.flicker_min_correlation_s = r.number("flicker_min_correlation_s", m.flicker_min_correlation_s, strict_json::positive());
  m.time_jitter_s = r.number("time_jitter_s", m.time_jitter_s, strict_json::non_negative());
  m.missing_sample_probability =
      r.number("missing_sample_probability", m.missing_sample_probability, strict_json::half_open(0, 1));
  if (auto v = r.opt_integer("missing_burst_samples", strict_json::closed(1, 1e6))) m.missing_burst_samples = static_cast<int>(*v);
}

void read_mag(ObjectReader& r, MagModel& m) {
  read_meta(r, "magnetometer", m.name, m.description, m.datasheet, m.notes);
  m.rate_hz = r.number("rate_hz", m.rate_hz, strict_json::positive());
  if (auto v = r.opt_axes("noise_ut", strict_json::non_negative())) m.noise_ut = *v;
  if (auto v = r.opt_axes("hard_iron_ut")) m.hard_iron_ut = *v;
  if (const json* v = r.get("soft_iron")) {
    const json wrapped = json::object({{"soft_iron", *v}});
    ObjectReader tmp(wrapped, r.source(), r.path());
    if (v->is_array() && v->size() == 3 && (*v)[0].is_array()) {
      m.soft_iron = *tmp.opt_matrix3("soft_iron");
    } else if (v->is_number() || v->is_array()) {
      m.soft_iron = Eigen::Matrix3d(tmp.opt_axes("soft_iron", strict_json::positive())->asDiagonal());
    } else {
      r.fail_key("soft_iron", "expected a 3x3 matrix, [x, y, z] (a diagonal) or a number, got " + strict_json::describe(*v));
    }
    if (!(std::abs(m.soft_iron.determinant()) > 1e-6)) r.fail_key("soft_iron", "the matrix is singular");
  }
  if (auto v = r.opt_axes("range_ut", strict_json::positive())) m.range_ut = *v;
  if (auto v = r.opt_axes("lsb_ut", strict_json::non_negative())) m.lsb_ut = *v;
  if (const json* v = r.get("disturbances")) {
    const std::string p = r.key_path("disturbances");
    if (!v->is_array()) strict_json::fail(r.source(), p, "expected an array of objects, got " + strict_json::describe(*v));
    m.disturbances.clear();
    for (std::size_t i = 0; i < v->size(); ++i) {
      ObjectReader d((*v)[i], r.source(), strict_json::index_path(p, i));
      MagDisturbance md;
      md.start_s = d.required_number("start_s");
      md.end_s = d.required_number("end_s");
      if (!(md.end_s > md.start_s)) d.fail_key("end_s", "must be after start_s");
      const auto off = d.opt_vector3("offset_ut");
      if (!off) d.fail_key("offset_ut", "missing ([x, y, z] in uT is required)");
      md.offset_ut = *off;
      const std::string frame = d.opt_string("frame").value_or("ned");
      if (frame != "ned" && frame != "body") d.fail_key("frame", "expected \"ned\" or \"body\", got \"" + frame + "\"");
      md.body_frame = frame == "body";
      d.finish();
      m.disturbances.push_back(md);
    }
  }
}

std::vector<TimeSpan> read_spans(ObjectReader& r, const std::string& key, std::vector<double>* scales) {
  std::vector<TimeSpan> out;
  const json* v = r.get(key);
  if (!v) return out;
  const std::string p = r.key_path(key);
  if (!v->is_array()) strict_json::fail(r.source(), p, "expected an array of objects, got " + strict_json::describe(*v));
  for (std::size_t i = 0; i < v->size(); ++i) {
    ObjectReader d((*v)[i], r.source(), strict_json::index_path(p, i));
    TimeSpan s;
    s.start_s = d.required_number("start_s");
    s.end_s = d.required_number("end_s");
    if (!(s.end_s > s.start_s)) d.fail_key("end_s", "must be after start_s");
    if (scales) scales->push_back(d.required_number("sigma_scale", strict_json::positive()));
    d.finish();
    out.push_back(s);
  }
  return out;
}

void read_gnss(ObjectReader& r, GnssModel& m) {
  read_meta(r, "gnss", m.name, m.description, m.datasheet, m.notes);
  m.rate_hz = r.number("rate_hz", m.rate_hz, strict_json::positive());
  m.horizontal_sigma_m = r.number("horizontal_sigma_m", m.horizontal_sigma_m, strict_json::non_negative());
  m.vertical_sigma_m = r.number("vertical_sigma_m", m.vertical_sigma_m, strict_json::non_negative());
  m.velocity_sigma_m_s = r.number("velocity_sigma_m_s", m.velocity_sigma_m_s, strict_json::non_negative());
  m.correlation_s = r.number("correlation_s", m.correlation_s, strict_json::non_negative());
  m.reported_h_acc_m = r.number("reported_h_acc_m", m.reported_h_acc_m, strict_json::positive());
  m.reported_v_acc_m = r.number("reported_v_acc_m", m.reported_v_acc_m, strict_json::positive());
  m.reported_s_acc_m_s = r.number("reported_s_acc_m_s", m.reported_s_acc_m_s, strict_json::positive());
  m.reported_accuracy_factor = r.number("reported_accuracy_factor", m.reported_accuracy_factor, strict_json::positive());
  m.latency_s = r.number("latency_s", m.latency_s, strict_json::non_negative());
  m.first_fix_s = r.number("first_fix_s", m.first_fix_s, strict_json::non_negative());
  if (auto v = r.opt_integer("fix", strict_json::closed(0, 6))) m.fix = static_cast<int>(*v);
  m.velocity = r.boolean("velocity", m.velocity);
  m.vertical_velocity = r.boolean("vertical_velocity", m.vertical_velocity);
  m.outlier_probability = r.number("outlier_probability", m.outlier_probability, strict_json::closed(0, 1));
  m.outlier_min_m = r.number("outlier_min_m", m.outlier_min_m, strict_json::non_negative());
  m.outlier_max_m = r.number("outlier_max_m", m.outlier_max_m, strict_json::non_negative());
  if (m.outlier_max_m < m.outlier_min_m)
    r.fail_key(r.has("outlier_max_m") ? "outlier_max_m" : "outlier_min_m", "outlier_max_m must be >= outlier_min_m");
  if (r.has("outages")) m.outages = read_spans(r, "outages", nullptr);
  if (r.has("degraded")) {
    std::vector<double> scales;
    const std::vector<TimeSpan> spans = read_spans(r, "degraded", &scales);
    m.degraded.clear();
    for (std::size_t i = 0; i < spans.size(); ++i) m.degraded.push_back({spans[i], scales[i]});
  }
}

void check_imu(const ImuModel& m, ObjectReader& r) {
  if (m.bias_instability_model == BiasInstabilityModel::Flicker &&
      !(m.flicker_min_correlation_s < m.bias_instability_correlation_s))
    r.fail_key(r.has("flicker_min_correlation_s") ? "flicker_min_correlation_s" : "bias_instability_correlation_s",
               "flicker needs flicker_min_correlation_s < bias_instability_correlation_s");
}

template <class Model, class Read>
Model load_preset(const std::string& path, Read read) {
  const json j = strict_json::parse_json_file(path);
  ObjectReader r(j, path, "");
  Model m;
  read(r, m);
  r.finish();
  return m;
}

std::string resolve_preset(const std::string& name, const std::string& source, const std::string& path,
                           const PresetDirs& dirs) {
  const bool is_path = name.find('/') != std::string::npos || (name.size() > 5 && name.substr(name.size() - 5) == ".json");
  if (is_path) {
    fs::path p(name);
    if (p.is_relative()) p = fs::path(source).parent_path() / p;
    if (!fs::is_regular_file(p)) strict_json::fail(source, path, "no sensor preset file '" + p.string() + "'");
    return p.string();
  }
  std::string looked;
  for (const std::string& d : dirs.dirs) {
    const fs::path p = fs::path(d) / (name + ".json");
    if (fs::is_regular_file(p)) return p.string();
    looked += (looked.empty() ? "" : ", ") + d;
  }
  strict_json::fail(source, path, "no sensor preset '" + name + "' (looked for " + name + ".json in: " + looked + ")");
}

template <class Model, class Read>
Model from_json(const json& j, const std::string& source, const std::string& path, const PresetDirs& dirs, Read read) {
  if (j.is_string()) return load_preset<Model>(resolve_preset(j.get<std::string>(), source, path, dirs), read);
  if (!j.is_object())
    strict_json::fail(source, path, "expected a preset name or an object of model keys, got " + strict_json::describe(j));
  ObjectReader r(j, source, path);
  Model m;
  if (auto preset = r.opt_string("preset"))
    m = load_preset<Model>(resolve_preset(*preset, source, r.key_path("preset"), dirs), read);
  read(r, m);
  r.finish();
  return m;
}

}  // namespace

std::string default_sensor_dir() {
  const char* env = std::getenv("IMUNAV_SENSOR_DIR");
  if (env != nullptr && *env != '\0') return env;
  return IMUNAV_DEFAULT_SENSOR_DIR;
}

namespace {
void read_imu_checked(ObjectReader& r, ImuModel& m) {
  read_imu(r, m);
  check_imu(m, r);
}
}  // namespace

ImuModel load_imu_preset(const std::string& path) { return load_preset<ImuModel>(path, read_imu_checked); }
MagModel load_mag_preset(const std::string& path) { return load_preset<MagModel>(path, read_mag); }
GnssModel load_gnss_preset(const std::string& path) { return load_preset<GnssModel>(path, read_gnss); }

ImuModel imu_from_json(const json& j, const std::string& source, const std::string& path, const PresetDirs& dirs) {
  return from_json<ImuModel>(j, source, path, dirs, read_imu_checked);
}
MagModel mag_from_json(const json& j, const std::string& source, const std::string& path, const PresetDirs& dirs) {
  return from_json<MagModel>(j, source, path, dirs, read_mag);
}
GnssModel gnss_from_json(const json& j, const std::string& source, const std::string& path, const PresetDirs& dirs) {
  return from_json<GnssModel>(j, source, path, dirs, read_gnss);
}

}  // namespace imunav::sim
