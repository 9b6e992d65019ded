#include "nav_frame.hpp"

#include <cmath>

#include "imunav/fusion/rotation.hpp"

namespace imunav::engine {

imunav::TrajectoryRow make_row(double t, const fusion::NominalVector<double>& x, const fusion::ErrorCovariance<double>& P,
                               double fs, const NavFrame& nav, const earth::LocalFrame& frame) {
  using fusion::cov;
  using fusion::seg;
  namespace State = fusion::State;
  constexpr double kDeg = M_PI / 180.0;
  imunav::TrajectoryRow r;
  r.t = t;
  const Eigen::Vector3d p = nav.out(Eigen::Vector3d(seg<State::Position>(x)));
  const earth::Geodetic g = frame.to_geodetic(p);
  r.lat = g.lat_deg;
  r.lon = g.lon_deg;
  r.alt = g.alt_m;
  r.p_ned = p;
  r.v_ned = nav.out(Eigen::Vector3d(seg<State::Velocity>(x)));
  const Eigen::Quaterniond q = nav.out(fusion::quat_from_vec<double>(seg<State::Orientation>(x)));
  r.q_nb = fusion::vec_from_quat<double>(q);
  const Eigen::Vector3d rpy = fusion::euler_from_quat<double>(q);
  r.rpy_deg = rpy / kDeg;
  r.sigma_p = nav.out(Eigen::Matrix3d(cov<State::Position, State::Position>(P))).diagonal().cwiseMax(0.0).cwiseSqrt();
  r.sigma_v = nav.out(Eigen::Matrix3d(cov<State::Velocity, State::Velocity>(P))).diagonal().cwiseMax(0.0).cwiseSqrt();
  // The attitude error is in the body frame: the same in either navigation frame.
  const Eigen::Matrix3d W = fusion::euler_error_jacobian<double>(rpy.x(), rpy.y());
  const Eigen::Matrix3d P_rpy = W * cov<State::Orientation, State::Orientation>(P) * W.transpose();
  r.sigma_rpy_deg = P_rpy.diagonal().cwiseMax(0.0).cwiseSqrt() / kDeg;
  r.b_g = seg<State::DeltaAngleBias>(x) * fs;
  r.b_a = seg<State::DeltaVelocityBias>(x) * fs;
  r.m_n = nav.out(Eigen::Vector3d(seg<State::GeomagneticField>(x)));
  r.b_m = seg<State::MagnetometerBias>(x);
  return r;
}

}  // namespace imunav::engine
