// imunav::InsFilterMARG: a facade over fusion::ErrorStateFilter<double> with the property and
// method names of MATLAB's insfilterMARG, for people porting a MATLAB loop.
//
// Accessor style
//   Tunable properties are PUBLIC DATA MEMBERS spelled as in MATLAB (IMUSampleRate,
//   ReferenceLocation, GyroscopeNoise, ...); they are read at every predict/fuse call, so
//   `f.GyroscopeNoise = Eigen::Vector3d::Constant(1e-8);` works like MATLAB's
//   `f.GyroscopeNoise = 1e-8`. State and StateCovariance live in the core filter and are
//   reached through getters State(), StateCovariance() and setters setState(),
//   setStateCovariance(); ReferenceFrame is fixed at construction (as in MATLAB) and read with
//   ReferenceFrame().
//
// Defaults (MATLAB's): IMUSampleRate 100 Hz, ReferenceLocation [0 0 0] (deg deg m),
//   GyroscopeNoise 1e-9 (rad/s)^2, AccelerometerNoise 1e-4 (m/s^2)^2, GyroscopeBiasNoise 1e-10,
//   AccelerometerBiasNoise 1e-4, GeomagneticVectorNoise 1e-6 uT^2, MagnetometerBiasNoise 0.1 uT^2
//   (per axis). Default State: the unit quaternion, zeros, and MATLAB's default geomagnetic
//   vector [27.5550 -2.4169 -16.0849] uT (NED; in ENU the same field in ENU axes).
//   Default StateCovariance: imunav keeps the 21x21 ERROR covariance (body-frame attitude
//   error) and starts it at 1e-9*I (MATLAB starts its 22x22 at 1e-9*eye(22)). StateCovariance()
//   maps it to the 22x22 layout as J P J^T (fusion/filter.hpp), so the 18 vector elements read
//   1e-9*I and the quaternion block is 1e-9 J_q J_q^T (rank 3). setStateCovariance(P22) applies
//   the left inverse of J: the quaternion block's component along q (the norm, which a unit
//   quaternion cannot change) is dropped. setStateCovariance(1e-9*eye(22)) is accepted.
//
// State vector (22x1, MATLAB order; stateinfo() gives 1-based ranges):
//   1:4 Orientation (qw qx qy qz, navigation from body), 5:7 Position (m), 8:10 Velocity (m/s),
//   11:13 DeltaAngleBias (rad), 14:16 DeltaVelocityBias (m/s), 17:19 GeomagneticFieldVector (uT),
//   20:22 MagnetometerBias (uT). Position, velocity and the field are in ReferenceFrame axes.
//
// Accelerometer convention (read this before porting MATLAB data)
//   predict() takes SPECIFIC FORCE f_b = R_nb^T (a_n - g_n) in the FRD body frame: a level
//   device at rest reads (0, 0, -9.81) m/s^2. MATLAB's navigation toolbox models the
//   accelerometer reading as the negative of that (gravity minus acceleration: a level device
//   at rest reads [0 0 +9.81] with the z axis down; e.g. the insfilterAsync fuseaccel example
//   predicts [0 0 9.81] for the identity orientation). To feed MATLAB accelReadings to
//   imunav: f_b = -accelReadings. Gyroscope (rad/s) and magnetometer (uT) readings are used
//   as they are. In ENU the body frame is still the body frame the data is expressed in; the
//   rule is the same (negate MATLAB's accelerometer readings).
//
// Frames: "NED" runs the core in NED (gravity (0,0,+g)); "ENU" runs the same core in ENU
//   (gravity (0,0,-g), GNSS positions/velocities and the field in ENU): the core is frame
//   agnostic (fusion/conventions.hpp). fusegps() always takes geodetic [lat lon alt] and a
//   velocity in ReferenceFrame axes, like MATLAB. Gravity is WGS84 normal gravity at
//   ReferenceLocation with its linear tangent-plane gradient (earth::tangent_gravity), as in
//   `imunav fuse`; MATLAB uses a constant magnitude, so long runs differ slightly.
//
// Indices: correct() takes 1-BASED state indices, like MATLAB. Residuals returned are z - h(x)
//   before the update and S = H P H^T + R, in ReferenceFrame axes. fusegps() with a velocity
//   fuses position and velocity in ONE 6-dimensional update, as MATLAB does. No lever arm
//   (MATLAB has none). Gated/failed updates cannot happen (no gate); a numerical failure
//   leaves the state unchanged and is reported by the returned status.
// Errors: bad arguments (unknown frame, index outside 1..22, size mismatch, non-finite input)
//   throw std::invalid_argument.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "imunav/fusion/filter.hpp"

