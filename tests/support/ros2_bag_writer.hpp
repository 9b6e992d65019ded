// ROS 2 bags written from the formats' specifications, for the tests: a small CDR (XCDR1 plain)
// writer, the sensor_msgs layouts (Imu, MagneticField, NavSatFix; nav_msgs/Odometry for an
// ignored topic) and a rosbag2 sqlite3 .db3 written with the sqlite3 C API (the tables of
// schema version 4: schema, metadata, topics with QoS and type hash, message_definitions,
// messages), plus metadata.yaml for a bag directory.
#pragma once

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <GeographicLib/LocalCartesian.hpp>

#include "imunav/base/dataset.hpp"
#include "imunav/base/files.hpp"

namespace imunav::test {

class CdrWriter {
 public:
  explicit CdrWriter(bool little = true) : little_(little) { b_ = std::string{'\0', little ? '\1' : '\0', '\0', '\0'}; }

  template <class T>
  CdrWriter& put(T v) {
    while ((b_.size() - 4) % sizeof(T) != 0) b_.push_back('\0');
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, &v, sizeof(T));  // the test host is little-endian (x86-64 / aarch64)
    if (!little_) std::reverse(raw, raw + sizeof(T));
    b_.append(reinterpret_cast<const char*>(raw), sizeof(T));
    return *this;
  }
  CdrWriter& str(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size() + 1));
    b_ += s;
    b_.push_back('\0');
    return *this;
  }
  CdrWriter& vec3(const Eigen::Vector3d& v) { return put(v.x()).put(v.y()).put(v.z()); }
  CdrWriter& cov(double first, int n = 9) {
    put(first);
    for (int k = 1; k < n; ++k) put(0.0);
    return *this;
  }
  CdrWriter& header(std::int32_t sec, std::uint32_t nsec, const std::string& frame) {
    return put(sec).put(nsec).str(frame);
  }
  const std::string& bytes() const { return b_; }

 private:
  bool little_;
  std::string b_;
};

// A header stamp `base` + `rel` seconds, exact to the nanosecond (a double holding UNIX seconds
// has only ~0.2 us resolution).
struct Stamp {
  std::int32_t sec = 0;
  std::uint32_t nsec = 0;
};
inline Stamp stamp(double rel, std::int32_t base = 0) {
  const double s = std::floor(rel);
  Stamp st{static_cast<std::int32_t>(base + s), static_cast<std::uint32_t>(std::llround((rel - s) * 1e9))};
  if (st.nsec >= 1000000000u) {
    ++st.sec;
    st.nsec -= 1000000000u;
  }
  return st;
}
// The receive time (messages.timestamp) `base` + `rel` seconds in ns.
inline std::int64_t ns(double rel, std::int64_t base = 0) { return base * 1000000000 + std::llround(rel * 1e9); }

// sensor_msgs/msg/Imu with angular velocity `w` (rad/s) and acceleration `f` (m/s^2) in the
// message's axes; `cov0`: element 0 of both covariances (-1: "no data").
inline std::string imu_cdr(const Stamp& s, const Eigen::Vector3d& w, const Eigen::Vector3d& f, const std::string& frame = "imu_link",
                           bool little = true, double cov0 = 0.0001) {
  CdrWriter c(little);
  c.header(s.sec, s.nsec, frame);
  c.put(0.0).put(0.0).put(0.0).put(1.0);  // orientation x, y, z, w
  c.cov(-1);                              // no orientation estimate
  c.vec3(w).cov(cov0).vec3(f).cov(cov0);
  return c.bytes();
}

inline std::string mag_cdr(const Stamp& s, const Eigen::Vector3d& tesla, const std::string& frame = "imu_link", bool little = true) {
  CdrWriter c(little);
  c.header(s.sec, s.nsec, frame).vec3(tesla).cov(0);
  return c.bytes();
}

inline std::string navsatfix_cdr(const Stamp& s, double lat, double lon, double alt, double var_h, double var_v,
                                 std::int8_t status = 0, std::uint8_t cov_type = 2, bool little = true) {
  CdrWriter c(little);
  c.header(s.sec, s.nsec, "gnss");
  c.put(status).put(std::uint16_t{1});  // NavSatStatus: status, service GPS
  c.put(lat).put(lon).put(alt);
  const double cov[9] = {var_h, 0, 0, 0, var_h, 0, 0, 0, var_v};
  for (double x : cov) c.put(x);
  c.put(cov_type);
  return c.bytes();
}

