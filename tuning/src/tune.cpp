#include "imunav/tuning/tune.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>

#include "imunav/engine/fuse.hpp"
#include "imunav/fusion/rotation.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/earth/earth.hpp"

namespace imunav::tuning {
namespace {

using nlohmann::json;
constexpr double kRadToDeg = 180.0 / M_PI;

// ---- Parameters -------------------------------------------------------------------------------

Eigen::Vector3d* vector_param(imunav::Config& c, const std::string& key) {
  imunav::ProcessNoiseConfig& p = c.process_noise;
  if (key == "process_noise.gyroscope_noise") return &p.gyroscope_noise;
  if (key == "process_noise.accelerometer_noise") return &p.accelerometer_noise;
  if (key == "process_noise.gyroscope_bias_noise") return &p.gyroscope_bias_noise;
  if (key == "process_noise.accelerometer_bias_noise") return &p.accelerometer_bias_noise;
  if (key == "process_noise.geomagnetic_vector_noise") return &p.geomagnetic_vector_noise;
  if (key == "process_noise.magnetometer_bias_noise") return &p.magnetometer_bias_noise;
  return nullptr;
}

double* scalar_param(imunav::Config& c, const std::string& key) {
  if (key == "gnss.position_noise_scale") return &c.gnss.position_noise_scale;
  if (key == "gnss.velocity_noise_scale") return &c.gnss.velocity_noise_scale;
  if (key == "gnss.default_h_acc_m") return &c.gnss.default_h_acc_m;
  if (key == "gnss.default_v_acc_m") return &c.gnss.default_v_acc_m;
  if (key == "gnss.default_s_acc_m_s") return &c.gnss.default_s_acc_m_s;
  if (key == "mag.noise_ut") return &c.mag.noise_ut;
  if (key == "gnss.time_offset_s") return &c.gnss.time_offset_s;
  return nullptr;
}

const TunableInfo& info(const std::string& key) {
  for (const auto& t : tunable_parameters())
    if (t.key == key) return t;
  throw std::invalid_argument("not a tunable parameter: " + key);
}

// The optimiser's coordinate u of a parameter value, and back (header: ln, or linear).
double u_of_value(const std::string& key, double v) {
  const TunableInfo& p = info(key);
  return p.linear_unit > 0 ? v / p.linear_unit : std::log(v);
}
double value_of_u(const std::string& key, double u) {
  const TunableInfo& p = info(key);
  return p.linear_unit > 0 ? u * p.linear_unit : std::exp(u);
}

// ---- Parallel runs ----------------------------------------------------------------------------

// Runs f(0) .. f(n-1) on up to `threads` threads; rethrows the first exception.
template <class F>
void parallel_for(std::size_t n, int threads, F&& f) {
  const std::size_t nt = std::min<std::size_t>(n, static_cast<std::size_t>(std::max(1, threads)));
  if (nt <= 1) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex m;
  std::vector<std::thread> pool;
  for (std::size_t t = 0; t < nt; ++t)
    pool.emplace_back([&] {
      for (std::size_t i; (i = next++) < n;) {
        try {
          f(i);
        } catch (...) {
          std::lock_guard<std::mutex> lock(m);
          if (!error) error = std::current_exception();
        }
      }
    });
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

// ---- Truth residuals ----------------------------------------------------------------------------

// The truth epochs inside the IMU time span and what they carry: a fixed residual layout.
struct TruthLayout {
  std::vector<std::size_t> epochs;  // indices into data.truth
  std::vector<Eigen::Vector3d> p;   // truth positions, NED about the first truth sample
  bool velocity = false, attitude = false;
  int per_epoch = 3;
  std::unique_ptr<earth::LocalFrame> frame;
  std::size_t residuals() const { return epochs.size() * static_cast<std::size_t>(per_epoch); }
};

TruthLayout truth_layout(const imunav::Dataset& d) {
  TruthLayout L;
  if (d.truth.empty() || d.imu.size() < 2) return L;
  L.frame = std::make_unique<earth::LocalFrame>(
      earth::Geodetic{d.truth.front().lat_deg, d.truth.front().lon_deg, d.truth.front().alt_m});
  const double t0 = d.imu.front().t, t1 = d.imu.back().t;
  for (std::size_t i = 0; i < d.truth.size(); ++i) {
    const imunav::TruthSample& s = d.truth[i];
    if (s.t < t0 || s.t > t1) continue;
    L.epochs.push_back(i);
    L.p.push_back(L.frame->to_ned({s.lat_deg, s.lon_deg, s.alt_m}));
    L.velocity = L.velocity || s.v_ned.allFinite();
    L.attitude = L.attitude || s.q_nb.allFinite();
  }
  L.per_epoch = 3 + (L.velocity ? 3 : 0) + (L.attitude ? 3 : 0);
  return L;
}

struct Weights {
  double p = 1, v = 1, a = 1;
};

// Runs the filter and writes the weighted per-epoch residuals (layout L) to r. False if the run
// produced non-finite values.
bool truth_residuals(const imunav::Dataset& d, const imunav::Config& cfg, const TruthLayout& L, const Weights& w, double* r) {
  std::vector<imunav::TrajectoryRow> rows;
  rows.reserve(d.imu.size() + 1);
  imunav::Config run = cfg;
  run.output.rate_hz = 0;  // every IMU sample: interpolated at the truth epochs
  engine::fuse(d, run, [&](const imunav::TrajectoryRow& row) { rows.push_back(row); });
  if (!std::is_sorted(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.t < b.t; }))
    std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.t < b.t; });
  const int k = L.per_epoch;
  std::size_t i = 0;
  for (std::size_t j = 0; j < L.epochs.size(); ++j) {
    const imunav::TruthSample& ref = d.truth[L.epochs[j]];
    double* o = r + j * static_cast<std::size_t>(k);
    while (i + 1 < rows.size() && rows[i + 1].t < ref.t) ++i;
    if (rows.empty()) return false;
    const imunav::TrajectoryRow& a = rows[i];
    const imunav::TrajectoryRow& b = rows[std::min(i + 1, rows.size() - 1)];
    const double u = b.t > a.t ? std::clamp((ref.t - a.t) / (b.t - a.t), 0.0, 1.0) : 0.0;
    const Eigen::Vector3d pa = L.frame->to_ned({a.lat, a.lon, a.alt});
    const Eigen::Vector3d pb = L.frame->to_ned({b.lat, b.lon, b.alt});
    const Eigen::Vector3d e = pa + u * (pb - pa) - L.p[j];
    for (int c = 0; c < 3; ++c) o[c] = w.p * e[c];
    int at = 3;
    if (L.velocity) {
      const Eigen::Vector3d ev =
          ref.v_ned.allFinite() ? Eigen::Vector3d(a.v_ned + u * (b.v_ned - a.v_ned) - ref.v_ned) : Eigen::Vector3d::Zero();
      for (int c = 0; c < 3; ++c) o[at + c] = w.v * ev[c];
      at += 3;
    }
    if (L.attitude) {
      Eigen::Vector3d ea = Eigen::Vector3d::Zero();
      if (ref.q_nb.allFinite()) {
        const Eigen::Quaterniond qa = fusion::quat_from_vec<double>(a.q_nb), qb = fusion::quat_from_vec<double>(b.q_nb);
        const Eigen::Quaterniond qr = fusion::quat_from_vec<double>(ref.q_nb).normalized();
        ea = fusion::boxminus<double>(qa.slerp(u, qb), qr) * kRadToDeg;
      }
      for (int c = 0; c < 3; ++c) o[at + c] = w.a * ea[c];
    }
  }
  for (std::size_t j = 0; j < L.residuals(); ++j)
    if (!std::isfinite(r[j])) return false;
  return true;
}

