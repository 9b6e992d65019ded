// The state table (insfilterMARG order, names, ranges) and the 22-element state covariance
// mapping of the filter (filter.hpp state_covariance / set_state_covariance).
#include <gtest/gtest.h>

#include "fusion/test_support.hpp"

namespace imunav::test {
namespace {

TEST(StateCovariance, TwentyTwoLayoutRoundTrip) {
  std::mt19937_64 rng(11);
  ErrorStateFilter<double> f;
  f.set_state(random_state(rng));
  Eigen::Matrix<double, kErrorDim, kErrorDim> A = Eigen::Matrix<double, kErrorDim, kErrorDim>::Random();
  const ErrorCovariance<double> P = A * A.transpose();
  f.set_error_covariance(P);
  const NominalCovariance<double> P22 = f.state_covariance();
  // The quaternion block is rank 3 and orthogonal to q itself (unit-norm constraint).
  const Eigen::Vector4d q = f.state().head<4>();
  EXPECT_LT((P22.topLeftCorner<4, 4>() * q).norm(), 1e-10 * P22.norm());
  EXPECT_NEAR(P22(5, 7), P(4, 6), 1e-12);  // position/velocity blocks map one to one
  ASSERT_TRUE(f.set_state_covariance(P22));
  EXPECT_LT((f.error_covariance() - P).cwiseAbs().maxCoeff(), 1e-10 * P.cwiseAbs().maxCoeff());
}

TEST(StateTable, InsfilterMargOrderNamesAndRanges) {
  const auto& t = State::kTable;
  const char* names[] = {"Orientation (quaternion parts)", "Position (NED)", "Velocity (NED)", "Delta Angle Bias (XYZ)",
                         "Delta Velocity Bias (XYZ)", "Geomagnetic Field Vector (NED)", "Magnetometer Bias (XYZ)"};
  const int first[] = {0, 4, 7, 10, 13, 16, 19};
  int next = 0, next_err = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_STREQ(t[i].name, names[i]);
    EXPECT_EQ(t[i].idx, first[i]);
    EXPECT_EQ(t[i].idx, next);
    EXPECT_EQ(t[i].err_idx, next_err);
    next += t[i].dim;
    next_err += t[i].err_dim;
  }
  EXPECT_EQ(next, 22);
  EXPECT_EQ(next_err, 21);
}

}  // namespace
}  // namespace imunav::test