// nav_msgs/msg/Odometry (header, child_frame_id, pose with covariance, twist with covariance):
// position `p` and orientation `q` (child -> frame) in `frame`, linear twist `v` in the child frame.
inline std::string odometry_cdr(const Stamp& s, const Eigen::Vector3d& p,
                                const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity(),
                                const Eigen::Vector3d& v = Eigen::Vector3d::Zero(), const std::string& frame = "odom",
                                const std::string& child = "base_link") {
  CdrWriter c;
  c.header(s.sec, s.nsec, frame).str(child);
  c.vec3(p).put(q.x()).put(q.y()).put(q.z()).put(q.w()).cov(0, 36);
  c.vec3(v).vec3(Eigen::Vector3d::Zero()).cov(0, 36);
  return c.bytes();
}

// The simulated truth as nav_msgs/msg/Odometry in a local frame "odom" (z up): the ENU position
// about the first truth sample rotated by -psi about up, shifted by -origin and scaled by `scale`
// (1: a rigid frame; otherwise an odometry with a scale error); orientation FLU -> odom; twist in
// FLU. Every `stride`-th truth sample, the first `span_s` seconds.
struct OdometryTopic {
  double psi_deg = 0;                                  // odom -> ENU: a rotation about up by psi
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();    // in ENU
  double scale = 1;
  int stride = 1;
  double span_s = INFINITY;
};

// A rosbag2 sqlite3 file.
class BagWriter {
 public:
  explicit BagWriter(const std::string& path) {
    std::filesystem::remove(path);
    if (sqlite3_open(path.c_str(), &db_) != SQLITE_OK) throw std::runtime_error("cannot create " + path);
    exec("CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);"
         "INSERT INTO schema VALUES(4, 'jazzy');"
         "CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);"
         "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, serialization_format "
         "TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL, type_description_hash TEXT NOT NULL);"
         "CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL, encoding TEXT NOT NULL, "
         "encoded_message_definition TEXT NOT NULL, type_description_hash TEXT NOT NULL);"
         "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data BLOB NOT NULL);"
         "CREATE INDEX timestamp_idx ON messages (timestamp ASC);"
         "BEGIN TRANSACTION;");
    sqlite3_prepare_v2(db_, "INSERT INTO messages (timestamp, topic_id, data) VALUES (?, ?, ?)", -1, &insert_, nullptr);
  }
  ~BagWriter() { close(); }
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  int topic(const std::string& name, const std::string& type, const std::string& format = "cdr") {
    const int id = ++topics_;
    exec("INSERT INTO topics VALUES(" + std::to_string(id) + ", '" + name + "', '" + type + "', '" + format + "', '', '');");
    return id;
  }
  void write(int topic, std::int64_t receive_ns, const std::string& data) {
    sqlite3_bind_int64(insert_, 1, receive_ns);
    sqlite3_bind_int(insert_, 2, topic);
    sqlite3_bind_blob(insert_, 3, data.data(), static_cast<int>(data.size()), SQLITE_TRANSIENT);
    if (sqlite3_step(insert_) != SQLITE_DONE) throw std::runtime_error(sqlite3_errmsg(db_));
    sqlite3_reset(insert_);
  }
  void close() {
    if (!db_) return;
    sqlite3_finalize(insert_);
    exec("COMMIT;");
    sqlite3_close(db_);
    db_ = nullptr;
  }

 private:
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_ = nullptr;
  int topics_ = 0;
  void exec(const std::string& sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string e = err ? err : "?";
      sqlite3_free(err);
      throw std::runtime_error("sqlite: " + e);
    }
  }
};

// metadata.yaml of a bag directory listing `files` (as rosbag2 writes it, block style).
inline void write_bag_metadata(const std::filesystem::path& dir, const std::vector<std::string>& files,
                               const std::string& storage = "sqlite3", const std::string& compression = "") {
  std::string y = "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: " + storage + "\n  relative_file_paths:\n";
  for (const auto& f : files) y += "    - " + f + "\n";
  y += "  duration:\n    nanoseconds: 1\n  starting_time:\n    nanoseconds_since_epoch: 1\n  message_count: 0\n";
  y += "  compression_format: \"" + compression + "\"\n  compression_mode: \"" + (compression.empty() ? "" : "FILE") + "\"\n";
  write_file_atomic((dir / "metadata.yaml").string(), y);
}