double nll_of(const engine::FuseSummary& s, std::size_t* updates) {
  if (updates) *updates = s.gnss_position.fused + s.gnss_velocity.fused + s.mag.fused;
  return s.gnss_position.nll_sum + s.gnss_velocity.nll_sum + s.mag.nll_sum;
}

// ---- The problem: datasets, parameters, evaluations -------------------------------------------

struct Tuner {
  const std::vector<imunav::Dataset>& data;
  std::vector<imunav::Config> bases;  // per dataset: the tuning configuration (gates off, heading frozen)
  std::vector<std::string> keys;
  std::vector<double> lo, hi;  // bounds of u = ln(value)
  TuneOptions opt;
  Weights w;
  std::vector<TruthLayout> layouts;
  std::atomic<std::size_t> runs{0};
  int threads = 1;
  std::vector<double> u0;      // the start: centre of the prior
  std::vector<double> sigma_u; // prior standard deviation in u (infinite: no prior)
  std::vector<double> data_scale;  // truth mode, per dataset: sqrt(m_d / sum r0^2) (see tune.hpp)

  imunav::Config config_at(const double* u, std::size_t d) const {
    imunav::Config c = bases[d];
    for (std::size_t i = 0; i < keys.size(); ++i) set_parameter(c, keys[i], value_of_u(keys[i], u[i]));
    return c;
  }
  std::size_t n() const { return keys.size(); }
  bool has_prior() const { return !sigma_u.empty() && std::isfinite(sigma_u[0]); }
  // The prior's term: truth mode 0.5 sum z^2 (Ceres' convention), truth-free sum z^2 (-2 ln p,
  // like the NLL), z = (u - u0) / sigma_u; with the gradient in u when grad is given.
  double prior(const double* u, double* grad = nullptr) const {
    const double k = opt.truth_free ? 1.0 : 0.5;
    double c = 0;
    for (std::size_t i = 0; i < n(); ++i) {
      const double z = has_prior() ? (u[i] - u0[i]) / sigma_u[i] : 0.0;
      c += k * z * z;
      if (grad) grad[i] = has_prior() ? 2 * k * z / sigma_u[i] : 0.0;
    }
    return c;
  }

