// Sensor Logger CSV exports written here from the app's published layout
// (tests/support/phone_export.hpp): the axes (a phone lying face up reads (0,0,-9.81) FRD), the
// accuracy conversion, the accelerometer resampled onto the gyroscope's times, columns in any
// order, iOS's negated acceleration, errors naming file, line and column, the count of every
// skipped row, and the folder told from a dataset directory.
#include <gtest/gtest.h>

#include "support/input_error.hpp"
#include "support/phone_export.hpp"

#include <imunav/base/rpy_and_dates.hpp>
#include <imunav/io/dataset_reader.hpp>
#include <imunav/io/dataset_writer.hpp>
#include <imunav/io/open_input.hpp>
#include <imunav/io/phone_dataset.hpp>

#include <cmath>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using namespace imunav;
using namespace imunav::io;
using namespace imunav::test;
using Eigen::Vector3d;

namespace {

// n samples from t0 every dt of a constant vector.
std::string constant(double t0, double dt, int n, const Vector3d& v) {
  std::vector<double> t;
  std::vector<Vector3d> x;
  for (int k = 0; k < n; ++k) t.push_back(t0 + k * dt), x.push_back(v);
  return sensor_csv(t, x);
}

// A phone lying still, face up, for 1 s: gyro at 100 Hz, accelerometer at 50 Hz.
std::map<std::string, std::string> still_face_up() {
  return {{"Gyroscope.csv", constant(0.003, 0.01, 100, Vector3d(0, 0, 0.1))},
          {"TotalAcceleration.csv", constant(0.0, 0.02, 51, Vector3d(0, 0, 9.81))},
          {"Metadata.csv", metadata_csv("android")}};
}

PhoneConversion conversion;

Dataset convert(const std::map<std::string, std::string>& files, const PhoneOptions& o = {}) {
  return phone_to_dataset(parse_phone_export(files, "walk"), o, &conversion);
}

}  // namespace

TEST(Phone, LyingFaceUpReadsMinusGInFrd) {
  const Dataset ds = convert(still_face_up());
  ASSERT_EQ(ds.imu.size(), 100u);
  const Vector3d f_b = ds.info.R_body_sensor * ds.imu[0].f_s, w_b = ds.info.R_body_sensor * ds.imu[0].w_s;
  EXPECT_NEAR(f_b.x(), 0, 1e-12);
  EXPECT_NEAR(f_b.y(), 0, 1e-12);
  EXPECT_NEAR(f_b.z(), -9.81, 1e-9);  // specific force of a level device at rest: up, so -g on down
  EXPECT_NEAR(w_b.z(), -0.1, 1e-12);  // turning counterclockwise seen from above is a left turn: negative yaw rate
  // Forward is the top edge (y), right is x.
  EXPECT_EQ(ds.info.R_body_sensor * Vector3d(0, 1, 0), Vector3d(1, 0, 0));
  EXPECT_EQ(ds.info.R_body_sensor * Vector3d(1, 0, 0), Vector3d(0, 1, 0));
  EXPECT_TRUE(ds.info.R_body_sensor.isApprox(rotation_from_rpy_deg(180, 0, 90), 1e-12));
  EXPECT_EQ(ds.info.start_utc, "2025-06-10T06:13:20Z");
  EXPECT_NEAR(ds.imu[0].t, 0.003, 1e-6);
  EXPECT_EQ(conversion.accel_source, "TotalAcceleration.csv");
  EXPECT_EQ(conversion.platform, "android");
  EXPECT_EQ(conversion.device, "Test, Phone");
  // The dataset written and read back keeps the mapping.
  const fs::path dir = fs::temp_directory_path() / "imunav_test_phone_dataset";
  fs::remove_all(dir);
  write_dataset(ds, dir.string());
  const Dataset back = read_dataset(dir.string());
  EXPECT_TRUE(back.info.R_body_sensor.isApprox(ds.info.R_body_sensor, 1e-9));
  EXPECT_EQ(back.info.start_utc, ds.info.start_utc);
  fs::remove_all(dir);
}

