#include <imunav/io/dataset_reader.hpp>

#include <imunav/io/csv.hpp>
#include <imunav/io/large_buffer.hpp>

#include "imunav/base/strict_json.hpp"

#include <Eigen/Geometry>

#include <cctype>
#include <cmath>
#include <initializer_list>
#include <filesystem>
#include <system_error>

namespace imunav::io {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;


std::string join(const std::string& dir, const char* name) { return (fs::path(dir) / name).string(); }

std::string quoted_list(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "'" : ", '") + n + "'";
  return s;
}

// The contract column an ignored column was probably meant to be ("hacc" -> "h_acc"): the nearest
// by edit distance once case and '_' / '-' / ' ' are set aside, if it is near enough.
std::string meant_column(const std::string& name, const std::vector<std::string>& contract) {
  const auto fold = [](const std::string& c) {
    std::string f;
    for (char ch : c)
      if (ch != '_' && ch != '-' && ch != ' ') f += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    return f;
  };
  std::string best;
  std::size_t best_d = 3;  // at most two edits
  for (const auto& c : contract) {
    const std::size_t d = strict_json::edit_distance(fold(name), fold(c));
    if (d < best_d) best_d = d, best = c;
  }
  return best_d <= (fold(name).size() > 3 ? 2u : 0u) ? best : std::string();
}

// Warnings common to every CSV file of a dataset. `contract`: the columns the contract defines
// for the file (for "did you mean" hints on the ignored ones).
void csv_warnings(const CsvTable& t, std::vector<std::string>& warnings, const std::vector<std::string>& contract) {
  if (!t.ignored_columns.empty()) {
    std::string hints;
    for (const auto& c : t.ignored_columns) {
      const std::string m = meant_column(c, contract);
      if (!m.empty() && !t.has(m)) hints += "; '" + c + "': did you mean '" + m + "'?";
    }
    warnings.push_back(t.path + ": column" + (t.ignored_columns.size() > 1 ? "s " : " ") +
                       quoted_list(t.ignored_columns) + (t.ignored_columns.size() > 1 ? " are" : " is") +
                       " not in the dataset contract and " + (t.ignored_columns.size() > 1 ? "were" : "was") +
                       " ignored" + hints);
  }
  if (t.blank_lines_skipped > 0)
    warnings.push_back(t.path + ": " + std::to_string(t.blank_lines_skipped) + " blank line" +
                       (t.blank_lines_skipped > 1 ? "s" : "") + " between data rows skipped (first at line " +
                       std::to_string(t.first_blank_line) + ")");
}

// Values no sensor can give are input errors, not numbers to integrate: larger than any IMU,
// magnetometer or GNSS receiver measures (high-g accelerometers reach a few hundred g, the fastest
// gyros tens of rad/s, magnetometers a few thousand uT; GNSS receivers work below 100 km and are
// limited to about 500 m/s), with a wide margin so that no real recording is refused.
constexpr double kMaxSpecificForce = 2e4;  // m/s^2 (about 2000 g)
constexpr double kMaxRate = 1e3;           // rad/s
constexpr double kMaxField = 1e4;          // uT (100 gauss)
constexpr double kMaxHeight = 1e6;         // m above or below the ellipsoid
constexpr double kMaxSpeed = 1e4;          // m/s
constexpr double kMaxTime = 1e11;          // s: any clock origin in seconds (UNIX, GPS, boot)

void check_range(const CsvTable& t, std::initializer_list<const char*> columns, double limit, const char* unit,
                 const char* what) {
  for (const char* c : columns) {
    const auto* v = t.find(c);
    if (!v) continue;
    for (std::size_t i = 0; i < v->size(); ++i)
      if (std::abs((*v)[i]) > limit)  // NaN (an empty optional cell) passes
        throw t.error(i, c, "value " + format_number((*v)[i]) + " " + unit + " is beyond any " + what +
                                "'s range (|value| <= " + format_number(limit) + " " + unit + ")");
  }
}

