// Sensor error models (see sensors.hpp for the equations).
#include "imunav/sim/sensors.hpp"

#include <algorithm>
#include <cmath>

#include "imunav/sim/allan_variance.hpp"

namespace imunav::sim {

namespace {

// The maximum over tau of sqrt(sum_j AVAR_GM(sigma = 1, T_j, tau)).
double unit_peak_adev(const std::vector<double>& T) {
  const double lo = *std::min_element(T.begin(), T.end()) / 100, hi = *std::max_element(T.begin(), T.end()) * 100;
  double best = 0;
  const int per_decade = 400;
  const int n = static_cast<int>(std::ceil(std::log10(hi / lo) * per_decade));
  for (int i = 0; i <= n; ++i) {
    const double tau = lo * std::pow(10.0, static_cast<double>(i) / per_decade);
    double v = 0;
    for (double t : T) v += allan_variance_gauss_markov(1.0, t, tau);
    best = std::max(best, std::sqrt(v));
  }
  return best;
}

std::vector<double> instability_correlation_times(const ImuModel& m) {
  if (m.bias_instability_model == BiasInstabilityModel::GaussMarkov) return {m.bias_instability_correlation_s};
  const double tmin = std::min(m.flicker_min_correlation_s, m.bias_instability_correlation_s);
  const double tmax = std::max(m.flicker_min_correlation_s, m.bias_instability_correlation_s);
  // Spacing of about sqrt(10) (two per decade): the Allan deviation ripples by a few % only.
  const int n = std::max(1, static_cast<int>(std::ceil(2 * std::log10(tmax / tmin) - 1e-9))) + 1;
  std::vector<double> T;
  for (int j = 0; j < n; ++j) T.push_back(tmin * std::pow(tmax / tmin, static_cast<double>(j) / (n - 1)));
  return T;
}

Eigen::Vector3d saturate_quantise(Eigen::Vector3d y, const Eigen::Vector3d& range, const Eigen::Vector3d& lsb) {
  for (int i = 0; i < 3; ++i) {
    y[i] = std::clamp(y[i], -range[i], range[i]);
    if (lsb[i] > 0) y[i] = lsb[i] * std::round(y[i] / lsb[i]);
  }
  return y;
}

}  // namespace

std::vector<GaussMarkovTerm> bias_instability_terms(const ImuModel& m, const Eigen::Vector3d& B) {
  std::vector<GaussMarkovTerm> out;
  if (B.isZero(0)) return out;
  const std::vector<double> T = instability_correlation_times(m);
  const double peak = unit_peak_adev(T);
  for (double t : T) out.push_back({t, B / peak});
  return out;
}

double model_allan_deviation(const ImuModel& m, bool gyro, int axis, double tau) {
  const TriadModel& t = gyro ? m.gyro : m.accel;
  double v = allan_variance_white(t.noise_density[axis], tau) +
             allan_variance_quantization(t.lsb[axis], m.rate_hz, tau) +
             allan_variance_random_walk(t.bias_random_walk[axis], tau);
  for (const GaussMarkovTerm& g : bias_instability_terms(m, t.bias_instability))
    v += allan_variance_gauss_markov(g.sigma[axis], g.correlation_s, tau);
  return std::sqrt(v);
}

fusion::ProcessNoise<double> matching_process_noise(const ImuModel& m) {
  fusion::ProcessNoise<double> q;
  const double fs = m.rate_hz;
  auto white = [&](const TriadModel& t) -> Eigen::Vector3d {
    return (t.noise_density.cwiseAbs2() * fs + t.lsb.cwiseAbs2() / 12.0).eval();
  };
  auto bias = [&](const TriadModel& t) -> Eigen::Vector3d {
    Eigen::Vector3d k2 = t.bias_random_walk.cwiseAbs2();
    for (const GaussMarkovTerm& g : bias_instability_terms(m, t.bias_instability))
      k2 += 2.0 * g.sigma.cwiseAbs2() / g.correlation_s;
    return k2 / fs;
  };
  q.gyroscope_noise = white(m.gyro);
  q.accelerometer_noise = white(m.accel);
  q.gyroscope_bias_noise = bias(m.gyro);
  q.accelerometer_bias_noise = bias(m.accel);
  return q;
}

// ---- IMU -----------------------------------------------------------------------------------

ImuErrorModel::Triad ImuErrorModel::make_triad(const ImuModel& m, const TriadModel& t, Rng& rng) {
  Triad s;
  const double dt = 1.0 / m.rate_hz;
  s.M = Eigen::Matrix3d::Identity() + Eigen::Matrix3d(( t.scale_factor_ppm * 1e-6).asDiagonal()) + t.misalignment;
  s.fixed = t.bias;
  s.turn_on = t.turn_on_bias.cwiseProduct(rng.normal3());
  s.white_sigma = t.noise_density * std::sqrt(m.rate_hz);
  s.rw_step_sigma = t.bias_random_walk * std::sqrt(dt);
  for (const GaussMarkovTerm& g : bias_instability_terms(m, t.bias_instability)) {
    s.gm_a.push_back(std::exp(-dt / g.correlation_s));
    s.gm_drive.push_back(g.sigma * std::sqrt(-std::expm1(-2 * dt / g.correlation_s)));
    s.gm.push_back(g.sigma.cwiseProduct(rng.normal3()));  // stationary from the start
  }
  s.range = t.range;
  s.lsb = t.lsb;
  return s;
}

Eigen::Vector3d ImuErrorModel::Triad::bias() const {
  Eigen::Vector3d b = fixed + turn_on + rw;
  for (const Eigen::Vector3d& g : gm) b += g;
  return b;
}

Eigen::Vector3d ImuErrorModel::Triad::measure(const Eigen::Vector3d& x, Rng& rng) {
  Eigen::Vector3d y = M * x + bias();
  if (!white_sigma.isZero(0)) y += white_sigma.cwiseProduct(rng.normal3());
  y = saturate_quantise(y, range, lsb);
  for (std::size_t j = 0; j < gm.size(); ++j) gm[j] = gm_a[j] * gm[j] + gm_drive[j].cwiseProduct(rng.normal3());
  if (!rw_step_sigma.isZero(0)) rw += rw_step_sigma.cwiseProduct(rng.normal3());
  return y;
}

ImuErrorModel::ImuErrorModel(const ImuModel& m, std::uint64_t seed) : model_(m), rng_(seed) {
  gyro_ = make_triad(m, m.gyro, rng_);
  accel_ = make_triad(m, m.accel, rng_);
}

void ImuErrorModel::measure(const Eigen::Vector3d& f_true, const Eigen::Vector3d& w_true, Eigen::Vector3d& f_meas,
                            Eigen::Vector3d& w_meas) {
  w_meas = gyro_.measure(w_true, rng_);
  f_meas = accel_.measure(f_true, rng_);
}

// ---- Magnetometer --------------------------------------------------------------------------

void mag_disturbance(const MagModel& m, double t, Eigen::Vector3d& ned_ut, Eigen::Vector3d& body_ut) {
  ned_ut.setZero();
  body_ut.setZero();
  for (const MagDisturbance& d : m.disturbances)
    if (t >= d.start_s && t < d.end_s) (d.body_frame ? body_ut : ned_ut) += d.offset_ut;
}

Eigen::Vector3d MagErrorModel::measure(const Eigen::Vector3d& m_sensor_ut) {
  Eigen::Vector3d y = model_.soft_iron * m_sensor_ut + model_.hard_iron_ut;
  if (!model_.noise_ut.isZero(0)) y += model_.noise_ut.cwiseProduct(rng_.normal3());
  return saturate_quantise(y, model_.range_ut, model_.lsb_ut);
}

// ---- GNSS ----------------------------------------------------------------------------------

bool GnssModel::in_outage(double t) const {
  return std::any_of(outages.begin(), outages.end(), [&](const TimeSpan& s) { return s.contains(t); });
}

double GnssModel::sigma_scale(double t) const {
  double k = 1;
  for (const GnssDegradation& d : degraded)
    if (d.span.contains(t)) k *= d.sigma_scale;
  return k;
}

GnssErrorModel::GnssErrorModel(const GnssModel& m, std::uint64_t seed) : model_(m), rng_(seed) {}

GnssErrorModel::Errors GnssErrorModel::next(double t) {
  const GnssModel& m = model_;
  Errors e;
  const double k = m.sigma_scale(t);
  const Eigen::Vector3d sigma_p(m.horizontal_sigma_m, m.horizontal_sigma_m, m.vertical_sigma_m);
  const Eigen::Vector3d n_p = rng_.normal3();
  if (m.correlation_s > 0) {
    const double dt = 1.0 / m.rate_hz;
    const double a = std::exp(-dt / m.correlation_s);
    correlated_ = started_ ? Eigen::Vector3d(a * correlated_ + std::sqrt(-std::expm1(-2 * dt / m.correlation_s)) * n_p)
                           : n_p;  // stationary unit variance from the first fix
    started_ = true;
    e.position_ned = k * sigma_p.cwiseProduct(correlated_);
  } else {
    e.position_ned = k * sigma_p.cwiseProduct(n_p);
  }
  e.velocity_ned = k * m.velocity_sigma_m_s * rng_.normal3();
  if (m.outlier_probability > 0 && rng_.bernoulli(m.outlier_probability)) {
    const double mag = rng_.uniform(m.outlier_min_m, m.outlier_max_m);
    e.position_ned += mag * rng_.unit_vector();
    e.outlier = true;
  }
  auto reported = [&](double r, double sigma) { return (std::isnan(r) ? sigma : r) * m.reported_accuracy_factor * k; };
  e.h_acc_m = reported(m.reported_h_acc_m, m.horizontal_sigma_m);
  e.v_acc_m = reported(m.reported_v_acc_m, m.vertical_sigma_m);
  e.s_acc_m_s = reported(m.reported_s_acc_m_s, m.velocity_sigma_m_s);
  return e;
}

}  // namespace imunav::sim
