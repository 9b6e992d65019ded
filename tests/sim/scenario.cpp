// Scenario files (sim/scenario.hpp): every shipped scenario passes the filter's exact-IMU
// strapdown check, the segments do what they say, the walking motion is exact, and bad files
// are errors that name the file and the key path.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "imunav/fusion/filter.hpp"
#include "imunav/base/error.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"

namespace {

namespace fs = std::filesystem;
using namespace imunav;
using namespace imunav::earth;
using namespace imunav::sim;
using imunav::fusion::boxminus;
using Eigen::Vector3d;

constexpr double kDeg = M_PI / 180.0;

const std::string kScenarioDir = std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios";

std::vector<std::string> scenario_files() {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(kScenarioDir))
    if (e.path().extension() == ".json") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

Scenario from_text(const std::string& text, const std::string& name = "drive.json") {
  const std::string source = kScenarioDir + "/" + name;  // relative preset paths resolve from there
  return scenario_from_json(nlohmann::json::parse(text), source, scenario_preset_dirs(source));
}

// ---- Every shipped scenario: the filter's exact-IMU strapdown check --------------------------

// ErrorStateFilter<double> started at the true state and only propagated with the exact IMU
// samples (body axes, no sensor errors) at the scenario's IMU rate, with the scenario's gravity,
// reproduces the motion to < 1 cm over the first 60 s (the whole scenario when shorter).
TEST(Scenario, EveryScenarioPassesTheExactImuCheck) {
  const std::vector<std::string> files = scenario_files();
  ASSERT_GE(files.size(), 4u);
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    const Scenario sc = load_scenario(file);
    const Trajectory full(sc.trajectory);
    const double t_end = std::min(60.0, full.duration());  // the first 60 s
    const imunav::fusion::Gravity<double> g = scenario_gravity(sc);
    const double fs = sc.imu.rate_hz;
    std::vector<double> stamps;
    for (long k = 1; k <= static_cast<long>(std::floor(t_end * fs + 1e-6)); ++k) stamps.push_back(k / fs);
    const std::vector<ImuTruthSample> imu = exact_imu(full, stamps, g);

    imunav::fusion::FilterParams<double> params;
    params.imu_sample_rate_hz = fs;
    params.gravity = g;
    imunav::fusion::ErrorStateFilter<double> filter(params);
    const TrajectoryPoint p0 = full.at(0);
    imunav::fusion::NominalVector<double> x = filter.state();
    namespace S = imunav::fusion::State;
    imunav::fusion::seg<S::Orientation>(x) = imunav::fusion::vec_from_quat<double>(p0.q_nb);
    imunav::fusion::seg<S::Position>(x) = p0.p_n;
    imunav::fusion::seg<S::Velocity>(x) = p0.v_n;
    ASSERT_TRUE(filter.set_state(x));
    double max_p = 0, max_v = 0, max_att = 0, t_prev = 0;
    for (const ImuTruthSample& s : imu) {
      ASSERT_TRUE(filter.predict(s.f_b, s.w_b, s.t - t_prev));
      t_prev = s.t;
      const TrajectoryPoint truth = full.at(s.t);
      max_p = std::max(max_p, (filter.position() - truth.p_n).norm());
      max_v = std::max(max_v, (filter.velocity() - truth.v_n).norm());
      max_att = std::max(max_att, boxminus<double>(truth.q_nb, filter.orientation()).norm());
    }
    std::printf("[ exact    ] %-22s %5.0f Hz, %4.0f s: max error p %.2e m, v %.2e m/s, att %.2e rad\n",
                fs::path(file).stem().c_str(), fs, t_end, max_p, max_v, max_att);
    EXPECT_LT(max_p, 0.01);
    EXPECT_LT(max_v, 1e-3);
    EXPECT_LT(max_att, 1e-4);
  }
}

// ---- Segments ------------------------------------------------------------------------------

const char* kHead = R"("start": {"lat_deg": 48, "lon_deg": 11, "alt_m": 500, "utc": "2025-06-01T09:30:00Z", "course_deg": 30},
  "imu": {"rate_hz": 100}, )";

