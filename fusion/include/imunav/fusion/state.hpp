// The insfilterMARG 22-element nominal state and the 21-element error state, and the optional
// extension by IMU scale-factor errors (28 / 27 elements).
//
// Every slice of the state vector and of the covariance goes through the block table
// below: offsets are derived from the previous block, so sizes and offsets cannot disagree.
//   nominal x (22): q_nb (4) | p_n (3) | v_n (3) | b_dtheta (3) | b_dvel (3) | m_n (3) | b_m (3)
//   error  dx (21): dtheta_b (3) | dp_n | dv_n | db_dtheta | db_dvel | dm_n | db_m
// The delta-angle and delta-velocity biases are, as in insfilterMARG, the bias of one IMU
// sample's increment at the nominal rate IMUSampleRate: b_dtheta = b_gyro / fs (rad),
// b_dvel = b_accel / fs (m/s).
//
// Optional scale-factor states (layout ScaleFactors, after the 22): the relative scale errors
// k_g of the gyroscope and k_a of the accelerometer, per axis (dimensionless), appended as
//   nominal x (28): ... | k_g (3) | k_a (3)       error dx (27): ... | dk_g (3) | dk_a (3)
// with the measurement model w_meas = (I + diag(k_g)) w + b (first order: w = (1 - k_g) w_meas - b),
// as KF-GINS carries them. The 22-state layout (Marg22) stays the default and the facade's view.
#pragma once

#include <Eigen/Core>
#include <array>

#include "imunav/fusion/conventions.hpp"

