#include "drive_log.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "imunav/earth/earth.hpp"
#include "imunav/earth/magnetic.hpp"
#include "imunav/sim/trajectory.hpp"

#ifndef IMUNAV_BENCH_CACHE_DIR
#define IMUNAV_BENCH_CACHE_DIR "/tmp/imunav-bench-cache"
#endif

namespace imunav::bench {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;
using sim::Change;
using sim::Segment;

constexpr int kVersion = 1;  // bump when the generated data changes
constexpr double kImuHz = 400, kMagHz = 100, kGnssHz = 1;
constexpr double kMagOffsetS = 0.001;  // magnetometer stamps are not on the IMU grid
const earth::Geodetic kReference{48.137, 11.575, 520.0};
constexpr const char* kStartUtc = "2025-06-02T09:00:00Z";
const Vector3d kLeverArm_b(0.8, 0.0, -1.2);
constexpr unsigned long long kSeed = 0x1a4d2025;

// Sensor errors (1 sigma per sample / fix) and constant biases.
constexpr double kSigmaGyro = 2e-3;    // rad/s per 400 Hz sample (0.0057 deg/s/sqrt(Hz))
constexpr double kSigmaAccel = 2e-2;   // m/s^2 per sample
const Vector3d kGyroBias(0.0004, -0.0007, 0.0003);  // rad/s
const Vector3d kAccelBias(0.03, -0.02, 0.04);       // m/s^2
constexpr double kSigmaMag = 0.3;      // uT
const Vector3d kMagBias(1.5, -2.0, 0.8);            // uT, hard iron
constexpr double kHAcc = 0.8, kVAcc = 1.5, kSAcc = 0.1;  // GNSS 1 sigma (m, m, m/s)

Change to(double target, double blend_s) { return Change{target, blend_s}; }

// 10 s stop, then 2-minute blocks (speeds 10/15/20/25 m/s), cut at duration_s.
sim::TrajectorySpec drive_spec(double duration_s) {
  sim::TrajectorySpec spec;
  spec.initial.course_rad = 0.3;
  spec.sway_frequency_hz = 1.3;
  std::vector<Segment> plan;
  Segment still;
  still.duration_s = 10;
  still.roll_sway_rad = to(0.004, 2);
  still.pitch_sway_rad = to(0.002, 2);
  plan.push_back(still);
  for (int b = 0; b < 1000 && 10 + 120.0 * b < duration_s; ++b) {
    const double V = 10 + 5 * (b % 4);
    Segment s;
    s = {};
    s.duration_s = 20;
    s.speed_mps = to(V, 10);
    plan.push_back(s);
    s = {};
    s.duration_s = 12;
    s.course_rate_rps = to(0.12, 3);
    s.roll_rad = to(0.02, 3);
    plan.push_back(s);
    s = {};
    s.duration_s = 18;
    s.course_rate_rps = to(0, 3);
    s.roll_rad = to(0, 3);
    plan.push_back(s);
    s = {};
    s.duration_s = 20;
    s.flight_path_rad = to(0.03, 5);
    s.speed_mps = to(0.6 * V, 10);
    s.pitch_offset_rad = to(0.01, 5);
    plan.push_back(s);
    s = {};
    s.duration_s = 12;
    s.course_rate_rps = to(-0.1, 3);
    s.flight_path_rad = to(-0.03, 5);
    s.roll_rad = to(-0.02, 3);
    plan.push_back(s);
    s = {};
    s.duration_s = 18;
    s.course_rate_rps = to(0, 3);
    s.flight_path_rad = to(0, 5);
    s.roll_rad = to(0, 3);
    s.pitch_offset_rad = to(0, 5);
    plan.push_back(s);
    s = {};
    s.duration_s = 20;
    s.speed_mps = to(0, 12);
    plan.push_back(s);
  }
  double t = 0;
  for (Segment s : plan) {
    const double left = duration_s - t;
    if (left <= 1e-9) break;
    if (s.duration_s > left) {
      s.duration_s = left;
      for (std::optional<Change>* c : {&s.speed_mps, &s.course_rate_rps, &s.flight_path_rad, &s.roll_rad,
                                       &s.pitch_offset_rad, &s.roll_sway_rad, &s.pitch_sway_rad})
        if (*c) (*c)->blend_s = std::min((*c)->blend_s, left);
    }
    spec.segments.push_back(s);
    t += s.duration_s;
  }
  return spec;
}

// A growing text buffer with fixed-decimal number output.
class Text {
 public:
  Text() { s_.reserve(1 << 20); }
  Text& num(double v, int decimals) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
    s_.append(buf, r.ptr);
    return *this;
  }
  Text& integer(long v) {
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    s_.append(buf, r.ptr);
    return *this;
  }
  Text& c(char ch) {
    s_.push_back(ch);
    return *this;
  }
  Text& str(const char* t) {
    s_.append(t);
    return *this;
  }
  Text& vec(const Vector3d& v, int decimals) { return num(v.x(), decimals).c(',').num(v.y(), decimals).c(',').num(v.z(), decimals); }
  const std::string& text() const { return s_; }

