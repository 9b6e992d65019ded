// The checks every measurement model of fusion/measurements/ must pass, as one battery of
// GoogleTest tests per model (in the manner of manif's test macros):
//
//   IMUNAV_MEASUREMENT_BATTERY(Name, Model, make_measurement)
//
// instantiates the TEST()s of suite Name. Model describes one model with its parameters bound:
//   static constexpr int M;                                          the measurement's size
//   template <typename T> static auto predict(const NominalVector<T>& x);   its Prediction<T, M>
// and make_measurement(x, rng) returns a measurement z (M x 1, double) of the kind the filter is
// given at state x (a noisy reading of a nearby true state, or the constraint's fixed value).
//
// Each check runs at three kinds of state: the identity attitude; near the singularities (the
// body x axis 0.01 rad from the vertical, i.e. pitch near +-90 deg, where the heading of the
// forward axis is ill-defined; and a device nearly at rest: velocity and biases ~1e-6 of their
// usual size); and random states (random_state()):
//   (a) J_z_dx equals the central difference of h through the manifold,
//       (h(x (+) eps e_i) - h(x (-) eps e_i)) / (2 eps) with the filter's own error injection
//       (inject_error, boxplus on the attitude); the float model against the same difference
//       of the double model at the same (float) state;
//   (b) J_z_dx, and the numerical Jacobian, are zero outside the blocks the model declares in
//       nonzero_blocks; the blocks in identity_blocks are exactly the identity; at random states
//       every declared block is used (unless the model declares all of them);
//   (c) kalman_update() with the model's masks, in both covariance forms and with the default
//       masks, equals the dense textbook Joseph-form update of update.hpp's header:
//         S = H P H^T + R,  K = P H^T S^-1,  dx = K r,
//         P+ = (I - K H) P (I - K H)^T + K R K^T,  x+ = x (+) dx,
//         then the attitude reset P+ <- G P+ G^T, G = blockdiag(I - 1/2 [dtheta]x, I),
//       with residual, S and NIS alike; the float update against the double reference.
#pragma once

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fusion/test_support.hpp"

namespace imunav::test::battery {

enum class StateKind { Identity, NearVertical, NearlyAtRest, Random };

inline const char* kind_name(StateKind k) {
  switch (k) {
    case StateKind::Identity: return "identity attitude";
    case StateKind::NearVertical: return "body x axis near the vertical";
    case StateKind::NearlyAtRest: return "nearly at rest";
    case StateKind::Random: return "random state";
  }
  return "";
}

inline constexpr StateKind kAllKinds[] = {StateKind::Identity, StateKind::NearVertical, StateKind::NearlyAtRest,
                                          StateKind::Random};

// The states of one kind (seeded: the same on every run).
inline std::vector<NominalVector<double>> states(StateKind kind) {
  using namespace State;
  const int n = kind == StateKind::Random ? 8 : 2;
  std::vector<NominalVector<double>> out;
  for (int i = 0; i < n; ++i) {
    std::mt19937_64 rng(1000u * static_cast<unsigned>(kind) + static_cast<unsigned>(i));
    NominalVector<double> x = random_state(rng, kind == StateKind::Identity);
    if (kind == StateKind::NearVertical) {
      std::uniform_real_distribution<double> angle(-M_PI, M_PI);
      const double pitch = (i % 2 ? -1.0 : 1.0) * (M_PI / 2 - 0.01);
      seg<Orientation>(x) = vec_from_quat<double>(quat_from_euler<double>(angle(rng), pitch, angle(rng)));
    }
    if (kind == StateKind::NearlyAtRest) {
      seg<Velocity>(x) *= 1e-6;
      seg<DeltaAngleBias>(x) *= 1e-6;
      seg<DeltaVelocityBias>(x) *= 1e-6;
    }
    out.push_back(x);
  }
  return out;
}

inline std::string where(StateKind kind, std::size_t i) {
  return std::string(kind_name(kind)) + " #" + std::to_string(i);
}

// ---- (a) Jacobians --------------------------------------------------------------------------

// The numerical Jacobian of the model's h through the manifold, in double, at x.
template <class Model>
Jacobian<double, Model::M> manifold_difference(const NominalVector<double>& x) {
  return numeric_jacobian<Model::M>(x, [](const NominalVector<double>& xx) {
    return Eigen::Matrix<double, Model::M, 1>(Model::template predict<double>(xx).h);
  });
}

// max |analytic - numeric| relative to the Jacobian's largest element (at least 1).
template <int M>
double jacobian_mismatch(const Jacobian<double, M>& analytic, const Jacobian<double, M>& numeric) {
  const double scale = std::max(1.0, numeric.cwiseAbs().maxCoeff());
  return (analytic - numeric).cwiseAbs().maxCoeff() / scale;
}

template <class Model>
void check_jacobian(StateKind kind) {
  const auto xs = states(kind);
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const auto pred = Model::template predict<double>(xs[i]);
    const Jacobian<double, Model::M> numeric = manifold_difference<Model>(xs[i]);
    EXPECT_LT(jacobian_mismatch<Model::M>(pred.J_z_dx, numeric), 1e-7)
        << where(kind, i) << "\nanalytic\n" << pred.J_z_dx << "\nnumeric\n" << numeric;
  }
}

