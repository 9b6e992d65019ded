// imunav::InsFilterMARG: MATLAB defaults, agreement with the core filter, 1-based correct,
// ENU = rotated NED, stateinfo order.
#include <gtest/gtest.h>

#include <stdexcept>

#include "imunav/engine/insfilter_marg.hpp"
#include "imunav/earth/earth.hpp"

using imunav::InsFilterMARG;
using namespace imunav::fusion;

namespace {

const Eigen::Vector3d kRef(40.0966916, -105.1471665, 1580.0);

// The core filter configured as the facade's NED filter at kRef.
ErrorStateFilter<double> core_at_ref() {
  FilterParams<double> p;
  const imunav::earth::TangentGravity tg = imunav::earth::tangent_gravity({kRef.x(), kRef.y(), kRef.z()});
  p.gravity.g0_n = Eigen::Vector3d(0, 0, tg.g0);
  p.gravity.gradient = tg.gradient;
  ErrorStateFilter<double> f(p);
  NominalVector<double> x = f.state();
  seg<State::GeomagneticField>(x) = Eigen::Vector3d(27.5550, -2.4169, -16.0849);
  f.set_state(x);
  return f;
}

Eigen::Vector3d accel(int k) { return Eigen::Vector3d(0.3 * std::sin(0.1 * k), 0.1, -9.78); }
Eigen::Vector3d gyro(int k) { return Eigen::Vector3d(0.01, -0.02 * std::cos(0.05 * k), 0.1); }

}  // namespace

TEST(InsFilterMARG, DefaultsAreMatlabs) {
  InsFilterMARG f;
  EXPECT_EQ(f.IMUSampleRate, 100.0);
  EXPECT_EQ(f.ReferenceLocation, Eigen::Vector3d::Zero());
  EXPECT_EQ(f.ReferenceFrame(), "NED");
  EXPECT_EQ(f.GyroscopeNoise, Eigen::Vector3d::Constant(1e-9));
  EXPECT_EQ(f.AccelerometerNoise, Eigen::Vector3d::Constant(1e-4));
  EXPECT_EQ(f.GyroscopeBiasNoise, Eigen::Vector3d::Constant(1e-10));
  EXPECT_EQ(f.AccelerometerBiasNoise, Eigen::Vector3d::Constant(1e-4));
  EXPECT_EQ(f.GeomagneticVectorNoise, Eigen::Vector3d::Constant(1e-6));
  EXPECT_EQ(f.MagnetometerBiasNoise, Eigen::Vector3d::Constant(0.1));
  InsFilterMARG::StateVector x0 = InsFilterMARG::StateVector::Zero();
  x0(0) = 1;
  x0.segment<3>(16) = Eigen::Vector3d(27.5550, -2.4169, -16.0849);
  EXPECT_EQ(f.State(), x0);
  const InsFilterMARG::StateMatrix P = f.StateCovariance();
  const Eigen::Matrix<double, 18, 18> P18 = P.bottomRightCorner<18, 18>();
  EXPECT_TRUE(P18.isApprox(1e-9 * Eigen::Matrix<double, 18, 18>::Identity()));
  EXPECT_THROW(InsFilterMARG("XYZ"), std::invalid_argument);
  // reset() restores State and StateCovariance.
  f.predict(accel(0), gyro(0));
  f.reset();
  EXPECT_EQ(f.State(), x0);
  EXPECT_TRUE(f.StateCovariance().isApprox(P));
}

