// The covariance kernels' safety net: the structured covariance propagation (every kernel the
// build has: rows at every packet width, columns) against the dense reference, in double and
// float and over long runs, and the one-step process noise (the benchmarks in bench/ time both
// sides; these tests say they compute the same thing). The structured update against the dense
// Joseph form is in the measurement battery (measurement_battery.hpp), for every model.
#include <cmath>
#include <random>
#include <utility>

#include <gtest/gtest.h>

#include "fusion/test_support.hpp"

namespace {

using namespace imunav::test;

template <typename T>
ErrorCovariance<T> random_covariance(unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix<double, kErrorDim, kErrorDim> A;
  for (int i = 0; i < kErrorDim; ++i)
    for (int j = 0; j < kErrorDim; ++j) A(i, j) = n(rng);
  ErrorCovariance<double> P = A * A.transpose() + ErrorCovariance<double>::Identity();
  P = (0.5 * (P + P.transpose())).eval();  // exactly symmetric (the product need not be, with FMA)
  return P.cast<T>();
}

enum class Kernel { Selected, Columns, Rows2, Rows4, Rows8 };

// The row kernel with packets of L lanes, if the build has them for T (else false).
template <int L, typename T>
bool propagate_rows(ErrorCovariance<T>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  if constexpr (kRowLanes<T, L> == L) {
    propagate_covariance_rows<T, L>(P, F, n, fs);
    return true;
  } else {
    return false;
  }
}

template <typename T>
bool propagate_with(Kernel kernel, ErrorCovariance<T>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  switch (kernel) {
    case Kernel::Selected: propagate_covariance(P, F, n, fs); return true;
    case Kernel::Columns: propagate_covariance_columns(P, F, n, fs); return true;
    case Kernel::Rows2: return propagate_rows<2>(P, F, n, fs);
    case Kernel::Rows4: return propagate_rows<4>(P, F, n, fs);
    case Kernel::Rows8: return propagate_rows<8>(P, F, n, fs);
  }
  return false;
}

// Runs `steps` predictions with a structured kernel and the dense propagation from the same
// state and inputs; returns the largest difference relative to the largest element of the
// dense result (-1 if the build has no such kernel).
template <typename T>
double structured_vs_dense(int steps, unsigned seed, Kernel kernel = Kernel::Selected) {
  std::mt19937_64 rng(seed);
  NominalVector<T> x = random_state(rng).cast<T>();
  ErrorCovariance<T> P = random_covariance<T>(seed + 1), P_dense = P;
  ProcessNoise<T> noise;
  noise.accelerometer_noise = Vec3<T>(T(1e-3), T(2e-3), T(3e-3));
  Gravity<T> g;
  g.gradient = Vec3<T>(T(-1.5e-6), T(-1.6e-6), T(3.1e-6));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0;
  for (int k = 0; k < steps; ++k) {
    const Vec3<T> f_b = Vec3<T>(T(5 * u(rng)), T(5 * u(rng)), T(-9.8 + 5 * u(rng)));
    const Vec3<T> w_b = Vec3<T>(T(2 * u(rng)), T(2 * u(rng)), T(2 * u(rng)));
    const Transition<T> F = propagate_nominal(x, f_b, w_b, T(0.0025 * (1 + 0.3 * (k % 3))), T(400), g);
    if (!propagate_with(kernel, P, F, noise, T(400))) return -1;  // no such packets in this build
    propagate_covariance_dense(P_dense, F, noise, T(400));
    EXPECT_EQ((P - P.transpose()).cwiseAbs().maxCoeff(), T(0)) << "step " << k;
    const double scale = static_cast<double>(P_dense.cwiseAbs().maxCoeff());
    worst = std::max(worst, static_cast<double>((P - P_dense).cwiseAbs().maxCoeff()) / scale);
    if (k % 1000 == 999) {  // keep the two on one trajectory (the differences do not accumulate)
      P_dense = P;
    }
  }
  return worst;
}

TEST(Propagation, StructuredEqualsDenseReferenceFloat) {
  EXPECT_LT(structured_vs_dense<float>(50, 7), 2e-6);
}

TEST(Propagation, StructuredEqualsDenseReferenceLongRunDouble) {
  EXPECT_LT(structured_vs_dense<double>(10000, 11), 1e-12);
}

TEST(Propagation, StructuredEqualsDenseReferenceLongRunFloat) {
  EXPECT_LT(structured_vs_dense<float>(10000, 13), 2e-5);
}

// Both kernels, whichever the build selects (rows on SIMD hosts, columns on the MCU).
TEST(Propagation, ColumnKernelEqualsDenseReference) {
  EXPECT_LT(structured_vs_dense<double>(3000, 17, Kernel::Columns), 1e-12);
  EXPECT_LT(structured_vs_dense<float>(3000, 19, Kernel::Columns), 2e-5);
}

// The row kernel with every packet width the build has (SSE: 2 doubles, 4 floats; AVX: 4
// doubles, 8 floats; NEON: 2 doubles, 4 floats): the partial blocks and blends differ by width.
TEST(Propagation, RowKernelEqualsDenseReferenceAtEveryPacketWidth) {
  bool tested_selected_double = false, tested_selected_float = false;
  for (const auto& [k, lanes] : {std::pair{Kernel::Rows2, 2}, std::pair{Kernel::Rows4, 4}, std::pair{Kernel::Rows8, 8}}) {
    const double d = structured_vs_dense<double>(3000, 23, k), f = structured_vs_dense<float>(3000, 29, k);
    if (d >= 0) {
      EXPECT_LT(d, 1e-12) << "double, " << lanes << " lanes";
    }
    if (f >= 0) {
      EXPECT_LT(f, 2e-5) << "float, " << lanes << " lanes";
    }
    tested_selected_double |= d >= 0 && lanes == kRowLanes<double>;
    tested_selected_float |= f >= 0 && lanes == kRowLanes<float>;
  }
  // The widths propagate_covariance() uses on this host were among them.
  EXPECT_TRUE(tested_selected_double) << kRowLanes<double> << " lanes";
  EXPECT_TRUE(tested_selected_float) << kRowLanes<float> << " lanes";
}

// From P = 0 one step adds exactly the discrete noise of process_noise.hpp: Q_dtheta =
// GyroscopeNoise dt/fs on theta, R_nb diag(AccelerometerNoise dt/fs) R_nb^T on v, the bias noises
// dt/fs and the field / magnetometer-bias noises dt fs on their diagonals, nothing else (every
// kernel, with a sample interval 1.3 times the nominal one).
TEST(Propagation, OneStepFromZeroAddsTheDocumentedProcessNoise) {
  std::mt19937_64 rng(41);
  NominalVector<double> x = random_state(rng);
  ProcessNoise<double> n;
  n.gyroscope_noise = Vec3<double>(1e-5, 2e-5, 3e-5);
  n.accelerometer_noise = Vec3<double>(1e-3, 4e-3, 9e-3);
  n.gyroscope_bias_noise = Vec3<double>(1e-10, 2e-10, 3e-10);
  n.accelerometer_bias_noise = Vec3<double>(1e-7, 2e-7, 3e-7);
  n.geomagnetic_vector_noise = Vec3<double>(1e-6, 2e-6, 3e-6);
  n.magnetometer_bias_noise = Vec3<double>(1e-4, 2e-4, 3e-4);
  const double fs = 400, dt = 1.3 / fs;
  const Mat3<double> R = quat_from_vec<double>(seg<State::Orientation>(x)).toRotationMatrix();
  const Transition<double> F = propagate_nominal(x, Vec3<double>(0.3, -0.2, -9.7), Vec3<double>(0.5, -0.4, 0.9), dt, fs, Gravity<double>());
  ErrorCovariance<double> Q = ErrorCovariance<double>::Zero();
  using namespace State;
  cov<Orientation, Orientation>(Q) = (n.gyroscope_noise * dt / fs).asDiagonal();
  cov<Velocity, Velocity>(Q) = R * (n.accelerometer_noise * dt / fs).asDiagonal() * R.transpose();
  cov<DeltaAngleBias, DeltaAngleBias>(Q) = (n.gyroscope_bias_noise * dt / fs).asDiagonal();
  cov<DeltaVelocityBias, DeltaVelocityBias>(Q) = (n.accelerometer_bias_noise * dt / fs).asDiagonal();
  cov<GeomagneticField, GeomagneticField>(Q) = (n.geomagnetic_vector_noise * dt * fs).asDiagonal();
  cov<MagnetometerBias, MagnetometerBias>(Q) = (n.magnetometer_bias_noise * dt * fs).asDiagonal();
  for (const Kernel k : {Kernel::Selected, Kernel::Columns}) {
    ErrorCovariance<double> P = ErrorCovariance<double>::Zero();
    ASSERT_TRUE(propagate_with(k, P, F, n, fs));
    EXPECT_LT((P - Q).cwiseAbs().maxCoeff(), 1e-12 * Q.cwiseAbs().maxCoeff()) << "kernel " << static_cast<int>(k);
    EXPECT_EQ((P - P.transpose()).cwiseAbs().maxCoeff(), 0.0);
  }
  ErrorCovariance<double> P = ErrorCovariance<double>::Zero();
  propagate_covariance_dense(P, F, n, fs);
  EXPECT_LT((P - Q).cwiseAbs().maxCoeff(), 1e-12 * Q.cwiseAbs().maxCoeff());
}

TEST(Propagation, RowAndColumnKernelsAgree) {
  std::mt19937_64 rng(31);
  NominalVector<double> x = random_state(rng);
  ErrorCovariance<double> P_rows = random_covariance<double>(37), P_cols = P_rows;
  ProcessNoise<double> noise;
  Gravity<double> g;
  g.gradient = Vec3<double>(-1.5e-6, -1.6e-6, 3.1e-6);
  for (int k = 0; k < 500; ++k) {
    const Transition<double> F =
        propagate_nominal(x, Vec3<double>(0.3, -0.2, -9.7), Vec3<double>(0.5, -0.4, 0.9), 0.0025, 400.0, g);
    propagate_covariance_rows(P_rows, F, noise, 400.0);
    propagate_covariance_columns(P_cols, F, noise, 400.0);
  }
  EXPECT_LT((P_rows - P_cols).cwiseAbs().maxCoeff(), 1e-12 * P_cols.cwiseAbs().maxCoeff());
  EXPECT_EQ((P_rows - P_rows.transpose()).cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
