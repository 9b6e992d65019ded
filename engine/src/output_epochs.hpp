// Which IMU epochs get a trajectory row (engine internal): every one, one per 1 / output.rate_hz
// on the grid from the first sample, or those bracketing output.at_times_s. The host's pass and
// the online pass (online_pass.cpp, online_run.cpp) pick them alike.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"

namespace imunav::engine {

class OutputEpochs {
 public:
  OutputEpochs(const imunav::OutputConfig& c, const std::vector<imunav::ImuSample>& imu)
      : times_(&c.at_times_s), imu_(&imu), dt_(c.rate_hz > 0 ? 1.0 / c.rate_hz : 0.0),
        t0_(imu.empty() ? 0.0 : imu.front().t), next_out_(t0_) {}

  // Whether epoch k gets a row; asked for k in increasing order, each once.
  bool wanted(std::size_t k) {
    if (!times_->empty()) return brackets_a_time(k);
    if (dt_ <= 0) return true;
    const double t = (*imu_)[k].t;
    if (t + 1e-9 < next_out_) return false;
    next_out_ = t0_ + (std::floor((t - t0_) / dt_ + 1e-9) + 1) * dt_;
    return true;
  }

 private:
  // A time in (t_k-1, t_k]: k is the first epoch at or after it; in (t_k, t_k+1]: the last before.
  bool brackets_a_time(std::size_t k) {
    const std::vector<imunav::ImuSample>& imu = *imu_;
    const std::vector<double>& times = *times_;
    const double t_prev = k > 0 ? imu[k - 1].t : -INFINITY;
    const double t_next = k + 1 < imu.size() ? imu[k + 1].t : INFINITY;
    while (next_time_ < times.size() && !(times[next_time_] > t_prev)) ++next_time_;
    return next_time_ < times.size() && times[next_time_] <= t_next;
  }

  const std::vector<double>* times_;  // pointers, not references: a pass is copied and reassigned
  const std::vector<imunav::ImuSample>* imu_;
  double dt_, t0_, next_out_;
  std::size_t next_time_ = 0;  // the first time after the previous epoch
};

}  // namespace imunav::engine
