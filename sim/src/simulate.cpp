// Scenario -> complete dataset (see simulate.hpp).
#include "imunav/sim/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "imunav/fusion/rotation.hpp"
#include "imunav/earth/magnetic.hpp"

namespace imunav::sim {

namespace {

constexpr double kSecondsPerYear = 365.25 * 86400.0;

std::vector<double> slot_times(double duration_s, double rate_hz) {
  std::vector<double> t;
  const long n = static_cast<long>(std::floor(duration_s * rate_hz + 1e-6));
  t.reserve(static_cast<std::size_t>(std::max(0L, n)));
  for (long k = 1; k <= n; ++k) t.push_back(static_cast<double>(k) / rate_hz);
  return t;
}

}  // namespace

fusion::Gravity<double> scenario_gravity(const Scenario& sc) {
  const earth::TangentGravity tg = earth::tangent_gravity(sc.start);
  fusion::Gravity<double> g;
  g.g0_n = Eigen::Vector3d(0, 0, tg.g0);
  g.gradient = tg.gradient;
  return g;
}

imunav::Dataset simulate(const Scenario& sc, std::uint64_t seed, SimulationReport* report) {
  SimulationReport rep;
  const Trajectory traj(sc.trajectory);
  const earth::LocalFrame frame(sc.start);
  const fusion::Gravity<double> g = scenario_gravity(sc);
  rep.duration_s = traj.duration();
  rep.gravity_m_s2 = g.g0_n.z();
  const Eigen::Matrix3d R_sb = sc.R_body_sensor.transpose();
  const Eigen::Matrix3d R_ecef_start = earth::R_ned_ecef(sc.start).transpose();  // start tangent NED -> ECEF

  imunav::Dataset ds;
  ds.info.name = sc.name;
  ds.info.description = sc.description;
  if (!ds.info.description.empty()) ds.info.description += " ";
  ds.info.description += "Simulated by 'imunav simulate' from " + std::filesystem::path(sc.source).filename().string() +
                         ", seed " + std::to_string(seed) + ".";
  ds.info.start_utc = sc.start_utc;
  ds.info.time_origin = "seconds since start_utc (the start of the simulated scenario)";
  ds.info.R_body_sensor = sc.R_body_sensor;
  ds.info.gnss_lever_arm_b = sc.gnss_lever_arm_b;

  // ---- IMU ----
  {
    const ImuModel& m = sc.imu;
    const std::vector<ImuTruthSample> truth = exact_imu(traj, m.rate_hz, g);
    if (truth.size() < 2) throw std::runtime_error(sc.source + ": the scenario is shorter than two IMU samples");
    ImuErrorModel errors(m, stream_seed(seed, kImuErrors));
    Rng timing(stream_seed(seed, kImuTiming));
    const double jitter_max = 0.4 / m.rate_hz;
    long gap_left = 0;
    ds.imu.reserve(truth.size());
    for (const ImuTruthSample& s : truth) {
      imunav::ImuSample out;
      errors.measure(R_sb * s.f_b, R_sb * s.w_b, out.f_s, out.w_s);
      bool drop = false;
      if (gap_left > 0) {
        drop = true;
        --gap_left;
      } else if (m.missing_sample_probability > 0 && timing.bernoulli(m.missing_sample_probability)) {
        drop = true;
        gap_left = timing.uniform_int(1, m.missing_burst_samples) - 1;
      }
      double t = s.t;
      if (m.time_jitter_s > 0) t += std::clamp(m.time_jitter_s * timing.normal(), -jitter_max, jitter_max);
      if (drop) {
        ++rep.imu_dropped;
        continue;
      }
      out.t = t;
      ds.imu.push_back(out);
    }
    if (ds.imu.size() < 2) throw std::runtime_error(sc.source + ": fewer than two IMU samples left after the missing ones");
    rep.imu_samples = ds.imu.size();
    rep.gyro_turn_on_bias = errors.gyro_turn_on_bias();
    rep.accel_turn_on_bias = errors.accel_turn_on_bias();
    rep.gyro_bias_end = errors.gyro_bias();
    rep.accel_bias_end = errors.accel_bias();
  }

  // ---- Truth ----
  for (const TruthSample& s : truth_samples(traj, sc.truth_rate_hz)) {
    imunav::TruthSample out;
    out.t = s.t;
    const earth::Geodetic p = frame.to_geodetic(s.p_n);
    out.lat_deg = p.lat_deg;
    out.lon_deg = p.lon_deg;
    out.alt_m = p.alt_m;
    out.v_ned = s.v_n + Eigen::Vector3d::Zero();  // + 0: no "-0" cells
    out.q_nb = fusion::vec_from_quat<double>(s.q_nb.normalized());
    ds.truth.push_back(out);
  }
  rep.truth_samples = ds.truth.size();

  // ---- Magnetometer ----
  if (sc.mag) {
    const MagModel& m = *sc.mag;
    const earth::MagneticField wmm;
    MagErrorModel errors(m, stream_seed(seed, kMagErrors));
    for (double t : slot_times(traj.duration(), m.rate_hz)) {
      const TrajectoryPoint pt = traj.at(t);
      const earth::Geodetic p = frame.to_geodetic(pt.p_n);
      // Field in the local NED at p, then in the start's tangent-plane axes.
      const Eigen::Vector3d m_local = wmm.field_ned_ut(p, sc.decimal_year + t / kSecondsPerYear);
      Eigen::Vector3d d_ned, d_body;
      mag_disturbance(m, t, d_ned, d_body);
      const Eigen::Vector3d m_n = earth::R_ned_ecef(sc.start) * (earth::R_ned_ecef(p).transpose() * m_local) + d_ned;
      const Eigen::Vector3d m_b = pt.q_nb.toRotationMatrix().transpose() * m_n + d_body;
      imunav::MagSample out;
      out.t = t;
      out.m_s = errors.measure(R_sb * m_b);
      ds.mag.push_back(out);
    }
    rep.mag_samples = ds.mag.size();
  }

  // ---- GNSS ----
  if (sc.gnss) {
    const GnssModel& m = *sc.gnss;
    GnssErrorModel errors(m, stream_seed(seed, kGnssErrors));
    const Eigen::Vector3d& l_b = sc.gnss_lever_arm_b;
    for (double t : slot_times(traj.duration(), m.rate_hz)) {
      const GnssErrorModel::Errors e = errors.next(t);  // every slot: the correlated error runs on
      const double t_true = t - m.latency_s;
      if (t < m.first_fix_s || m.in_outage(t) || t_true < traj.start_time()) {
        ++rep.gnss_outage_slots;
        continue;
      }
      const TrajectoryPoint pt = traj.at(t_true);
      const Eigen::Matrix3d R_nb = pt.q_nb.toRotationMatrix();
      const Eigen::Vector3d p_a = pt.p_n + R_nb * l_b;
      const Eigen::Vector3d v_a = pt.v_n + R_nb * pt.w_b.cross(l_b);
      const earth::Geodetic fix = frame.to_geodetic(p_a + e.position_ned);
      imunav::GnssSample out;
      out.t = t;
      out.lat_deg = fix.lat_deg;
      out.lon_deg = fix.lon_deg;
      out.alt_m = fix.alt_m;
      out.h_acc_m = e.h_acc_m;
      out.v_acc_m = e.v_acc_m;
      if (m.velocity) {
        // Receivers report velocity in the local NED at the fix.
        out.v_ned = earth::R_ned_ecef(fix) * (R_ecef_start * v_a) + e.velocity_ned;
        if (!m.vertical_velocity) out.v_ned.z() = std::numeric_limits<double>::quiet_NaN();  // vd empty
        out.s_acc_m_s = e.s_acc_m_s;
      }
      out.fix = m.fix;
      ds.gnss.push_back(out);
      if (e.outlier) rep.gnss_outlier_t.push_back(t);
    }
    rep.gnss_fixes = ds.gnss.size();
  }

  if (report) *report = rep;
  return ds;
}

}  // namespace imunav::sim