namespace imunav {

class InsFilterMARG {
 public:
  using Vector3 = Eigen::Vector3d;
  using Matrix3 = Eigen::Matrix3d;
  using StateVector = Eigen::Matrix<double, 22, 1>;
  using StateMatrix = Eigen::Matrix<double, 22, 22>;

  // [res, resCov] of MATLAB, plus whether the state was updated.
  struct Residual {
    Eigen::VectorXd res;
    Eigen::MatrixXd resCov;
    bool accepted = false;  // false only for the update functions on a numerical failure
  };
  struct Pose {
    Vector3 position;                // m, ReferenceFrame
    Eigen::Quaterniond orientation;  // navigation-from-body (MATLAB's quaternion, point rotation)
    Vector3 velocity;                // m/s, ReferenceFrame
  };
  struct StateInfo {
    std::string name;  // MATLAB's stateinfo() field name
    int first;         // 1-based, inclusive
    int last;          // 1-based, inclusive
  };

  // reference_frame: "NED" (default) or "ENU".
  explicit InsFilterMARG(const std::string& reference_frame = "NED");
  ~InsFilterMARG();
  InsFilterMARG(const InsFilterMARG&);
  InsFilterMARG& operator=(const InsFilterMARG&);

  // ---- Properties (MATLAB names) ----
  double IMUSampleRate = 100.0;                         // Hz
  Vector3 ReferenceLocation = Vector3::Zero();          // [lat deg, lon deg, alt m]
  Vector3 GyroscopeNoise = Vector3::Constant(1e-9);     // (rad/s)^2
  Vector3 AccelerometerNoise = Vector3::Constant(1e-4); // (m/s^2)^2
  Vector3 GyroscopeBiasNoise = Vector3::Constant(1e-10);
  Vector3 AccelerometerBiasNoise = Vector3::Constant(1e-4);
  Vector3 GeomagneticVectorNoise = Vector3::Constant(1e-6);  // uT^2
  Vector3 MagnetometerBiasNoise = Vector3::Constant(0.1);    // uT^2

  const std::string& ReferenceFrame() const { return frame_; }
  StateVector State() const;
  void setState(const StateVector& x);  // the quaternion is normalised
  StateMatrix StateCovariance() const;
  void setStateCovariance(const StateMatrix& P);

  // ---- Methods ----
  // One IMU sample: specific force (m/s^2, FRD body, see the header note) and rate (rad/s),
  // over 1/IMUSampleRate.
  void predict(const Vector3& accel, const Vector3& gyro);
  // GNSS fix: lla = [lat deg, lon deg, alt m], posCov (m^2, ReferenceFrame axes), velocity
  // (m/s, ReferenceFrame axes) and velCov. Scalar covariances mean c*I.
  Residual fusegps(const Vector3& lla, const Matrix3& posCov, const Vector3& vel, const Matrix3& velCov);
  Residual fusegps(const Vector3& lla, double posCov, const Vector3& vel, double velCov);
  Residual fusegps(const Vector3& lla, const Matrix3& posCov);  // position only (3 residuals)
  Residual fusegps(const Vector3& lla, double posCov);
  Residual fusemag(const Vector3& mag, const Matrix3& magCov);  // uT, body axes
  Residual fusemag(const Vector3& mag, double magCov);
  // Direct state measurement z of the 1-based state elements idx (1..22), covariance R.
  Residual correct(const std::vector<int>& idx, const Eigen::VectorXd& z, const Eigen::MatrixXd& R);
  // The residuals the fuse functions would use, without updating.
  Residual residualgps(const Vector3& lla, const Matrix3& posCov, const Vector3& vel, const Matrix3& velCov) const;
  Residual residualgps(const Vector3& lla, const Matrix3& posCov) const;
  Residual residualmag(const Vector3& mag, const Matrix3& magCov) const;

  Pose pose() const;
  static std::vector<StateInfo> stateinfo();
  // State and StateCovariance back to their defaults (properties are kept, as in MATLAB).
  void reset();

  // The core filter (parameters synchronised from the properties at every call).
  const fusion::ErrorStateFilter<double>& core() const { return filter_; }

 private:
  struct Impl;
  void sync() const;
  Vector3 lla_to_frame(const Vector3& lla) const;

  std::string frame_;
  mutable fusion::ErrorStateFilter<double> filter_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace imunav
