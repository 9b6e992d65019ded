// The Jacobian of the truth residuals from forward differences (the default: one perturbed run
// per parameter) and from central ones (TuneOptions::central_differences: two) lead the
// Levenberg-Marquardt search to the same minimum of a smooth cost. The detected vehicle aid runs
// in the cost as it will in use, with its gate (a ZUPT that a smooth acceleration fakes is gated):
// that makes the cost piecewise, and its minimum is flat along the accelerometer noise (measured:
// 447.5 and 448.0 at 0.603 and 0.569 (m/s^2)^2).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "imunav/io/config_loader.hpp"
#include "imunav/tuning/tune.hpp"
#include "tuning/drives.hpp"

namespace {

using namespace imunav;
using namespace imunav::test_tune;

TEST(TuneDifferences, ForwardAndCentralFindTheSameMinimum) {
  const json sc = consumer_scenario();
  const Dataset data = simulate(sc, 1);
  // The heading from the magnetometer: no heading round, one smooth cost.
  Config start = io::default_config();
  start.init.heading_source = "mag";
  start.smoother.enabled = false;
  tuning::TuneOptions opt;
  opt.params = {"accelerometer_noise", "gyroscope_noise", "position_noise_scale"};
  opt.max_iterations = 20;
  tuning::TuneOptions central = opt;
  central.central_differences = true;
  const tuning::TuneResult f = tuning::tune({data}, start, opt), c = tuning::tune({data}, start, central);
  std::printf("forward: cost %.6g -> %.6g, %d iterations, %zu runs; central: %.6g -> %.6g, %d iterations, %zu runs\n",
              f.cost_before, f.cost_after, f.iterations, f.filter_runs, c.cost_before, c.cost_after, c.iterations,
              c.filter_runs);
  // Where the optimiser ended (whether the result is handed out is decided afterwards: here the
  // gain is too small for three parameters, and the start values are kept).
  std::printf("objective %.6g -> forward %.6g, central %.6g\n", f.objective_before, f.objective_optimised,
              c.objective_optimised);
  EXPECT_EQ(f.cost_before, c.cost_before);
  EXPECT_LT(f.objective_optimised, f.objective_before);
  EXPECT_NEAR(f.objective_optimised / c.objective_optimised, 1.0, 0.01);
  ASSERT_EQ(f.params.size(), c.params.size());
  for (std::size_t i = 0; i < f.params.size(); ++i) {
    std::printf("  %s %.5g -> forward %.5g, central %.5g\n", f.params[i].key.c_str(), f.params[i].start,
                f.params[i].optimised, c.params[i].optimised);
    EXPECT_LT(std::abs(std::log(f.params[i].optimised / c.params[i].optimised)), 0.1) << f.params[i].key;
  }
  EXPECT_LT(f.filter_runs, c.filter_runs);
}

}  // namespace
