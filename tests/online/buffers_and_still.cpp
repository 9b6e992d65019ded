// The online engine's fixed-capacity containers and its still detector.
#include <gtest/gtest.h>

#include "imunav/online/buffers.hpp"
#include "imunav/online/step_detector.hpp"
#include "imunav/online/still_detector.hpp"

#include <cmath>

namespace {

using namespace imunav::online;

struct Item {
  std::int64_t t_us;
  int id;
};

TEST(TimeQueue, KeepsArrivalsInTimeOrderAndGivesUpTheOldestWhenFull) {
  TimeQueue<Item, 4> q;
  EXPECT_TRUE(q.insert({30, 0}));
  EXPECT_TRUE(q.insert({10, 1}));  // out of order: goes first
  EXPECT_TRUE(q.insert({20, 2}));
  EXPECT_TRUE(q.insert({20, 3}));  // equal time: after the earlier arrival
  EXPECT_FALSE(q.insert({25, 4}));  // full: the oldest (t 10) goes
  const int want[] = {2, 3, 4, 0};
  for (int id : want) {
    ASSERT_FALSE(q.empty());
    EXPECT_EQ(q.front().id, id);
    q.pop();
  }
  EXPECT_TRUE(q.empty());
}

TEST(Ring, IsFirstInFirstOutAcrossTheWrap) {
  Ring<int, 3> r;
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(r.push(i));
    if (r.full()) {
      EXPECT_FALSE(r.push(99));
      EXPECT_EQ(r.front(), i - 2);
      EXPECT_EQ(r[1], i - 1);
      EXPECT_EQ(r.back(), i);
      r.pop();
    }
  }
  EXPECT_EQ(r.size(), 2);
}

using V3 = Eigen::Vector3d;

TEST(StillDetector, RestIsStillAndASmoothPullAwayIsNot) {
  StillDetector<double, 64> s;
  s.configure(50, StillThresholds<double>());
  const double g = 9.81;
  int still = 0;
  for (int k = 0; k < 200; ++k) still += s.add(V3(0.01 * (k % 3), 0, -g), V3(0.001, 0, 0), g);
  EXPECT_EQ(still, 200 - 49);  // once the window is full, every sample
  // A car pulling away at 0.8 m/s^2 without vibration: |f| stays within 0.04 of g and the rate
  // is zero, but the specific force turns forward.
  int still_moving = 0;
  for (int k = 0; k < 200; ++k) {
    const double a = std::min(0.8, 0.01 * k);
    still_moving += s.add(V3(a, 0, -g), V3::Zero(), g);
  }
  EXPECT_LE(still_moving, 50);  // only until the window's mean force has moved by 0.2 m/s^2
  // Turning on the spot is not still either.
  StillDetector<double, 64> r;
  r.configure(50, StillThresholds<double>());
  int still_turning = 0;
  for (int k = 0; k < 200; ++k) still_turning += r.add(V3(0, 0, -g), V3(0, 0, 0.2), g);
  EXPECT_EQ(still_turning, 0);
}

// A car that braked to a stop: the first quiet window still holds the braking (f_x -0.5 m/s^2
// in 30 of its 50 samples), and its mean specific force settles by 0.3 m/s^2 while the car
// stands. Within a window of the period's start the anchor follows (the host pass's rule): the
// stop is still throughout. Once settled, a smooth pull-away ends it as before.
TEST(StillDetector, TheAnchorFollowsAStopSettlingAndThenHolds) {
  StillDetector<double, 64> s;
  s.configure(50, StillThresholds<double>());
  const double g = 9.81;
  int still = 0;
  for (int k = 0; k < 300; ++k) still += s.add(V3(k < 30 ? -0.5 : 0.0, 0, -g), V3::Zero(), g);
  EXPECT_EQ(still, 300 - 49);  // every full window, the settling included
  int still_moving = 0;
  for (int k = 0; k < 200; ++k) still_moving += s.add(V3(std::min(0.8, 0.01 * k), 0, -g), V3::Zero(), g);
  EXPECT_LE(still_moving, 50);
  // A force that keeps changing (a slow tilt, 0.3 m/s^2 per window) is followed for one window
  // only: after that the period ends.
  StillDetector<double, 64> t;
  t.configure(50, StillThresholds<double>());
  int still_tilting = 0;
  for (int k = 0; k < 400; ++k) still_tilting += t.add(V3(0.006 * k, 0, -g), V3::Zero(), g);
  EXPECT_GT(still_tilting, 0);
  EXPECT_LT(still_tilting, 150);
}