 private:
  std::string s_;
};

void write_text(const fs::path& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error(path.string() + ": cannot create");
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error(path.string() + ": cannot write");
}

fs::path cache_root() {
  const char* env = std::getenv("IMUNAV_BENCH_CACHE");
  return fs::path(env && *env ? env : IMUNAV_BENCH_CACHE_DIR);
}

DriveLogInfo generate(const fs::path& dir, double duration_s) {
  DriveLogInfo info;
  info.dir = dir.string();
  const sim::Trajectory traj(drive_spec(duration_s));
  const earth::LocalFrame frame(kReference);
  const earth::TangentGravity tg = earth::tangent_gravity(kReference);
  fusion::Gravity<double> g;
  g.g0_n = Vector3d(0, 0, tg.g0);
  g.gradient = tg.gradient;
  const earth::MagneticField wmm;
  const Vector3d m_n = wmm.field_ned_ut(kReference, earth::decimal_year_from_iso8601(kStartUtc));

  std::mt19937_64 rng(kSeed);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto noise3 = [&](double s) { return Vector3d(s * n01(rng), s * n01(rng), s * n01(rng)); };

  const fs::path tmp = dir.string() + ".tmp";
  fs::remove_all(tmp);
  fs::create_directories(tmp);

  {  // imu.csv: t_k = k / 400 (the sample averages over (t_k-1, t_k]); the first stamp is 0.
    const std::vector<sim::ImuTruthSample> imu = sim::exact_imu(traj, kImuHz, g);
    Text t;
    t.str("t,ax,ay,az,gx,gy,gz\n");
    // A first sample at the start, so that the log starts at t = 0 (its values are not used).
    const sim::ImuTruthSample& s1 = imu.front();
    t.num(traj.start_time(), 6).c(',').vec(s1.f_b + kAccelBias, 6).c(',').vec(s1.w_b + kGyroBias, 8).c('\n');
    for (const auto& s : imu)
      t.num(s.t, 6).c(',').vec(s.f_b + kAccelBias + noise3(kSigmaAccel), 6).c(',')
          .vec(s.w_b + kGyroBias + noise3(kSigmaGyro), 8).c('\n');
    info.imu_rows = imu.size() + 1;
    write_text(tmp / "imu.csv", t.text());
  }
  {  // mag.csv at 100 Hz, 1 ms after the IMU grid.
    Text t;
    t.str("t,mx,my,mz\n");
    for (long k = 0;; ++k) {
      const double tm = traj.start_time() + k / kMagHz + kMagOffsetS;
      if (tm > traj.end_time()) break;
      const Eigen::Matrix3d R_nb = traj.at(tm).q_nb.toRotationMatrix();
      t.num(tm, 6).c(',').vec(R_nb.transpose() * m_n + kMagBias + noise3(kSigmaMag), 3).c('\n');
      ++info.mag_rows;
    }
    write_text(tmp / "mag.csv", t.text());
  }
  {  // gnss.csv and truth.csv at 1 Hz.
    Text gt, tt;
    gt.str("t,lat,lon,alt,h_acc,v_acc,vn,ve,vd,s_acc,fix\n");
    tt.str("t,lat,lon,alt,vn,ve,vd,qw,qx,qy,qz\n");
    for (long k = 0;; ++k) {
      const double tg_s = traj.start_time() + k / kGnssHz;
      if (tg_s > traj.end_time()) break;
      const sim::TrajectoryPoint pt = traj.at(tg_s);
      const Eigen::Matrix3d R_nb = pt.q_nb.toRotationMatrix();
      const Vector3d p_ant = pt.p_n + R_nb * kLeverArm_b;
      const Vector3d v_ant = pt.v_n + R_nb * pt.w_b.cross(kLeverArm_b);
      const Vector3d noise_p(kHAcc * n01(rng), kHAcc * n01(rng), kVAcc * n01(rng));
      const earth::Geodetic geo = frame.to_geodetic(p_ant + noise_p);
      gt.num(tg_s, 3).c(',').num(geo.lat_deg, 9).c(',').num(geo.lon_deg, 9).c(',').num(geo.alt_m, 3).c(',')
          .num(kHAcc, 3).c(',').num(kVAcc, 3).c(',').vec(v_ant + noise3(kSAcc), 3).c(',').num(kSAcc, 3).str(",3\n");
      const earth::Geodetic tgeo = frame.to_geodetic(pt.p_n);
      tt.num(tg_s, 3).c(',').num(tgeo.lat_deg, 9).c(',').num(tgeo.lon_deg, 9).c(',').num(tgeo.alt_m, 4).c(',')
          .vec(pt.v_n, 4).c(',').num(pt.q_nb.w(), 9).c(',').num(pt.q_nb.x(), 9).c(',').num(pt.q_nb.y(), 9).c(',')
          .num(pt.q_nb.z(), 9).c('\n');
      ++info.gnss_rows;
    }
    write_text(tmp / "gnss.csv", gt.text());
    write_text(tmp / "truth.csv", tt.text());
  }
  {
    Text j;
    j.str("{\n  \"name\": \"bench-drive\",\n  \"description\": \"generated by bench/drive_log.cpp (version ")
        .integer(kVersion)
        .str("): a vehicle drive of ")
        .num(duration_s, 0)
        .str(" s, 400 Hz IMU, 100 Hz magnetometer, 1 Hz GNSS, with biases and white noise\",\n")
        .str("  \"start_utc\": \"")
        .str(kStartUtc)
        .str("\",\n  \"sensor_to_body\": {\"matrix\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},\n")
        .str("  \"gnss_lever_arm_m\": [")
        .num(kLeverArm_b.x(), 3).str(", ").num(kLeverArm_b.y(), 3).str(", ").num(kLeverArm_b.z(), 3)
        .str("]\n}\n");
    write_text(tmp / "dataset.json", j.text());
  }
  write_text(tmp / "complete", "ok\n");
  fs::remove_all(dir);
  fs::rename(tmp, dir);
  return info;
}

