// A small PX4 ULog writer for the tests, written from the published ULog specification: header,
// flag bits, formats, info, parameters, subscriptions, data, dropouts, sync and logged strings,
// appended data; and the PX4 topics the reader maps (sensor_combined, sensor_mag, sensor_gps /
// vehicle_gps_position, vehicle_global_position, vehicle_attitude) with a dataset written as them.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>

#include <Eigen/Core>

#include "imunav/base/dataset.hpp"

namespace imunav::test {

// Little-endian packed fields.
struct Packer {
  std::string b;
  template <class T>
  Packer& put(T v) {
    static_assert(std::is_arithmetic<T>::value, "numbers only");
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, &v, sizeof(T));  // the tests run on little-endian machines
    b.append(reinterpret_cast<const char*>(raw), sizeof(T));
    return *this;
  }
  Packer& vec3f(const Eigen::Vector3d& v) {
    for (int k = 0; k < 3; ++k) put(static_cast<float>(v[k]));
    return *this;
  }
  Packer& zeros(std::size_t n) {
    b.append(n, '\0');
    return *this;
  }
};

class UlogWriter {
 public:
  // Header (version 1) and, unless `flag_bits` is false, the flag bits message.
  explicit UlogWriter(std::uint64_t start_us = 1000, bool flag_bits = true) {
    bytes.assign("ULog\x01\x12\x35", 7);
    bytes += '\x01';
    bytes += Packer().put(start_us).b;
    if (flag_bits) {
      flags_at = bytes.size();
      message('B', std::string(40, '\0'));
    }
  }

  void message(char type, const std::string& body) {
    bytes += Packer().put(static_cast<std::uint16_t>(body.size())).b;
    bytes += type;
    bytes += body;
  }
  void format(const std::string& def) { message('F', def); }
  void info(const std::string& key, const std::string& value) {
    message('I', std::string(1, static_cast<char>(key.size())) + key + value);
  }
  void parameter(const std::string& name, float v) {
    const std::string key = "float " + name;
    message('P', std::string(1, static_cast<char>(key.size())) + key + Packer().put(v).b);
  }
  void add_logged(std::uint16_t msg_id, std::uint8_t multi_id, const std::string& topic) {
    message('A', Packer().put(multi_id).put(msg_id).b + topic);
  }
  void data(std::uint16_t msg_id, const std::string& payload) { message('D', Packer().put(msg_id).b + payload); }
  void dropout(std::uint16_t ms) { message('O', Packer().put(ms).b); }
  void sync() { message('S', std::string("\x2F\x73\x13\x20\x25\x0C\xBB\x12", 8)); }
  void logging(std::uint8_t level, std::uint64_t t_us, const std::string& text) {
    message('L', Packer().put(level).put(t_us).b + text);
  }
  // Marks that appended data starts here (incompat flag bit 0, the first free offset).
  void start_appended() {
    bytes[flags_at + 3 + 8] = static_cast<char>(bytes[flags_at + 3 + 8] | 1);
    for (int k = 0; k < 3; ++k) {
      const std::size_t at = flags_at + 3 + 16 + 8 * k;
      std::uint64_t v;
      std::memcpy(&v, bytes.data() + at, 8);
      if (v != 0) continue;
      v = bytes.size();
      std::memcpy(&bytes[at], &v, 8);
      return;
    }
  }

  std::string bytes;
  std::size_t flags_at = 0;
};

