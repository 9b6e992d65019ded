// Sensor calibration (tuning/calibrate.hpp, calibration.hpp) on synthetic data with known errors:
// static segment detection, the six-position gain/offset fit, the full model with misalignment,
// the gyro bias, the magnetometer ellipsoid fit, the calibration file and its application, and
// the CLI (imunav calibrate accel|mag, imunav fuse --calibration).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "imunav/base/error.hpp"
#include "imunav/sim/random.hpp"
#include "imunav/tuning/calibrate.hpp"
#include "imunav/io/calibration.hpp"

namespace {

using namespace imunav;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kG = 9.80665;

// A recording of static poses (hold_s each) joined by 1.5 s rotations at 100 Hz. The sensor reads
// raw = M_true^-1 f + b_true + noise, with f = R^T (0, 0, -g) the true specific force at rest
// (sensor = body, z down) and, while rotating, the gyro rate plus a small vibration.
struct Recording {
  std::vector<imunav::ImuSample> imu;
  std::vector<std::pair<double, double>> holds;  // [start, end] of each pose
};

Recording six_position_recording(const std::vector<Quaterniond>& poses, const Matrix3d& M_true, const Vector3d& b_true,
                                 const Vector3d& bg_true, double noise, std::uint64_t seed, double hold_s = 3.0) {
  sim::Rng rng(seed);
  Recording rec;
  const double fs = 100, move_s = 1.5;
  const Matrix3d Minv = M_true.inverse();
  double t = 0;
  auto sample = [&](const Quaterniond& q, const Vector3d& w, const Vector3d& vib) {
    imunav::ImuSample s;
    t += 1 / fs;
    s.t = t;
    const Vector3d f = q.conjugate() * Vector3d(0, 0, -kG) + vib;
    s.f_s = Minv * f + b_true + noise * rng.normal3();
    s.w_s = w + bg_true + 0.002 * rng.normal3();
    rec.imu.push_back(s);
  };
  for (std::size_t p = 0; p < poses.size(); ++p) {
    const double t0 = t;
    for (int k = 0; k < static_cast<int>(hold_s * fs); ++k) sample(poses[p], Vector3d::Zero(), Vector3d::Zero());
    rec.holds.push_back({t0, t});
    if (p + 1 == poses.size()) break;
    // Rotate to the next pose (slerp), with a hand-held vibration.
    const Quaterniond a = poses[p], b = poses[p + 1];
    const Eigen::AngleAxisd d(a.conjugate() * b);
    const int n = static_cast<int>(move_s * fs);
    for (int k = 1; k <= n; ++k) {
      const Quaterniond q = a.slerp(static_cast<double>(k) / n, b);
      sample(q, d.axis() * d.angle() / move_s, 0.5 * rng.normal3());
    }
  }
  return rec;
}

Quaterniond rpy(double r, double p, double y) {
  const double d = M_PI / 180;
  return Quaterniond(Eigen::AngleAxisd(y * d, Vector3d::UnitZ()) * Eigen::AngleAxisd(p * d, Vector3d::UnitY()) *
                     Eigen::AngleAxisd(r * d, Vector3d::UnitX()));
}

// The six positions: each axis up and down.
std::vector<Quaterniond> six_poses() {
  return {rpy(0, 0, 0), rpy(180, 0, 0), rpy(90, 0, 0), rpy(-90, 0, 0), rpy(0, 90, 0), rpy(0, -90, 0)};
}

// Six positions plus twelve tilted ones: enough to determine the misalignment.
std::vector<Quaterniond> eighteen_poses() {
  std::vector<Quaterniond> p = six_poses();
  for (double r : {45.0, -45.0, 135.0, -135.0})
    for (double pitch : {-35.0, 0.0, 35.0}) p.push_back(rpy(r, pitch, 20));
  return p;
}

TEST(Calibrate, StaticSegmentsAreFoundAutomatically) {
  const Recording rec = six_position_recording(six_poses(), Matrix3d::Identity(), Vector3d::Zero(), Vector3d::Zero(), 0.01, 1);
  const tuning::StaticDetection det = tuning::detect_static_segments(rec.imu);
  ASSERT_EQ(det.segments.size(), rec.holds.size());
  for (std::size_t i = 0; i < det.segments.size(); ++i) {
    const auto& s = det.segments[i];
    EXPECT_GE(s.t_start, rec.holds[i].first - 1e-9) << i;
    EXPECT_LE(s.t_end, rec.holds[i].second + 1e-9) << i;
    EXPECT_GT(s.t_end - s.t_start, 2.0) << i;  // of the 3 s hold, at most half a window is lost at each end
    EXPECT_NEAR(s.mean_f.norm(), kG, 0.01) << i;
  }
  std::printf("static segments: %zu found, thresholds accel %.4f m/s^2 gyro %.4f rad/s\n", det.segments.size(),
              det.accel_threshold_m_s2, det.gyro_threshold_rad_s);
  EXPECT_THROW(tuning::detect_static_segments(std::vector<imunav::ImuSample>(3)), std::invalid_argument);
}

TEST(Calibrate, SixPositionRecoversGainAndOffset) {
  const Matrix3d M_true = Vector3d(1.02, 0.985, 1.01).asDiagonal();
  const Vector3d b_true(0.15, -0.08, 0.25), bg_true(0.01, -0.02, 0.005);
  const Recording rec = six_position_recording(six_poses(), M_true, b_true, bg_true, 0.02, 2);
  const tuning::StaticDetection det = tuning::detect_static_segments(rec.imu);
  ASSERT_EQ(det.segments.size(), 6u);
  tuning::AccelCalibrationOptions o;
  o.gravity_m_s2 = kG;
  const tuning::AccelCalibrationResult r = tuning::calibrate_accel(det.segments, o);
  EXPECT_EQ(r.model, tuning::AccelModel::gain_offset);  // 6 poses: no misalignment
  const Matrix3d dM = r.accel.matrix - M_true;
  const Vector3d db = r.accel.bias - b_true;
  std::printf("six-position: gain error %.2e, offset error %.2e m/s^2, gyro bias error %.2e rad/s, residual %.4f -> %.2e m/s^2\n",
              dM.cwiseAbs().maxCoeff(), db.cwiseAbs().maxCoeff(), (r.gyro.bias - bg_true).cwiseAbs().maxCoeff(),
              r.rms_before_m_s2, r.rms_after_m_s2);
  EXPECT_LT(dM.cwiseAbs().maxCoeff(), 5e-4);
  EXPECT_LT(db.cwiseAbs().maxCoeff(), 5e-3);
  EXPECT_LT((r.gyro.bias - bg_true).cwiseAbs().maxCoeff(), 5e-4);
  EXPECT_GT(r.rms_before_m_s2, 0.1);
  EXPECT_LT(r.rms_after_m_s2, 1e-3);
  EXPECT_THROW(tuning::calibrate_accel({det.segments.begin(), det.segments.begin() + 5}, o), std::invalid_argument);
}

TEST(Calibrate, FullModelRecoversMisalignmentWhenThePosesAllowIt) {
  // Upper-triangular correction (the rotation part is not observable from magnitudes).
  Matrix3d M_true;
  M_true << 1.015, 0.008, -0.006, 0, 0.99, 0.004, 0, 0, 1.007;
  const Vector3d b_true(-0.12, 0.2, 0.09);
  const Recording rec = six_position_recording(eighteen_poses(), M_true, b_true, Vector3d::Zero(), 0.02, 3);
  const tuning::StaticDetection det = tuning::detect_static_segments(rec.imu);
  ASSERT_EQ(det.segments.size(), 18u);
  tuning::AccelCalibrationOptions o;
  o.gravity_m_s2 = kG;
  const tuning::AccelCalibrationResult r = tuning::calibrate_accel(det.segments, o);
  ASSERT_EQ(r.model, tuning::AccelModel::full) << r.message;
  const Matrix3d dM = r.accel.matrix - M_true;
  const Vector3d db = r.accel.bias - b_true;
  std::printf("full model: matrix error %.2e, offset error %.2e m/s^2; residual %.4f -> gain/offset %.4f -> full %.2e m/s^2\n",
              dM.cwiseAbs().maxCoeff(), db.cwiseAbs().maxCoeff(), r.rms_before_m_s2, r.rms_gain_offset_m_s2, r.rms_after_m_s2);
  EXPECT_LT(dM.cwiseAbs().maxCoeff(), 5e-4);
  EXPECT_LT(db.cwiseAbs().maxCoeff(), 5e-3);
  EXPECT_LT(r.rms_after_m_s2, 0.5 * r.rms_gain_offset_m_s2);  // the misalignment matters
  EXPECT_LT(r.rms_after_m_s2, 2e-3);                          // about the noise of the segment means

  // Twelve poses but only the six axis directions: the misalignment is not determined.
  std::vector<Quaterniond> twice = six_poses();
  for (const auto& q : six_poses()) twice.push_back(q);
  const Recording rec2 = six_position_recording(twice, M_true, b_true, Vector3d::Zero(), 0.02, 4);
  const tuning::AccelCalibrationResult r2 = tuning::calibrate_accel(tuning::detect_static_segments(rec2.imu).segments, o);
  EXPECT_EQ(r2.model, tuning::AccelModel::gain_offset) << r2.message;
  EXPECT_TRUE(r2.full_fitted);
  EXPECT_FALSE(r2.full_usable);
}

// The device tumbled smoothly through all orientations (a rotation of 2 deg per sample about an
// axis that wanders), the field through hard and soft iron.
std::vector<imunav::MagSample> mag_samples(const Matrix3d& W_soft, const Vector3d& hard, double noise, std::size_t n,
                                       std::uint64_t seed, const Vector3d& field_ned = Vector3d(20.5, 1.3, 44.0)) {
  sim::Rng rng(seed);
  std::vector<imunav::MagSample> out(n);
  Quaterniond q = Quaterniond::Identity();
  Vector3d axis = rng.unit_vector();
  for (std::size_t i = 0; i < n; ++i) {
    axis = (axis + 0.05 * rng.normal3()).normalized();
    q = (q * Quaterniond(Eigen::AngleAxisd(2 * M_PI / 180, axis))).normalized();
    out[i].t = 0.02 * static_cast<double>(i + 1);
    out[i].m_s = W_soft * (q.conjugate() * field_ned) + hard + noise * rng.normal3();
  }
  return out;
}

TEST(Calibrate, EllipsoidFitRecoversHardAndSoftIron) {
  Matrix3d W;
  W << 1.06, 0.03, -0.02, 0.03, 0.95, 0.04, -0.02, 0.04, 1.02;  // symmetric soft iron
  const Vector3d hard(12.0, -7.5, 30.0);
  const std::vector<imunav::MagSample> mag = mag_samples(W, hard, 0.2, 3000, 5);
  const double B = Vector3d(20.5, 1.3, 44.0).norm();
  tuning::MagCalibrationOptions o;
  o.field_ut = B;
  const tuning::MagCalibrationResult r = tuning::calibrate_mag(mag, o);
  const Matrix3d dM = r.mag.matrix - W.inverse();
  const Vector3d db = r.mag.bias - hard;
  std::printf("ellipsoid: matrix error %.2e, hard iron error %.3f uT; magnitude std %.3f -> %.3f uT (mean %.2f -> %.2f)\n",
              dM.cwiseAbs().maxCoeff(), db.cwiseAbs().maxCoeff(), r.std_before_ut, r.std_after_ut, r.mean_before_ut,
              r.mean_after_ut);
  EXPECT_LT(dM.cwiseAbs().maxCoeff(), 2e-3);
  EXPECT_LT(db.cwiseAbs().maxCoeff(), 0.1);
  EXPECT_NEAR(r.mean_after_ut, B, 0.05);
  EXPECT_LT(r.std_after_ut, 0.1 * r.std_before_ut);
  EXPECT_LT(r.std_after_ut, 0.3);  // about the noise

  // Without a given field: the corrected magnitude is the raw ellipsoid's mean radius, the shape the same.
  const tuning::MagCalibrationResult r2 = tuning::calibrate_mag(mag);
  EXPECT_LT((r2.mag.matrix / r2.field_ut * B - W.inverse()).cwiseAbs().maxCoeff(), 2e-3);
  EXPECT_LT((r2.mag.bias - hard).cwiseAbs().maxCoeff(), 0.1);
  EXPECT_LT(r2.std_after_ut / r2.mean_after_ut, 0.01);
  std::printf("coverage: narrowest spread %.1f uT, noise %.3f uT (true 0.2)\n", r.narrowest_spread_ut, r.noise_ut);
  EXPECT_NEAR(r.noise_ut, 0.2, 0.05);

  // Turned about the vertical only (a level walk): refused, not a wrong ellipsoid.
  std::vector<imunav::MagSample> level(2000);
  for (std::size_t i = 0; i < level.size(); ++i) {
    const Quaterniond q(Eigen::AngleAxisd(0.01 * static_cast<double>(i), Vector3d::UnitZ()));
    level[i].t = 0.02 * static_cast<double>(i + 1);
    level[i].m_s = W * (q.conjugate() * Vector3d(20.5, 1.3, 44.0)) + hard + 0.2 * sim::Rng(i).normal3();
  }
  EXPECT_THROW(tuning::calibrate_mag(level), std::invalid_argument);
}

TEST(Calibrate, FileRoundTripAndApplication) {
  io::Calibration c;
  c.source = "test";
  c.accel = io::TriadCorrection{};
  c.accel->matrix << 1.01, 0.002, 0, 0, 0.99, 0.001, 0, 0, 1.003;
  c.accel->bias = Vector3d(0.1, -0.2, 0.3);
  c.accel->report = {{"rms_after_m_s2", 1e-4}};
  c.mag = io::TriadCorrection{};
  c.mag->bias = Vector3d(5, 6, 7);
  const std::filesystem::path p = std::filesystem::temp_directory_path() / "imunav_test_calibration.json";
  io::save_calibration(c, p.string());
  const io::Calibration back = io::load_calibration(p.string());
  ASSERT_TRUE(back.accel && back.mag);
  EXPECT_FALSE(back.gyro);
  EXPECT_TRUE(back.accel->matrix.isApprox(c.accel->matrix, 1e-15));
  EXPECT_TRUE(back.accel->bias.isApprox(c.accel->bias, 1e-15));
  EXPECT_TRUE(back.mag->matrix.isIdentity());

  imunav::Dataset d;
  d.imu.resize(1);
  d.imu[0].f_s = Vector3d(1, 2, 3);
  d.imu[0].w_s = Vector3d(0.1, 0.2, 0.3);
  d.mag.resize(1);
  d.mag[0].m_s = Vector3d(10, 10, 10);
  const Vector3d raw = d.imu[0].f_s;
  io::apply_calibration(d, back);
  EXPECT_TRUE(d.imu[0].f_s.isApprox(c.accel->matrix * (raw - c.accel->bias)));
  EXPECT_TRUE(d.imu[0].w_s.isApprox(Vector3d(0.1, 0.2, 0.3)));  // no gyro section
  EXPECT_TRUE(d.mag[0].m_s.isApprox(Vector3d(5, 4, 3)));
  EXPECT_TRUE(back.accel->invert(d.imu[0].f_s).isApprox(raw));
  EXPECT_EQ(d.warnings.size(), 1u);

  // Strict reading: unknown keys and bad shapes name the key.
  auto bad = [](const nlohmann::json& j, const std::string& what) {
    try {
      io::calibration_from_json(j, "cal.json");
      ADD_FAILURE() << "no error for " << j.dump();
    } catch (const imunav::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  bad({{"acel", {{"bias", {0, 0, 0}}}}}, "acel");
  bad({{"accel", {{"bias", {0, 0}}}}}, "accel.bias");
  bad({{"accel", {{"matrix", {{1, 0, 0}, {0, 1, 0}, {0, 0, 0}}}}}}, "singular");
  bad({{"mag", {{"scale", 1}}}}, "mag.scale");
  bad(nlohmann::json::object(), "no \"accel\"");
  std::filesystem::remove(p);
}

// imunav calibrate accel / mag on a dataset directory, merged into one file, then imunav fuse --calibration.
TEST(Calibrate, CommandLine) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "imunav_test_calibrate";
  fs::remove_all(dir);
  fs::create_directories(dir / "rec");
  Matrix3d M_true;
  M_true << 1.015, 0.008, -0.006, 0, 0.99, 0.004, 0, 0, 1.007;
  const Vector3d b_true(-0.12, 0.2, 0.09);
  const Recording rec = six_position_recording(eighteen_poses(), M_true, b_true, Vector3d(0.01, 0, -0.01), 0.02, 6);
  Matrix3d W;
  W << 1.06, 0.03, -0.02, 0.03, 0.95, 0.04, -0.02, 0.04, 1.02;
  const std::vector<imunav::MagSample> mag = mag_samples(W, Vector3d(12, -7.5, 30), 0.2, rec.imu.size() / 2, 7);
  {
    std::ofstream os(dir / "rec" / "imu.csv");
    os.precision(17);
    os << "t,ax,ay,az,gx,gy,gz\n";
    for (const auto& s : rec.imu)
      os << s.t << "," << s.f_s[0] << "," << s.f_s[1] << "," << s.f_s[2] << "," << s.w_s[0] << "," << s.w_s[1] << ","
         << s.w_s[2] << "\n";
    std::ofstream om(dir / "rec" / "mag.csv");
    om.precision(17);
    om << "t,mx,my,mz\n";
    for (std::size_t i = 0; i < mag.size(); ++i)
      om << rec.imu[2 * i].t << "," << mag[i].m_s[0] << "," << mag[i].m_s[1] << "," << mag[i].m_s[2] << "\n";
  }
  const std::string cli = IMUNAV_CLI;
  const std::string cal = (dir / "cal.json").string();
  const std::string a = cli + " calibrate accel " + (dir / "rec").string() + " --out " + cal + " > " +
                        (dir / "accel.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(a.c_str()), 0) << a;
  const std::string m = cli + " calibrate mag " + (dir / "rec").string() + " --field 48.6 --out " + cal + " > " +
                        (dir / "mag.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(m.c_str()), 0) << m;
  const io::Calibration c = io::load_calibration(cal);
  ASSERT_TRUE(c.accel && c.gyro && c.mag);  // the mag run kept the accel and gyro sections
  EXPECT_LT((c.accel->matrix - M_true).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((c.gyro->bias - Vector3d(0.01, 0, -0.01)).cwiseAbs().maxCoeff(), 5e-4);
  EXPECT_LT((c.mag->bias - Vector3d(12, -7.5, 30)).cwiseAbs().maxCoeff(), 0.2);
  EXPECT_EQ(c.accel->report["model"], "full");
  // imunav fuse --calibration applies it to the samples (said in summary.json's warnings).
  const std::string f = cli + " fuse " + (dir / "rec").string() + " --calibration " + cal + " --no-smooth --out " +
                        (dir / "out").string() + " -q > /dev/null 2>&1";
  ASSERT_EQ(std::system(f.c_str()), 0) << f;
  std::ifstream is(dir / "out" / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(is);
  bool said = false;
  for (const auto& w : summary["warnings"]) said = said || w.get<std::string>().find("calibration") != std::string::npos;
  EXPECT_TRUE(said) << summary["warnings"].dump();
  // A recording that is not six-position: a message, exit code 1.
  const std::string bad = cli + " calibrate accel " + (dir / "nothing").string() + " --out " + cal + " > /dev/null 2>&1";
  EXPECT_NE(std::system(bad.c_str()), 0);
  fs::remove_all(dir);
}

}  // namespace