TEST(Phone, HorizontalAccuracyIsThe68PercentRadius) {
  auto files = still_face_up();
  PhoneFix f{0.5, 52.5, 13.4, 80.0, 15.096, 3.0, 2.0, 90.0, 0.5, 10.0};
  PhoneFix slow = f, no_bearing = f, invalid = f, null_island = f, no_acc = f;
  slow.t = 0.6, slow.speed = 0.3;
  no_bearing.t = 0.7, no_bearing.bearing = -1;
  invalid.t = 0.8, invalid.h_radius = -1;
  null_island.t = 0.85, null_island.lat = 0, null_island.lon = 0;
  no_acc.t = 0.9, no_acc.h_radius = 0, no_acc.v_acc = 0, no_acc.s_acc = 0, no_acc.b_acc = 0;
  files["Location.csv"] = location_csv({f, slow, no_bearing, invalid, null_island, no_acc});
  const Dataset ds = convert(files);
  ASSERT_EQ(ds.gnss.size(), 4u);
  const GnssSample& g = ds.gnss[0];
  EXPECT_NEAR(sigma_of_radius68(1.0), 0.6624305, 1e-7);  // 1 / sqrt(-2 ln 0.32)
  EXPECT_NEAR(g.h_acc_m, 10.0, 1e-3);
  EXPECT_NEAR(1 - std::exp(-15.096 * 15.096 / (2 * g.h_acc_m * g.h_acc_m)), 0.68, 1e-4);
  EXPECT_DOUBLE_EQ(g.v_acc_m, 3.0);  // one-dimensional 68 %: 1-sigma
  EXPECT_NEAR(g.v_ned.x(), 0, 1e-9);
  EXPECT_NEAR(g.v_ned.y(), 2.0, 1e-9);
  EXPECT_TRUE(std::isnan(g.v_ned.z()));  // horizontal velocity only
  EXPECT_NEAR(g.s_acc_m_s, std::hypot(0.5, 2.0 * 10 * M_PI / 180), 1e-9);  // the bearing's spread across the track
  EXPECT_DOUBLE_EQ(g.alt_m, 80.0);  // above the ellipsoid, as the app writes it
  EXPECT_NEAR(g.t, 0.5, 1e-6);
  EXPECT_TRUE(std::isnan(ds.gnss[1].v_ned.x()));  // 0.3 m/s: no bearing to trust
  EXPECT_TRUE(std::isnan(ds.gnss[2].v_ned.x()));
  EXPECT_TRUE(std::isnan(ds.gnss[3].h_acc_m));  // 0: no accuracy
  EXPECT_TRUE(std::isnan(ds.gnss[3].v_acc_m));
  EXPECT_TRUE(std::isnan(ds.gnss[3].s_acc_m_s));
  EXPECT_EQ(conversion.gnss_invalid, 2u);
  EXPECT_EQ(conversion.gnss_no_h_acc, 1u);
  EXPECT_EQ(conversion.gnss_no_velocity, 2u);
  EXPECT_EQ(conversion.gnss_velocities, 2u);
  EXPECT_NEAR(conversion.median_h_acc_radius_m, 15.096, 1e-9);
}

TEST(Phone, AccelerometerInterpolatedToTheGyroscopesTimes) {
  // Accelerometer at 137 Hz with jitter, the gyroscope at 100 Hz; f(t) linear in x (exact), a
  // sine in y (linear interpolation's error bound h^2/8 max|f''|).
  std::vector<double> ta, tg;
  std::vector<Vector3d> a, g;
  for (int k = 0; k < 300; ++k) {
    const double t = k / 137.0 + 0.0007 * std::sin(7.3 * k);
    ta.push_back(t), a.push_back(Vector3d(1 + 2 * t, std::sin(3 * t), 9.81));
  }
  for (int k = 0; k < 220; ++k) tg.push_back(0.004 + k * 0.01), g.push_back(Vector3d(0.1 * k, 0, 0));
  const Dataset ds = convert({{"Gyroscope.csv", sensor_csv(tg, g)}, {"TotalAcceleration.csv", sensor_csv(ta, a)}});
  ASSERT_GT(ds.imu.size(), 200u);
  const double h = 1 / 137.0 + 0.0014, bound = h * h / 8 * 9 + 1e-7;
  for (const ImuSample& s : ds.imu) {
    EXPECT_NEAR(s.f_s.x(), 1 + 2 * s.t, 2e-6) << s.t;  // the CSV's 9 digits and the 256 ns of a double
    EXPECT_NEAR(s.f_s.y(), std::sin(3 * s.t), bound) << s.t;
    EXPECT_NEAR(s.w_s.x(), 0.1 * std::round((s.t - 0.004) / 0.01), 1e-9);  // the gyroscope's own values
  }
  EXPECT_EQ(conversion.imu_outside_accel, 220u - ds.imu.size());  // after the accelerometer's last sample
  EXPECT_NEAR(conversion.gyro.rate_hz, 100, 0.1);
}

