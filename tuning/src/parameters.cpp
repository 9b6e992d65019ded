// The tunable parameters: their table, how a parameter is read from and written into a
// configuration (one value per key: the geometric mean of a process noise's three axes), the
// optimiser's coordinate u, and the default choice for a set of datasets.
#include "parameters.hpp"

#include <cmath>
#include <stdexcept>

namespace imunav::tuning {
namespace {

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
  if (key == "gnss.velocity_lag_s") return &c.gnss.velocity_lag_s;
  if (key == "zupt.velocity_noise_m_s") return &c.zupt.velocity_noise_m_s;
  if (key == "zupt.rate_noise_rad_s") return &c.zupt.rate_noise_rad_s;
  if (key == "vehicle.lateral_noise_m_s") return &c.vehicle.lateral_noise_m_s;
  if (key == "vehicle.vertical_noise_m_s") return &c.vehicle.vertical_noise_m_s;
  if (key == "walking.speed_noise_m_s") return &c.walking.speed_noise_m_s;
  if (key == "walking.lateral_noise_m_s") return &c.walking.lateral_noise_m_s;
  if (key == "walking.vertical_noise_m_s") return &c.walking.vertical_noise_m_s;
  if (key == "imu.scale_sigma_gyro") return &c.imu.scale_sigma_gyro;
  if (key == "imu.scale_sigma_accel") return &c.imu.scale_sigma_accel;
  if (key == "imu.scale_noise_gyro") return &c.imu.scale_noise_gyro;
  if (key == "imu.scale_noise_accel") return &c.imu.scale_noise_accel;
  return nullptr;
}

bool all_report(const std::vector<imunav::Dataset>& data, double imunav::GnssSample::*field) {
  bool any = false;
  for (const auto& d : data)
    for (const auto& g : d.gnss) {
      if (!std::isfinite(g.*field)) return false;
      any = true;
    }
  return any;
}

}  // namespace

namespace detail {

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

}  // namespace detail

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
      {"gnss.velocity_lag_s", "s", -1.0, 1.0, 0.1},
      // The motion aids' pseudo-measurement noises (configs/README.md): from nearly exact to
      // meaningless (a lateral 1-sigma of 10 m/s constrains nothing in a car).
      {"zupt.velocity_noise_m_s", "m/s", 1e-4, 1.0},
      {"zupt.rate_noise_rad_s", "rad/s", 1e-5, 0.1},
      {"vehicle.lateral_noise_m_s", "m/s", 1e-3, 10.0},
      {"vehicle.vertical_noise_m_s", "m/s", 1e-3, 10.0},
      {"walking.speed_noise_m_s", "m/s", 1e-3, 10.0},
      {"walking.lateral_noise_m_s", "m/s", 1e-3, 10.0},
      {"walking.vertical_noise_m_s", "m/s", 1e-3, 10.0},
      // The scale-factor states (imu.scale_factor_states): their prior, from a navigation-grade
      // 10 ppm to 5 %, and their random walk per IMU sample (1e-8 at 100 Hz: 0.8 % a minute).
      {"imu.scale_sigma_gyro", "-", 1e-5, 0.05},
      {"imu.scale_sigma_accel", "-", 1e-5, 0.05},
      {"imu.scale_noise_gyro", "-", 1e-22, 1e-8},
      {"imu.scale_noise_accel", "-", 1e-22, 1e-8},
  };
  return t;
}

std::string tunable_key(const std::string& name) {
  std::string names;
  std::vector<std::string> leaf_matches;
  for (const auto& t : tunable_parameters()) {
    if (name == t.key) return t.key;
    if (name == t.key.substr(t.key.find('.') + 1)) leaf_matches.push_back(t.key);
    names += (names.empty() ? "" : ", ") + t.key;
  }
  if (leaf_matches.size() == 1) return leaf_matches[0];
  if (leaf_matches.size() > 1)  // e.g. lateral_noise_m_s: vehicle. or walking.
    throw std::invalid_argument("tunable parameter '" + name + "' is ambiguous: give " + leaf_matches[0] + " or " +
                                leaf_matches[1]);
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
  // The motion aids the base configuration switches on (vehicle and walking bring the ZUPT).
  const bool walking = base.walking.enabled, vehicle = base.vehicle.enabled;
  if (base.zupt.enabled || walking || vehicle) {
    k.push_back("zupt.velocity_noise_m_s");
    if (base.zupt.zaru) k.push_back("zupt.rate_noise_rad_s");
  }
  if (vehicle) {
    k.push_back("vehicle.lateral_noise_m_s");
    k.push_back("vehicle.vertical_noise_m_s");
  }
  if (walking) {
    k.push_back("walking.speed_noise_m_s");
    k.push_back("walking.lateral_noise_m_s");
    k.push_back("walking.vertical_noise_m_s");
  }
  // The scale-factor states' random walks, not their priors: a recording holds one draw of the
  // scale errors, not their spread over parts (tuned on a simulated consumer drive, the gyro prior
  // went 1 % -> 0.04 % against a 1 % truth and the held-out seed got worse); --params has them.
  if (base.imu.scale_factor_states) {
    k.push_back("imu.scale_noise_gyro");
    k.push_back("imu.scale_noise_accel");
  }
  return k;
}

}  // namespace imunav::tuning