namespace imunav::fusion {

// One named block of the state: nominal index/size, error-state index/size.
struct StateBlockInfo {
  int idx;
  int dim;
  int err_idx;
  int err_dim;
  const char* name;
  const char* unit;
};

namespace State {

template <int Idx, int Dim, int ErrIdx, int ErrDim>
struct Block {
  static constexpr int idx = Idx;
  static constexpr int dim = Dim;
  static constexpr int err_idx = ErrIdx;
  static constexpr int err_dim = ErrDim;
};

// Each block starts where the previous one ends (in both the nominal and the error state).
template <class Prev, int Dim, int ErrDim>
using Next = Block<Prev::idx + Prev::dim, Dim, Prev::err_idx + Prev::err_dim, ErrDim>;

struct Orientation : Block<0, 4, 0, 3> {
  static constexpr const char* name = "Orientation (quaternion parts)";
  static constexpr const char* unit = "";
};
struct Position : Next<Orientation, 3, 3> {
  static constexpr const char* name = "Position (NED)";
  static constexpr const char* unit = "m";
};
struct Velocity : Next<Position, 3, 3> {
  static constexpr const char* name = "Velocity (NED)";
  static constexpr const char* unit = "m/s";
};
struct DeltaAngleBias : Next<Velocity, 3, 3> {
  static constexpr const char* name = "Delta Angle Bias (XYZ)";
  static constexpr const char* unit = "rad";
};
struct DeltaVelocityBias : Next<DeltaAngleBias, 3, 3> {
  static constexpr const char* name = "Delta Velocity Bias (XYZ)";
  static constexpr const char* unit = "m/s";
};
struct GeomagneticField : Next<DeltaVelocityBias, 3, 3> {
  static constexpr const char* name = "Geomagnetic Field Vector (NED)";
  static constexpr const char* unit = "uT";
};
struct MagnetometerBias : Next<GeomagneticField, 3, 3> {
  static constexpr const char* name = "Magnetometer Bias (XYZ)";
  static constexpr const char* unit = "uT";
};

using Last = MagnetometerBias;
inline constexpr int nominal_dim = Last::idx + Last::dim;
inline constexpr int error_dim = Last::err_idx + Last::err_dim;
static_assert(nominal_dim == 22, "insfilterMARG layout has 22 states");
static_assert(error_dim == 21, "the error state has 21 elements");

// The optional extension (layout ScaleFactors below).
struct GyroscopeScale : Next<MagnetometerBias, 3, 3> {
  static constexpr const char* name = "Gyroscope Scale Factor Error (XYZ)";
  static constexpr const char* unit = "";
};
struct AccelerometerScale : Next<GyroscopeScale, 3, 3> {
  static constexpr const char* name = "Accelerometer Scale Factor Error (XYZ)";
  static constexpr const char* unit = "";
};

template <class B>
constexpr StateBlockInfo info() {
  return {B::idx, B::dim, B::err_idx, B::err_dim, B::name, B::unit};
}

inline constexpr std::array<StateBlockInfo, 7> kTable = {
    info<Orientation>(),    info<Position>(),         info<Velocity>(),
    info<DeltaAngleBias>(), info<DeltaVelocityBias>(), info<GeomagneticField>(),
    info<MagnetometerBias>()};
inline constexpr std::array<StateBlockInfo, 9> kScaleFactorTable = {
    info<Orientation>(),      info<Position>(),         info<Velocity>(),
    info<DeltaAngleBias>(),   info<DeltaVelocityBias>(), info<GeomagneticField>(),
    info<MagnetometerBias>(), info<GyroscopeScale>(),    info<AccelerometerScale>()};

}  // namespace State

// The two layouts the filter can carry (ErrorStateFilter<T, Layout>).
struct Marg22 {
  static constexpr int nominal_dim = State::nominal_dim;  // 22
  static constexpr int error_dim = State::error_dim;      // 21
  static constexpr bool scale_factors = false;
  static constexpr const char* name = "insfilterMARG (22 states)";
};
struct ScaleFactors {
  static constexpr int nominal_dim = State::AccelerometerScale::idx + State::AccelerometerScale::dim;
  static constexpr int error_dim = State::AccelerometerScale::err_idx + State::AccelerometerScale::err_dim;
  static constexpr bool scale_factors = true;
  static constexpr const char* name = "insfilterMARG + IMU scale factors (28 states)";
};
static_assert(ScaleFactors::nominal_dim == 28 && ScaleFactors::error_dim == 27, "six scale-factor states");

inline constexpr int kNominalDim = State::nominal_dim;
inline constexpr int kErrorDim = State::error_dim;

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;
template <typename T>
using NominalVector = Eigen::Matrix<T, kNominalDim, 1>;
template <typename T>
using ErrorVector = Eigen::Matrix<T, kErrorDim, 1>;
template <typename T>
using ErrorCovariance = Eigen::Matrix<T, kErrorDim, kErrorDim>;
template <typename T>
using NominalCovariance = Eigen::Matrix<T, kNominalDim, kNominalDim>;
// The same for a layout L.
template <typename T, class L>
using NominalVectorOf = Eigen::Matrix<T, L::nominal_dim, 1>;
template <typename T, class L>
using ErrorVectorOf = Eigen::Matrix<T, L::error_dim, 1>;
template <typename T, class L>
using ErrorCovarianceOf = Eigen::Matrix<T, L::error_dim, L::error_dim>;
template <typename T, class L>
using NominalCovarianceOf = Eigen::Matrix<T, L::nominal_dim, L::nominal_dim>;

// The 22 insfilterMARG elements of a layout's state, and their 21 x 21 error covariance: the
// state itself for Marg22 (a reference, no copy), its leading part with the scale factors.
template <typename T>
const NominalVector<T>& marg_state(const NominalVector<T>& x) {
  return x;
}
template <typename T>
NominalVector<T> marg_state(const NominalVectorOf<T, ScaleFactors>& x) {
  return x.template head<kNominalDim>();
}
template <typename T>
const ErrorCovariance<T>& marg_covariance(const ErrorCovariance<T>& P) {
  return P;
}
template <typename T>
ErrorCovariance<T> marg_covariance(const ErrorCovarianceOf<T, ScaleFactors>& P) {
  return P.template topLeftCorner<kErrorDim, kErrorDim>();
}

// Slices through the table: seg<B>(x) of the nominal vector, err<B>(dx) of an error
// vector or of the columns of a Jacobian row block, cov<A,B>(P) of the error covariance.
template <class B, class V>
auto seg(V&& x) {
  return x.template segment<B::dim>(B::idx);
}
template <class B, class V>
auto err(V&& dx) {
  return dx.template segment<B::err_dim>(B::err_idx);
}
template <class A, class B, class M>
auto cov(M&& P) {
  return P.template block<A::err_dim, B::err_dim>(A::err_idx, B::err_idx);
}
// Columns of block B in a Jacobian J (rows x kErrorDim).
template <class B, class M>
auto cols(M&& J) {
  return J.template middleCols<B::err_dim>(B::err_idx);
}

}  // namespace imunav::fusion
