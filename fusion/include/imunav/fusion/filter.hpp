// The 22-state error-state Kalman filter (insfilterMARG layout) for IMU, magnetometer, GNSS.
//
// predict() runs at the IMU rate with the actual sample interval; the fuse_*() functions are
// the measurement models of measurements/ run through the one generic kalman_update().
// No heap, no exceptions, no I/O: the same code runs in float on a Cortex-M4 and in double on
// a host. Inputs that cannot be used (non-positive dt, non-finite samples, indices outside the
// state) are refused with a status; the state is then left unchanged.
//
// Covariance in the 22-element layout: the filter keeps the 21x21 error covariance P of
// dx = (dtheta_b, dp, dv, db_dtheta, db_dvel, dm, db_m). state_covariance() maps it to the
// nominal layout as J P J^T with J = d x / d dx (22x21): identity for the 18 vector elements,
// quat_error_jacobian(q) (4x3) for the quaternion parts. set_state_covariance() applies the
// left inverse of J, so set(get()) is the identity.
//
// Layout (state.hpp): Marg22 by default; ErrorStateFilter<T, ScaleFactors> carries the six
// IMU scale-factor states as well (28 / 27 elements, scale_factor_propagation.hpp). The
// measurement models are those of the 22 states (their Jacobians have no scale columns) and
// see the first 22 elements; the predict runs the corrected samples.
#pragma once

#include <array>

#include "imunav/fusion/chi_square.hpp"
#include "imunav/fusion/measurements/gnss_horizontal_velocity.hpp"
#include "imunav/fusion/measurements/gnss_position.hpp"
#include "imunav/fusion/measurements/gnss_velocity.hpp"
#include "imunav/fusion/measurements/magnetometer.hpp"
#include "imunav/fusion/measurements/nonholonomic.hpp"
#include "imunav/fusion/measurements/pedestrian_velocity.hpp"
#include "imunav/fusion/measurements/state_correction.hpp"
#include "imunav/fusion/measurements/zero_angular_rate.hpp"
#include "imunav/fusion/measurements/zero_velocity.hpp"
#include "imunav/fusion/propagation.hpp"
#include "imunav/fusion/scale_factor_propagation.hpp"

namespace imunav::fusion {

template <typename T>
struct FilterParams {
  T imu_sample_rate_hz = T(100);  // IMUSampleRate: the nominal rate of the increments
  ProcessNoise<T> noise;
  ScaleFactorNoise<T> scale_noise;  // read by the ScaleFactors layout only
  Gravity<T> gravity;
  CovarianceUpdate covariance_update = CovarianceUpdate::Joseph;  // update.hpp
};

template <typename T>
struct Pose {
  Vec3<T> p_n;
  Quat<T> q_nb;
  Vec3<T> v_n;
};

template <typename T, class L = Marg22>
class ErrorStateFilter {
 public:
  using Vec = Vec3<T>;
  using Mat = Mat3<T>;
  using Layout = L;
  static constexpr int kNx = L::nominal_dim;
  static constexpr int kDx = L::error_dim;
  using StateVector = NominalVectorOf<T, L>;
  using Covariance = ErrorCovarianceOf<T, L>;

  explicit ErrorStateFilter(const FilterParams<T>& params = FilterParams<T>()) : params_(params) { reset(); }

  // Nominal state: identity attitude, zero position/velocity/biases, a field of 1 uT north;
  // covariance diag(1e-9)... as insfilterMARG's defaults are a placeholder, callers initialise.
  void reset() {
    x_.setZero();
    x_(State::Orientation::idx) = T(1);
    seg<State::GeomagneticField>(x_) = Vec(T(1), T(0), T(0));
    P_ = Covariance::Identity() * T(1e-9);
    w_meas_b_.setZero();
  }

  const FilterParams<T>& params() const { return params_; }
  void set_params(const FilterParams<T>& p) { params_ = p; }

  // One IMU sample: specific force f_b (m/s^2) and rate w_b (rad/s) held over dt seconds.
  bool predict(const Vec& f_b, const Vec& w_b, T dt) {
    if (!(dt > T(0)) || !f_b.allFinite() || !w_b.allFinite()) return false;
    const T fs = params_.imu_sample_rate_hz;
    if constexpr (L::scale_factors) {
      S_ = propagate_nominal_scaled(x_, f_b, w_b, dt, fs, params_.gravity, F_);
      propagate_covariance_scaled(P_, F_, S_, params_.noise, params_.scale_noise, fs);
      w_meas_b_ = w_b - seg<State::GyroscopeScale>(x_).cwiseProduct(w_b);
    } else {
      propagate_nominal(x_, f_b, w_b, dt, fs, params_.gravity, F_);  // in place: no copy of F
      propagate_covariance(P_, F_, params_.noise, fs);
      w_meas_b_ = w_b;
    }
    return true;
  }
  // insfilterMARG predict(accel, gyro): one sample at the nominal rate.
  bool predict(const Vec& f_b, const Vec& w_b) { return predict(f_b, w_b, T(1) / params_.imu_sample_rate_hz); }