  // Truth-free: the NLL of every dataset at u and (with grad) the central-difference gradient of
  // their sum; all (2n + 1) x datasets runs in parallel.
  bool nll(const double* u, double* total, double* grad, std::vector<double>* per_dataset = nullptr,
           std::vector<std::size_t>* updates = nullptr) {
    const std::size_t D = data.size(), P = grad ? 2 * n() + 1 : 1;
    std::vector<double> v(D * P, NAN);
    std::vector<std::size_t> up(D * P, 0);
    parallel_for(D * P, threads, [&](std::size_t idx) {
      const std::size_t d = idx / P, p = idx % P;
      std::vector<double> x(u, u + n());
      if (p > 0) x[(p - 1) / 2] += ((p - 1) % 2 == 0 ? 1.0 : -1.0) * opt.log_step;
      ++runs;
      v[idx] = negative_log_likelihood(data[d], config_at(x.data(), d), &up[idx]);
    });
    *total = 0;
    for (std::size_t d = 0; d < D; ++d) *total += v[d * P];
    if (per_dataset) {
      per_dataset->resize(D);
      for (std::size_t d = 0; d < D; ++d) (*per_dataset)[d] = v[d * P];
    }
    if (updates) {
      updates->resize(D);
      for (std::size_t d = 0; d < D; ++d) (*updates)[d] = up[d * P];
    }
    if (!std::isfinite(*total)) return false;
    if (grad) {
      for (std::size_t i = 0; i < n(); ++i) {
        double g = 0;
        for (std::size_t d = 0; d < D; ++d) {
          const double fp = v[d * P + 1 + 2 * i], fm = v[d * P + 2 + 2 * i], f0 = v[d * P];
          if (std::isfinite(fp) && std::isfinite(fm)) g += (fp - fm) / (2 * opt.log_step);
          else if (std::isfinite(fp)) g += (fp - f0) / opt.log_step;
          else if (std::isfinite(fm)) g += (f0 - fm) / opt.log_step;
          else return false;
        }
        grad[i] = g;
      }
    }
    return true;
  }

  // Truth: residuals of dataset d at u and (with J, row-major residuals x n) their Jacobian.
  bool truth(std::size_t d, const double* u, double* r, double* J, int inner_threads) {
    const TruthLayout& L = layouts[d];
    const std::size_t m = L.residuals(), P = J ? 2 * n() + 1 : 1;
    std::vector<std::vector<double>> res(P, std::vector<double>(m));
    std::vector<char> ok(P, 0);
    parallel_for(P, inner_threads, [&](std::size_t p) {
      std::vector<double> x(u, u + n());
      if (p > 0) x[(p - 1) / 2] += ((p - 1) % 2 == 0 ? 1.0 : -1.0) * opt.log_step;
      ++runs;
      ok[p] = truth_residuals(data[d], config_at(x.data(), d), L, w, res[p].data());
    });
    if (!ok[0]) return false;
    std::copy(res[0].begin(), res[0].end(), r);
    if (J) {
      for (std::size_t i = 0; i < n(); ++i) {
        const bool okp = ok[1 + 2 * i], okm = ok[2 + 2 * i];
        if (!okp && !okm) return false;
        const double h = okp && okm ? 2 * opt.log_step : opt.log_step;
        const std::vector<double>& a = okp ? res[1 + 2 * i] : res[0];
        const std::vector<double>& b = okm ? res[2 + 2 * i] : res[0];
        for (std::size_t k = 0; k < m; ++k) J[k * n() + i] = (a[k] - b[k]) / h;
      }
    }
    return true;
  }
};

// One dataset's residual block (truth mode).
class TruthCost : public ceres::CostFunction {
 public:
  TruthCost(Tuner& t, std::size_t d, int inner_threads) : t_(t), d_(d), inner_(inner_threads) {
    set_num_residuals(static_cast<int>(t.layouts[d].residuals()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(t.n()));
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    double* J = jacobians && jacobians[0] ? jacobians[0] : nullptr;
    try {
      if (!t_.truth(d_, params[0], residuals, J, inner_)) return false;
    } catch (const std::exception&) {
      return false;
    }
    const double s = t_.data_scale[d_];
    const std::size_t m = t_.layouts[d_].residuals();
    for (std::size_t k = 0; k < m; ++k) residuals[k] *= s;
    if (J)
      for (std::size_t k = 0; k < m * t_.n(); ++k) J[k] *= s;
    return true;
  }

 private:
  Tuner& t_;
  std::size_t d_;
  int inner_;
};

// Truth-free: the NLL in z, u = c + h tanh(z / h) (see u_of).
class NllFunction : public ceres::FirstOrderFunction {
 public:
  explicit NllFunction(Tuner& t) : t_(t) {}
  int NumParameters() const override { return static_cast<int>(t_.n()); }
  bool Evaluate(const double* z, double* cost, double* gradient) const override {
    const std::size_t n = t_.n();
    std::vector<double> u(n), g(n);
    for (std::size_t i = 0; i < n; ++i) u[i] = u_of(i, z[i]);
    try {
      if (!t_.nll(u.data(), cost, gradient ? g.data() : nullptr)) return false;
    } catch (const std::exception&) {
      return false;
    }
    std::vector<double> gp(n);
    *cost += t_.prior(u.data(), gp.data());
    if (gradient)
      for (std::size_t i = 0; i < n; ++i) gradient[i] = (g[i] + gp[i]) * (1 - std::pow(std::tanh(z[i] / half(i)), 2));
    return true;
  }
  double centre(std::size_t i) const { return 0.5 * (t_.lo[i] + t_.hi[i]); }
  double half(std::size_t i) const { return 0.5 * (t_.hi[i] - t_.lo[i]); }
  // u = c + h tanh(z / h): du/dz = 1 at the centre, so a step in z is a step in ln(value) there
  // (Ceres' first line-search step is at most 1 in the steepest coordinate: a factor e).
  double u_of(std::size_t i, double z) const { return centre(i) + half(i) * std::tanh(z / half(i)); }
  double z_of(std::size_t i, double u) const {
    // Keep the start strictly inside (atanh(+-1) is infinite).
    const double s = std::clamp((u - centre(i)) / half(i), -0.999999, 0.999999);
    return half(i) * std::atanh(s);
  }

