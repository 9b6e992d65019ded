// Conversions between the C++ structures and Python objects for the imunav module:
//   - a dataset <-> dict {"imu": {"t","ax",...}, "mag", "gnss", "truth", "info", "warnings", "dir"}
//     whose stream dicts hold one float64 numpy array per CSV column of docs/dataset-format.md
//     (gnss "fix" is int64 with -1 for no value; other empty cells are NaN);
//   - trajectory rows <-> dict {column: float64 array} with the columns of trajectory.csv;
//   - nlohmann::json <-> Python objects (through the json module: exact for numbers, NaN -> None).
// Must be included after the pybind11 headers; everything is inline (one translation unit).
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "imunav/base/dataset.hpp"
#include "imunav/io/imunav_log.hpp"
#include "imunav/io/trajectory_writer.hpp"

namespace imunav::pybind {

namespace py = pybind11;

// str or os.PathLike -> str.
inline std::string path_string(const py::object& o) {
  return py::str(py::module_::import("os").attr("fspath")(o)).cast<std::string>();
}

inline nlohmann::json to_json(const py::object& o) {
  const std::string text = py::module_::import("json").attr("dumps")(o).cast<std::string>();
  return nlohmann::json::parse(text);
}

inline py::object from_json(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

template <class T>
py::array_t<T> to_array(const std::vector<T>& v) {
  return py::array_t<T>(static_cast<py::ssize_t>(v.size()), v.data());
}

// The values of one column, read from a stream dict: float64, length n (or absent -> NaN).
inline std::vector<double> column(const py::dict& d, const char* name, std::size_t n, bool required,
                                  const std::string& stream) {
  if (!d.contains(name)) {
    if (required) throw std::invalid_argument(stream + ": missing column '" + std::string(name) + "'");
    return std::vector<double>(n, NAN);
  }
  const py::array_t<double, py::array::c_style | py::array::forcecast> a(d[name]);
  if (a.ndim() != 1 || static_cast<std::size_t>(a.size()) != n)
    throw std::invalid_argument(stream + ": column '" + std::string(name) + "' has " + std::to_string(a.size()) +
                                " values, column 't' has " + std::to_string(n));
  return std::vector<double>(a.data(), a.data() + n);
}

inline std::size_t stream_length(const py::dict& d, const std::string& stream) {
  if (!d.contains("t")) throw std::invalid_argument(stream + ": missing column 't'");
  const py::array_t<double, py::array::c_style | py::array::forcecast> t(d["t"]);
  if (t.ndim() != 1) throw std::invalid_argument(stream + ": column 't' must be one-dimensional");
  return static_cast<std::size_t>(t.size());
}

inline py::dict imu_dict(const std::vector<imunav::ImuSample>& s) {
  std::vector<double> c[7];
  for (auto& v : c) v.reserve(s.size());
  for (const auto& x : s) {
    c[0].push_back(x.t);
    for (int k = 0; k < 3; ++k) c[1 + k].push_back(x.f_s[k]), c[4 + k].push_back(x.w_s[k]);
  }
  const char* names[7] = {"t", "ax", "ay", "az", "gx", "gy", "gz"};
  py::dict d;
  for (int k = 0; k < 7; ++k) d[names[k]] = to_array(c[k]);
  return d;
}

inline py::dict mag_dict(const std::vector<imunav::MagSample>& s) {
  std::vector<double> c[4];
  for (const auto& x : s) {
    c[0].push_back(x.t);
    for (int k = 0; k < 3; ++k) c[1 + k].push_back(x.m_s[k]);
  }
  const char* names[4] = {"t", "mx", "my", "mz"};
  py::dict d;
  for (int k = 0; k < 4; ++k) d[names[k]] = to_array(c[k]);
  return d;
}

inline py::dict gnss_dict(const std::vector<imunav::GnssSample>& s) {
  std::vector<double> c[10];
  std::vector<std::int64_t> fix;
  for (const auto& x : s) {
    const double v[10] = {x.t, x.lat_deg, x.lon_deg, x.alt_m, x.h_acc_m, x.v_acc_m, x.v_ned.x(), x.v_ned.y(), x.v_ned.z(), x.s_acc_m_s};
    for (int k = 0; k < 10; ++k) c[k].push_back(v[k]);
    fix.push_back(x.fix);
  }
  const char* names[10] = {"t", "lat", "lon", "alt", "h_acc", "v_acc", "vn", "ve", "vd", "s_acc"};
  py::dict d;
  for (int k = 0; k < 10; ++k) d[names[k]] = to_array(c[k]);
  d["fix"] = to_array(fix);
  return d;
}

inline py::dict truth_dict(const std::vector<imunav::TruthSample>& s) {
  std::vector<double> c[11];
  for (const auto& x : s) {
    const double v[11] = {x.t, x.lat_deg, x.lon_deg, x.alt_m, x.v_ned.x(), x.v_ned.y(), x.v_ned.z(),
                          x.q_nb[0], x.q_nb[1], x.q_nb[2], x.q_nb[3]};
    for (int k = 0; k < 11; ++k) c[k].push_back(v[k]);
  }
  const char* names[11] = {"t", "lat", "lon", "alt", "vn", "ve", "vd", "qw", "qx", "qy", "qz"};
  py::dict d;
  for (int k = 0; k < 11; ++k) d[names[k]] = to_array(c[k]);
  return d;
}

inline py::dict dataset_dict(const imunav::Dataset& ds) {
  py::dict info;
  info["name"] = ds.info.name;
  info["description"] = ds.info.description;
  info["start_utc"] = ds.info.start_utc;
  info["time_origin"] = ds.info.time_origin;
  info["truth_source"] = ds.info.truth_source;
  info["truth_independent"] = ds.info.truth_independent;
  info["sensor_to_body"] = Eigen::Matrix3d(ds.info.R_body_sensor);
  info["gnss_lever_arm_m"] = Eigen::Vector3d(ds.info.gnss_lever_arm_b);
  py::dict d;
  d["dir"] = ds.dir;
  d["info"] = info;
  d["imu"] = imu_dict(ds.imu);
  d["mag"] = mag_dict(ds.mag);
  d["gnss"] = gnss_dict(ds.gnss);
  d["truth"] = truth_dict(ds.truth);
  d["warnings"] = ds.warnings;
  return d;
}

// The reverse of dataset_dict() (streams other than imu may be absent). The filter validates
// timing itself; here only shapes are checked.
inline imunav::Dataset dataset_from_dict(const py::dict& d) {
  imunav::Dataset ds;
  if (d.contains("dir") && !d["dir"].is_none()) ds.dir = py::str(d["dir"]).cast<std::string>();
  if (d.contains("info")) {
    const py::dict info = d["info"].cast<py::dict>();
    auto str = [&](const char* k, std::string& out) {
      if (info.contains(k) && !info[k].is_none()) out = py::str(info[k]).cast<std::string>();
    };
    str("name", ds.info.name);
    str("description", ds.info.description);
    str("start_utc", ds.info.start_utc);
    str("time_origin", ds.info.time_origin);
    str("truth_source", ds.info.truth_source);
    if (info.contains("truth_independent")) ds.info.truth_independent = info["truth_independent"].cast<bool>();
    if (info.contains("sensor_to_body")) ds.info.R_body_sensor = info["sensor_to_body"].cast<Eigen::Matrix3d>();
    if (info.contains("gnss_lever_arm_m")) ds.info.gnss_lever_arm_b = info["gnss_lever_arm_m"].cast<Eigen::Vector3d>();
  }
  if (!d.contains("imu")) throw std::invalid_argument("dataset: missing stream 'imu'");
  {
    const py::dict s = d["imu"].cast<py::dict>();
    const std::size_t n = stream_length(s, "imu");
    const auto t = column(s, "t", n, true, "imu");
    std::vector<double> c[6];
    const char* names[6] = {"ax", "ay", "az", "gx", "gy", "gz"};
    for (int k = 0; k < 6; ++k) c[k] = column(s, names[k], n, true, "imu");
    ds.imu.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      ds.imu[i].t = t[i];
      ds.imu[i].f_s = {c[0][i], c[1][i], c[2][i]};
      ds.imu[i].w_s = {c[3][i], c[4][i], c[5][i]};
    }
  }
  if (d.contains("mag")) {
    const py::dict s = d["mag"].cast<py::dict>();
    const std::size_t n = stream_length(s, "mag");
    const auto t = column(s, "t", n, true, "mag"), x = column(s, "mx", n, true, "mag"),
               y = column(s, "my", n, true, "mag"), z = column(s, "mz", n, true, "mag");
    ds.mag.resize(n);
    for (std::size_t i = 0; i < n; ++i) ds.mag[i] = {t[i], {x[i], y[i], z[i]}};
  }
  if (d.contains("gnss")) {
    const py::dict s = d["gnss"].cast<py::dict>();
    const std::size_t n = stream_length(s, "gnss");
    const char* names[10] = {"t", "lat", "lon", "alt", "h_acc", "v_acc", "vn", "ve", "vd", "s_acc"};
    std::vector<double> c[10];
    for (int k = 0; k < 10; ++k) c[k] = column(s, names[k], n, k < 4, "gnss");
    std::vector<double> fix = column(s, "fix", n, false, "gnss");
    ds.gnss.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      imunav::GnssSample& g = ds.gnss[i];
      g.t = c[0][i], g.lat_deg = c[1][i], g.lon_deg = c[2][i], g.alt_m = c[3][i];
      g.h_acc_m = c[4][i], g.v_acc_m = c[5][i], g.v_ned = {c[6][i], c[7][i], c[8][i]}, g.s_acc_m_s = c[9][i];
      g.fix = std::isfinite(fix[i]) ? static_cast<int>(fix[i]) : -1;
    }
  }
  if (d.contains("truth")) {
    const py::dict s = d["truth"].cast<py::dict>();
    const std::size_t n = stream_length(s, "truth");
    const char* names[11] = {"t", "lat", "lon", "alt", "vn", "ve", "vd", "qw", "qx", "qy", "qz"};
    std::vector<double> c[11];
    for (int k = 0; k < 11; ++k) c[k] = column(s, names[k], n, k < 4, "truth");
    ds.truth.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      imunav::TruthSample& g = ds.truth[i];
      g.t = c[0][i], g.lat_deg = c[1][i], g.lon_deg = c[2][i], g.alt_m = c[3][i];
      g.v_ned = {c[4][i], c[5][i], c[6][i]};
      g.q_nb = {c[7][i], c[8][i], c[9][i], c[10][i]};
    }
  }
  return ds;
}