// PX4's formats of the topics the reader uses (PX4 v1.14 field layout, trimmed of fields the
// reader does not read; sensor_mag keeps its trailing padding, which is not logged).
inline void px4_formats(UlogWriter& w, bool new_gps = true) {
  w.format("sensor_combined:uint64_t timestamp;float[3] gyro_rad;uint32_t gyro_integral_dt;"
           "int32_t accelerometer_timestamp_relative;float[3] accelerometer_m_s2;uint32_t accelerometer_integral_dt;"
           "uint8_t accelerometer_clipping;uint8_t gyro_clipping;uint8_t accel_calibration_count;uint8_t gyro_calibration_count;");
  w.format("sensor_mag:uint64_t timestamp;uint64_t timestamp_sample;uint32_t device_id;float x;float y;float z;"
           "float temperature;uint32_t error_count;bool is_external;uint8_t[7] _padding0;");
  w.format("vehicle_magnetometer:uint64_t timestamp;uint64_t timestamp_sample;uint32_t device_id;"
           "float[3] magnetometer_ga;uint8_t calibration_count;uint8_t[7] _padding0;");
  if (new_gps)
    w.format("sensor_gps:uint64_t timestamp;uint64_t timestamp_sample;uint32_t device_id;double latitude_deg;"
             "double longitude_deg;double altitude_msl_m;double altitude_ellipsoid_m;float s_variance_m_s;"
             "float c_variance_rad;uint8_t fix_type;float eph;float epv;float vel_m_s;float vel_n_m_s;float vel_e_m_s;"
             "float vel_d_m_s;bool vel_ned_valid;uint64_t time_utc_usec;uint8_t satellites_used;uint8_t[6] _padding0;");
  else
    w.format("vehicle_gps_position:uint64_t timestamp;uint64_t time_utc_usec;int32_t lat;int32_t lon;int32_t alt;"
             "int32_t alt_ellipsoid;float s_variance_m_s;float c_variance_rad;uint8_t fix_type;float eph;float epv;"
             "float vel_m_s;float vel_n_m_s;float vel_e_m_s;float vel_d_m_s;bool vel_ned_valid;");
  w.format("vehicle_global_position:uint64_t timestamp;uint64_t timestamp_sample;double lat;double lon;float alt;"
           "float alt_ellipsoid;float eph;float epv;");
  w.format("vehicle_attitude:uint64_t timestamp;uint64_t timestamp_sample;float[4] q;float[4] delta_q_reset;"
           "uint8_t quat_reset_counter;uint8_t[7] _padding0;");
}

inline std::uint64_t to_us(double t) { return static_cast<std::uint64_t>(std::llround(t * 1e6)); }

inline std::string sensor_combined(std::uint64_t t_us, const Eigen::Vector3d& f_b, const Eigen::Vector3d& w_b,
                                   std::int32_t accel_rel = 0) {
  return Packer().put(t_us).vec3f(w_b).put(std::uint32_t{2500}).put(accel_rel).vec3f(f_b).put(std::uint32_t{2500})
      .put(std::uint8_t{0}).put(std::uint8_t{0}).put(std::uint8_t{1}).put(std::uint8_t{1}).b;
}

// Without its trailing 7 padding bytes, as PX4 logs it.
inline std::string sensor_mag(std::uint64_t t_us, const Eigen::Vector3d& m_gauss) {
  return Packer().put(t_us).put(t_us).put(std::uint32_t{0x123}).vec3f(m_gauss).put(25.0f).put(std::uint32_t{0})
      .put(std::uint8_t{0}).b;
}

// Without its trailing 7 padding bytes, as PX4 logs it.
inline std::string vehicle_magnetometer(std::uint64_t t_us, const Eigen::Vector3d& m_gauss) {
  return Packer().put(t_us).put(t_us).put(std::uint32_t{0x123}).vec3f(m_gauss).put(std::uint8_t{1}).b;
}

inline std::string sensor_gps(std::uint64_t t_us, const GnssSample& g, std::uint64_t utc_us, double geoid_m = 47.0) {
  Packer p;
  p.put(t_us).put(t_us).put(std::uint32_t{7}).put(g.lat_deg).put(g.lon_deg).put(g.alt_m - geoid_m).put(g.alt_m);
  p.put(static_cast<float>(g.s_acc_m_s)).put(0.01f).put(static_cast<std::uint8_t>(g.fix < 0 ? 3 : g.fix));
  p.put(static_cast<float>(g.h_acc_m)).put(static_cast<float>(g.v_acc_m));
  p.put(static_cast<float>(std::hypot(g.v_ned.x(), g.v_ned.y()))).vec3f(g.v_ned).put(std::uint8_t{g.v_ned.allFinite()});
  p.put(utc_us).put(std::uint8_t{12});
  return p.zeros(6).b;  // this trailing padding is logged: allowed, the data is then the full size
}

inline std::string vehicle_gps_position(std::uint64_t t_us, const GnssSample& g, std::uint64_t utc_us, double geoid_m = 47.0) {
  Packer p;
  p.put(t_us).put(utc_us).put(static_cast<std::int32_t>(std::llround(g.lat_deg * 1e7)))
      .put(static_cast<std::int32_t>(std::llround(g.lon_deg * 1e7)))
      .put(static_cast<std::int32_t>(std::llround((g.alt_m - geoid_m) * 1e3)))
      .put(static_cast<std::int32_t>(std::llround(g.alt_m * 1e3)));
  p.put(static_cast<float>(g.s_acc_m_s)).put(0.01f).put(static_cast<std::uint8_t>(g.fix < 0 ? 3 : g.fix));
  p.put(static_cast<float>(g.h_acc_m)).put(static_cast<float>(g.v_acc_m));
  p.put(static_cast<float>(std::hypot(g.v_ned.x(), g.v_ned.y()))).vec3f(g.v_ned).put(std::uint8_t{g.v_ned.allFinite()});
  return p.b;
}