void check_time(const CsvTable& t) {
  const auto& tt = t.col("t");
  for (std::size_t i = 0; i < tt.size(); ++i)
    if (!(std::abs(tt[i]) <= kMaxTime))
      throw t.error(i, "t", "time " + format_number(tt[i]) + " s is not a time in seconds (|t| <= " +
                                format_number(kMaxTime) + " s)");
  for (std::size_t i = 1; i < tt.size(); ++i) {
    if (tt[i] > tt[i - 1]) continue;
    if (tt[i] == tt[i - 1])
      throw t.error(i, "t", "time repeats: " + format_number(tt[i]) + " (same as line " +
                                std::to_string(t.line[i - 1]) + "); t must be strictly increasing");
    throw t.error(i, "t", "time goes backwards: " + format_number(tt[i]) + " after " + format_number(tt[i - 1]) +
                              " (line " + std::to_string(t.line[i - 1]) + "); t must be strictly increasing");
  }
}

void check_lat_lon(const CsvTable& t) {
  const auto& lat = t.col("lat");
  const auto& lon = t.col("lon");
  for (std::size_t i = 0; i < t.rows(); ++i) {
    if (!(lat[i] >= -90.0 && lat[i] <= 90.0))
      throw t.error(i, "lat", "latitude " + format_number(lat[i]) + " deg is outside [-90, 90]");
    if (!(lon[i] >= -180.0 && lon[i] < 360.0))
      throw t.error(i, "lon", "longitude " + format_number(lon[i]) + " deg is outside [-180, 360)");
  }
}

void check_non_negative(const CsvTable& t, const char* name) {
  const auto* c = t.find(name);
  if (!c) return;
  for (std::size_t i = 0; i < c->size(); ++i)
    if ((*c)[i] < 0.0) throw t.error(i, name, "negative accuracy " + format_number((*c)[i]) + " (a 1-sigma must be >= 0)");
}

// Columns that only make sense together (vn,ve or qw,qx,qy,qz): all present or none; and in each
// row all cells given or all empty. Returns true if the group is present.
bool check_group(const CsvTable& t, const std::vector<std::string>& names) {
  std::vector<std::string> present, absent;
  for (const auto& n : names) (t.has(n) ? present : absent).push_back(n);
  if (present.empty()) return false;
  std::string all;
  for (const auto& n : names) all += (all.empty() ? "" : ",") + n;
  if (!absent.empty())
    throw InputError(t.path, 1, absent.front(),
                     "columns " + all + " must be given together: missing " + quoted_list(absent),
                     FieldKind::none);
  for (std::size_t i = 0; i < t.rows(); ++i) {
    std::size_t empty = 0;
    std::string first_empty;
    std::string first_given;
    for (const auto& n : names) {
      if (std::isnan(t.col(n)[i])) {
        if (empty++ == 0) first_empty = n;
      } else if (first_given.empty()) {
        first_given = n;
      }
    }
    if (empty != 0 && empty != names.size())
      throw t.error(i, first_empty,
                    "empty cell while '" + first_given + "' has a value: " + all + " must be all given or all empty");
  }
  return true;
}

void time_span_warning(const std::vector<double>& t, const Dataset& ds, const std::string& path,
                       std::vector<std::string>& warnings) {
  if (t.empty() || ds.imu.empty()) return;
  const double a = ds.imu.front().t, b = ds.imu.back().t;
  if (t.back() < a || t.front() > b)
    warnings.push_back(path + ": all " + std::to_string(t.size()) + " samples (t = " + format_number(t.front()) +
                       " .. " + format_number(t.back()) + ") lie outside the IMU time span (t = " + format_number(a) +
                       " .. " + format_number(b) + "); the files must share one clock");
}

// ---- dataset.json ----

double json_number(const json& v, const std::string& path, const std::string& key) {
  if (!v.is_number()) throw InputError(path, 0, key, "expected a number, got " + strict_json::describe(v), FieldKind::key);
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw InputError(path, 0, key, "not a finite number", FieldKind::key);
  return d;
}

Eigen::Vector3d json_vector3(const json& v, const std::string& path, const std::string& key) {
  if (!v.is_array() || v.size() != 3)
    throw InputError(path, 0, key, "expected an array of 3 numbers, got " + strict_json::describe(v), FieldKind::key);
  Eigen::Vector3d r;
  for (int i = 0; i < 3; ++i) r[i] = json_number(v[static_cast<std::size_t>(i)], path, key + "[" + std::to_string(i) + "]");
  return r;
}