  // Generic update with a model's prediction: residual z - h.
  template <int M>
  UpdateResult<T, M> update(const Prediction<T, M>& pred, const Eigen::Matrix<T, M, 1>& z,
                            const Eigen::Matrix<T, M, M>& R, T gate_nis) {
    const Eigen::Matrix<T, M, 1> r = z - pred.h;
    if constexpr (L::scale_factors) {
      Eigen::Matrix<T, M, kDx> H = Eigen::Matrix<T, M, kDx>::Zero();  // no model sees the scale errors
      H.template leftCols<kErrorDim>() = pred.J_z_dx;
      return kalman_update<T, M>(x_, P_, r, H, R, gate_nis, pred.nonzero_blocks, pred.identity_blocks,
                                 params_.covariance_update);
    } else {
      return kalman_update<T, M>(x_, P_, r, pred.J_z_dx, R, gate_nis, pred.nonzero_blocks, pred.identity_blocks,
                                 params_.covariance_update);
    }
  }
  // The 22 insfilterMARG elements of the state, what the measurement models read (state.hpp's
  // marg_state() for the filter's own state, written out here: called through it, the
  // Cortex-M4's scale-layout updates took 5 % more instructions, and forced inline the host's
  // rounding in the updates moved).
  decltype(auto) marg_state() const {
    if constexpr (L::scale_factors)
      return NominalVector<T>(x_.template head<kNominalDim>());
    else
      return (x_);
  }

  // GNSS antenna position z_n (navigation frame, m), covariance R, lever arm l_b (body, m).
  UpdateResult<T, 3> fuse_gnss_position(const Vec& z_n, const Mat& R, const Vec& l_b,
                                        T gate_nis = T(INFINITY)) {
    return update<3>(gnss_position<T>(marg_state(), l_b), z_n, R, gate_nis);
  }
  // GNSS antenna velocity z_n (m/s); uses the rate of the last predicted sample for the lever arm.
  UpdateResult<T, 3> fuse_gnss_velocity(const Vec& z_n, const Mat& R, const Vec& l_b,
                                        T gate_nis = T(INFINITY)) {
    return update<3>(gnss_velocity<T>(marg_state(), l_b, w_meas_b_, params_.imu_sample_rate_hz), z_n, R, gate_nis);
  }
  // North and east antenna velocity z_n (receivers without a vertical rate), noise R (m/s)^2.
  UpdateResult<T, 2> fuse_gnss_horizontal_velocity(const Eigen::Matrix<T, 2, 1>& z_n, const Eigen::Matrix<T, 2, 2>& R,
                                                   const Vec& l_b, T gate_nis = T(INFINITY)) {
    return update<2>(gnss_horizontal_velocity<T>(marg_state(), l_b, w_meas_b_, params_.imu_sample_rate_hz), z_n, R, gate_nis);
  }
  // Magnetometer z_b (uT, body axes).
  UpdateResult<T, 3> fuse_mag(const Vec& z_b, const Mat& R, T gate_nis = T(INFINITY)) {
    return update<3>(magnetometer<T>(marg_state()), z_b, R, gate_nis);
  }
  // Motion aids (measurements/zero_velocity.hpp, zero_angular_rate.hpp, nonholonomic.hpp,
  // pedestrian_velocity.hpp). ZUPT: velocity zero, noise R (m/s)^2.
  UpdateResult<T, 3> fuse_zero_velocity(const Mat& R, T gate_nis = T(INFINITY)) {
    return update<3>(zero_velocity<T>(marg_state()), Vec::Zero(), R, gate_nis);
  }
  // ZARU: z = the measured delta angle of one sample at the nominal rate while still (rad).
  UpdateResult<T, 3> fuse_zero_angular_rate(const Vec& z_dtheta, const Mat& R, T gate_nis = T(INFINITY)) {
    return update<3>(zero_angular_rate<T>(marg_state()), z_dtheta, R, gate_nis);
  }
  // Vehicle lateral and vertical velocity zero; C_vb: IMU body to vehicle frame.
  UpdateResult<T, 2> fuse_nonholonomic(const Mat& C_vb, const Eigen::Matrix<T, 2, 2>& R, T gate_nis = T(INFINITY)) {
    return update<2>(nonholonomic<T>(marg_state(), C_vb), Eigen::Matrix<T, 2, 1>::Zero(), R, gate_nis);
  }
  // Heading-frame velocity (forward, lateral, vertical) from a detected step.
  UpdateResult<T, 3> fuse_pedestrian_velocity(const Vec& z_h, const Mat& R, T gate_nis = T(INFINITY)) {
    return update<3>(pedestrian_velocity<T>(marg_state()), z_h, R, gate_nis);
  }
  // insfilterMARG correct(idx, z, R) with 0-based indices into the 22-element state.
  template <int M>
  UpdateResult<T, M> correct(const std::array<int, M>& idx, const Eigen::Matrix<T, M, 1>& z,
                             const Eigen::Matrix<T, M, M>& R, T gate_nis = T(INFINITY)) {
    const StateCorrectionPrediction<T, M> pred = state_correction<T, M>(marg_state(), idx);
    if (!pred.valid) return UpdateResult<T, M>();
    return update<M>(pred, z, R, gate_nis);
  }