// The cells of one trajectory row in trajectory_columns() (+ extra columns) order.
template <class Row, class F>
void for_each_trajectory_value(Row& r, F&& f) {
  f(r.t), f(r.lat), f(r.lon), f(r.alt);
  for (int k = 0; k < 3; ++k) f(r.p_ned[k]);
  for (int k = 0; k < 3; ++k) f(r.v_ned[k]);
  for (int k = 0; k < 4; ++k) f(r.q_nb[k]);
  for (int k = 0; k < 3; ++k) f(r.rpy_deg[k]);
  for (int k = 0; k < 3; ++k) f(r.sigma_p[k]);
  for (int k = 0; k < 3; ++k) f(r.sigma_v[k]);
  for (int k = 0; k < 3; ++k) f(r.sigma_rpy_deg[k]);
  for (int k = 0; k < 3; ++k) f(r.b_g[k]);
  for (int k = 0; k < 3; ++k) f(r.b_a[k]);
  for (int k = 0; k < 3; ++k) f(r.m_n[k]);
  for (int k = 0; k < 3; ++k) f(r.b_m[k]);
}

inline std::vector<std::string> all_trajectory_columns(bool extra) {
  std::vector<std::string> c = io::trajectory_columns();
  if (extra) c.insert(c.end(), io::trajectory_extra_columns().begin(), io::trajectory_extra_columns().end());
  return c;
}