// A window filled with raw rates and then rid of an offset is the window that took the rates
// without it from the start: the same mean rate, the same verdicts on the samples that follow.
TEST(StillDetector, AnOffsetRemovedFromTheWindowIsAsIfNeverThere) {
  const double g = 9.81;
  const V3 offset(0.039, 0.018, -0.004);  // a consumer gyro's zero-rate offset, rad/s
  StillDetector<double, 64> raw, clean;
  raw.configure(50, StillThresholds<double>());
  clean.configure(50, StillThresholds<double>());
  for (int k = 0; k < 70; ++k) {  // past the window: some samples already replaced
    const V3 w(0.002 * std::sin(0.3 * k), 0.001 * std::cos(0.7 * k), 0.0005 * k / 70.0);
    raw.add(V3(0, 0, -g), w + offset, g);
    clean.add(V3(0, 0, -g), w, g);
  }
  EXPECT_GT((raw.mean_rate() - clean.mean_rate()).norm(), 0.04);
  raw.remove_rate(offset);
  EXPECT_LT((raw.mean_rate() - clean.mean_rate()).norm(), 1e-15);
  for (int k = 0; k < 100; ++k) {
    const V3 w(0, 0, k < 60 ? 0.0 : 0.1);  // still, then turning
    EXPECT_EQ(raw.add(V3(0, 0, -g), w, g), clean.add(V3(0, 0, -g), w, g)) << k;
  }
  EXPECT_LT((raw.mean_rate() - clean.mean_rate()).norm(), 1e-15);
}

}  // namespace

namespace {

// A gait: |f| = g + 2 sin(2 pi 1.8 t) m/s^2 at 400 Hz. Every cycle is one step of period
// 1 / 1.8 s; Weinberg's length follows the smoothed swing.
TEST(StepDetector, FindsEveryStepOfAGaitWithItsPeriod) {
  imunav::online::StepDetector<double, 512> d;
  d.configure(400.0, imunav::online::StepConfig<double>());
  int steps = 0;
  double period_sum = 0, length = 0;
  const double cadence = 1.8;
  for (int k = 0; k < 400 * 20; ++k) {
    const double t = k / 400.0;
    imunav::online::StepDetector<double, 512>::Step st;
    if (d.add(static_cast<std::int64_t>(t * 1e6), 9.81 + 2.0 * std::sin(2 * M_PI * cadence * t), st)) {
      ++steps;
      if (steps > 2) period_sum += st.period_s;
      length = st.length_m;
    }
  }
  EXPECT_NEAR(steps, 20 * cadence, 2);  // the 1 s baseline needs a cycle to settle
  EXPECT_NEAR(period_sum / (steps - 2), 1 / cadence, 0.01);
  // The 0.2 s moving average keeps sin(pi f 0.2) / (pi f 0.2) = 0.80 of the swing at 1.8 Hz:
  // s_max - s_min = 2 * 2 * 0.80, the length K (s_max - s_min)^(1/4).
  const double keep = std::sin(M_PI * cadence * 0.2) / (M_PI * cadence * 0.2);
  EXPECT_NEAR(length, 0.45 * std::pow(4 * keep, 0.25), 0.01);
  // Still (with some noise): no step once the last swing has left the 1 s baseline.
  int still_steps = 0;
  for (int k = 0; k < 4000; ++k) {
    imunav::online::StepDetector<double, 512>::Step st;
    const bool step = d.add(static_cast<std::int64_t>((20 + k / 400.0) * 1e6), 9.81 + 0.02 * ((k * 7919) % 11 - 5), st);
    if (k >= 800) still_steps += step;
  }
  EXPECT_EQ(still_steps, 0);
}

}  // namespace