TEST(Scenario, SegmentsDoWhatTheySay) {
  const Scenario sc = from_text(std::string("{") + kHead + R"(
    "segments": [
      {"hold": {"duration_s": 5}},
      {"accelerate": {"to_speed_mps": 10, "duration_s": 8}},
      {"turn": {"rate_deg_s": 15, "angle_deg": 90, "blend_s": 2, "roll_deg": -3}},
      {"turn": {"radius_m": -50, "duration_s": 10}},
      {"accelerate": {"to_speed_mps": 20, "max_accel_mps2": 2.5}},
      {"climb": {"angle_deg": 5, "duration_s": 20}},
      {"cruise": {"duration_s": 5}},
      {"stop": {"max_decel_mps2": 3}},
      {"attitude": {"duration_s": 4, "roll_deg": 10, "pitch_deg": -5, "yaw_offset_deg": 20, "blend_s": 2}},
      {"hold": {"duration_s": 5}}
    ]})");
  ASSERT_EQ(sc.segments.size(), 10u);
  const Trajectory traj(sc.trajectory);
  auto at_end = [&](int i) { return traj.at(sc.segments[static_cast<std::size_t>(i)].t_end); };
  auto yaw = [](const TrajectoryPoint& p) { return imunav::fusion::euler_from_quat<double>(p.q_nb).z(); };
  EXPECT_EQ(sc.segments[0].kind, "hold");
  EXPECT_LT(at_end(0).p_n.norm(), 1e-12);
  EXPECT_NEAR(at_end(1).v_n.norm(), 10, 1e-12);
  // Turn by 90 deg at 15 deg/s with 2 s blends: 6 s at the rate + 2 s, course +90 deg, roll back to 0.
  EXPECT_NEAR(sc.segments[2].t_end - sc.segments[2].t_start, 8.0, 1e-12);
  EXPECT_NEAR(yaw(at_end(2)) - yaw(at_end(1)), 90 * kDeg, 1e-9);
  EXPECT_NEAR(imunav::fusion::euler_from_quat<double>(traj.at(sc.segments[2].t_start + 4).q_nb).x(), -3 * kDeg, 1e-12);
  EXPECT_NEAR(imunav::fusion::euler_from_quat<double>(at_end(2).q_nb).x(), 0, 1e-12);
  // A left turn on a 50 m radius for 10 s at 10 m/s: -0.2 rad/s for 10 - 2 s.
  EXPECT_NEAR(yaw(at_end(3)) - yaw(at_end(2)), -0.2 * 8, 1e-9);
  EXPECT_NEAR(traj.at(sc.segments[3].t_start + 5).a_n.norm(), 10 * 0.2, 1e-9);  // V^2 / R
  // Peak acceleration 2.5 m/s^2 of the smoothstep 10 -> 20 m/s.
  EXPECT_NEAR(sc.segments[4].t_end - sc.segments[4].t_start, 1.875 * 10 / 2.5, 1e-12);
  EXPECT_NEAR(traj.at(0.5 * (sc.segments[4].t_start + sc.segments[4].t_end)).a_n.norm(), 2.5, 1e-9);
  // Climb: 5 deg flight path in the middle, level again at the end.
  const TrajectoryPoint mid = traj.at(0.5 * (sc.segments[5].t_start + sc.segments[5].t_end));
  EXPECT_NEAR(std::asin(-mid.v_n.z() / mid.v_n.norm()), 5 * kDeg, 1e-12);
  EXPECT_NEAR(at_end(5).v_n.z(), 0, 1e-12);
  EXPECT_LT(at_end(7).v_n.norm(), 1e-12);
  const Vector3d rpy = imunav::fusion::euler_from_quat<double>(at_end(8).q_nb);
  EXPECT_NEAR(rpy.x(), 10 * kDeg, 1e-12);
  EXPECT_NEAR(rpy.y(), -5 * kDeg, 1e-12);
  EXPECT_NEAR(rpy.z() - yaw(at_end(7)), 20 * kDeg, 1e-12);
  EXPECT_NEAR(sc.duration_s(), sc.segments.back().t_end, 0);
  EXPECT_NEAR(traj.duration(), sc.duration_s(), 1e-9);
}