template <class Model>
void check_float_jacobian() {
  for (const StateKind kind : kAllKinds) {
    const auto xs = states(kind);
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const NominalVector<float> xf = xs[i].cast<float>();
      const auto pred = Model::template predict<float>(xf);
      const Jacobian<double, Model::M> numeric = manifold_difference<Model>(xf.cast<double>());
      const Jacobian<double, Model::M> analytic = pred.J_z_dx.template cast<double>();
      EXPECT_LT(jacobian_mismatch<Model::M>(analytic, numeric), 1e-4)
          << where(kind, i) << "\nanalytic (float)\n" << analytic << "\nnumeric\n" << numeric;
    }
  }
}

// ---- (b) block masks ------------------------------------------------------------------------

template <class Model>
void check_block_mask() {
  constexpr int M = Model::M;
  for (const StateKind kind : kAllKinds) {
    const auto xs = states(kind);
    for (std::size_t i = 0; i < xs.size(); ++i) {
      SCOPED_TRACE(where(kind, i));
      const auto pred = Model::template predict<double>(xs[i]);
      const auto pred_f = Model::template predict<float>(xs[i].cast<float>());
      EXPECT_EQ(pred.nonzero_blocks & ~kAllBlocks, 0u);
      EXPECT_EQ(pred.identity_blocks & ~pred.nonzero_blocks, 0u) << "an identity block outside the nonzero ones";
      if (M != 3) {
        EXPECT_EQ(pred.identity_blocks, 0u) << "identity blocks are used for M = 3 only";
      }
      EXPECT_EQ(pred_f.nonzero_blocks, pred.nonzero_blocks);
      EXPECT_EQ(pred_f.identity_blocks, pred.identity_blocks);
      const Jacobian<double, M> numeric = manifold_difference<Model>(xs[i]);
      const double scale = std::max(1.0, numeric.cwiseAbs().maxCoeff());
      for (int b = 0; b < kBlocks; ++b) {
        const std::uint32_t bit = 1u << b;
        const Eigen::Matrix<double, M, 3> H_b = pred.J_z_dx.template middleCols<3>(3 * b);
        const Eigen::Matrix<float, M, 3> H_b_f = pred_f.J_z_dx.template middleCols<3>(3 * b);
        if (!(pred.nonzero_blocks & bit)) {
          EXPECT_EQ(H_b.cwiseAbs().maxCoeff(), 0.0) << "block " << b << " is not declared\n" << H_b;
          EXPECT_EQ(H_b_f.cwiseAbs().maxCoeff(), 0.0f) << "block " << b << " is not declared (float)";
          EXPECT_LT(numeric.template middleCols<3>(3 * b).cwiseAbs().maxCoeff(), 1e-7 * scale)
              << "h depends on block " << b << ", which is not declared\n"
              << numeric.template middleCols<3>(3 * b);
        } else if (kind == StateKind::Random && pred.nonzero_blocks != kAllBlocks) {
          EXPECT_GT(H_b.cwiseAbs().maxCoeff(), 0.0) << "block " << b << " is declared but unused";
        }
        if constexpr (M == 3) {
          if (pred.identity_blocks & bit) {
            EXPECT_EQ(H_b, Eigen::Matrix3d::Identity()) << "block " << b << " is declared the identity";
            EXPECT_EQ(H_b_f, Eigen::Matrix3f::Identity()) << "block " << b << " is declared the identity (float)";
          }
        }
      }
    }
  }
}

