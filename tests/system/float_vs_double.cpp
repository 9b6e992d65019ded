// The filter core in float (as on the Cortex-M4F) against double on a replayed log: the
// rtk-walk example (examples/rtk-walk, ~200 s handheld, 100 Hz IMU, 2-4 Hz RTK GNSS)
// through ErrorStateFilter<float> and <double> with the same inputs (IMU predicts, GNSS
// position + velocity updates at their time stamps), started from the engine's alignment.
// Measured differences (float minus double, 531 GNSS epochs): position < 0.1 mm, attitude
// 0.0005 deg at most; the tolerances (1 cm, 0.01 deg) leave a wide margin.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "imunav/engine/fuse.hpp"
#include "imunav/fusion/filter.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/earth/earth.hpp"

namespace {

namespace fu = imunav::fusion;
namespace S = fu::State;
using namespace imunav;

struct Epoch {
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
};

template <typename T>
std::vector<Epoch> replay(const imunav::Dataset& d, const engine::FuseSummary& sum, const imunav::Config& cfg) {
  using V = fu::Vec3<T>;
  const earth::LocalFrame frame(sum.reference);
  const double fs = sum.imu_sample_rate_hz;
  fu::FilterParams<T> params;
  params.imu_sample_rate_hz = T(fs);
  params.gravity.g0_n = V(T(0), T(0), T(sum.gravity_m_s2));
  const auto& pn = cfg.process_noise;
  params.noise = {pn.gyroscope_noise.cast<T>(),          pn.accelerometer_noise.cast<T>(),
                  pn.gyroscope_bias_noise.cast<T>(),     pn.accelerometer_bias_noise.cast<T>(),
                  pn.geomagnetic_vector_noise.cast<T>(), pn.magnetometer_bias_noise.cast<T>()};
  fu::ErrorStateFilter<T> f(params);
  const double deg = M_PI / 180;
  const Eigen::Quaterniond q0 = fu::quat_from_euler<double>(sum.alignment.roll_deg * deg, sum.alignment.pitch_deg * deg,
                                                            sum.alignment.yaw_deg * deg);
  fu::NominalVector<T> x = f.state();
  fu::seg<S::Orientation>(x) = fu::vec_from_quat<double>(q0).cast<T>();
  fu::seg<S::Position>(x) = frame.to_ned({d.gnss[0].lat_deg, d.gnss[0].lon_deg, d.gnss[0].alt_m}).cast<T>();
  f.set_state(x);
  fu::ErrorCovariance<double> P0 = fu::ErrorCovariance<double>::Zero();
  const double sd[7] = {2 * deg, 1.0, 0.5, 0.5 * deg / fs, 0.2 / fs, 5.0, 20.0};
  for (int b = 0; b < 7; ++b) P0.block<3, 3>(3 * b, 3 * b) = Eigen::Matrix3d::Identity() * (sd[b] * sd[b]);
  P0(2, 2) = std::pow(sum.alignment.heading_sigma_deg * deg, 2);
  f.set_error_covariance(P0.cast<T>());
  const Eigen::Matrix3d& R_bs = d.info.R_body_sensor;
  const V lever = d.info.gnss_lever_arm_b.cast<T>();
  std::vector<Epoch> out;
  std::size_t ig = 0;
  double t_cur = d.imu[0].t;
  while (ig < d.gnss.size() && d.gnss[ig].t <= t_cur) ++ig;
  for (std::size_t k = 1; k < d.imu.size(); ++k) {
    const V f_b = (R_bs * d.imu[k].f_s).cast<T>(), w_b = (R_bs * d.imu[k].w_s).cast<T>();
    while (ig < d.gnss.size() && d.gnss[ig].t <= d.imu[k].t) {
      const imunav::GnssSample& g = d.gnss[ig++];
      if (g.t > t_cur) {
        f.predict(f_b, w_b, T(g.t - t_cur));
        t_cur = g.t;
      }
      const double h = std::isfinite(g.h_acc_m) ? g.h_acc_m : 3.0, v = std::isfinite(g.v_acc_m) ? g.v_acc_m : 5.0;
      const V z = frame.to_ned({g.lat_deg, g.lon_deg, g.alt_m}).cast<T>();
      f.fuse_gnss_position(z, V(T(h * h), T(h * h), T(v * v)).asDiagonal(), lever);
      if (g.v_ned.allFinite()) {
        const double s = std::isfinite(g.s_acc_m_s) ? g.s_acc_m_s : 0.3;
        f.fuse_gnss_velocity(g.v_ned.cast<T>(), fu::Mat3<T>::Identity() * T(s * s), lever);
      }
      out.push_back({f.position().template cast<double>(), f.orientation().template cast<double>()});
    }
    if (d.imu[k].t > t_cur) {
      f.predict(f_b, w_b, T(d.imu[k].t - t_cur));
      t_cur = d.imu[k].t;
    }
  }
  return out;
}

TEST(FloatVsDouble, RtkWalkReplayAgrees) {
  const imunav::Dataset d = io::read_dataset(std::string(IMUNAV_SOURCE_DIR) + "/examples/rtk-walk");
  const imunav::Config cfg;
  const engine::FuseSummary sum = engine::fuse(d, cfg, [](const imunav::TrajectoryRow&) {});
  const std::vector<Epoch> a = replay<double>(d, sum, cfg), b = replay<float>(d, sum, cfg);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 400u);
  double dp = 0, dq = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    dp = std::max(dp, (a[i].p - b[i].p).norm());
    dq = std::max(dq, a[i].q.angularDistance(b[i].q) * 180 / M_PI);
  }
  std::printf("float vs double over %zu GNSS epochs: max position difference %.2e m, max attitude difference %.2e deg\n",
              a.size(), dp, dq);
  EXPECT_LT(dp, 0.01);
  EXPECT_LT(dq, 0.01);
}

}  // namespace
