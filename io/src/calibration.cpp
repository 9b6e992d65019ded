#include "imunav/io/calibration.hpp"

#include <cmath>
#include <vector>

#include <Eigen/LU>

#include "imunav/base/error.hpp"
#include "imunav/base/files.hpp"
#include "imunav/base/strict_json.hpp"

namespace imunav::io {
namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& src, const std::string& key, const std::string& msg) {
  throw imunav::InputError(src, 0, key, msg, imunav::FieldKind::key);
}

Eigen::Vector3d read_vec(const json& v, const std::string& src, const std::string& key) {
  if (!v.is_array() || v.size() != 3) bad(src, key, "expected an array of 3 numbers");
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
      bad(src, key + "[" + std::to_string(i) + "]", "expected a finite number");
    out[i] = v[i].get<double>();
  }
  return out;
}

Eigen::Matrix3d read_mat(const json& v, const std::string& src, const std::string& key) {
  if (!v.is_array() || v.size() != 3) bad(src, key, "expected 3 rows of 3 numbers");
  Eigen::Matrix3d M;
  for (int r = 0; r < 3; ++r) M.row(r) = read_vec(v[r], src, key + "[" + std::to_string(r) + "]").transpose();
  if (!(std::abs(M.determinant()) > 1e-12)) bad(src, key, "the matrix is singular");
  return M;
}

json vec_json(const Eigen::Vector3d& v) { return json::array({v[0], v[1], v[2]}); }
json mat_json(const Eigen::Matrix3d& M) {
  json j = json::array();
  for (int r = 0; r < 3; ++r) j.push_back(vec_json(M.row(r).transpose()));
  return j;
}

TriadCorrection read_triad(const json& v, const std::string& src, const std::string& key) {
  if (!v.is_object()) bad(src, key, "expected an object with \"matrix\" and/or \"bias\"");
  TriadCorrection t;
  for (const auto& [k, x] : v.items()) {
    if (k == "matrix") t.matrix = read_mat(x, src, key + ".matrix");
    else if (k == "bias") t.bias = read_vec(x, src, key + ".bias");
    else if (k == "report") t.report = x;
    else bad(src, key + "." + k, "unknown key (expected matrix, bias, report)");
  }
  return t;
}

}  // namespace

Eigen::Vector3d TriadCorrection::invert(const Eigen::Vector3d& corrected) const {
  return matrix.lu().solve(corrected) + bias;
}

void apply_calibration(imunav::Dataset& data, const Calibration& cal) {
  std::vector<std::string> what;
  if (cal.accel || cal.gyro)
    for (imunav::ImuSample& s : data.imu) {
      if (cal.accel) s.f_s = cal.accel->apply(s.f_s);
      if (cal.gyro) s.w_s = cal.gyro->apply(s.w_s);
    }
  if (cal.mag)
    for (imunav::MagSample& s : data.mag) s.m_s = cal.mag->apply(s.m_s);
  if (cal.accel) what.push_back("accelerometer");
  if (cal.gyro) what.push_back("gyroscope");
  if (cal.mag) what.push_back("magnetometer");
  std::string list;
  for (std::size_t i = 0; i < what.size(); ++i)
    list += (i == 0 ? "" : i + 1 == what.size() ? " and " : ", ") + what[i];
  if (!list.empty())
    data.warnings.push_back("calibration" + (cal.source.empty() ? std::string() : " from " + cal.source) +
                            " applied to the " + list + " samples");
}

nlohmann::json calibration_to_json(const Calibration& cal) {
  json j = json::object();
  j["type"] = "imunav_calibration";
  if (!cal.source.empty()) j["source"] = cal.source;
  auto put = [&](const char* name, const std::optional<TriadCorrection>& t) {
    if (!t) return;
    json s = {{"matrix", mat_json(t->matrix)}, {"bias", vec_json(t->bias)}};
    if (!t->report.empty()) s["report"] = t->report;
    j[name] = s;
  };
  put("accel", cal.accel);
  put("gyro", cal.gyro);
  put("mag", cal.mag);
  return j;
}

Calibration calibration_from_json(const nlohmann::json& j, const std::string& src) {
  if (!j.is_object()) throw imunav::InputError(src, 0, "", "expected a JSON object at the top level", imunav::FieldKind::none);
  Calibration c;
  for (const auto& [k, v] : j.items()) {
    if (k == "accel") c.accel = read_triad(v, src, k);
    else if (k == "gyro") c.gyro = read_triad(v, src, k);
    else if (k == "mag") c.mag = read_triad(v, src, k);
    else if (k == "type" || k == "source") {
      if (!v.is_string()) bad(src, k, "expected a string");
      if (k == "source") c.source = v.get<std::string>();
    } else {
      bad(src, k, "unknown key (expected accel, gyro, mag, type, source)");
    }
  }
  if (!c.accel && !c.gyro && !c.mag)
    throw imunav::InputError(src, 0, "", "no \"accel\", \"gyro\" or \"mag\" section", imunav::FieldKind::none);
  return c;
}

Calibration load_calibration(const std::string& path) {
  // Syntax errors and repeated keys are InputErrors naming the file and line.
  Calibration c = calibration_from_json(strict_json::parse_json_file(path), path);
  if (c.source.empty()) c.source = path;
  return c;
}

void save_calibration(const Calibration& cal, const std::string& path) {
  imunav::write_file_atomic(path, calibration_to_json(cal).dump(2) + "\n");
}

}  // namespace imunav::io