inline std::string vehicle_global_position(std::uint64_t t_us, const TruthSample& r, double geoid_m = 47.0) {
  return Packer().put(t_us).put(t_us).put(r.lat_deg).put(r.lon_deg).put(static_cast<float>(r.alt_m - geoid_m))
      .put(static_cast<float>(r.alt_m)).put(0.5f).put(0.8f).b;
}

inline std::string vehicle_attitude(std::uint64_t t_us, const Eigen::Vector4d& q) {
  Packer p;
  p.put(t_us).put(t_us);
  for (int k = 0; k < 4; ++k) p.put(static_cast<float>(q[k]));
  return p.put(1.0f).put(0.0f).put(0.0f).put(0.0f).put(std::uint8_t{0}).b;
}

// msg_ids of ulog_from_dataset().
enum : std::uint16_t { kImuId = 0, kMag0Id = 1, kMag1Id = 2, kGpsId = 3, kGlobalId = 4, kAttitudeId = 5 };

// A dataset (sensor samples rotated to the body frame with its sensor_to_body) as a PX4 log:
// t_us = (t + boot_s) * 1e6; the magnetometer twice, instance 0 a mis-scaled copy (x 10, far
// outside the Earth's field) and instance 1 the real one; truth as vehicle_global_position +
// vehicle_attitude; messages in time order, a sync message every 1000 IMU samples.
inline std::string ulog_from_dataset(const Dataset& ds, double boot_s, bool new_gps = true) {
  UlogWriter w(to_us(boot_s));
  w.info("char[3] sys_name", "PX4");
  w.info("char[9] ver_hw", "SITL_TEST");
  w.parameter("SENS_BOARD_ROT", 0.0f);
  px4_formats(w, new_gps);
  w.add_logged(kImuId, 0, "sensor_combined");
  if (!ds.mag.empty()) {
    w.add_logged(kMag0Id, 0, "sensor_mag");
    w.add_logged(kMag1Id, 1, "sensor_mag");
  }
  w.add_logged(kGpsId, 0, new_gps ? "sensor_gps" : "vehicle_gps_position");
  if (!ds.truth.empty()) {
    w.add_logged(kGlobalId, 0, "vehicle_global_position");
    w.add_logged(kAttitudeId, 0, "vehicle_attitude");
  }
  const Eigen::Matrix3d& R = ds.info.R_body_sensor;
  std::size_t i = 0, m = 0, g = 0, r = 0;
  const std::uint64_t utc0 = 1748770200ull * 1000000ull;  // 2025-06-01T09:30:00Z
  const auto next_t = [&](std::size_t k, const auto& v) { return k < v.size() ? v[k].t : INFINITY; };
  while (i < ds.imu.size() || m < ds.mag.size() || g < ds.gnss.size() || r < ds.truth.size()) {
    const double ti = next_t(i, ds.imu), tm = next_t(m, ds.mag), tg = next_t(g, ds.gnss), tr = next_t(r, ds.truth);
    const double t = std::min({ti, tm, tg, tr});
    const std::uint64_t us = to_us(t + boot_s);
    if (t == ti) {
      w.data(kImuId, sensor_combined(us, R * ds.imu[i].f_s, R * ds.imu[i].w_s));
      if (i % 1000 == 0) w.sync();
      ++i;
    } else if (t == tm) {
      const Eigen::Vector3d gauss = R * ds.mag[m].m_s / 100.0;
      w.data(kMag0Id, sensor_mag(us, gauss * 10));
      w.data(kMag1Id, sensor_mag(us, gauss));
      ++m;
    } else if (t == tg) {
      w.data(kGpsId, new_gps ? sensor_gps(us, ds.gnss[g], utc0 + to_us(t)) : vehicle_gps_position(us, ds.gnss[g], utc0 + to_us(t)));
      ++g;
    } else {
      w.data(kGlobalId, vehicle_global_position(us, ds.truth[r]));
      if (ds.truth[r].q_nb.allFinite()) w.data(kAttitudeId, vehicle_attitude(us, ds.truth[r].q_nb));
      ++r;
    }
  }
  return w.bytes;
}

}  // namespace imunav::test