inline py::dict trajectory_dict(const std::vector<imunav::TrajectoryRow>& rows, bool extra) {
  const std::vector<std::string> names = all_trajectory_columns(extra);
  const std::size_t nc = names.size(), n = rows.size();
  std::vector<py::array_t<double>> cols;
  for (std::size_t k = 0; k < nc; ++k) cols.emplace_back(static_cast<py::ssize_t>(n));
  std::vector<double*> ptr;
  for (auto& c : cols) ptr.push_back(c.mutable_data());
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t k = 0;
    for_each_trajectory_value(rows[i], [&](double v) {
      if (k < nc) ptr[k][i] = v;
      ++k;
    });
  }
  py::dict d;
  for (std::size_t k = 0; k < nc; ++k) d[py::str(names[k])] = cols[k];
  return d;
}

// The reverse: every contract column required; the extra columns all or none (*extra tells).
inline std::vector<imunav::TrajectoryRow> trajectory_rows(const py::dict& d, bool* extra) {
  const std::size_t n = stream_length(d, "trajectory");
  *extra = d.contains(io::trajectory_extra_columns().front().c_str());
  const std::vector<std::string> names = all_trajectory_columns(*extra);
  std::vector<std::vector<double>> cols;
  for (const auto& name : names) cols.push_back(column(d, name.c_str(), n, true, "trajectory"));
  std::vector<imunav::TrajectoryRow> rows(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t k = 0;
    for_each_trajectory_value(rows[i], [&](double& v) {
      if (k < cols.size()) v = cols[k][i];
      ++k;
    });
  }
  return rows;
}

// The logger's records as one float64 array per logger CSV column (imunav_csv_columns()); cells of
// a block the record does not carry are NaN.
inline py::dict imunav_records_dict(const io::ImunavLog& log) {
  const std::vector<std::string>& names = io::imunav_csv_columns();
  std::vector<std::vector<double>> cols(names.size());
  for (auto& c : cols) c.reserve(log.records.size());
  for (const auto& r : log.records) {
    std::size_t k = 0;
    io::for_each_imunav_field(r, [&](const char*, io::ImunavBlock b, const auto& v) {
      if (k < cols.size())
        cols[k].push_back(r.has(b) || b == io::ImunavBlock::pad ? static_cast<double>(v) : NAN);
      ++k;
    });
  }
  py::dict d;
  for (std::size_t k = 0; k < names.size(); ++k) d[py::str(names[k])] = to_array(cols[k]);
  return d;
}

}  // namespace imunav::pybind