std::string json_string(const json& v, const std::string& path, const std::string& key) {
  if (!v.is_string()) throw InputError(path, 0, key, "expected a string, got " + strict_json::describe(v), FieldKind::key);
  return v.get<std::string>();
}

Eigen::Matrix3d read_sensor_to_body(const json& v, const std::string& path) {
  const std::string key = "sensor_to_body";
  if (!v.is_object())
    throw InputError(path, 0, key,
                     "expected an object {\"rpy_deg\": [r, p, y]} or {\"matrix\": [[...], [...], [...]]}, got " +
                         strict_json::describe(v),
                     FieldKind::key);
  for (const auto& [k, _] : v.items())
    if (k != "rpy_deg" && k != "matrix")
      throw InputError(path, 0, key + "." + k, "unknown key (sensor_to_body takes either 'rpy_deg' or 'matrix')",
                       FieldKind::key);
  if (v.size() != 1)
    throw InputError(path, 0, key, "give exactly one of 'rpy_deg' and 'matrix'", FieldKind::key);
  if (v.contains("rpy_deg")) {
    const Eigen::Vector3d rpy = json_vector3(v["rpy_deg"], path, key + ".rpy_deg");
    return rotation_from_rpy_deg(rpy[0], rpy[1], rpy[2]);
  }
  const json& m = v["matrix"];
  const std::string mkey = key + ".matrix";
  if (!m.is_array() || m.size() != 3)
    throw InputError(path, 0, mkey, "expected an array of 3 rows of 3 numbers, got " + strict_json::describe(m),
                     FieldKind::key);
  Eigen::Matrix3d R;
  for (std::size_t r = 0; r < 3; ++r) {
    const Eigen::Vector3d row = json_vector3(m[r], path, mkey + "[" + std::to_string(r) + "]");
    R.row(static_cast<Eigen::Index>(r)) = row.transpose();
  }
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  if (ortho > 1e-6 || std::abs(det - 1.0) > 1e-6)
    throw InputError(path, 0, mkey,
                     "not a rotation matrix: max |R^T R - I| = " + format_number(ortho) + ", det = " +
                         format_number(det) + " (need orthonormal with det +1 within 1e-6)",
                     FieldKind::key);
  return R;
}

void read_info(const std::string& path, DatasetInfo& info, std::vector<std::string>& warnings) {
  const json j = strict_json::parse_json_file(path);
  if (!j.is_object())
    throw InputError(path, 0, "", "expected a JSON object at the top level, got " + strict_json::describe(j),
                     FieldKind::none);
  for (const auto& [k, v] : j.items()) {
    if (k == "name") {
      info.name = json_string(v, path, k);
    } else if (k == "description") {
      info.description = json_string(v, path, k);
    } else if (k == "time_origin") {
      info.time_origin = json_string(v, path, k);
    } else if (k == "start_utc") {
      info.start_utc = json_string(v, path, k);
      if (!info.start_utc.empty() && !is_iso8601(info.start_utc))
        throw InputError(path, 0, k,
                         "not an ISO 8601 date/time: \"" + info.start_utc + "\" (e.g. \"2025-08-28T17:30:22Z\")",
                         FieldKind::key);
    } else if (k == "sensor_to_body") {
      info.R_body_sensor = read_sensor_to_body(v, path);
    } else if (k == "gnss_lever_arm_m") {
      info.gnss_lever_arm_b = json_vector3(v, path, k);
    } else if (k == "truth_source") {
      info.truth_source = json_string(v, path, k);
    } else if (k == "truth_independent") {
      if (!v.is_boolean())
        throw InputError(path, 0, k, "expected true or false, got " + strict_json::describe(v), FieldKind::key);
      info.truth_independent = v.get<bool>();
    } else {
      warnings.push_back(path + ": unknown key '" + k +
                         "' ignored (the contract defines name, description, start_utc, sensor_to_body, "
                         "gnss_lever_arm_m, time_origin, truth_source, truth_independent)");
    }
  }
}


}  // namespace

