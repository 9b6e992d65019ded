// The still phase before the in-motion heading alignment (engine/src/updates.cpp: the updates
// run with the yaw frozen out of the covariance and its prior variance given back after them).
// With a stiff filter (process noises a tuner finds on a tactical IMU, a precise GNSS velocity)
// the variance given back along the yaw axis of before the update leaked into roll and pitch at
// every update; at rest the tilt then diverged (roll 80 deg after 20 s), the alignment never
// came and the run ended 568 km off. The yaw axis is now taken after the updates.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"

namespace {

using namespace imunav;

TEST(StillPhase, AStiffFilterStaysLevelWhileItWaitsForTheHeading) {
  const imunav::Dataset d =
      sim::simulate(sim::load_scenario(std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/car-drive-outages.json"), 1);
  imunav::Config c = io::default_config();
  c.smoother.enabled = false;
  c.process_noise.gyroscope_noise.setConstant(2.51e-7);
  c.process_noise.accelerometer_noise.setConstant(0.009028);
  c.process_noise.gyroscope_bias_noise.setConstant(2.333e-14);
  c.process_noise.accelerometer_bias_noise.setConstant(4.291e-10);
  c.gnss.position_noise_scale = 1.237;
  c.gnss.velocity_noise_scale = 0.7463;
  std::vector<imunav::TrajectoryRow> rows;
  const engine::FuseSummary s = engine::fuse(d, c, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
  double max_tilt_deg = 0;  // before the car moves (the first 20 s of the drive are a hold)
  for (const imunav::TrajectoryRow& r : rows)
    if (r.t < 20.0) max_tilt_deg = std::max({max_tilt_deg, std::abs(r.rpy_deg.x()), std::abs(r.rpy_deg.y())});
  const analysis::ErrorStats e = analysis::evaluate(rows, d.truth);
  std::printf("[ still phase ] largest roll / pitch at rest %.2f deg; heading aligned at %.1f s; horizontal RMS %.3f m\n",
              max_tilt_deg, s.alignment.heading_t, e.horizontal_rms_m);
  EXPECT_LT(max_tilt_deg, 1.0);  // the drive's hold is level
  EXPECT_TRUE(s.alignment.heading_known);
  EXPECT_NE(s.verdict.status, "failed");
  EXPECT_LT(e.horizontal_rms_m, 1.5);
}

}  // namespace
