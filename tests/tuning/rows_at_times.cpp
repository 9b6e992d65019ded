// output.at_times_s, the rows of the tuner's truth runs: only the IMU epochs that bracket the
// given times are emitted, and interpolating between them gives exactly what the rows of every
// IMU epoch give, for the forward filter's rows and the smoother's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Geometry>

#include "imunav/engine/fuse.hpp"
#include "imunav/fusion/rotation.hpp"
#include "tuning/drives.hpp"

namespace {

using namespace imunav;
using namespace imunav::test_tune;

// The output at time t interpolated the way the truth cost does it (truth_cost.cpp): between the
// last row before t and the next one, clamped to the first / last row outside them.
struct Sample {
  double lat, lon, alt;
  Eigen::Vector3d v_ned, sigma_p;
  Eigen::Quaterniond q_nb;
};

Sample at(const std::vector<TrajectoryRow>& rows, double t) {
  std::size_t i = 0;
  while (i + 1 < rows.size() && rows[i + 1].t < t) ++i;
  const TrajectoryRow& a = rows[i];
  const TrajectoryRow& b = rows[std::min(i + 1, rows.size() - 1)];
  const double u = b.t > a.t ? std::clamp((t - a.t) / (b.t - a.t), 0.0, 1.0) : 0.0;
  Sample s;
  s.lat = a.lat + u * (b.lat - a.lat);
  s.lon = a.lon + u * (b.lon - a.lon);
  s.alt = a.alt + u * (b.alt - a.alt);
  s.v_ned = a.v_ned + u * (b.v_ned - a.v_ned);
  s.sigma_p = a.sigma_p + u * (b.sigma_p - a.sigma_p);
  s.q_nb = fusion::quat_from_vec<double>(a.q_nb).slerp(u, fusion::quat_from_vec<double>(b.q_nb));
  return s;
}

std::vector<TrajectoryRow> run(const Dataset& d, const Config& c, engine::FuseSummary* sum = nullptr) {
  std::vector<TrajectoryRow> rows;
  const engine::FuseSummary s = engine::fuse(d, c, [&](const TrajectoryRow& r) { rows.push_back(r); });
  if (sum) *sum = s;
  return rows;
}

// The forward filter's rows (the tuner's forward objective), the smoother's (the smoothed one)
// and the online engine's forward pass (forward_engine "online").
class RowsAtTimes : public ::testing::TestWithParam<std::string> {};

TEST_P(RowsAtTimes, InterpolateExactlyLikeARowAtEveryImuEpoch) {
  const json sc = consumer_scenario();
  const Dataset data = simulate(sc, 3);
  Config full = matching_config(sc, 0.5);
  full.output.rate_hz = 0;  // every IMU epoch
  full.smoother.enabled = GetParam() == "smoothed";
  if (GetParam() == "online") full.forward_engine = "online";
  // The truth epochs plus the edge cases: before, at and after the IMU span, exactly at an IMU
  // epoch, the same time twice, two times between the same two epochs.
  const double t0 = data.imu.front().t, t1 = data.imu.back().t, tk = data.imu[5000].t;
  std::vector<double> times = {t0 - 1.0, t0, tk, tk, tk + 0.001, tk + 0.002, t1, t1 + 1.0};
  for (const TruthSample& s : data.truth) times.push_back(s.t);
  std::sort(times.begin(), times.end());

  Config sparse = full;
  sparse.output.at_times_s = times;
  sparse.output.rate_hz = 7;  // ignored
  engine::FuseSummary sum;
  const std::vector<TrajectoryRow> all = run(data, full), some = run(data, sparse, &sum);
  ASSERT_GT(all.size(), 4 * some.size());  // 100 Hz IMU, 10 Hz truth: two rows in ten
  EXPECT_LE(some.size(), 2 * times.size());
  EXPECT_EQ(sum.output_rows, some.size());
  EXPECT_EQ(some.front().t, t0);
  EXPECT_EQ(some.back().t, t1);
  for (double t : times) {
    const Sample a = at(all, t), b = at(some, t);
    EXPECT_NEAR(a.lat, b.lat, 1e-12) << "t = " << t;
    EXPECT_NEAR(a.lon, b.lon, 1e-12) << "t = " << t;
    EXPECT_NEAR(a.alt, b.alt, 1e-9) << "t = " << t;
    EXPECT_LT((a.v_ned - b.v_ned).norm(), 1e-12) << "t = " << t;
    EXPECT_LT((a.sigma_p - b.sigma_p).norm(), 1e-12) << "t = " << t;
    EXPECT_LT(a.q_nb.angularDistance(b.q_nb), 1e-12) << "t = " << t;
  }
}

INSTANTIATE_TEST_SUITE_P(ForwardAndSmoothed, RowsAtTimes, ::testing::Values("forward", "smoothed", "online"));

}  // namespace