Dataset read_dataset(const std::string& dir) {
  Dataset ds;
  ds.dir = dir;
  std::error_code ec;
  if (!fs::exists(dir, ec))
    throw InputError(dir, 0, "", "dataset directory does not exist", FieldKind::none);
  if (!fs::is_directory(dir, ec))
    throw InputError(dir, 0, "", "not a directory (a dataset is a directory holding imu.csv)", FieldKind::none);

  const std::string imu_path = join(dir, "imu.csv");
  const std::string mag_path = join(dir, "mag.csv");
  const std::string gnss_path = join(dir, "gnss.csv");
  const std::string truth_path = join(dir, "truth.csv");
  const std::string json_path = join(dir, "dataset.json");

  if (!fs::exists(imu_path, ec))
    throw InputError(imu_path, 0, "", "required file is missing (every dataset needs imu.csv with t,ax,ay,az,gx,gy,gz)",
                     FieldKind::none);

  if (fs::exists(json_path, ec)) read_info(json_path, ds.info, ds.warnings);

  // imu.csv (required)
  {
    const CsvTable t = read_csv(imu_path, {"t", "ax", "ay", "az", "gx", "gy", "gz"});
    csv_warnings(t, ds.warnings, {"t", "ax", "ay", "az", "gx", "gy", "gz"});
    if (t.rows() == 0) throw InputError(imu_path, 0, "", "no data rows (only a header)", FieldKind::none);
    check_time(t);
    check_range(t, {"ax", "ay", "az"}, kMaxSpecificForce, "m/s^2", "accelerometer");
    check_range(t, {"gx", "gy", "gz"}, kMaxRate, "rad/s", "gyroscope");
    const auto &tt = t.col("t"), &ax = t.col("ax"), &ay = t.col("ay"), &az = t.col("az");
    const auto &gx = t.col("gx"), &gy = t.col("gy"), &gz = t.col("gz");
    reserve_large(ds.imu, t.rows());  // filled once (resize would first write every sample as zeros)
    for (std::size_t i = 0; i < t.rows(); ++i)
      ds.imu.push_back({tt[i], Eigen::Vector3d(ax[i], ay[i], az[i]), Eigen::Vector3d(gx[i], gy[i], gz[i])});
  }

  // mag.csv
  if (fs::exists(mag_path, ec)) {
    const CsvTable t = read_csv(mag_path, {"t", "mx", "my", "mz"});
    csv_warnings(t, ds.warnings, {"t", "mx", "my", "mz"});
    if (t.rows() == 0) ds.warnings.push_back(mag_path + ": no data rows");
    check_time(t);
    check_range(t, {"mx", "my", "mz"}, kMaxField, "uT", "magnetometer");
    const auto &tt = t.col("t"), &mx = t.col("mx"), &my = t.col("my"), &mz = t.col("mz");
    reserve_large(ds.mag, t.rows());
    ds.mag.resize(t.rows());
    for (std::size_t i = 0; i < t.rows(); ++i) {
      ds.mag[i].t = tt[i];
      ds.mag[i].m_s = Eigen::Vector3d(mx[i], my[i], mz[i]);
    }
    time_span_warning(tt, ds, mag_path, ds.warnings);
  }

  // gnss.csv
  if (fs::exists(gnss_path, ec)) {
    const CsvTable t = read_csv(gnss_path, {"t", "lat", "lon", "alt"},
                                {"h_acc", "v_acc", "vn", "ve", "vd", "s_acc", "fix"});
    csv_warnings(t, ds.warnings, {"t", "lat", "lon", "alt", "h_acc", "v_acc", "vn", "ve", "vd", "s_acc", "fix"});
    if (t.rows() == 0) ds.warnings.push_back(gnss_path + ": no data rows");
    check_time(t);
    check_lat_lon(t);
    check_range(t, {"alt"}, kMaxHeight, "m", "GNSS receiver");
    check_range(t, {"vn", "ve", "vd"}, kMaxSpeed, "m/s", "GNSS receiver");
    for (const char* c : {"h_acc", "v_acc", "s_acc"}) check_non_negative(t, c);
    // vn,ve together; vd may be absent or empty where the source gives horizontal velocity only
    // (NMEA RMC/VTG, phones), but never given without vn,ve.
    const bool has_v = check_group(t, {"vn", "ve"});
    const auto* vd = t.find("vd");
    if (vd && !has_v) throw InputError(t.path, 1, "vd", "vd given without vn,ve", FieldKind::column);
    const auto* fix = t.find("fix");
    const auto* h_acc = t.find("h_acc");
    const auto* v_acc = t.find("v_acc");
    const auto* s_acc = t.find("s_acc");
    const auto &tt = t.col("t"), &lat = t.col("lat"), &lon = t.col("lon"), &alt = t.col("alt");
    ds.gnss.resize(t.rows());
    for (std::size_t i = 0; i < t.rows(); ++i) {
      GnssSample& s = ds.gnss[i];
      s.t = tt[i];
      s.lat_deg = lat[i];
      s.lon_deg = lon[i];
      s.alt_m = alt[i];
      if (h_acc) s.h_acc_m = (*h_acc)[i];
      if (v_acc) s.v_acc_m = (*v_acc)[i];
      if (s_acc) s.s_acc_m_s = (*s_acc)[i];
      if (has_v) {
        s.v_ned = Eigen::Vector3d(t.col("vn")[i], t.col("ve")[i], vd ? (*vd)[i] : NAN);
        if (std::isnan(s.v_ned.x()) && !std::isnan(s.v_ned.z()))
          throw t.error(i, "vd", "vd has a value while vn,ve are empty");
      }
      if (fix && !std::isnan((*fix)[i])) {
        const double f = (*fix)[i];
        if (!(f >= 0.0 && f <= 6.0) || f != std::floor(f))
          throw t.error(i, "fix",
                        "fix must be an integer 0..6 (0 none, 2 2D, 3 3D, 4 DGNSS, 5 RTK float, 6 RTK fixed), got " +
                            format_number(f));
        s.fix = static_cast<int>(f);
      }
    }
    time_span_warning(tt, ds, gnss_path, ds.warnings);
  }

  // truth.csv
  if (fs::exists(truth_path, ec)) {
    const CsvTable t = read_csv(truth_path, {"t", "lat", "lon", "alt"}, {"vn", "ve", "vd", "qw", "qx", "qy", "qz"});
    csv_warnings(t, ds.warnings, {"t", "lat", "lon", "alt", "vn", "ve", "vd", "qw", "qx", "qy", "qz"});
    if (t.rows() == 0) ds.warnings.push_back(truth_path + ": no data rows");
    check_time(t);
    check_lat_lon(t);
    check_range(t, {"alt"}, kMaxHeight, "m", "reference");
    check_range(t, {"vn", "ve", "vd"}, kMaxSpeed, "m/s", "reference");
    const bool has_v = check_group(t, {"vn", "ve", "vd"});
    const bool has_q = check_group(t, {"qw", "qx", "qy", "qz"});
    const auto &tt = t.col("t"), &lat = t.col("lat"), &lon = t.col("lon"), &alt = t.col("alt");
    ds.truth.resize(t.rows());
    for (std::size_t i = 0; i < t.rows(); ++i) {
      TruthSample& s = ds.truth[i];
      s.t = tt[i];
      s.lat_deg = lat[i];
      s.lon_deg = lon[i];
      s.alt_m = alt[i];
      if (has_v) s.v_ned = Eigen::Vector3d(t.col("vn")[i], t.col("ve")[i], t.col("vd")[i]);
      if (has_q) {
        s.q_nb = Eigen::Vector4d(t.col("qw")[i], t.col("qx")[i], t.col("qy")[i], t.col("qz")[i]);
        if (!std::isnan(s.q_nb[0]) && std::abs(s.q_nb.norm() - 1.0) > 1e-3)
          throw t.error(i, "qw", "quaternion qw,qx,qy,qz is not a unit quaternion (norm " +
                                     format_number(s.q_nb.norm()) + ", need 1 within 1e-3)");
      }
    }
    time_span_warning(tt, ds, truth_path, ds.warnings);
  }
  return ds;
}

}  // namespace imunav::io
