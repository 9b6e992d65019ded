#include "imunav/engine/motion_aids.hpp"

#include <algorithm>
#include <cmath>

namespace imunav::engine {

namespace {

// f(k), w(k): sample k's specific force and rate in some axes; R rotates the means to the body.
template <class F, class W>
StillDetection still_of(std::size_t n, F f_b, W w_b, const Eigen::Matrix3d& R, double fs, double g,
                        const imunav::ZuptConfig& c, const Eigen::Vector3d& w0 = Eigen::Vector3d::Zero()) {
  StillDetection out;
  out.window = static_cast<std::size_t>(std::max(2.0, std::round(c.window_s * fs)));
  out.still.assign(n, 0);
  out.mean_w_b.assign(n, Eigen::Vector3d::Zero());
  out.mean_f_b.assign(n, Eigen::Vector3d::Zero());
  // Running sums over the window (prefix sums would lose precision on long recordings).
  double sa = 0, sa2 = 0, sg = 0;
  Eigen::Vector3d sw = Eigen::Vector3d::Zero(), sf = Eigen::Vector3d::Zero();
  const double N = static_cast<double>(out.window);
  for (std::size_t k = 0; k < n; ++k) {
    const double a = f_b(k).norm();
    sa += a;
    sa2 += a * a;
    sg += (w_b(k) - w0).norm();
    sw += w_b(k);
    sf += f_b(k);
    if (k >= out.window) {
      const std::size_t j = k - out.window;
      const double aj = f_b(j).norm();
      sa -= aj;
      sa2 -= aj * aj;
      sg -= (w_b(j) - w0).norm();
      sw -= w_b(j);
      sf -= f_b(j);
    }
    if (k + 1 < out.window) continue;
    const double mean_a = sa / N;
    const double sd_a = std::sqrt(std::max(0.0, sa2 / N - mean_a * mean_a));
    out.mean_w_b[k] = R * (sw / N);
    out.mean_f_b[k] = R * (sf / N);
    out.still[k] = sd_a < c.accel_std_m_s2 && std::abs(mean_a - g) < c.accel_gravity_tol_m_s2 && sg / N < c.gyro_rad_s;
  }
  return out;
}

// a(k): |f| of sample k; t(k): its time.
template <class A, class T>
std::vector<Step> steps_of(std::size_t n, A norm_f, T t, double fs, const imunav::WalkingConfig& c) {
  std::vector<Step> steps;
  if (n < 3) return steps;
  // Trailing moving averages of |f|: s over smoothing_s, the baseline b over 1 s.
  auto moving_average = [&](double window_s) {
    const std::size_t m = static_cast<std::size_t>(std::max(1.0, std::round(window_s * fs)));
    std::vector<double> out(n);
    double acc = 0;
    for (std::size_t k = 0; k < n; ++k) {
      acc += norm_f(k);
      if (k >= m) acc -= norm_f(k - m);
      out[k] = acc / static_cast<double>(std::min(k + 1, m));
    }
    return out;
  };
  const std::vector<double> s = moving_average(c.smoothing_s), b = moving_average(1.0);
  const std::size_t max_back = static_cast<std::size_t>(std::max(1.0, std::round(c.max_step_interval_s * fs)));
  double typical = 0.5 * c.max_step_interval_s;  // running step period (first guess)
  bool high = false, have_prev = false;
  std::size_t k_max = 0, prev = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double h = s[k] - b[k];
    if (!high) {
      if (h > c.peak_threshold_m_s2) {
        high = true;
        k_max = k;
      }
      continue;
    }
    if (s[k] > s[k_max]) k_max = k;
    if (h >= 0) continue;
    high = false;  // back below the baseline: one step, its peak at k_max
    const double interval = have_prev ? t(k_max) - t(prev) : INFINITY;
    if (interval < c.min_step_interval_s) continue;
    Step st;
    st.k_peak = k_max;
    st.k = k;
    if (interval <= c.max_step_interval_s) {
      // Steps missed in between: the interval holds round(interval / typical) of them.
      const double missed = std::max(1.0, std::round(interval / typical));
      st.period_s = interval / missed;
      typical = 0.7 * typical + 0.3 * st.period_s;
    } else {
      st.period_s = typical;  // the first step after a pause
    }
    const std::size_t from = interval <= c.max_step_interval_s ? prev : (k_max >= max_back ? k_max - max_back : 0);
    const double a_min = *std::min_element(s.begin() + static_cast<std::ptrdiff_t>(from),
                                           s.begin() + static_cast<std::ptrdiff_t>(k_max) + 1);
    st.length_m = c.step_length_model == "fixed" ? c.step_length_m
                                                 : c.weinberg_k * std::pow(std::max(0.0, s[k_max] - a_min), 0.25);
    steps.push_back(st);
    prev = k_max;
    have_prev = true;
  }
  return steps;
}

}  // namespace

StillDetection detect_still(const std::vector<Eigen::Vector3d>& f_b, const std::vector<Eigen::Vector3d>& w_b,
                            double fs, double g, const imunav::ZuptConfig& c) {
  return still_of(
      f_b.size(), [&](std::size_t k) -> const Eigen::Vector3d& { return f_b[k]; },
      [&](std::size_t k) -> const Eigen::Vector3d& { return w_b[k]; }, Eigen::Matrix3d::Identity(), fs, g, c);
}

StillDetection detect_still(const std::vector<imunav::ImuSample>& imu, const Eigen::Matrix3d& R_bs, double fs, double g,
                            const imunav::ZuptConfig& c, const Eigen::Vector3d& w0_s) {
  return still_of(
      imu.size(), [&](std::size_t k) -> const Eigen::Vector3d& { return imu[k].f_s; },
      [&](std::size_t k) -> const Eigen::Vector3d& { return imu[k].w_s; }, R_bs, fs, g, c, w0_s);
}

std::vector<Step> detect_steps(const std::vector<Eigen::Vector3d>& f_b, const std::vector<double>& t, double fs,
                               double /*g*/, const imunav::WalkingConfig& c) {
  return steps_of(
      f_b.size(), [&](std::size_t k) { return f_b[k].norm(); }, [&](std::size_t k) { return t[k]; }, fs, c);
}

std::vector<Step> detect_steps(const std::vector<imunav::ImuSample>& imu, double fs, double /*g*/,
                               const imunav::WalkingConfig& c) {
  return steps_of(
      imu.size(), [&](std::size_t k) { return imu[k].f_s.norm(); }, [&](std::size_t k) { return imu[k].t; }, fs, c);
}

}  // namespace imunav::engine