// ---- (c) the update against the dense Joseph form -------------------------------------------

// Prior standard deviations of the error-state blocks (theta, p, v, b_dtheta, b_dvel, m, b_m):
// a covariance of realistic spread, and the scale differences are measured in.
inline ErrorVector<double> prior_sigmas() {
  ErrorVector<double> d;
  const double s[kBlocks] = {0.05, 2.0, 0.3, 1e-5, 1e-4, 2.0, 1.0};
  for (int b = 0; b < kBlocks; ++b) d.segment<3>(3 * b).setConstant(s[b]);
  return d;
}

// D C D with C a random correlation-like matrix (well conditioned, correlations everywhere).
inline ErrorCovariance<double> random_prior(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  ErrorCovariance<double> A;
  for (int i = 0; i < kErrorDim; ++i)
    for (int j = 0; j < kErrorDim; ++j) A(i, j) = n(rng);
  const ErrorCovariance<double> C = A * A.transpose() / kErrorDim + 0.2 * ErrorCovariance<double>::Identity();
  const ErrorVector<double> d = prior_sigmas();
  const ErrorCovariance<double> P = d.asDiagonal() * C * d.asDiagonal();
  return 0.5 * (P + P.transpose());  // exactly symmetric, as the filter keeps it
}

// Measurement noise comparable with the predicted spread H P H^T (so that the update neither
// ignores the measurement nor is dominated by it), with correlations.
template <int M>
Eigen::Matrix<double, M, M> random_noise(const Eigen::Matrix<double, M, M>& HPHt, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  Eigen::Matrix<double, M, M> C = Eigen::Matrix<double, M, M>::Identity();
  for (int i = 0; i < M; ++i)
    for (int j = 0; j < i; ++j) C(i, j) = C(j, i) = u(rng) / M;
  const Eigen::Matrix<double, M, 1> s = (0.5 * HPHt.diagonal().array() + 1e-12).sqrt();
  const Eigen::Matrix<double, M, M> R = s.asDiagonal() * C * s.asDiagonal();
  return 0.5 * (R + R.transpose());
}

template <int M>
struct DenseUpdate {
  NominalVector<double> x;
  ErrorCovariance<double> P;
  Eigen::Matrix<double, M, M> S;
  double nis;
};

template <int M>
DenseUpdate<M> dense_joseph_update(const NominalVector<double>& x0, const ErrorCovariance<double>& P0,
                                   const Eigen::Matrix<double, M, 1>& r, const Jacobian<double, M>& H,
                                   const Eigen::Matrix<double, M, M>& R) {
  DenseUpdate<M> out;
  out.S = H * P0 * H.transpose() + R;
  const Eigen::Matrix<double, M, M> S_inv = out.S.inverse();
  const Eigen::Matrix<double, kErrorDim, M> K = P0 * H.transpose() * S_inv;
  const ErrorCovariance<double> I_KH = ErrorCovariance<double>::Identity() - K * H;
  const ErrorCovariance<double> P = I_KH * P0 * I_KH.transpose() + K * R * K.transpose();
  const ErrorVector<double> dx = K * r;
  out.x = x0;
  inject_error(out.x, dx);
  ErrorCovariance<double> G = ErrorCovariance<double>::Identity();
  G.topLeftCorner<3, 3>() -= 0.5 * skew<double>(dx.head<3>());
  out.P = G * P * G.transpose();
  out.nis = r.dot(S_inv * r);
  return out;
}