std::size_t count_rows(const fs::path& file) {
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (!f) return 0;
  std::size_t lines = 0;
  char buf[1 << 16];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) lines += std::count(buf, buf + n, '\n');
  std::fclose(f);
  return lines > 0 ? lines - 1 : 0;
}

}  // namespace

DriveLogInfo drive_log(double duration_s) {
  const fs::path dir = cache_root() / ("drive-" + std::to_string(static_cast<long>(std::lround(duration_s))) +
                                       "s-v" + std::to_string(kVersion));
  if (fs::exists(dir / "complete")) {
    DriveLogInfo info;
    info.dir = dir.string();
    info.imu_rows = count_rows(dir / "imu.csv");
    info.mag_rows = count_rows(dir / "mag.csv");
    info.gnss_rows = count_rows(dir / "gnss.csv");
    return info;
  }
  fs::create_directories(dir.parent_path());
  const auto t0 = std::chrono::steady_clock::now();
  DriveLogInfo info = generate(dir, duration_s);
  info.generate_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return info;
}

imunav::Config drive_config(bool smooth) {
  imunav::Config c;
  c.output.rate_hz = 10;
  c.smoother.enabled = smooth;
  // Per-sample variances at the IMU rate (process_noise.hpp), twice the generated ones.
  c.process_noise.gyroscope_noise.setConstant(2 * kSigmaGyro * kSigmaGyro);
  c.process_noise.accelerometer_noise.setConstant(2 * kSigmaAccel * kSigmaAccel);
  c.process_noise.gyroscope_bias_noise.setConstant(1e-12);
  c.process_noise.accelerometer_bias_noise.setConstant(1e-9);
  c.mag.noise_ut = 2 * kSigmaMag;
  return c;
}

}  // namespace imunav::bench
