#include "imunav/engine/insfilter_marg.hpp"

#include <stdexcept>
#include <utility>

#include "imunav/earth/earth.hpp"

namespace imunav {

namespace S = fusion::State;

namespace {

// v_filter = C v_ned (identity for NED; ENU swaps x/y and flips z).
Eigen::Matrix3d frame_rotation(const std::string& frame) {
  Eigen::Matrix3d C = Eigen::Matrix3d::Identity();
  if (frame == "ENU") C << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  return C;
}

void check_finite(const Eigen::MatrixXd& m, const char* what) {
  if (!m.allFinite()) throw std::invalid_argument(std::string("InsFilterMARG: ") + what + " is not finite");
}

template <int M>
InsFilterMARG::Residual to_residual(const fusion::UpdateResult<double, M>& u) {
  return {u.residual, u.S, u.accepted()};
}

template <int M>
InsFilterMARG::Residual residual_of(const fusion::Prediction<double, M>& pred, const Eigen::Matrix<double, M, 1>& z,
                                    const Eigen::Matrix<double, M, M>& R, const fusion::ErrorCovariance<double>& P) {
  InsFilterMARG::Residual out;
  out.res = z - pred.h;
  out.resCov = pred.J_z_dx * P * pred.J_z_dx.transpose() + R;
  out.accepted = true;
  return out;
}

// Stacks the position and velocity models (MATLAB fuses them as one 6-vector).
fusion::Prediction<double, 6> gps_prediction(const fusion::ErrorStateFilter<double>& f) {
  const Eigen::Vector3d l = Eigen::Vector3d::Zero();
  const auto p = fusion::gnss_position<double>(f.state(), l);
  const auto v = fusion::gnss_velocity<double>(f.state(), l, f.last_gyro(), f.params().imu_sample_rate_hz);
  fusion::Prediction<double, 6> out;
  out.h << p.h, v.h;
  out.J_z_dx << p.J_z_dx, v.J_z_dx;
  out.nonzero_blocks = p.nonzero_blocks | v.nonzero_blocks;
  out.identity_blocks = 0;
  return out;
}

template <int M>
InsFilterMARG::Residual correct_fixed(fusion::ErrorStateFilter<double>& f, const std::vector<int>& idx,
                                      const Eigen::VectorXd& z, const Eigen::MatrixXd& R) {
  std::array<int, M> k{};
  for (int i = 0; i < M; ++i) k[static_cast<size_t>(i)] = idx[static_cast<size_t>(i)] - 1;
  const Eigen::Matrix<double, M, 1> zf = z;
  const Eigen::Matrix<double, M, M> Rf = R;
  return to_residual<M>(f.correct<M>(k, zf, Rf));
}

template <int... Ms>
InsFilterMARG::Residual correct_dispatch(std::integer_sequence<int, Ms...>, fusion::ErrorStateFilter<double>& f,
                                         const std::vector<int>& idx, const Eigen::VectorXd& z,
                                         const Eigen::MatrixXd& R) {
  InsFilterMARG::Residual out;
  const int m = static_cast<int>(idx.size());
  ((m == Ms + 1 ? (out = correct_fixed<Ms + 1>(f, idx, z, R), true) : false) || ...);
  return out;
}

}  // namespace

struct InsFilterMARG::Impl {
  Eigen::Matrix3d C = Eigen::Matrix3d::Identity();
  Eigen::Vector3d ref = Eigen::Vector3d::Constant(NAN);  // ReferenceLocation the cache is for
  std::unique_ptr<earth::LocalFrame> local;
  earth::TangentGravity tg{9.80665, Eigen::Vector3d::Zero()};
};

InsFilterMARG::InsFilterMARG(const std::string& reference_frame) : frame_(reference_frame), impl_(new Impl) {
  if (frame_ != "NED" && frame_ != "ENU")
    throw std::invalid_argument("InsFilterMARG: ReferenceFrame must be \"NED\" or \"ENU\", not \"" + frame_ + "\"");
  impl_->C = frame_rotation(frame_);
  reset();
}

InsFilterMARG::~InsFilterMARG() = default;

InsFilterMARG::InsFilterMARG(const InsFilterMARG& o)
    : IMUSampleRate(o.IMUSampleRate), ReferenceLocation(o.ReferenceLocation), GyroscopeNoise(o.GyroscopeNoise),
      AccelerometerNoise(o.AccelerometerNoise), GyroscopeBiasNoise(o.GyroscopeBiasNoise),
      AccelerometerBiasNoise(o.AccelerometerBiasNoise), GeomagneticVectorNoise(o.GeomagneticVectorNoise),
      MagnetometerBiasNoise(o.MagnetometerBiasNoise), frame_(o.frame_), filter_(o.filter_), impl_(new Impl) {
  impl_->C = o.impl_->C;
}

InsFilterMARG& InsFilterMARG::operator=(const InsFilterMARG& o) {
  if (this != &o) {
    IMUSampleRate = o.IMUSampleRate;
    ReferenceLocation = o.ReferenceLocation;
    GyroscopeNoise = o.GyroscopeNoise;
    AccelerometerNoise = o.AccelerometerNoise;
    GyroscopeBiasNoise = o.GyroscopeBiasNoise;
    AccelerometerBiasNoise = o.AccelerometerBiasNoise;
    GeomagneticVectorNoise = o.GeomagneticVectorNoise;
    MagnetometerBiasNoise = o.MagnetometerBiasNoise;
    frame_ = o.frame_;
    filter_ = o.filter_;
    impl_ = std::make_unique<Impl>();
    impl_->C = o.impl_->C;
  }
  return *this;
}

void InsFilterMARG::sync() const {
  if (!(IMUSampleRate > 0) || !std::isfinite(IMUSampleRate))
    throw std::invalid_argument("InsFilterMARG: IMUSampleRate must be positive");
  check_finite(ReferenceLocation, "ReferenceLocation");
  if (!impl_->local || ReferenceLocation != impl_->ref) {
    const earth::Geodetic g{ReferenceLocation.x(), ReferenceLocation.y(), ReferenceLocation.z()};
    impl_->local = std::make_unique<earth::LocalFrame>(g);
    impl_->tg = earth::tangent_gravity(g);
    impl_->ref = ReferenceLocation;
  }
  fusion::FilterParams<double> p = filter_.params();
  p.imu_sample_rate_hz = IMUSampleRate;
  p.noise = {GyroscopeNoise,         AccelerometerNoise,     GyroscopeBiasNoise,
             AccelerometerBiasNoise, GeomagneticVectorNoise, MagnetometerBiasNoise};
  p.gravity.g0_n = impl_->C * Eigen::Vector3d(0, 0, impl_->tg.g0);
  p.gravity.gradient = impl_->C.cwiseAbs() * impl_->tg.gradient;
  filter_.set_params(p);
}

InsFilterMARG::Vector3 InsFilterMARG::lla_to_frame(const Vector3& lla) const {
  check_finite(lla, "GPS position");
  return impl_->C * impl_->local->to_ned(earth::Geodetic{lla.x(), lla.y(), lla.z()});
}

InsFilterMARG::StateVector InsFilterMARG::State() const { return filter_.state(); }

void InsFilterMARG::setState(const StateVector& x) {
  if (!filter_.set_state(x)) throw std::invalid_argument("InsFilterMARG: State must be finite with a nonzero quaternion");
}

InsFilterMARG::StateMatrix InsFilterMARG::StateCovariance() const { return filter_.state_covariance(); }

void InsFilterMARG::setStateCovariance(const StateMatrix& P) {
  if (!filter_.set_state_covariance(P)) throw std::invalid_argument("InsFilterMARG: StateCovariance is not finite");
}

void InsFilterMARG::reset() {
  filter_.reset();
  fusion::NominalVector<double> x = filter_.state();
  fusion::seg<S::GeomagneticField>(x) = impl_->C * Eigen::Vector3d(27.5550, -2.4169, -16.0849);
  filter_.set_state(x);
}

void InsFilterMARG::predict(const Vector3& accel, const Vector3& gyro) {
  check_finite(accel, "accelerometer reading");
  check_finite(gyro, "gyroscope reading");
  sync();
  filter_.predict(accel, gyro);
}

InsFilterMARG::Residual InsFilterMARG::fusegps(const Vector3& lla, const Matrix3& posCov, const Vector3& vel,
                                               const Matrix3& velCov) {
  check_finite(vel, "GPS velocity");
  check_finite(posCov, "GPS position covariance");
  check_finite(velCov, "GPS velocity covariance");
  sync();
  Eigen::Matrix<double, 6, 1> z;
  z << lla_to_frame(lla), vel;
  Eigen::Matrix<double, 6, 6> R = Eigen::Matrix<double, 6, 6>::Zero();
  R.topLeftCorner<3, 3>() = posCov;
  R.bottomRightCorner<3, 3>() = velCov;
  return to_residual<6>(filter_.update<6>(gps_prediction(filter_), z, R, INFINITY));
}

InsFilterMARG::Residual InsFilterMARG::fusegps(const Vector3& lla, double posCov, const Vector3& vel, double velCov) {
  return fusegps(lla, Matrix3::Identity() * posCov, vel, Matrix3::Identity() * velCov);
}

InsFilterMARG::Residual InsFilterMARG::fusegps(const Vector3& lla, const Matrix3& posCov) {
  check_finite(posCov, "GPS position covariance");
  sync();
  return to_residual<3>(filter_.fuse_gnss_position(lla_to_frame(lla), posCov, Vector3::Zero()));
}

InsFilterMARG::Residual InsFilterMARG::fusegps(const Vector3& lla, double posCov) {
  return fusegps(lla, Matrix3::Identity() * posCov);
}

InsFilterMARG::Residual InsFilterMARG::fusemag(const Vector3& mag, const Matrix3& magCov) {
  check_finite(mag, "magnetometer reading");
  check_finite(magCov, "magnetometer covariance");
  sync();
  return to_residual<3>(filter_.fuse_mag(mag, magCov));
}

InsFilterMARG::Residual InsFilterMARG::fusemag(const Vector3& mag, double magCov) {
  return fusemag(mag, Matrix3::Identity() * magCov);
}

InsFilterMARG::Residual InsFilterMARG::correct(const std::vector<int>& idx, const Eigen::VectorXd& z,
                                               const Eigen::MatrixXd& R) {
  const Eigen::Index m = static_cast<Eigen::Index>(idx.size());
  if (m < 1 || m > 22) throw std::invalid_argument("InsFilterMARG::correct: 1 to 22 indices");
  if (z.size() != m || R.rows() != m || R.cols() != m)
    throw std::invalid_argument("InsFilterMARG::correct: z must have one element per index and R be square of that size");
  for (int k : idx)
    if (k < 1 || k > 22) throw std::invalid_argument("InsFilterMARG::correct: indices are 1-based, 1..22");
  check_finite(z, "correct measurement");
  check_finite(R, "correct covariance");
  sync();
  return correct_dispatch(std::make_integer_sequence<int, 22>(), filter_, idx, z, R);
}

InsFilterMARG::Residual InsFilterMARG::residualgps(const Vector3& lla, const Matrix3& posCov, const Vector3& vel,
                                                   const Matrix3& velCov) const {
  check_finite(vel, "GPS velocity");
  sync();
  Eigen::Matrix<double, 6, 1> z;
  z << lla_to_frame(lla), vel;
  Eigen::Matrix<double, 6, 6> R = Eigen::Matrix<double, 6, 6>::Zero();
  R.topLeftCorner<3, 3>() = posCov;
  R.bottomRightCorner<3, 3>() = velCov;
  return residual_of<6>(gps_prediction(filter_), z, R, filter_.error_covariance());
}

InsFilterMARG::Residual InsFilterMARG::residualgps(const Vector3& lla, const Matrix3& posCov) const {
  sync();
  return residual_of<3>(fusion::gnss_position<double>(filter_.state(), Vector3::Zero()), lla_to_frame(lla), posCov,
                        filter_.error_covariance());
}

InsFilterMARG::Residual InsFilterMARG::residualmag(const Vector3& mag, const Matrix3& magCov) const {
  check_finite(mag, "magnetometer reading");
  return residual_of<3>(fusion::magnetometer<double>(filter_.state()), mag, magCov, filter_.error_covariance());
}

InsFilterMARG::Pose InsFilterMARG::pose() const {
  const fusion::Pose<double> p = filter_.pose();
  return {p.p_n, p.q_nb, p.v_n};
}

std::vector<InsFilterMARG::StateInfo> InsFilterMARG::stateinfo() {
  static const char* const names[] = {"Orientation",       "Position",       "Velocity",        "DeltaAngleBias",
                                      "DeltaVelocityBias", "GeomagneticFieldVector", "MagnetometerBias"};
  std::vector<StateInfo> out;
  for (size_t i = 0; i < S::kTable.size(); ++i)
    out.push_back({names[i], S::kTable[i].idx + 1, S::kTable[i].idx + S::kTable[i].dim});
  return out;
}

}  // namespace imunav
