#include "mag_check.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "imunav/engine/mag_judge.hpp"
#include "text.hpp"

namespace imunav::engine {
namespace {

// Quasi-static: over +-kHalfWindow_s the mean rate is below kMaxRate and the mean specific
// force is gravity to kGravityTol: then it points up, to about kGravityTol / g (2 deg).
constexpr double kHalfWindow_s = 0.25;
constexpr double kMaxRate_rad_s = 0.05;
constexpr double kGravityTol_m_s2 = 0.3;
// The GNSS-aided pass is the attitude reference where its yaw 1-sigma is below this.
constexpr double kMaxReferenceSigmaYaw_deg = 2.0;

// The down direction in body axes from the accelerometer at each time of `t` where the IMU
// looked quasi-static, else NaN.
std::vector<Eigen::Vector3d> accelerometer_down(const Setup& su, double g, const std::vector<double>& t) {
  const std::vector<imunav::ImuSample>& imu = *su.imu;
  std::vector<Eigen::Vector3d> sum_f(imu.size() + 1, Eigen::Vector3d::Zero());
  std::vector<double> sum_w(imu.size() + 1, 0.0);
  for (std::size_t k = 0; k < imu.size(); ++k) {
    sum_f[k + 1] = sum_f[k] + su.f_b(k);
    sum_w[k + 1] = sum_w[k] + su.w_b(k).norm();
  }
  const auto index = [&](double when) {
    return static_cast<std::size_t>(
        std::lower_bound(imu.begin(), imu.end(), when, [](const imunav::ImuSample& s, double x) { return s.t < x; }) -
        imu.begin());
  };
  std::vector<Eigen::Vector3d> out(t.size(), Eigen::Vector3d::Constant(NAN));
  for (std::size_t i = 0; i < t.size(); ++i) {
    const std::size_t a = index(t[i] - kHalfWindow_s), b = index(t[i] + kHalfWindow_s);
    if (b < a + 5) continue;
    const double n = static_cast<double>(b - a);
    const Eigen::Vector3d f = (sum_f[b] - sum_f[a]) / n;
    if ((sum_w[b] - sum_w[a]) / n < kMaxRate_rad_s && std::abs(f.norm() - g) < kGravityTol_m_s2) out[i] = -f.normalized();
  }
  return out;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : "; ") + x;
  return s;
}

}  // namespace

void judge_mag(const imunav::Dataset& data, const imunav::Config& config, Setup& su, FuseSummary& sum,
               const InitialHeading& heading, const ReferencePass& ref) {
  if (!su.mag_on || !config.mag.judge) return;  // sum.mag_judge stays not_judged
  std::vector<MagJudgeSample> s;
  s.reserve(ref.ran ? ref.mag.size() : data.mag.size());
  const double t0 = data.imu.front().t, t1 = data.imu.back().t;
  if (ref.ran) {
    const double max_sigma = kMaxReferenceSigmaYaw_deg * kDeg;
    for (const MagProbe& p : ref.mag) {
      MagJudgeSample x;
      x.t = p.t;
      x.m_b = p.m_b;
      x.attitude_known = p.heading_known && p.sigma_yaw < max_sigma;
      x.q_nb = p.q_nb;
      x.sigma_yaw = p.sigma_yaw;
      x.speed = p.speed;
      s.push_back(x);
    }
  } else {
    for (const imunav::MagSample& m : data.mag)
      if (m.t >= t0 && m.t <= t1) {
        MagJudgeSample x;
        x.t = m.t;
        x.m_b = su.R_bs * m.m_s;
        s.push_back(x);
      }
  }
  std::vector<double> t(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) t[i] = s[i].t;
  const std::vector<Eigen::Vector3d> down = accelerometer_down(su, sum.gravity_m_s2, t);
  for (std::size_t i = 0; i < s.size(); ++i) s[i].down_b = down[i];

  MagJudgement& j = sum.mag_judge;
  j = judge_magnetometer(s, sum.field_ned_ut, sum.reference_source != "none", config.mag);
  if (j.status == "disabled") {
    su.mag_fuse = false;
    sum.warnings.push_back("magnetometer judged unusable and not fused: " + joined(j.reasons));
    if (heading.source == "mag")
      sum.warnings.push_back("the initial heading is from the magnetometer judged unusable: it may be far off");
    return;
  }
  if (j.status == "deweighted") {
    su.mag_noise_scale = j.noise_scale;
    sum.warnings.push_back("magnetometer de-weighted (noise x" + std::to_string(static_cast<int>(std::lround(j.noise_scale))) + "): " + joined(j.reasons));
  }
  su.mag_excluded = j.excluded_s;
  if (!j.excluded_s.empty())
    sum.warnings.push_back("magnetometer not fused over " + number_text(j.excluded_total_s(), 3) + " s in " +
                           std::to_string(j.excluded_s.size()) + " span(s) where its field is off the model (magnitude off the recording's median, or the vector off the "
                           "model's where the attitude is known, beyond " + number_text(config.mag.magnitude_tolerance_pct) +
                           " %, or the inclination beyond " + number_text(config.mag.inclination_tolerance_deg) +
                           " deg: a disturbance the field and bias states would absorb), the first from t = " + number_text(j.excluded_s.front()[0], 10) + " s");
  if (j.bias_fitted && !config.mag.bias_known()) {  // a configured bias (make_setup) stays
    su.mag_bias0 = j.bias_ut;
    su.sigma_mag_bias0 = j.bias_sigma_ut;
  }
}

}  // namespace imunav::engine