// Walking: the bounce, the lateral sway and the roll/pitch sway have the configured amplitudes
// and frequencies; position, velocity, attitude and their derivatives stay consistent through
// cadence, speed and amplitude changes and turns; the sway fades out at the stop.
TEST(Scenario, WalkingMotionIsExact) {
  const Scenario sc = from_text(std::string("{") + kHead + R"(
    "segments": [
      {"hold": {"duration_s": 3}},
      {"walk": {"speed_mps": 1.4, "duration_s": 30, "cadence_hz": 2.0, "bounce_m": 0.04, "lateral_sway_m": 0.03,
                "roll_sway_deg": 3, "pitch_sway_deg": 2, "blend_s": 2}},
      {"turn": {"rate_deg_s": 40, "angle_deg": 90}},
      {"walk": {"speed_mps": 1.1, "duration_s": 20, "cadence_hz": 1.6, "bounce_m": 0.02, "blend_s": 3}},
      {"stop": {"duration_s": 2}},
      {"hold": {"duration_s": 3}}
    ]})");
  const Trajectory traj(sc.trajectory);
  // Steady part of the first walk (5 .. 33 s): the down position oscillates by +-4 cm at 2 Hz, the
  // lateral position by +-3 cm at 1 Hz, roll by +-3 deg at 1 Hz, pitch by +-2 deg at 2 Hz.
  double dmin = 1e9, dmax = -1e9, rmin = 1e9, rmax = -1e9, pmin = 1e9, pmax = -1e9, lmin = 1e9, lmax = -1e9;
  const Vector3d u(std::cos(30 * kDeg), std::sin(30 * kDeg), 0), right(-std::sin(30 * kDeg), std::cos(30 * kDeg), 0);
  for (double t = 6; t < 16; t += 0.001) {
    const TrajectoryPoint p = traj.at(t);
    dmin = std::min(dmin, p.p_n.z());
    dmax = std::max(dmax, p.p_n.z());
    lmin = std::min(lmin, p.p_n.dot(right));
    lmax = std::max(lmax, p.p_n.dot(right));
    const Vector3d rpy = imunav::fusion::euler_from_quat<double>(p.q_nb);
    rmin = std::min(rmin, rpy.x());
    rmax = std::max(rmax, rpy.x());
    pmin = std::min(pmin, rpy.y());
    pmax = std::max(pmax, rpy.y());
  }
  EXPECT_NEAR(dmax - dmin, 0.08, 1e-4);
  EXPECT_NEAR(lmax - lmin, 0.06, 1e-4);
  EXPECT_NEAR(rmax - rmin, 6 * kDeg, 1e-5);
  EXPECT_NEAR(pmax - pmin, 4 * kDeg, 1e-5);
  // Frequencies: the vertical velocity changes sign 4 times a second, the lateral one twice.
  int zc_v = 0, zc_l = 0;
  double prev_v = traj.at(6).v_n.z(), prev_l = traj.at(6).v_n.dot(right);
  for (double t = 6.0005; t < 16; t += 0.001) {
    const TrajectoryPoint p = traj.at(t);
    const double vl = p.v_n.dot(right);
    zc_v += (p.v_n.z() > 0) != (prev_v > 0);
    zc_l += (vl > 0) != (prev_l > 0);
    prev_v = p.v_n.z();
    prev_l = vl;
  }
  EXPECT_EQ(zc_v, 40);
  EXPECT_EQ(zc_l, 20);
  EXPECT_NEAR(traj.at(16).v_n.dot(u), 1.4, 0.2);
  // Central differences of p, v, q against v, a, w over the whole scenario.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(0.01, traj.duration() - 0.01);
  const double h = 1e-4;
  for (int i = 0; i < 400; ++i) {
    const double t = U(rng);
    const TrajectoryPoint pm = traj.at(t - h), p0 = traj.at(t), pp = traj.at(t + h);
    ASSERT_LT(((pp.p_n - pm.p_n) / (2 * h) - p0.v_n).norm(), 1e-6) << t;
    ASSERT_LT(((pp.v_n - pm.v_n) / (2 * h) - p0.a_n).norm(), 1e-5) << t;
    ASSERT_LT((boxminus<double>(pp.q_nb, pm.q_nb) / (2 * h) - p0.w_b).norm(), 1e-5) << t;
  }
  // After the stop the sway is gone: still.
  const TrajectoryPoint end = traj.at(traj.duration() - 1);
  EXPECT_LT(end.v_n.norm(), 1e-12);
  EXPECT_LT(end.w_b.norm(), 1e-12);
}