  const StateVector& state() const { return x_; }
  // Sets the nominal state; the quaternion is normalised. Refuses non-finite states.
  bool set_state(const StateVector& x) {
    const T qn = seg<State::Orientation>(x).norm();
    if (!x.allFinite() || !(qn > T(0))) return false;
    x_ = x;
    seg<State::Orientation>(x_) /= qn;
    return true;
  }

  const Covariance& error_covariance() const { return P_; }
  bool set_error_covariance(const Covariance& P) {
    if (!P.allFinite()) return false;
    P_ = T(0.5) * (P + P.transpose());
    return true;
  }

  NominalCovarianceOf<T, L> state_covariance() const {
    const Eigen::Matrix<T, kNx, kDx> J = nominal_jacobian();
    return J * P_ * J.transpose();
  }
  bool set_state_covariance(const NominalCovarianceOf<T, L>& P22) {
    using O = State::Orientation;
    Eigen::Matrix<T, kDx, kNx> Jinv = Eigen::Matrix<T, kDx, kNx>::Zero();
    Jinv.template block<O::err_dim, O::dim>(O::err_idx, O::idx) = quat_error_jacobian_inverse<T>(orientation());
    Jinv.template bottomRightCorner<kDx - O::err_dim, kNx - O::dim>().setIdentity();
    return set_error_covariance(Jinv * P22 * Jinv.transpose());
  }

  Quat<T> orientation() const { return quat_from_vec<T>(seg<State::Orientation>(x_)); }
  Vec position() const { return seg<State::Position>(x_); }
  Vec velocity() const { return seg<State::Velocity>(x_); }
  Pose<T> pose() const { return {position(), orientation(), velocity()}; }
  // Bias-corrected rates in physical units: gyro rad/s, accelerometer m/s^2.
  Vec gyro_bias() const { return seg<State::DeltaAngleBias>(x_) * params_.imu_sample_rate_hz; }
  Vec accel_bias() const { return seg<State::DeltaVelocityBias>(x_) * params_.imu_sample_rate_hz; }
  // Relative scale-factor errors (ScaleFactors layout only): w_meas = (1 + k_g) w + b.
  Vec gyro_scale() const { return seg<State::GyroscopeScale>(x_); }
  Vec accel_scale() const { return seg<State::AccelerometerScale>(x_); }
  const Vec& last_gyro() const { return w_meas_b_; }
  // The error-state transition of the last predict (for smoothers); with the scale-factor
  // states, its scale columns come from last_scale_transition() too (scale_columns()).
  const Transition<T>& last_transition() const { return F_; }
  const ScaleTransition<T>& last_scale_transition() const { return S_; }

 private:
  Eigen::Matrix<T, kNx, kDx> nominal_jacobian() const {
    using O = State::Orientation;
    Eigen::Matrix<T, kNx, kDx> J = Eigen::Matrix<T, kNx, kDx>::Zero();
    J.template block<O::dim, O::err_dim>(O::idx, O::err_idx) = quat_error_jacobian<T>(orientation());
    J.template bottomRightCorner<kNx - O::dim, kDx - O::err_dim>().setIdentity();
    return J;
  }

  FilterParams<T> params_;
  StateVector x_;
  Covariance P_;
  Vec w_meas_b_;
  Transition<T> F_{};
  ScaleTransition<T> S_{Vec::Zero(), Vec::Zero()};  // ScaleFactors layout only
};

}  // namespace imunav::fusion