TEST(Phone, ColumnsAreFoundByName) {
  const std::string zyx = constant(0, 0.01, 50, Vector3d(0.5, -0.25, 9.5));
  std::string xyz = "x,y,z,time\n";
  for (int k = 0; k < 50; ++k) xyz += "0.5,-0.25,9.5," + ns_text(to_ns(k * 0.01)) + "\n";
  const Dataset a = convert({{"Gyroscope.csv", zyx}, {"TotalAcceleration.csv", zyx}});
  const Dataset b = convert({{"Gyroscope.csv", xyz}, {"TotalAcceleration.csv", zyx}});
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t i = 0; i < a.imu.size(); ++i) {
    EXPECT_EQ(a.imu[i].t, b.imu[i].t);
    EXPECT_EQ(a.imu[i].w_s, b.imu[i].w_s);
    EXPECT_EQ(a.imu[i].w_s, Vector3d(0.5, -0.25, 9.5));
  }
}

TEST(Phone, IosAccelerationIsNegatedUnlessStandardised) {
  // iOS: user acceleration + gravity, gravity pointing to -z lying face up (the app's iOS frame).
  std::map<std::string, std::string> f = {{"Gyroscope.csv", constant(0.005, 0.01, 50, Vector3d::Zero())},
                                          {"Accelerometer.csv", constant(0, 0.01, 51, Vector3d(0, 0, 0.19))},
                                          {"Gravity.csv", constant(0.002, 0.01, 51, Vector3d(0, 0, -9.80665))},
                                          {"Metadata.csv", metadata_csv("iOS", "false")}};
  Dataset ds = convert(f);
  EXPECT_TRUE(conversion.accel_negated);
  EXPECT_EQ(conversion.accel_source, "Accelerometer.csv + Gravity.csv");
  ASSERT_GT(ds.imu.size(), 40u);
  EXPECT_NEAR((ds.info.R_body_sensor * ds.imu[3].f_s).z(), -(9.80665 - 0.19), 1e-9);
  EXPECT_FALSE(ds.warnings.empty());
  // Standardised frames are Android's: gravity +z face up.
  f["Gravity.csv"] = constant(0.002, 0.01, 51, Vector3d(0, 0, 9.80665));
  f["Metadata.csv"] = metadata_csv("ios", "true");
  ds = convert(f);
  EXPECT_FALSE(conversion.accel_negated);
  EXPECT_NEAR((ds.info.R_body_sensor * ds.imu[3].f_s).z(), -(9.80665 + 0.19), 1e-9);
  // Without Metadata.csv the sign cannot be told: refused.
  f.erase("Metadata.csv");
  EXPECT_NE(error_of([&] { convert(f); }).find("walk: Accelerometer.csv + Gravity.csv without Metadata.csv"), std::string::npos);
}

TEST(Phone, BadInputNamesFileLineAndColumn) {
  auto f = still_face_up();
  f["Gyroscope.csv"] = "time,seconds_elapsed,z,y\n" + ns_text(to_ns(0)) + ",0,1,2\n";
  EXPECT_NE(error_of([&] { convert(f); }).find("walk/Gyroscope.csv"), std::string::npos);
  EXPECT_NE(error_of([&] { convert(f); }).find("'x'"), std::string::npos);
  f = still_face_up();
  f["Magnetometer.csv"] = "time,seconds_elapsed,z,y,x\n" + ns_text(to_ns(0)) + ",0,1,2,3\n" + ns_text(to_ns(0.02)) +
                          ",0.02,1,abc,3\n";
  EXPECT_EQ(error_of([&] { convert(f); }), "walk/Magnetometer.csv:3: column 'y': not a number: 'abc'");
  f = still_face_up();
  f["TotalAcceleration.csv"] = "time,x,y,z\n1718000000000,0,0,9.8\n";  // milliseconds
  EXPECT_EQ(error_of([&] { convert(f); }),
            "walk/TotalAcceleration.csv:2: column 'time': expected nanoseconds since the Unix epoch (about 1.7e18 in "
            "2024), got 1718000000000");
  f = still_face_up();
  f["Metadata.csv"] = "version,platform\n3\n";
  EXPECT_EQ(error_of([&] { convert(f); }), "walk/Metadata.csv:2: 1 cell(s), the header has 2");
  f = still_face_up();
  f["Metadata.csv"] = "platform\nwindows\n";
  EXPECT_EQ(error_of([&] { convert(f); }), "walk/Metadata.csv:2: column 'platform': expected android or ios, got 'windows'");
  EXPECT_NE(error_of([] { convert({{"Gyroscope.csv", constant(0, 0.01, 5, Vector3d::Zero())}}); })
                .find("walk: not a Sensor Logger export: it needs Gyroscope.csv and TotalAcceleration.csv"),
            std::string::npos);
  f = still_face_up();
  f["TotalAcceleration.csv"] = constant(5, 0.01, 10, Vector3d(0, 0, 9.8));  // no overlap with the gyroscope
  EXPECT_NE(error_of([&] { convert(f); }).find("fewer than two IMU samples"), std::string::npos);
}