// A sensor given as a preset with overrides keeps the preset's other values.
TEST(Scenario, PresetsAndOverrides) {
  const Scenario sc = from_text(R"({
    "start": {"lat_deg": 48, "lon_deg": 11, "utc": "2025-06-01T09:30:00Z"},
    "segments": [{"hold": {"duration_s": 2}}],
    "imu": {"preset": "adis16505-2", "rate_hz": 123, "gyro_noise_density": [1e-4, 2e-4, 3e-4]},
    "mag": "lsm303agr",
    "gnss": {"preset": "../sensors/neo-m8u.json", "outages": [{"start_s": 1, "end_s": 2}]},
    "sensor_to_body": {"rpy_deg": [0, 0, 90]},
    "gnss_lever_arm_m": [0.1, 0.2, 0.3],
    "seed": 77
  })");
  const ImuModel base = load_imu_preset(default_sensor_dir() + "/adis16505-2.json");
  EXPECT_EQ(sc.imu.rate_hz, 123);
  EXPECT_EQ(sc.imu.gyro.noise_density, Vector3d(1e-4, 2e-4, 3e-4));
  EXPECT_EQ(sc.imu.accel.noise_density, base.accel.noise_density);
  EXPECT_EQ(sc.imu.name, "ADIS16505-2");
  ASSERT_TRUE(sc.mag && sc.gnss);
  EXPECT_EQ(sc.mag->rate_hz, 100);
  EXPECT_DOUBLE_EQ(sc.gnss->horizontal_sigma_m, 2.12);
  ASSERT_EQ(sc.gnss->outages.size(), 1u);
  EXPECT_EQ(sc.seed, 77u);
  EXPECT_NEAR((sc.R_body_sensor * Vector3d::UnitX() - Vector3d::UnitY()).norm(), 0, 1e-15);
  EXPECT_EQ(sc.truth_rate_hz, 100);
  // Every shipped preset loads.
  for (const auto& e : fs::directory_iterator(default_sensor_dir())) {
    if (e.path().extension() != ".json") continue;
    const std::string type = nlohmann::json::parse(std::ifstream(e.path()))["type"];
    if (type == "imu") EXPECT_NO_THROW(load_imu_preset(e.path().string())) << e.path();
    else if (type == "magnetometer") EXPECT_NO_THROW(load_mag_preset(e.path().string())) << e.path();
    else if (type == "gnss") EXPECT_NO_THROW(load_gnss_preset(e.path().string())) << e.path();
    else ADD_FAILURE() << e.path() << ": type " << type;
  }
}

// ---- Errors name the file and the key ----------------------------------------------------------

std::string error_of(const std::string& text, const std::string& name = "drive.json") {
  const fs::path dir = fs::temp_directory_path() / "imunav_test_scenario";
  fs::create_directories(dir);
  const fs::path file = dir / name;
  std::ofstream(file) << text;
  try {
    (void)load_scenario(file.string(), PresetDirs{{kScenarioDir + "/../sensors"}});
  } catch (const imunav::InputError& e) {
    std::string w = e.what();
    const std::string prefix = dir.string() + "/";
    if (w.rfind(prefix, 0) == 0) w = w.substr(prefix.size());
    return w;
  }
  return "(no error)";
}