TEST(InsFilterMARG, PredictFusegpsFusemagMatchTheCore) {
  InsFilterMARG f;
  f.ReferenceLocation = kRef;
  ErrorStateFilter<double> c = core_at_ref();
  const imunav::earth::LocalFrame frame({kRef.x(), kRef.y(), kRef.z()});
  for (int k = 0; k < 100; ++k) {
    f.predict(accel(k), gyro(k));
    c.predict(accel(k), gyro(k));
  }
  EXPECT_TRUE(f.State().isApprox(c.state(), 1e-12));
  EXPECT_TRUE(f.StateCovariance().isApprox(c.state_covariance(), 1e-12));

  // Position-only fix.
  const Eigen::Vector3d lla(kRef.x() + 1e-5, kRef.y() - 2e-5, kRef.z() + 0.5);
  const Eigen::Vector3d z_n = frame.to_ned({lla.x(), lla.y(), lla.z()});
  const InsFilterMARG::Residual rp = f.fusegps(lla, 0.25);
  const auto up = c.fuse_gnss_position(z_n, 0.25 * Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  ASSERT_TRUE(rp.accepted);
  ASSERT_EQ(rp.res.size(), 3);
  EXPECT_TRUE(rp.res.isApprox(up.residual, 1e-12));
  EXPECT_TRUE(rp.resCov.isApprox(up.S, 1e-12));
  EXPECT_TRUE(f.State().isApprox(c.state(), 1e-12));

  // Position and velocity: residualgps does not update; fusegps is one 6-vector update, which
  // for these (linear, zero lever arm) models equals the position then the velocity update.
  const Eigen::Vector3d vel(0.5, -0.2, 0.05);
  const InsFilterMARG::StateVector before = f.State();
  const InsFilterMARG::Residual pre = f.residualgps(lla, 0.04 * Eigen::Matrix3d::Identity(), vel,
                                                    0.01 * Eigen::Matrix3d::Identity());
  EXPECT_EQ(f.State(), before);
  const InsFilterMARG::Residual r6 = f.fusegps(lla, 0.04, vel, 0.01);
  ASSERT_EQ(r6.res.size(), 6);
  ASSERT_EQ(r6.resCov.rows(), 6);
  EXPECT_TRUE(r6.res.isApprox(pre.res, 1e-12));
  EXPECT_TRUE(r6.resCov.isApprox(pre.resCov, 1e-12));
  const auto u1 = c.fuse_gnss_position(z_n, 0.04 * Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  c.fuse_gnss_velocity(vel, 0.01 * Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  EXPECT_TRUE(r6.res.head<3>().isApprox(u1.residual, 1e-12));
  EXPECT_TRUE(f.State().isApprox(c.state(), 1e-9));
  EXPECT_TRUE(f.StateCovariance().isApprox(c.state_covariance(), 1e-6));

  // Magnetometer.
  const Eigen::Vector3d mag(20.0, 3.0, -15.0);
  const InsFilterMARG::Residual rm0 = f.residualmag(mag, 4.0 * Eigen::Matrix3d::Identity());
  const InsFilterMARG::Residual rm = f.fusemag(mag, 4.0);
  const auto um = c.fuse_mag(mag, 4.0 * Eigen::Matrix3d::Identity());
  EXPECT_TRUE(rm.res.isApprox(rm0.res, 1e-12));
  EXPECT_TRUE(rm.res.isApprox(um.residual, 1e-9));
  EXPECT_TRUE(rm.resCov.isApprox(um.S, 1e-6));
  EXPECT_TRUE(f.State().isApprox(c.state(), 1e-9));

  // pose() is the core's pose.
  const InsFilterMARG::Pose p = f.pose();
  EXPECT_TRUE(p.position.isApprox(c.position(), 1e-9));
  EXPECT_TRUE(p.velocity.isApprox(c.velocity(), 1e-9));
  EXPECT_TRUE(p.orientation.coeffs().isApprox(c.orientation().coeffs(), 1e-9));

  // Properties are read at every call.
  f.GyroscopeNoise = Eigen::Vector3d::Constant(1e-6);
  f.predict(accel(0), gyro(0));
  EXPECT_EQ(f.core().params().noise.gyroscope_noise, Eigen::Vector3d::Constant(1e-6));
}

TEST(InsFilterMARG, CorrectTakesOneBasedIndices) {
  InsFilterMARG f;
  ErrorStateFilter<double> c = core_at_ref();
  f.ReferenceLocation = kRef;
  // MATLAB's correct(filter, 5:7, z, R): the position.
  const Eigen::Vector3d z(1.0, 2.0, -0.5);
  const InsFilterMARG::Residual r = f.correct({5, 6, 7}, z, 0.1 * Eigen::Matrix3d::Identity());
  const auto u = c.correct<3>({4, 5, 6}, z, 0.1 * Eigen::Matrix3d::Identity());
  ASSERT_TRUE(r.accepted);
  EXPECT_TRUE(r.res.isApprox(u.residual, 1e-12));
  EXPECT_TRUE(f.State().isApprox(c.state(), 1e-12));
  // A single element (size 1): the magnetometer bias z, element 22.
  const InsFilterMARG::Residual r1 = f.correct({22}, Eigen::VectorXd::Constant(1, 0.3), Eigen::MatrixXd::Constant(1, 1, 1.0));
  EXPECT_EQ(r1.res.size(), 1);
  EXPECT_NEAR(r1.res(0), 0.3, 1e-12);
  EXPECT_GT(f.State()(21), 0.0);
  EXPECT_THROW(f.correct({0}, Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1)), std::invalid_argument);
  EXPECT_THROW(f.correct({23}, Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1)), std::invalid_argument);
  EXPECT_THROW(f.correct({1, 2}, Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1)), std::invalid_argument);
}