// Differences in units of the prior standard deviations: max |P - P_ref|_ij / (D_i D_j), and
// max |x (-) x_ref|_i / D_i.
inline double covariance_mismatch(const ErrorCovariance<double>& P, const ErrorCovariance<double>& ref) {
  const ErrorVector<double> d_inv = prior_sigmas().cwiseInverse();
  return (d_inv.asDiagonal() * (P - ref) * d_inv.asDiagonal()).cwiseAbs().maxCoeff();
}
inline double state_mismatch(const NominalVector<double>& x, const NominalVector<double>& ref) {
  return state_difference(x, ref).cwiseQuotient(prior_sigmas()).cwiseAbs().maxCoeff();
}
template <int M>
double innovation_mismatch(const Eigen::Matrix<double, M, M>& S, const Eigen::Matrix<double, M, M>& ref) {
  const Eigen::Matrix<double, M, 1> s_inv = ref.diagonal().cwiseSqrt().cwiseInverse();
  return (s_inv.asDiagonal() * (S - ref) * s_inv.asDiagonal()).cwiseAbs().maxCoeff();
}

// One structured update of scalar T against the double reference computed from the same
// (T-valued) inputs; tol in the units above.
template <class Model, typename T, class MakeMeasurement>
void check_update_at(const NominalVector<double>& x_state, std::mt19937_64& rng, MakeMeasurement make, double tol) {
  constexpr int M = Model::M;
  const NominalVector<T> x0 = x_state.cast<T>();
  const auto pred = Model::template predict<T>(x0);
  const Eigen::Matrix<T, M, 1> z = Eigen::Matrix<double, M, 1>(make(x_state, rng)).template cast<T>();
  const Eigen::Matrix<T, M, 1> r = z - pred.h;
  const ErrorCovariance<double> P0 = random_prior(rng).cast<T>().template cast<double>();
  const Jacobian<double, M> H = pred.J_z_dx.template cast<double>();
  const Eigen::Matrix<T, M, M> R = random_noise<M>(H * P0 * H.transpose(), rng).template cast<T>();
  const DenseUpdate<M> ref = dense_joseph_update<M>(x0.template cast<double>(), P0, r.template cast<double>(), H,
                                                    R.template cast<double>());
  struct Variant {
    const char* name;
    std::uint32_t nonzero, identity;
    CovarianceUpdate form;
  };
  const Variant variants[] = {
      {"declared masks, Joseph", pred.nonzero_blocks, pred.identity_blocks, CovarianceUpdate::Joseph},
      {"declared masks, optimal gain", pred.nonzero_blocks, pred.identity_blocks, CovarianceUpdate::OptimalGain},
      {"default masks, Joseph", kAllBlocks, 0u, CovarianceUpdate::Joseph},
  };
  for (const Variant& v : variants) {
    SCOPED_TRACE(v.name);
    NominalVector<T> x = x0;
    ErrorCovariance<T> P = P0.cast<T>();
    const UpdateResult<T, M> res =
        kalman_update<T, M>(x, P, r, pred.J_z_dx, R, T(INFINITY), v.nonzero, v.identity, v.form);
    ASSERT_TRUE(res.accepted());
    EXPECT_EQ(res.residual, r);
    EXPECT_LT(innovation_mismatch<M>(res.S.template cast<double>(), ref.S), tol)
        << "S\n" << res.S << "\nreference\n" << ref.S;
    EXPECT_LT(std::abs(static_cast<double>(res.nis) - ref.nis) / std::max(1.0, ref.nis), tol)
        << res.nis << " against " << ref.nis;
    EXPECT_LT(state_mismatch(x.template cast<double>(), ref.x), tol);
    EXPECT_LT(covariance_mismatch(P.template cast<double>(), ref.P), tol);
    EXPECT_EQ((P - P.transpose()).cwiseAbs().maxCoeff(), T(0));
  }
}

