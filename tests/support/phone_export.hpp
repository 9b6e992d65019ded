// Sensor Logger CSV exports written for the tests, from the app's published layout: one file per
// sensor, `time` in ns since the Unix epoch, `seconds_elapsed`, then z,y,x (the app's order);
// Location.csv with its accuracies; Metadata.csv with one row. A simulated dataset in FRD body
// axes becomes an Android export (phone axes: x = y_b, y = x_b, z = -z_b).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "imunav/base/dataset.hpp"
#include "imunav/base/files.hpp"

namespace imunav::test {

constexpr std::int64_t kPhoneEpochNs = 1749536000000000000;  // 2025-06-10T06:13:20Z (inside WMM2025)
constexpr double kRadiusPerSigma68 = 1.5096;                 // sqrt(-2 ln 0.32)

inline std::string ns_text(std::int64_t ns) { return std::to_string(ns); }

inline std::int64_t to_ns(double t) { return kPhoneEpochNs + static_cast<std::int64_t>(std::llround(t * 1e9)); }

// time,seconds_elapsed,z,y,x rows of (t in s after kPhoneEpochNs, value).
inline std::string sensor_csv(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& v) {
  std::string s = "time,seconds_elapsed,z,y,x\n";
  char b[160];
  for (std::size_t i = 0; i < t.size(); ++i) {
    std::snprintf(b, sizeof b, ",%.9f,%.9g,%.9g,%.9g\n", t[i], v[i].z(), v[i].y(), v[i].x());
    s += ns_text(to_ns(t[i])) + b;
  }
  return s;
}

inline Eigen::Vector3d frd_to_phone(const Eigen::Vector3d& b) { return {b.y(), b.x(), -b.z()}; }

struct PhoneFix {
  double t = 0, lat = 0, lon = 0, alt = 0, h_radius = -1, v_acc = -1, speed = -1, bearing = -1, s_acc = -1, b_acc = -1;
};

inline std::string location_csv(const std::vector<PhoneFix>& fixes) {
  std::string s = "time,seconds_elapsed,bearingAccuracy,speedAccuracy,verticalAccuracy,horizontalAccuracy,speed,bearing,"
                  "altitude,longitude,latitude\n";
  char b[300];
  for (const PhoneFix& f : fixes) {
    std::snprintf(b, sizeof b, ",%.9f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4f,%.9f,%.9f\n", f.t, f.b_acc, f.s_acc, f.v_acc,
                  f.h_radius, f.speed, f.bearing, f.alt, f.lon, f.lat);
    s += ns_text(to_ns(f.t)) + b;
  }
  return s;
}

inline std::string metadata_csv(const std::string& platform, const std::string& standardisation = "false") {
  return "version,device name,recording epoch time,recording time,recording timezone,platform,appVersion,device id,"
         "sensors,sampleRateMs,standardisation,platform version\n"
         "3,\"Test, Phone\"," + std::to_string(kPhoneEpochNs / 1000000) + ",2025-06-10_06-13-20,UTC," + platform +
         ",1.40.0,abc,Gyroscope|TotalAcceleration,10|10," + standardisation + ",14\n";
}

inline void write_phone_export(const std::filesystem::path& dir, const std::map<std::string, std::string>& files) {
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (const auto& [name, text] : files) write_file_atomic((dir / name).string(), text);
}

// A simulated dataset (identity sensor_to_body: FRD samples) as an Android export: the IMU's
// samples alternate between the gyroscope (even ones) and the accelerometer (odd ones), each the
// mean of two samples (so a 200 Hz simulation gives two 100 Hz streams half a sample apart);
// fixes with horizontalAccuracy = h_acc x 1.5096 (the 68 % radius), bearing and speed.
inline std::map<std::string, std::string> phone_export_of(const Dataset& ds) {
  std::vector<double> tg, ta, tm;
  std::vector<Eigen::Vector3d> g, a, m;
  for (std::size_t k = 1; k < ds.imu.size(); ++k) {
    const Eigen::Vector3d w = 0.5 * (ds.imu[k].w_s + ds.imu[k - 1].w_s), f = 0.5 * (ds.imu[k].f_s + ds.imu[k - 1].f_s);
    if (k % 2 == 0) tg.push_back(ds.imu[k].t), g.push_back(frd_to_phone(w));
    else ta.push_back(ds.imu[k].t), a.push_back(frd_to_phone(f));
  }
  for (const MagSample& s : ds.mag) tm.push_back(s.t), m.push_back(frd_to_phone(s.m_s));
  std::vector<PhoneFix> fixes;
  for (const GnssSample& s : ds.gnss) {
    PhoneFix f;
    f.t = s.t, f.lat = s.lat_deg, f.lon = s.lon_deg, f.alt = s.alt_m;
    f.h_radius = s.h_acc_m * kRadiusPerSigma68;
    f.v_acc = s.v_acc_m;
    f.speed = std::hypot(s.v_ned.x(), s.v_ned.y());
    f.bearing = std::fmod(std::atan2(s.v_ned.y(), s.v_ned.x()) * 180 / M_PI + 360, 360);
    f.s_acc = s.s_acc_m_s;
    f.b_acc = f.speed > 0.1 ? s.s_acc_m_s / f.speed * 180 / M_PI : 180;
    fixes.push_back(f);
  }
  return {{"Gyroscope.csv", sensor_csv(tg, g)},
          {"TotalAcceleration.csv", sensor_csv(ta, a)},
          {"Magnetometer.csv", sensor_csv(tm, m)},
          {"Location.csv", location_csv(fixes)},
          {"Metadata.csv", metadata_csv("android")}};
}

}  // namespace imunav::test