TEST(Phone, DecodeReportCountsEverySkippedRow) {
  auto f = still_face_up();
  std::string gyro = "time,seconds_elapsed,z,y,x\n";
  const auto row = [](double t, const std::string& x) { return ns_text(to_ns(t)) + ",0," + x + ",0,0\n"; };
  for (int k = 0; k < 60; ++k) gyro += row(0.01 + 0.01 * k, "0.1");
  gyro += row(0.6, "0.1");                                     // line 62: repeats line 61's time
  gyro += row(0.55, "0.1");                                    // line 63: before it
  gyro += ns_text(to_ns(0.61)) + ",0,0.1,,0\n";                // line 64: an empty cell
  gyro += row(0.62, "2e12");                                   // line 65: no sensor value
  for (int k = 0; k < 60; ++k) gyro += row(0.63 + 0.01 * k, "0.1");  // past the accelerometer's end at 1.0 s
  f["Gyroscope.csv"] = gyro;
  std::string acc = "time,seconds_elapsed,z,y,x\n";
  for (int k = 0; k <= 50; ++k)
    if (k < 20 || k > 30) acc += ns_text(to_ns(0.02 * k)) + ",0,9.81,0,0\n";  // a 0.24 s gap from 0.38 s
  f["TotalAcceleration.csv"] = acc;
  const Dataset ds = convert(f);
  const PhoneConversion& c = conversion;
  EXPECT_EQ(c.gyro.rows, 124u);
  EXPECT_EQ(c.gyro.not_later, 2u);
  EXPECT_EQ(c.gyro.empty, 2u);
  EXPECT_EQ(c.imu_in_accel_gap, 22u);   // 0.39 .. 0.60 s (0.61 and 0.62 s were skipped before)
  EXPECT_EQ(c.imu_outside_accel, 22u);  // 1.01 .. 1.22 s
  EXPECT_EQ(ds.imu.size(), c.gyro.used - c.imu_in_accel_gap - c.imu_outside_accel);
  EXPECT_EQ(c.report.problems, 2u + 2u + c.imu_in_accel_gap + c.imu_outside_accel);
  ASSERT_GE(c.report.messages.size(), 4u);
  EXPECT_EQ(c.report.messages[0], "walk/Gyroscope.csv:62: column 'time': 1749536000600000000 repeats line 61's: row skipped");
  EXPECT_EQ(c.report.messages[1], "walk/Gyroscope.csv:63: column 'time': 1749536000550000000 is before line 61's: row skipped");
  EXPECT_EQ(c.report.messages[2], "walk/Gyroscope.csv:64: column 'y': an empty cell: row skipped");
  EXPECT_EQ(c.report.messages[3], "walk/Gyroscope.csv:65: column 'z': 2e+12 is beyond 1e9: row skipped");
  EXPECT_NE(c.report.messages[4].find("inside a gap of TotalAcceleration.csv: row skipped"), std::string::npos);
  EXPECT_EQ(c.report.messages_left_off(), c.report.problems - DecodeReport::kMaxMessages);
  EXPECT_GE(c.imu_gaps, 1u);
}

TEST(Phone, FolderToldByItsFilesAndOpenedAsARecording) {
  const fs::path dir = fs::temp_directory_path() / "imunav_test_phone_export";
  auto f = still_face_up();
  f["GyroscopeUncalibrated.csv"] = constant(0, 0.01, 10, Vector3d::Zero());
  f["Location.csv"] = location_csv({{0.5, 52.5, 13.4, 80.0, 3.0, 2.0, 0, 0, 0, 0}});
  write_phone_export(dir, f);
  EXPECT_TRUE(is_phone_export(dir.string()));
  const OpenedInput in = open_input(dir.string());
  EXPECT_EQ(in.type, LogType::phone);
  EXPECT_STREQ(log_type_name(in.type), "Sensor Logger CSV export");
  EXPECT_EQ(in.dataset.imu.size(), 100u);
  EXPECT_EQ(in.dataset.gnss.size(), 1u);
  EXPECT_EQ(in.phone.unused_files, std::vector<std::string>{"GyroscopeUncalibrated.csv"});
  EXPECT_EQ(in.dataset.info.name, "imunav_test_phone_export");
  write_file_atomic((dir / "imu.csv").string(), "t,ax,ay,az,gx,gy,gz\n");  // now a dataset directory
  EXPECT_FALSE(is_phone_export(dir.string()));
  fs::remove(dir / "imu.csv");
  fs::remove(dir / "TotalAcceleration.csv");
  EXPECT_FALSE(is_phone_export(dir.string()));
  fs::remove_all(dir);
}