 private:
  Tuner& t_;
};

// Progress: iteration, cost, parameter values.
class Progress : public ceres::IterationCallback {
 public:
  Progress(const TuneOptions& o, std::function<std::vector<double>()> values) : o_(o), values_(std::move(values)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (o_.on_iteration) {
      TuneIteration it;
      it.iteration = s.iteration;
      it.cost = s.cost;
      it.successful = s.step_is_successful || s.iteration == 0;
      it.values = values_();
      o_.on_iteration(it);
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const TuneOptions& o_;
  std::function<std::vector<double>()> values_;
};

bool all_report(const std::vector<imunav::Dataset>& data, double imunav::GnssSample::*field) {
  bool any = false;
  for (const auto& d : data)
    for (const auto& g : d.gnss) {
      if (!std::isfinite(g.*field)) return false;
      any = true;
    }
  return any;
}

// The initial heading each dataset gets with configuration c, frozen into it (heading_source
// fixed): the GNSS in-motion alignment is a discrete decision (which fix completes it) that
// depends on the noises, and would make the cost jump. Returns the headings (NaN: never known).
std::vector<double> freeze_headings(const std::vector<imunav::Dataset>& data, const imunav::Config& c, int threads,
                                    std::vector<imunav::Config>& out) {
  out.assign(data.size(), c);
  std::vector<double> yaw(data.size(), NAN);
  parallel_for(data.size(), threads, [&](std::size_t d) {
    imunav::Config x = c;
    x.output.rate_hz = 1e-3;
    x.smoother.enabled = false;
    const engine::FuseSummary s = engine::fuse(data[d], x, [](const imunav::TrajectoryRow&) {});
    if (!s.alignment.heading_known) return;
    yaw[d] = std::remainder(s.alignment.yaw_deg, 360.0);
    out[d].init.heading_source = "fixed";
    out[d].init.heading_deg = yaw[d];
    out[d].init.sigma_yaw_deg = std::max(s.alignment.heading_sigma_deg, 0.1);
  });
  return yaw;
}

json value_json(const Eigen::Vector3d& v) {
  if (v[0] == v[1] && v[1] == v[2]) return v[0];
  return json::array({v[0], v[1], v[2]});
}

}  // namespace

const std::vector<TunableInfo>& tunable_parameters() {
  static const std::vector<TunableInfo> t = {
      {"process_noise.gyroscope_noise", "(rad/s)^2", 1e-14, 1.0},
      {"process_noise.accelerometer_noise", "(m/s^2)^2", 1e-12, 100.0},
      {"process_noise.gyroscope_bias_noise", "(rad/s)^2", 1e-24, 1e-4},
      {"process_noise.accelerometer_bias_noise", "(m/s^2)^2", 1e-22, 1e-1},
      {"process_noise.geomagnetic_vector_noise", "uT^2", 1e-14, 10.0},
      {"process_noise.magnetometer_bias_noise", "uT^2", 1e-14, 10.0},
      {"gnss.position_noise_scale", "-", 0.01, 100.0},
      {"gnss.velocity_noise_scale", "-", 0.01, 100.0},
      {"gnss.default_h_acc_m", "m", 1e-3, 100.0},
      {"gnss.default_v_acc_m", "m", 1e-3, 100.0},
      {"gnss.default_s_acc_m_s", "m/s", 1e-4, 10.0},
      {"mag.noise_ut", "uT", 1e-3, 100.0},
      {"gnss.time_offset_s", "s", -1.0, 1.0, 0.1},
  };
  return t;
}

std::string tunable_key(const std::string& name) {
  std::string names;
  for (const auto& t : tunable_parameters()) {
    const std::string leaf = t.key.substr(t.key.find('.') + 1);
    if (name == t.key || name == leaf) return t.key;
    names += (names.empty() ? "" : ", ") + t.key;
  }
  throw std::invalid_argument("unknown tunable parameter '" + name + "' (tunable: " + names + ")");
}

double get_parameter(const imunav::Config& c0, const std::string& key) {
  imunav::Config c = c0;
  if (Eigen::Vector3d* v = vector_param(c, key)) {
    if (v->minCoeff() <= 0) return v->mean();
    return std::cbrt(v->prod());
  }
  if (double* s = scalar_param(c, key)) return *s;
  throw std::invalid_argument("not a tunable parameter: " + key);
}

void set_parameter(imunav::Config& c, const std::string& key, double value) {
  if (Eigen::Vector3d* v = vector_param(c, key)) {
    if (v->minCoeff() <= 0) v->setConstant(value);
    else *v *= value / std::cbrt(v->prod());
    return;
  }
  if (double* s = scalar_param(c, key)) {
    *s = value;
    return;
  }
  throw std::invalid_argument("not a tunable parameter: " + key);
}

std::vector<std::string> default_tune_parameters(const std::vector<imunav::Dataset>& data, const imunav::Config& base) {
  bool mag = false, gnss = false, vel = false;
  for (const auto& d : data) {
    mag = mag || (!d.mag.empty() && base.mag.enabled);
    gnss = gnss || (!d.gnss.empty() && base.gnss.enabled);
    for (const auto& g : d.gnss) vel = vel || (g.v_ned.allFinite() && base.gnss.use_velocity && base.gnss.enabled);
  }
  std::vector<std::string> k = {"process_noise.gyroscope_noise", "process_noise.accelerometer_noise",
                                "process_noise.gyroscope_bias_noise", "process_noise.accelerometer_bias_noise"};
  if (mag) {
    k.push_back("process_noise.geomagnetic_vector_noise");
    k.push_back("process_noise.magnetometer_bias_noise");
  }
  if (gnss) {
    if (all_report(data, &imunav::GnssSample::h_acc_m) && all_report(data, &imunav::GnssSample::v_acc_m)) {
      k.push_back("gnss.position_noise_scale");
    } else {
      k.push_back("gnss.default_h_acc_m");
      k.push_back("gnss.default_v_acc_m");
    }
    if (vel) k.push_back(all_report(data, &imunav::GnssSample::s_acc_m_s) ? "gnss.velocity_noise_scale" : "gnss.default_s_acc_m_s");
  }
  if (mag) k.push_back("mag.noise_ut");
  return k;
}

imunav::Config tuning_config(const imunav::Config& c) {
  imunav::Config t = c;
  t.gnss.gate_probability = 1.0;
  t.mag.gate_probability = 1.0;
  t.gnss.reset_after_gated = 0;
  return t;
}

double negative_log_likelihood(const imunav::Dataset& data, const imunav::Config& config, std::size_t* updates) {
  imunav::Config c = tuning_config(config);
  c.output.rate_hz = 1e-3;  // the rows are not needed
  c.smoother.enabled = false;  // the innovations are those of the forward filter
  const engine::FuseSummary s = engine::fuse(data, c, [](const imunav::TrajectoryRow&) {});
  return nll_of(s, updates);
}

analysis::ErrorStats truth_errors(const imunav::Dataset& data, const imunav::Config& config) {
  std::vector<imunav::TrajectoryRow> rows;
  imunav::Config c = config;
  c.output.rate_hz = 0;
  engine::fuse(data, c, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
  return analysis::evaluate(rows, data.truth);
}

TuneResult tune(const std::vector<imunav::Dataset>& data, const imunav::Config& base_in, const TuneOptions& opt) {
  const auto wall = std::chrono::steady_clock::now();
  if (data.empty()) throw std::invalid_argument("tune: no datasets");
  if (!(opt.log_step > 0)) throw std::invalid_argument("tune: log_step must be > 0");
  if (!(opt.prior_decades >= 0)) throw std::invalid_argument("tune: prior_decades must be >= 0");
  if (!(opt.error_correlation_s > 0)) throw std::invalid_argument("tune: error_correlation_s must be > 0");
  if (opt.max_iterations < 1) throw std::invalid_argument("tune: max_iterations must be >= 1");
  TuneResult res;
  res.cost_kind = opt.truth_free ? "nll" : "truth";

  Tuner t{data, {}, {}, {}, {}, opt, {opt.position_weight, opt.velocity_weight, opt.attitude_weight}, {}, {}, 1, {}, {}, {}};
  for (const std::string& p : opt.params.empty() ? default_tune_parameters(data, base_in) : opt.params) {
    const std::string key = tunable_key(p);
    if (std::find(t.keys.begin(), t.keys.end(), key) != t.keys.end())
      throw std::invalid_argument("tune: parameter " + key + " given twice");
    t.keys.push_back(key);
  }
  if (t.keys.empty()) throw std::invalid_argument("tune: nothing to tune");
  const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  t.threads = opt.threads > 0 ? opt.threads : hw;

  std::vector<double> u(t.n());
  for (std::size_t i = 0; i < t.n(); ++i) {
    const TunableInfo& inf = info(t.keys[i]);
    TunedParameter tp;
    tp.key = inf.key;
    tp.unit = inf.unit;
    tp.lower = inf.lower;
    tp.upper = inf.upper;
    tp.start = get_parameter(base_in, inf.key);
    if (!(tp.start > 0) && inf.linear_unit == 0) tp.start = std::sqrt(inf.lower * inf.upper);
    const double s = std::clamp(tp.start, inf.lower, inf.upper);
    if (s != tp.start) res.warnings.push_back(inf.key + ": the start value is outside the bounds; clamped");
    u[i] = u_of_value(inf.key, s);
    t.lo.push_back(u_of_value(inf.key, inf.lower));
    t.hi.push_back(u_of_value(inf.key, inf.upper));
    res.params.push_back(tp);
  }
  t.u0 = u;
  t.sigma_u.assign(t.n(), opt.prior_decades > 0 ? opt.prior_decades * std::log(10.0) : INFINITY);
  auto values_of = [&](const std::vector<double>& uu) {
    std::vector<double> v(uu.size());
    for (std::size_t i = 0; i < uu.size(); ++i) v[i] = value_of_u(t.keys[i], uu[i]);
    return v;
  };
  auto config_of = [&](const std::vector<double>& uu) {
    imunav::Config c = base_in;
    for (std::size_t i = 0; i < t.n(); ++i) set_parameter(c, t.keys[i], value_of_u(t.keys[i], uu[i]));
    return c;
  };
  res.datasets.resize(data.size());
  for (std::size_t d = 0; d < data.size(); ++d) {
    res.datasets[d].name = data[d].info.name.empty() ? data[d].dir : data[d].info.name;
    res.datasets[d].has_truth = !data[d].truth.empty();
    if (!opt.truth_free) {
      t.layouts.push_back(truth_layout(data[d]));
      if (t.layouts.back().epochs.empty())
        throw std::invalid_argument("tune: " + res.datasets[d].name +
                                    " has no truth.csv epochs inside its IMU time span (use truth-free tuning)");
      res.datasets[d].updates = t.layouts.back().residuals();
    }
  }
  t.data_scale.assign(data.size(), 1.0);

  // The cost of every dataset at uu with the current frozen headings.
  auto costs = [&](const std::vector<double>& uu, std::vector<double>& per, std::vector<std::size_t>* updates) {
    if (opt.truth_free) {
      double total = 0;
      if (!t.nll(uu.data(), &total, nullptr, &per, updates))
        throw std::runtime_error("tune: the negative log-likelihood is not finite");
      return total;
    }
    per.resize(data.size());
    double total = 0;
    for (std::size_t d = 0; d < data.size(); ++d) {
      std::vector<double> r(t.layouts[d].residuals());
      if (!t.truth(d, uu.data(), r.data(), nullptr, 1))
        throw std::runtime_error("tune: the filter output is not finite for " + res.datasets[d].name);
      double s2 = 0;
      for (double x : r) s2 += x * x;
      per[d] = 0.5 * s2;
      total += per[d];
    }
    return total;
  };

  // One optimisation from uu (in place); returns the Ceres summary's iterations and message.
  auto optimise = [&](std::vector<double>& uu, int& iterations, std::string& message) {
    if (opt.truth_free) {
      NllFunction* f = new NllFunction(t);
      std::vector<double> z(t.n());
      for (std::size_t i = 0; i < t.n(); ++i) z[i] = f->z_of(i, uu[i]);
      ceres::GradientProblem problem(f);  // takes ownership
      ceres::GradientProblemSolver::Options o;
      o.line_search_direction_type = ceres::LBFGS;
      o.max_num_iterations = opt.max_iterations;
      o.function_tolerance = 1e-7;
      o.parameter_tolerance = 1e-6;
      o.logging_type = ceres::SILENT;
      o.update_state_every_iteration = true;
      Progress cb(opt, [&] {
        std::vector<double> v(t.n());
        for (std::size_t i = 0; i < t.n(); ++i) v[i] = value_of_u(t.keys[i], f->u_of(i, z[i]));
        return v;
      });
      o.callbacks.push_back(&cb);
      ceres::GradientProblemSolver::Summary summary;
      ceres::Solve(o, problem, z.data(), &summary);
      for (std::size_t i = 0; i < t.n(); ++i) uu[i] = f->u_of(i, z[i]);
      iterations += static_cast<int>(summary.iterations.size()) - 1;
      message = summary.message;
      return;
    }
    const int outer = std::min<int>(t.threads, static_cast<int>(data.size()));
    const int inner = std::max(1, t.threads / std::max(1, outer));
    ceres::Problem problem;  // owns the cost functions
    for (std::size_t d = 0; d < data.size(); ++d) problem.AddResidualBlock(new TruthCost(t, d, inner), nullptr, uu.data());
    if (t.has_prior()) {
      const auto n = static_cast<Eigen::Index>(t.n());
      const Eigen::MatrixXd A = Eigen::Map<const Eigen::VectorXd>(t.sigma_u.data(), n).cwiseInverse().asDiagonal();
      const Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXd>(t.u0.data(), n);
      problem.AddResidualBlock(new ceres::NormalPrior(A, b), nullptr, uu.data());  // 0.5 |A (u - u0)|^2
    }
    for (std::size_t i = 0; i < t.n(); ++i) {
      problem.SetParameterLowerBound(uu.data(), static_cast<int>(i), t.lo[i]);
      problem.SetParameterUpperBound(uu.data(), static_cast<int>(i), t.hi[i]);
    }
    ceres::Solver::Options o;
    o.linear_solver_type = ceres::DENSE_QR;
    o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    o.max_num_iterations = opt.max_iterations;
    o.num_threads = outer;
    o.function_tolerance = 1e-6;
    o.parameter_tolerance = 1e-5;
    o.gradient_tolerance = 1e-10;
    o.logging_type = ceres::SILENT;
    o.update_state_every_iteration = true;
    Progress cb(opt, [&] { return values_of(uu); });
    o.callbacks.push_back(&cb);
    ceres::Solver::Summary summary;
    ceres::Solve(o, &problem, &summary);
    iterations += static_cast<int>(summary.iterations.size()) - 1;
    message = summary.message;
  };

  // Round 1 with the headings the start values give; a second round when the tuned values move a
  // dataset's initial heading by more than half its sigma (at least 0.5 deg).
  std::vector<double> yaw = freeze_headings(data, tuning_config(base_in), t.threads, t.bases);
  std::vector<double> per0, per1;
  std::vector<std::size_t> up0, up1;
  res.cost_before = costs(u, per0, opt.truth_free ? &up0 : nullptr);
  if (!opt.truth_free)
    for (std::size_t d = 0; d < data.size(); ++d) {
      // m_d independent errors (tune.hpp): 0.5 sum (s r)^2 = m_d / 2 at the start.
      const TruthLayout& L = t.layouts[d];
      const double span = data[d].truth[L.epochs.back()].t - data[d].truth[L.epochs.front()].t;
      const double m = std::max(1.0, span / opt.error_correlation_s);
      if (per0[d] > 0) t.data_scale[d] = std::sqrt(m / (2 * per0[d]));
    }
  // The optimised objective: the (scaled) costs plus the prior.
  auto objective = [&](const std::vector<double>& uu, const std::vector<double>& per) {
    double o = t.prior(uu.data());
    for (std::size_t d = 0; d < per.size(); ++d) o += t.data_scale[d] * t.data_scale[d] * per[d];
    return o;
  };
  const double objective0 = objective(u, per0);
  double objective1 = objective0;
  const std::vector<double> u0 = u;
  for (int round = 0; round < 2; ++round) {
    const std::vector<double> u_round = u;
    optimise(u, res.iterations, res.termination);
    double before_round = objective0;
    if (round > 0) {  // the headings changed: the start of this round has another cost
      std::vector<double> per_round;
      costs(u_round, per_round, nullptr);
      before_round = objective(u_round, per_round);
    }
    double after = costs(u, per1, opt.truth_free ? &up1 : nullptr);
    objective1 = objective(u, per1);
    if (objective1 > before_round) {  // never worse than where the round started
      u = u_round;
      after = costs(u, per1, opt.truth_free ? &up1 : nullptr);
      objective1 = objective(u, per1);
    }
    res.cost_after = after;
    res.rounds = round + 1;
    if (round == 1) break;
    std::vector<imunav::Config> bases;
    const std::vector<double> yaw1 = freeze_headings(data, tuning_config(config_of(u)), t.threads, bases);
    bool moved = false;
    for (std::size_t d = 0; d < data.size(); ++d) {
      const double tol = std::max(0.5, 0.5 * t.bases[d].init.sigma_yaw_deg);
      if (std::isfinite(yaw[d]) != std::isfinite(yaw1[d]) ||
          (std::isfinite(yaw[d]) && std::abs(std::remainder(yaw1[d] - yaw[d], 360.0)) > tol))
        moved = true;
    }
    if (!moved) break;
    res.warnings.push_back("the tuned noises change the initial heading alignment: tuned again with the new headings");
    t.bases = bases;
    yaw = yaw1;
  }
  if (objective1 > objective0 && res.rounds == 1) {
    u = u0;
    res.cost_after = res.cost_before;
    per1 = per0;
    up1 = up0;
    res.warnings.push_back("tuning did not lower the cost; the start values are kept");
  }
  res.prior_cost = t.prior(u.data());
  res.prior_decades = opt.prior_decades;
  for (std::size_t d = 0; d < data.size(); ++d) {
    res.datasets[d].cost_before = per0[d];
    res.datasets[d].cost_after = per1[d];
    if (opt.truth_free) {
      res.datasets[d].updates = up1[d];
      if (res.rounds == 1 && up0[d] != up1[d])
        res.warnings.push_back(res.datasets[d].name + ": the number of fused updates changed during tuning (" +
                               std::to_string(up0[d]) + " -> " + std::to_string(up1[d]) +
                               "): the likelihoods are not strictly comparable");
    }
  }

  res.config = config_of(u);
  for (std::size_t i = 0; i < t.n(); ++i) {
    TunedParameter& p = res.params[i];
    p.value = value_of_u(t.keys[i], u[i]);
    p.at_bound = std::abs(u[i] - t.lo[i]) < 0.01 * (t.hi[i] - t.lo[i]) || std::abs(u[i] - t.hi[i]) < 0.01 * (t.hi[i] - t.lo[i]);
    if (p.at_bound) res.warnings.push_back(p.key + " ended at a bound of its range: it is not determined by these data");
  }
  // Errors against truth before and after, with the output configuration (gates, alignment as given).
  std::vector<std::size_t> with_truth;
  for (std::size_t d = 0; d < data.size(); ++d)
    if (!data[d].truth.empty()) with_truth.push_back(d);
  parallel_for(2 * with_truth.size(), t.threads, [&](std::size_t i) {
    const std::size_t d = with_truth[i / 2];
    if (i % 2 == 0) res.datasets[d].errors_before = truth_errors(data[d], base_in);
    else res.datasets[d].errors_after = truth_errors(data[d], res.config);
  });
  {
    imunav::Config c = base_in;
    c.output.rate_hz = 1e-3;
    c.smoother.enabled = false;
    res.imu_sample_rate_hz =
        c.imu_sample_rate_hz > 0 ? c.imu_sample_rate_hz : engine::fuse(data[0], c, [](const imunav::TrajectoryRow&) {}).imu_sample_rate_hz;
  }
  res.filter_runs = t.runs.load();
  res.run_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count();
  return res;
}

nlohmann::json identified_sensor_figures(const imunav::Config& c, double fs) {
  const imunav::ProcessNoiseConfig& p = c.process_noise;
  json j;
  j["imu_sample_rate_hz"] = fs;
  j["gyro_noise_density"] = value_json((p.gyroscope_noise / fs).cwiseSqrt());
  j["accel_noise_density"] = value_json((p.accelerometer_noise / fs).cwiseSqrt());
  j["gyro_bias_random_walk"] = value_json((p.gyroscope_bias_noise * fs).cwiseSqrt());
  j["accel_bias_random_walk"] = value_json((p.accelerometer_bias_noise * fs).cwiseSqrt());
  j["mag_noise_ut"] = c.mag.noise_ut;
  j["gnss_position_noise_scale"] = c.gnss.position_noise_scale;
  j["gnss_velocity_noise_scale"] = c.gnss.velocity_noise_scale;
  j["units"] = {{"gyro_noise_density", "rad/s/sqrt(Hz)"},
                {"accel_noise_density", "m/s^2/sqrt(Hz)"},
                {"gyro_bias_random_walk", "rad/s^2/sqrt(Hz)"},
                {"accel_bias_random_walk", "m/s^3/sqrt(Hz)"},
                {"mag_noise_ut", "uT"}};
  return j;
}

nlohmann::json tuned_config_json(const TuneResult& r) {
  json j = io::config_to_json(r.config);
  json rep;
  rep["identified"] = identified_sensor_figures(r.config, r.imu_sample_rate_hz);
  rep["cost"] = {{"kind", r.cost_kind},
                 {"meaning", r.cost_kind == "nll" ? "sum over datasets of ln det S + r^T S^-1 r over the fused updates (gates off)"
                                                  : "0.5 * sum of squared weighted per-epoch errors against truth.csv (gates off)"},
                 {"before", r.cost_before},
                 {"after", r.cost_after},
                 {"prior_decades", r.prior_decades},
                 {"prior_cost", r.prior_cost}};
  rep["iterations"] = r.iterations;
  rep["rounds"] = r.rounds;
  rep["filter_runs"] = r.filter_runs;
  rep["termination"] = r.termination;
  rep["run_time_s"] = r.run_time_s;
  json ps = json::array();
  for (const auto& p : r.params)
    ps.push_back({{"key", p.key}, {"unit", p.unit}, {"start", p.start}, {"value", p.value}, {"lower", p.lower},
                  {"upper", p.upper}, {"at_bound", p.at_bound}});
  rep["parameters"] = ps;
  json ds = json::array();
  for (const auto& d : r.datasets) {
    json x = {{"name", d.name}, {"cost_before", d.cost_before}, {"cost_after", d.cost_after},
              {r.cost_kind == "nll" ? "updates" : "residuals", d.updates}};
    if (d.has_truth) {
      x["errors_before"] = analysis::error_stats_to_json(d.errors_before);
      x["errors_after"] = analysis::error_stats_to_json(d.errors_after);
    }
    ds.push_back(x);
  }
  rep["datasets"] = ds;
  rep["warnings"] = r.warnings;
  j["tuning_report"] = rep;
  return j;
}

}  // namespace imunav::tuning