TEST(InsFilterMARG, EnuIsTheNedResultRotated) {
  Eigen::Matrix3d C;
  C << 0, 1, 0, 1, 0, 0, 0, 0, -1;  // v_enu = C v_ned
  const Eigen::Quaterniond qC(C);
  InsFilterMARG ned("NED"), enu("ENU");
  ned.ReferenceLocation = enu.ReferenceLocation = kRef;
  EXPECT_EQ(enu.ReferenceFrame(), "ENU");
  EXPECT_TRUE(enu.State().segment<3>(16).isApprox(C * ned.State().segment<3>(16)));
  // The same physical initial attitude (body aligned with NED).
  InsFilterMARG::StateVector x = enu.State();
  x.head<4>() << qC.w(), qC.x(), qC.y(), qC.z();
  enu.setState(x);

  const Eigen::Vector3d lla(kRef.x() + 2e-5, kRef.y() + 1e-5, kRef.z() - 0.3);
  const Eigen::Vector3d v_ned(0.4, 0.1, -0.02), mag(21.0, 4.0, 40.0);
  for (int k = 0; k < 200; ++k) {
    ned.predict(accel(k), gyro(k));
    enu.predict(accel(k), gyro(k));
    if (k % 20 == 19) {
      const auto rn = ned.fusegps(lla, 0.1, v_ned, 0.01);
      const auto re = enu.fusegps(lla, 0.1, C * v_ned, 0.01);
      EXPECT_TRUE(re.res.head<3>().isApprox(C * rn.res.head<3>(), 1e-6));
    }
    if (k % 10 == 5) {
      ned.fusemag(mag, 1.0);
      enu.fusemag(mag, 1.0);
    }
  }
  const InsFilterMARG::Pose pn = ned.pose(), pe = enu.pose();
  EXPECT_LT((pe.position - C * pn.position).norm(), 1e-6);
  EXPECT_LT((pe.velocity - C * pn.velocity).norm(), 1e-7);
  EXPECT_LT((pe.orientation.toRotationMatrix() - C * pn.orientation.toRotationMatrix()).norm(), 1e-7);
  const InsFilterMARG::StateVector xn = ned.State(), xe = enu.State();
  EXPECT_LT((xe.segment<3>(16) - C * xn.segment<3>(16)).norm(), 1e-6);  // field, rotated
  EXPECT_LT((xe.segment<6>(10) - xn.segment<6>(10)).norm(), 1e-9);      // biases: body frame
  EXPECT_LT((xe.segment<3>(19) - xn.segment<3>(19)).norm(), 1e-6);
}

TEST(InsFilterMARG, StateinfoIsMatlabOrder) {
  const std::vector<InsFilterMARG::StateInfo> s = InsFilterMARG::stateinfo();
  ASSERT_EQ(s.size(), 7u);
  const char* names[] = {"Orientation",       "Position",
                         "Velocity",          "DeltaAngleBias",
                         "DeltaVelocityBias", "GeomagneticFieldVector",
                         "MagnetometerBias"};
  const int first[] = {1, 5, 8, 11, 14, 17, 20}, last[] = {4, 7, 10, 13, 16, 19, 22};
  for (size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(s[i].name, names[i]);
    EXPECT_EQ(s[i].first, first[i]);
    EXPECT_EQ(s[i].last, last[i]);
  }
}