template <class Model, class MakeMeasurement>
void check_update(StateKind kind, MakeMeasurement make) {
  const auto xs = states(kind);
  for (std::size_t i = 0; i < xs.size(); ++i) {
    SCOPED_TRACE(where(kind, i));
    std::mt19937_64 rng(77 + i);
    check_update_at<Model, double>(xs[i], rng, make, 1e-10);
  }
}

template <class Model, class MakeMeasurement>
void check_float_update(MakeMeasurement make) {
  for (const StateKind kind : kAllKinds) {
    const auto xs = states(kind);
    for (std::size_t i = 0; i < xs.size(); ++i) {
      SCOPED_TRACE(where(kind, i));
      std::mt19937_64 rng(91 + i);
      check_update_at<Model, float>(xs[i], rng, make, 1e-4);
    }
  }
}

// A true state near x: x (+) a draw of half the prior standard deviations (for measurements
// that read the truth).
inline NominalVector<double> nearby_truth(const NominalVector<double>& x, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 0.5);
  ErrorVector<double> dx;
  for (int i = 0; i < kErrorDim; ++i) dx(i) = n(rng);
  NominalVector<double> truth = x;
  inject_error(truth, dx.cwiseProduct(prior_sigmas()).eval());
  return truth;
}

}  // namespace imunav::test::battery

// The battery for one model (see the top of this file). The TEST()s are named after what they
// check and where; Name is the suite (the model, in UpperCamelCase).
#define IMUNAV_MEASUREMENT_BATTERY(Name, Model, make_measurement)                                         \
  TEST(Name, JacobianMatchesManifoldDifferenceAtIdentity) {                                              \
    ::imunav::test::battery::check_jacobian<Model>(::imunav::test::battery::StateKind::Identity);        \
  }                                                                                                      \
  TEST(Name, JacobianMatchesManifoldDifferenceNearVertical) {                                            \
    ::imunav::test::battery::check_jacobian<Model>(::imunav::test::battery::StateKind::NearVertical);    \
  }                                                                                                      \
  TEST(Name, JacobianMatchesManifoldDifferenceNearlyAtRest) {                                            \
    ::imunav::test::battery::check_jacobian<Model>(::imunav::test::battery::StateKind::NearlyAtRest);    \
  }                                                                                                      \
  TEST(Name, JacobianMatchesManifoldDifferenceAtRandomStates) {                                          \
    ::imunav::test::battery::check_jacobian<Model>(::imunav::test::battery::StateKind::Random);          \
  }                                                                                                      \
  TEST(Name, FloatJacobianMatchesManifoldDifference) { ::imunav::test::battery::check_float_jacobian<Model>(); } \
  TEST(Name, JacobianIsNonzeroOnlyInItsDeclaredBlocks) { ::imunav::test::battery::check_block_mask<Model>(); }   \
  TEST(Name, UpdateEqualsDenseJosephAtIdentity) {                                                        \
    ::imunav::test::battery::check_update<Model>(::imunav::test::battery::StateKind::Identity, make_measurement); \
  }                                                                                                      \
  TEST(Name, UpdateEqualsDenseJosephNearVertical) {                                                      \
    ::imunav::test::battery::check_update<Model>(::imunav::test::battery::StateKind::NearVertical,       \
                                                 make_measurement);                                      \
  }                                                                                                      \
  TEST(Name, UpdateEqualsDenseJosephNearlyAtRest) {                                                      \
    ::imunav::test::battery::check_update<Model>(::imunav::test::battery::StateKind::NearlyAtRest,       \
                                                 make_measurement);                                      \
  }                                                                                                      \
  TEST(Name, UpdateEqualsDenseJosephAtRandomStates) {                                                    \
    ::imunav::test::battery::check_update<Model>(::imunav::test::battery::StateKind::Random, make_measurement); \
  }                                                                                                      \
  TEST(Name, FloatUpdateEqualsDenseJoseph) { ::imunav::test::battery::check_float_update<Model>(make_measurement); }