// A simulated dataset (samples rotated to the FRD body with its sensor_to_body) as a bag
// directory: /imu/data (FLU), /imu/mag (FLU, tesla), /gnss/fix (diagonal covariance from
// h_acc, v_acc), stamps base + t, receive times 2 ms later; split into `files` .db3 files by time.
inline void bag_from_dataset(const Dataset& ds, const std::filesystem::path& dir, std::int32_t base, int files = 1,
                             const OdometryTopic* odometry = nullptr) {
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const Eigen::Matrix3d& R = ds.info.R_body_sensor;
  const auto flu = [](const Eigen::Vector3d& v) { return Eigen::Vector3d(v.x(), -v.y(), -v.z()); };
  const double t_end = ds.imu.back().t;
  std::vector<std::string> names;
  std::size_t i = 0, m = 0, g = 0;
  for (int f = 0; f < files; ++f) {
    const std::string name = dir.filename().string() + "_" + std::to_string(f) + ".db3";
    names.push_back(name);
    BagWriter w((dir / name).string());
    const int imu = w.topic("/imu/data", "sensor_msgs/msg/Imu");
    const int mag = w.topic("/imu/mag", "sensor_msgs/msg/MagneticField");
    const int fix = w.topic("/gnss/fix", "sensor_msgs/msg/NavSatFix");
    const double until = f + 1 == files ? INFINITY : t_end * (f + 1) / files;
    for (; i < ds.imu.size() && ds.imu[i].t < until; ++i)
      w.write(imu, ns(ds.imu[i].t + 0.002, base), imu_cdr(stamp(ds.imu[i].t, base), flu(R * ds.imu[i].w_s), flu(R * ds.imu[i].f_s)));
    for (; m < ds.mag.size() && ds.mag[m].t < until; ++m)
      w.write(mag, ns(ds.mag[m].t + 0.002, base), mag_cdr(stamp(ds.mag[m].t, base), flu(R * ds.mag[m].m_s) * 1e-6));
    for (; g < ds.gnss.size() && ds.gnss[g].t < until; ++g) {
      const GnssSample& s = ds.gnss[g];
      w.write(fix, ns(s.t + 0.002, base),
              navsatfix_cdr(stamp(s.t, base), s.lat_deg, s.lon_deg, s.alt_m, s.h_acc_m * s.h_acc_m, s.v_acc_m * s.v_acc_m));
    }
    if (odometry && f == 0) {
      const int odom = w.topic("/odometry/filtered", "nav_msgs/msg/Odometry");
      const TruthSample& r0 = ds.truth.front();
      const GeographicLib::LocalCartesian enu(r0.lat_deg, r0.lon_deg, r0.alt_m);
      Eigen::Matrix3d A_ned_enu;
      A_ned_enu << 0, 1, 0, 1, 0, 0, 0, 0, -1;
      const Eigen::Matrix3d B = Eigen::Vector3d(1, -1, -1).asDiagonal();  // FRD <-> FLU
      const Eigen::Matrix3d R_o_enu =
          Eigen::AngleAxisd(-odometry->psi_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      for (std::size_t k = 0; k < ds.truth.size(); k += static_cast<std::size_t>(odometry->stride)) {
        const TruthSample& r = ds.truth[k];
        if (r.t - r0.t > odometry->span_s) break;
        Eigen::Vector3d e;
        enu.Forward(r.lat_deg, r.lon_deg, r.alt_m, e.x(), e.y(), e.z());
        const Eigen::Matrix3d R_nb = Eigen::Quaterniond(r.q_nb[0], r.q_nb[1], r.q_nb[2], r.q_nb[3]).toRotationMatrix();
        const Eigen::Matrix3d R_enu_flu = A_ned_enu.transpose() * R_nb * B;
        const Eigen::Vector3d p = odometry->scale * (R_o_enu * (e - odometry->origin));
        w.write(odom, ns(r.t + 0.002, base),
                odometry_cdr(stamp(r.t, base), p, Eigen::Quaterniond(R_o_enu * R_enu_flu),
                             R_enu_flu.transpose() * A_ned_enu.transpose() * r.v_ned));
      }
    }
  }
  write_bag_metadata(dir, names);
}

}  // namespace imunav::test
