// The MATLAB insfilterMARG loop, in C++ with imunav::InsFilterMARG:
//
//   filt = insfilterMARG; filt.IMUSampleRate = fs; filt.ReferenceLocation = refloc;
//   for k = 1:N
//     predict(filt, accel(k,:), gyro(k,:));
//     if gps fix at k:  fusegps(filt, lla, Rpos, gpsvel, Rvel);
//     if mag at k:      fusemag(filt, mag, Rmag);
//     [pos, orient, vel] = pose(filt);
//   end
//
// on examples/rtk-walk (or the dataset directory given as the first argument), read with
// io::read_dataset. imunav's accelerometer input is specific force (level at rest: z = -9.81 in
// FRD); MATLAB data (z = +9.81 at rest) must be negated first, see insfilter_marg.hpp.
// The attitude starts level from the first samples and at zero yaw; GNSS velocity fixes the
// heading once the walk moves (this is a port of the plain loop, not of `imunav fuse`).
#include <cmath>
#include <cstdio>
#include <string>

#include "imunav/engine/insfilter_marg.hpp"
#include "imunav/io/dataset_reader.hpp"

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : IMUNAV_EXAMPLES_DIR "/rtk-walk";
  const imunav::Dataset d = imunav::io::read_dataset(dir);
  if (d.imu.size() < 200 || d.gnss.empty()) {
    std::fprintf(stderr, "%s: needs IMU samples and GNSS fixes\n", dir.c_str());
    return 1;
  }
  const double fs = (d.imu.size() - 1) / (d.imu.back().t - d.imu.front().t);

  imunav::InsFilterMARG filt("NED");
  filt.IMUSampleRate = fs;
  filt.ReferenceLocation = {d.gnss.front().lat_deg, d.gnss.front().lon_deg, d.gnss.front().alt_m};
  filt.AccelerometerBiasNoise = Eigen::Vector3d::Constant(1e-7);
  filt.GyroscopeNoise = Eigen::Vector3d::Constant(1e-5);
  filt.AccelerometerNoise = Eigen::Vector3d::Constant(1e-2);

  // Level initial attitude from the mean specific force of the first second.
  Eigen::Vector3d f0 = Eigen::Vector3d::Zero();
  const size_t n0 = static_cast<size_t>(fs);
  for (size_t k = 0; k < n0; ++k) f0 += d.info.R_body_sensor * d.imu[k].f_s;
  f0 /= static_cast<double>(n0);
  const double roll = std::atan2(-f0.y(), -f0.z()), pitch = std::atan2(f0.x(), std::hypot(f0.y(), f0.z()));
  const Eigen::Quaterniond q0(Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
  imunav::InsFilterMARG::StateVector x = filt.State();
  x.head<4>() << q0.w(), q0.x(), q0.y(), q0.z();
  filt.setState(x);
  imunav::InsFilterMARG::StateMatrix P = filt.StateCovariance();
  P.block<3, 3>(7, 7) = Eigen::Matrix3d::Identity() * 0.01;  // velocity (8:10 in MATLAB)
  filt.setStateCovariance(P);

  size_t g = 0, m = 0, fixes = 0;
  while (g < d.gnss.size() && d.gnss[g].t < d.imu.front().t) ++g;
  for (size_t k = 0; k < d.imu.size(); ++k) {
    const imunav::ImuSample& s = d.imu[k];
    filt.predict(d.info.R_body_sensor * s.f_s, d.info.R_body_sensor * s.w_s);
    for (; g < d.gnss.size() && d.gnss[g].t <= s.t; ++g) {
      const imunav::GnssSample& fix = d.gnss[g];
      if (fix.fix == 0 || !std::isfinite(fix.h_acc_m)) continue;
      const double sh = std::max(fix.h_acc_m, 0.02), sv = std::max(fix.v_acc_m, 0.02);
      const double ss = std::isfinite(fix.s_acc_m_s) ? std::max(fix.s_acc_m_s, 0.05) : 0.2;
      const Eigen::Matrix3d Rpos = Eigen::Vector3d(sh * sh, sh * sh, sv * sv).asDiagonal();
      const Eigen::Vector3d lla(fix.lat_deg, fix.lon_deg, fix.alt_m);
      if (fix.v_ned.allFinite())
        filt.fusegps(lla, Rpos, fix.v_ned, Eigen::Matrix3d::Identity() * ss * ss);
      else
        filt.fusegps(lla, Rpos);
      ++fixes;
    }
    for (; m < d.mag.size() && d.mag[m].t <= s.t; ++m)
      filt.fusemag(d.info.R_body_sensor * d.mag[m].m_s, 4.0);
  }

  const imunav::InsFilterMARG::Pose p = filt.pose();
  std::printf("IMU samples %zu (%.1f Hz), GNSS fixes fused %zu, magnetometer samples %zu\n", d.imu.size(), fs,
              fixes, m);
  std::printf("final position NED  %.3f %.3f %.3f m\n", p.position.x(), p.position.y(), p.position.z());
  std::printf("final velocity NED  %.3f %.3f %.3f m/s\n", p.velocity.x(), p.velocity.y(), p.velocity.z());
  std::printf("final orientation   %.4f %.4f %.4f %.4f (qw qx qy qz)\n", p.orientation.w(), p.orientation.x(),
              p.orientation.y(), p.orientation.z());
  return 0;
}
