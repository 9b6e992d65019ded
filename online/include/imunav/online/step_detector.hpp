// Step detection sample by sample (the host's detector, engine/src/motion_aids.cpp detect_steps,
// without looking ahead): s = |f_b| averaged over `smoothing_s`, b = |f_b| over 1 s (trailing);
// a step is a rise of s above b + peak_threshold and its fall back below b, at the highest s in
// between. Its period is the time since the previous step's peak (steps missed in between
// counted against the running period, the running period after a pause), its length
// Weinberg's K (s_max - s_min)^(1/4) over the step, or a fixed length.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "imunav/online/buffers.hpp"

namespace imunav::online {

template <typename T>
struct StepConfig {
  T peak_threshold_m_s2 = T(0.3);
  T smoothing_s = T(0.2);
  T min_step_interval_s = T(0.25);
  T max_step_interval_s = T(1.2);
  bool weinberg = true;  // false: fixed length
  T weinberg_k = T(0.45);
  T step_length_m = T(0.7);
};

template <typename T, int N>
class StepDetector {
  static_assert(N >= 2, "capacity");

 public:
  struct Step {
    T period_s = T(0), length_m = T(0);
    T speed() const { return length_m / period_s; }
  };

  // fs: the IMU rate. The windows are clamped to the capacity (N - 1 samples: 1 s and the
  // longest step must fit).
  void configure(T fs, const StepConfig<T>& c) {
    c_ = c;
    m_s_ = std::max(1, std::min(N - 1, static_cast<int>(c.smoothing_s * fs + T(0.5))));
    m_b_ = std::max(1, std::min(N - 1, static_cast<int>(fs + T(0.5))));
    max_back_ = std::max(1, std::min(N - 1, static_cast<int>(c.max_step_interval_s * fs + T(0.5))));
    clear();
  }
  void clear() {
    a_.clear();
    s_.clear();
    sum_s_ = sum_b_ = T(0);
    k_ = 0;
    high_ = have_prev_ = false;
    typical_ = T(0.5) * c_.max_step_interval_s;
  }

  // One sample's |f_b| at t_us; true when it completes a step (written to `step`).
  bool add(std::int64_t t_us, T norm_f, Step& step) {
    // Trailing sums over the last m samples of |f| (a_ holds the last m_b values, newest last).
    if (a_.full()) a_.pop();
    a_.push(norm_f);
    sum_s_ += norm_f;
    sum_b_ += norm_f;
    const int n = a_.size();
    if (n > m_s_) sum_s_ -= a_[n - 1 - m_s_];
    if (n > m_b_) sum_b_ -= a_[n - 1 - m_b_];
    if ((k_ & 1023) == 1023) resum();
    const T s = sum_s_ / T(std::min(n, m_s_)), b = sum_b_ / T(std::min(n, m_b_));
    if (s_.full()) s_.pop();
    s_.push(s);
    const std::int64_t k = k_++;
    const T h = s - b;
    if (!high_) {
      if (h > c_.peak_threshold_m_s2) {
        high_ = true;
        k_max_ = k;
        s_max_ = s;
        t_max_ = t_us;
      }
      return false;
    }
    if (s > s_max_) {
      k_max_ = k;
      s_max_ = s;
      t_max_ = t_us;
    }
    if (h >= T(0)) return false;
    high_ = false;  // back below the baseline: one step, its peak at k_max_
    const T interval = have_prev_ ? T(t_max_ - t_prev_) * T(1e-6) : T(1e30);
    if (interval < c_.min_step_interval_s) return false;
    if (interval <= c_.max_step_interval_s) {
      const T missed = std::max(T(1), std::round(interval / typical_));
      step.period_s = interval / missed;
      typical_ = T(0.7) * typical_ + T(0.3) * step.period_s;
    } else {
      step.period_s = typical_;
    }
    // The smallest s from the previous peak (or max_back samples before this one) to this peak.
    const std::int64_t from = interval <= c_.max_step_interval_s ? k_prev_ : std::max<std::int64_t>(0, k_max_ - max_back_);
    T s_min = s_max_;
    const int size = s_.size();
    for (int i = 0; i < size; ++i) {
      const std::int64_t ki = k - (size - 1 - i);
      if (ki >= from && ki <= k_max_) s_min = std::min(s_min, s_[i]);
    }
    step.length_m = c_.weinberg ? c_.weinberg_k * std::sqrt(std::sqrt(std::max(T(0), s_max_ - s_min))) : c_.step_length_m;
    k_prev_ = k_max_;
    t_prev_ = t_max_;
    have_prev_ = true;
    return true;
  }

 private:
  void resum() {
    const int n = a_.size();
    sum_s_ = sum_b_ = T(0);
    for (int i = std::max(0, n - m_s_); i < n; ++i) sum_s_ += a_[i];
    for (int i = std::max(0, n - m_b_); i < n; ++i) sum_b_ += a_[i];
  }

  StepConfig<T> c_;
  int m_s_ = 1, m_b_ = 1, max_back_ = 1;
  Ring<T, N> a_;  // |f| of the last samples
  Ring<T, N> s_;  // smoothed |f| of the last samples (for the step's minimum)
  T sum_s_ = T(0), sum_b_ = T(0);
  std::int64_t k_ = 0, k_max_ = 0, k_prev_ = 0, t_max_ = 0, t_prev_ = 0;
  bool high_ = false, have_prev_ = false;
  T s_max_ = T(0), typical_ = T(0.6);
};

}  // namespace imunav::online