TEST(Scenario, BadFilesNameFileAndKey) {
  const std::string ok_start = R"("start": {"lat_deg": 48, "lon_deg": 11, "utc": "2025-06-01T09:30:00Z"}, "imu": "adis16505-2")";
  auto with_segments = [&](const std::string& segs) { return "{" + ok_start + ", \"segments\": [" + segs + "]}"; };
  const std::string four = R"({"hold": {"duration_s": 1}}, {"accelerate": {"to_speed_mps": 5, "duration_s": 3}}, {"cruise": {"duration_s": 2}}, )";
  EXPECT_EQ(error_of(with_segments(four + R"({"turn": {"rate_deg_s": "fast", "angle_deg": 90}})")),
            "drive.json: segments[3].turn.rate_deg_s: expected a number, got string \"fast\"");
  EXPECT_EQ(error_of(with_segments(four + R"({"turn": {"rate_deg_s": 10, "angel_deg": 90}})")),
            "drive.json: segments[3].turn.angel_deg: unknown key (did you mean 'angle_deg'?)");
  EXPECT_EQ(error_of(with_segments(four + R"({"turn": {"rate_deg_s": 10, "angle_deg": 90, "blend": 1}})")),
            "drive.json: segments[3].turn.blend: unknown key (did you mean 'blend_s'?)");
  EXPECT_EQ(error_of(with_segments(R"({"jump": {"duration_s": 1}})")),
            "drive.json: segments[0].jump: unknown segment kind (expected hold, accelerate, cruise, turn, climb, stop, "
            "walk or attitude)");
  EXPECT_NE(error_of(with_segments(R"({"hold": {"duration_s": 1}, "cruise": {"duration_s": 1}})"))
                .find("drive.json: segments[0]: expected an object with exactly one key"),
            std::string::npos);
  EXPECT_EQ(error_of(with_segments(R"({"accelerate": {"to_speed_mps": 5, "duration_s": 3}}, {"hold": {"duration_s": 1}})")),
            "drive.json: segments[1].hold.duration_s: a hold needs the speed 0 at its start, it is 5.000000 m/s (add a "
            "stop before it)");
  EXPECT_EQ(error_of(with_segments(R"({"hold": {"duration_s": -1}})")),
            "drive.json: segments[0].hold.duration_s: must be > 0, got -1");
  EXPECT_EQ(error_of(with_segments(R"({"hold": {}})")),
            "drive.json: segments[0].hold.duration_s: missing (a number > 0 is required)");
  EXPECT_EQ(error_of(R"({"start": {"lat_deg": 48, "lon_deg": 11, "utc": "yesterday"}, "imu": "adis16505-2", "segments": [{"hold": {"duration_s": 1}}]})"),
            "drive.json: start.utc: not an ISO 8601 date/time: \"yesterday\"");
  EXPECT_EQ(error_of("{" + ok_start + R"(, "segments": [{"hold": {"duration_s": 1}}], "gnss": {"preset": "neo-m8u", "outages": [{"start_s": 5, "end_s": 1}]}})"),
            "drive.json: gnss.outages[0].end_s: must be after start_s");
  EXPECT_EQ(error_of("{" + ok_start + R"(, "segments": [{"hold": {"duration_s": 1}}], "gnss": {"preset": "neo-m8u", "horizontal_sigma": 1}})"),
            "drive.json: gnss.horizontal_sigma: unknown key (did you mean 'horizontal_sigma_m'?)");
  EXPECT_EQ(error_of(R"({"start": {"lat_deg": 48, "lon_deg": 11, "utc": "2025-06-01"}, "imu": {"preset": "adis16505-2", "gyro_noise_density": [1, 2]}, "segments": [{"hold": {"duration_s": 1}}]})"),
            "drive.json: imu.gyro_noise_density: expected a number or an array of 3 numbers [x, y, z], got an array of 2");
  EXPECT_EQ(error_of(R"({"start": {"lat_deg": 48, "lon_deg": 11, "utc": "2025-06-01"}, "imu": "neo-m8u", "segments": [{"hold": {"duration_s": 1}}]})")
                .find("neo-m8u.json: type: this is a \"gnss\" preset where a \"imu\" is expected") != std::string::npos,
            true);
  EXPECT_NE(error_of(R"({"start": {"lat_deg": 48, "lon_deg": 11, "utc": "2025-06-01"}, "imu": "adis99", "segments": [{"hold": {"duration_s": 1}}]})")
                .find("drive.json: imu: no sensor preset 'adis99'"),
            std::string::npos);
  EXPECT_EQ(error_of(R"({"start": {"lat_deg": 48, "lon_deg": 11, "utc": "2025-06-01"}, "segments": [{"hold": {"duration_s": 1}}]})"),
            "drive.json: imu: missing (a preset name such as \"adis16505-2\" or an object)");
  EXPECT_EQ(error_of("{\n  \"start\": {\"lat_deg\": 48,\n  }\n}"),
            "drive.json:3: invalid JSON: parse error at line 3, column 3: syntax error while parsing object key - unexpected "
            "'}'; expected string literal");
  EXPECT_EQ(error_of(R"({"start": {"lat_deg": 48, "lat_deg": 49}})"), "drive.json: duplicate key 'start.lat_deg'");
  EXPECT_EQ(error_of("{" + ok_start + R"(, "segments": [{"hold": {"duration_s": 1}}], "mag": {"preset": "lsm303agr", "disturbances": [{"start_s": 0, "end_s": 1, "offset_ut": [1, 2, 3], "frame": "enu"}]}})"),
            "drive.json: mag.disturbances[0].frame: expected \"ned\" or \"body\", got \"enu\"");
  EXPECT_EQ(error_of("{" + ok_start + R"(, "segments": [{"hold": {"duration_s": 1}}], "sensor_to_body": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}})"),
            "drive.json: sensor_to_body.matrix: not a rotation (orthonormal with determinant +1 within 1e-6)");
  EXPECT_EQ(error_of("{" + ok_start + R"(, "segments": [{"hold": {"duration_s": 1}}], "imu": "adis16505-2"})").find("duplicate key 'imu'") != std::string::npos, true);
}

}  // namespace
