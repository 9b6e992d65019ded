// The eight measurement models of fusion/measurements/: the battery of measurement_battery.hpp
// (Jacobian against the manifold difference, block masks, update against the dense Joseph
// form) for each, and what each predicts against its formula written out with Eigen.
#include <array>
#include <random>

#include <gtest/gtest.h>

#include "fusion/measurement_battery.hpp"

namespace imunav::test {
namespace {

using battery::nearby_truth;

// The models with their parameters bound (the battery's Model).
struct GnssPositionModel {
  static constexpr int M = 3;
  template <typename T>
  static Vec3<T> lever_arm() {
    return Vec3<T>(T(0.3), T(-0.2), T(0.5));
  }
  template <typename T>
  static Prediction<T, 3> predict(const NominalVector<T>& x) {
    return gnss_position<T>(x, lever_arm<T>());
  }
};

// The horizontal rows only (receivers without a vertical rate), with the same lever arm and rate.
struct GnssHorizontalVelocityModel {
  static constexpr int M = 2;
  template <typename T>
  static Prediction<T, 2> predict(const NominalVector<T>& x) {
    return gnss_horizontal_velocity<T>(x, Vec3<T>(T(0.3), T(-0.2), T(0.5)), Vec3<T>(T(0.4), T(-1.1), T(2.0)), T(200));
  }
};

struct GnssVelocityModel {
  static constexpr int M = 3;
  template <typename T>
  static Vec3<T> lever_arm() {
    return Vec3<T>(T(0.3), T(-0.2), T(0.5));
  }
  template <typename T>
  static Vec3<T> rate() {
    return Vec3<T>(T(0.4), T(-1.1), T(2.0));
  }
  static constexpr double kRateHz = 200;
  template <typename T>
  static Prediction<T, 3> predict(const NominalVector<T>& x) {
    return gnss_velocity<T>(x, lever_arm<T>(), rate<T>(), T(kRateHz));
  }
};

struct MagnetometerModel {
  static constexpr int M = 3;
  template <typename T>
  static Prediction<T, 3> predict(const NominalVector<T>& x) {
    return magnetometer<T>(x);
  }
};

struct NonholonomicModel {
  static constexpr int M = 2;
  template <typename T>
  static Mat3<T> body_to_vehicle() {
    return quat_from_euler<T>(T(0.05), T(-0.1), T(0.3)).toRotationMatrix();
  }
  template <typename T>
  static Prediction<T, 2> predict(const NominalVector<T>& x) {
    return nonholonomic<T>(x, body_to_vehicle<T>());
  }
};

struct PedestrianVelocityModel {
  static constexpr int M = 3;
  template <typename T>
  static Prediction<T, 3> predict(const NominalVector<T>& x) {
    return pedestrian_velocity<T>(x);
  }
};

// Quaternion parts, position, a delta-velocity bias and the last element.
struct StateCorrectionModel {
  static constexpr int M = 6;
  static constexpr std::array<int, 6> kIdx = {0, 2, 3, 5, 13, 21};
  template <typename T>
  static StateCorrectionPrediction<T, 6> predict(const NominalVector<T>& x) {
    return state_correction<T, 6>(x, kIdx);
  }
};

// One quaternion part (M = 1: the update's single-column path).
struct StateCorrectionOfOneElementModel {
  static constexpr int M = 1;
  template <typename T>
  static StateCorrectionPrediction<T, 1> predict(const NominalVector<T>& x) {
    return state_correction<T, 1>(x, {1});
  }
};

struct ZeroAngularRateModel {
  static constexpr int M = 3;
  template <typename T>
  static Prediction<T, 3> predict(const NominalVector<T>& x) {
    return zero_angular_rate<T>(x);
  }
};

struct ZeroVelocityModel {
  static constexpr int M = 3;
  template <typename T>
  static Prediction<T, 3> predict(const NominalVector<T>& x) {
    return zero_velocity<T>(x);
  }
};

// The measurements (the battery's make_measurement): a sensor reads a true state near x (GNSS,
// magnetometer, the still IMU's delta angle, chosen state elements); a constraint has its fixed
// value (ZUPT, NHC: zero; a detected step: step length / period forward).
template <class Model>
Eigen::Matrix<double, Model::M, 1> reading_of_truth(const NominalVector<double>& x, std::mt19937_64& rng) {
  return Model::template predict<double>(nearby_truth(x, rng)).h;
}
Eigen::Vector3d zero_velocity_constraint(const NominalVector<double>&, std::mt19937_64&) {
  return Eigen::Vector3d::Zero();
}
Eigen::Vector2d nonholonomic_constraint(const NominalVector<double>&, std::mt19937_64&) {
  return Eigen::Vector2d::Zero();
}
Eigen::Vector3d detected_step(const NominalVector<double>&, std::mt19937_64&) { return Eigen::Vector3d(1.2, 0, 0); }

IMUNAV_MEASUREMENT_BATTERY(GnssPosition, GnssPositionModel, reading_of_truth<GnssPositionModel>)
IMUNAV_MEASUREMENT_BATTERY(GnssVelocity, GnssVelocityModel, reading_of_truth<GnssVelocityModel>)
IMUNAV_MEASUREMENT_BATTERY(GnssHorizontalVelocity, GnssHorizontalVelocityModel,
                           reading_of_truth<GnssHorizontalVelocityModel>)
IMUNAV_MEASUREMENT_BATTERY(Magnetometer, MagnetometerModel, reading_of_truth<MagnetometerModel>)
IMUNAV_MEASUREMENT_BATTERY(Nonholonomic, NonholonomicModel, nonholonomic_constraint)
IMUNAV_MEASUREMENT_BATTERY(PedestrianVelocity, PedestrianVelocityModel, detected_step)
IMUNAV_MEASUREMENT_BATTERY(StateCorrection, StateCorrectionModel, reading_of_truth<StateCorrectionModel>)
IMUNAV_MEASUREMENT_BATTERY(StateCorrectionOfOneElement, StateCorrectionOfOneElementModel,
                           reading_of_truth<StateCorrectionOfOneElementModel>)
IMUNAV_MEASUREMENT_BATTERY(ZeroAngularRate, ZeroAngularRateModel, reading_of_truth<ZeroAngularRateModel>)
IMUNAV_MEASUREMENT_BATTERY(ZeroVelocity, ZeroVelocityModel, zero_velocity_constraint)

// ---- What each model predicts ----------------------------------------------------------------

// The identity attitude and seven random states.
std::vector<NominalVector<double>> some_states() {
  std::vector<NominalVector<double>> xs;
  for (int i = 0; i < 8; ++i) {
    std::mt19937_64 rng(1234 + i);
    xs.push_back(random_state(rng, i == 0));
  }
  return xs;
}

Eigen::Quaterniond attitude(const NominalVector<double>& x) {
  return quat_from_vec<double>(seg<State::Orientation>(x));
}

TEST(GnssPosition, PredictsTheAntennaPositionThroughTheLeverArm) {
  for (const auto& x : some_states()) {
    const Eigen::Vector3d l_b = GnssPositionModel::lever_arm<double>();
    const Eigen::Vector3d expected = Eigen::Vector3d(seg<State::Position>(x)) + attitude(x) * l_b;
    EXPECT_LT((GnssPositionModel::predict<double>(x).h - expected).norm(), 1e-12);
  }
}

TEST(GnssVelocity, PredictsTheAntennaVelocityFromTheBiasCorrectedRate) {
  for (const auto& x : some_states()) {
    const Eigen::Vector3d w_b =
        GnssVelocityModel::rate<double>() - GnssVelocityModel::kRateHz * Eigen::Vector3d(seg<State::DeltaAngleBias>(x));
    const Eigen::Vector3d expected =
        Eigen::Vector3d(seg<State::Velocity>(x)) + attitude(x) * w_b.cross(GnssVelocityModel::lever_arm<double>());
    EXPECT_LT((GnssVelocityModel::predict<double>(x).h - expected).norm(), 1e-12);
  }
}

TEST(Magnetometer, PredictsTheBodyFieldPlusTheHardIronBias) {
  for (const auto& x : some_states()) {
    const Eigen::Vector3d expected = attitude(x).conjugate() * Eigen::Vector3d(seg<State::GeomagneticField>(x)) +
                                     Eigen::Vector3d(seg<State::MagnetometerBias>(x));
    EXPECT_LT((MagnetometerModel::predict<double>(x).h - expected).norm(), 1e-12);
  }
}

TEST(StateCorrection, PredictsTheChosenElementsAndRefusesAnIndexOutsideTheState) {
  for (const auto& x : some_states()) {
    const auto pred = StateCorrectionModel::predict<double>(x);
    ASSERT_TRUE(pred.valid);
    for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(pred.h(i), x(StateCorrectionModel::kIdx[i]));
  }
  const NominalVector<double> x = some_states()[1];
  EXPECT_FALSE((state_correction<double, 2>(x, {3, 22}).valid));
  EXPECT_FALSE((state_correction<double, 1>(x, {-1}).valid));
}

TEST(ZeroVelocity, PredictsTheVelocity) {
  for (const auto& x : some_states())
    EXPECT_EQ(ZeroVelocityModel::predict<double>(x).h, Eigen::Vector3d(seg<State::Velocity>(x)));
}

TEST(ZeroAngularRate, PredictsTheDeltaAngleBias) {
  for (const auto& x : some_states())
    EXPECT_EQ(ZeroAngularRateModel::predict<double>(x).h, Eigen::Vector3d(seg<State::DeltaAngleBias>(x)));
}

// The lateral and vertical part of the vehicle-frame velocity.
TEST(Nonholonomic, PredictsTheLateralAndVerticalVehicleVelocity) {
  const Eigen::Matrix3d C_vb = NonholonomicModel::body_to_vehicle<double>();
  for (const auto& x : some_states()) {
    const auto pred = NonholonomicModel::predict<double>(x);
    const Eigen::Vector3d v_v = C_vb * (attitude(x).conjugate() * Eigen::Vector3d(seg<State::Velocity>(x)));
    EXPECT_NEAR(pred.h(0), v_v.y(), 1e-12);
    EXPECT_NEAR(pred.h(1), v_v.z(), 1e-12);
  }
}

// Speed is preserved and the vertical is v_z; a level device pointing along its velocity sees
// it all forward.
TEST(PedestrianVelocity, PreservesTheSpeedAndSeesALevelDeviceMovingForward) {
  for (const auto& x : some_states()) {
    const auto pred = PedestrianVelocityModel::predict<double>(x);
    EXPECT_NEAR(pred.h.norm(), seg<State::Velocity>(x).norm(), 1e-12);
    EXPECT_NEAR(pred.h.z(), x(State::Velocity::idx + 2), 1e-12);
    NominalVector<double> y = x;
    seg<State::Orientation>(y) = vec_from_quat<double>(quat_from_euler<double>(0.0, 0.2, 0.7));
    seg<State::Velocity>(y) = Eigen::Vector3d(1.3 * std::cos(0.7), 1.3 * std::sin(0.7), 0.0);
    const auto p = PedestrianVelocityModel::predict<double>(y);
    EXPECT_NEAR(p.h.x(), 1.3, 1e-12);
    EXPECT_NEAR(p.h.y(), 0.0, 1e-12);
  }
}

}  // namespace
}  // namespace imunav::test
