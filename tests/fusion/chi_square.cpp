// The chi-square and normal quantiles of the update gate (chi_square.hpp) against tables.
#include <cmath>

#include <gtest/gtest.h>

#include "imunav/fusion/chi_square.hpp"

namespace imunav::test {
namespace {

using namespace imunav::fusion;

TEST(ChiSquare, QuantilesAgainstTables) {
  // Reference values: chi2.ppf(p, k).
  EXPECT_NEAR(chi_square_quantile<double>(1, 0.95), 3.841459, 1e-5);
  EXPECT_NEAR(chi_square_quantile<double>(1, 0.9999), 15.13671, 1e-4);
  EXPECT_NEAR(chi_square_quantile<double>(2, 0.99), 9.21034, 1e-5);
  EXPECT_NEAR(chi_square_quantile<double>(3, 0.99), 11.34487, 1e-4);
  EXPECT_NEAR(chi_square_quantile<double>(3, 0.9999), 21.10751, 1e-4);
  EXPECT_NEAR(chi_square_quantile<double>(21, 0.99), 38.93217, 1e-4);
  EXPECT_NEAR(chi_square_quantile<double>(150, 0.005), 109.14225, 1e-4);
  EXPECT_NEAR(chi_square_quantile<double>(6, 0.999), 22.45774, 1e-4);
  EXPECT_NEAR(chi_square_quantile<double>(2000, 0.995), 2166.664, 0.02);  // large dof: no overflow
  EXPECT_NEAR(chi_square_quantile<double>(20000, 0.005), 19488.591, 0.05);
  EXPECT_TRUE(std::isinf(chi_square_quantile<double>(3, 1.0)));
  EXPECT_NEAR(normal_quantile<double>(0.975), 1.959964, 1e-6);
}

}  // namespace
}  // namespace imunav::test
