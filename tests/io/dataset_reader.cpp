// Dataset directory reader (io/include/imunav/io/dataset_reader.hpp).
#include <imunav/io/dataset_reader.hpp>

#include <imunav/io/csv.hpp>

#include <gtest/gtest.h>

#include "support/input_error.hpp"

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace fs = std::filesystem;
using imunav::Dataset;
using imunav::InputError;
using imunav::io::read_dataset;

namespace {

using imunav::test::error_of;

// A fresh dataset directory per test.
class DatasetReader : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir = (fs::temp_directory_path() /
           ("imunav_test_dataset_" + std::string(info->name()) + "_" + std::to_string(::getpid())))
              .string();
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }

  void write(const std::string& name, const std::string& text) const { std::ofstream(path(name)) << text; }
  std::string path(const std::string& name) const { return (fs::path(dir) / name).string(); }
  void write_imu() const { write("imu.csv", "t,ax,ay,az,gx,gy,gz\n0.00,0,0,-9.8,0,0,0\n0.01,0.1,0.2,-9.7,0.01,0.02,0.03\n0.02,0,0,-9.8,0,0,0\n"); }

  std::string dir;
};

}  // namespace

TEST_F(DatasetReader, ImuOnly) {
  write_imu();
  const Dataset ds = read_dataset(dir);
  EXPECT_EQ(ds.dir, dir);
  ASSERT_EQ(ds.imu.size(), 3u);
  EXPECT_DOUBLE_EQ(ds.imu[1].t, 0.01);
  EXPECT_EQ(ds.imu[1].f_s, Eigen::Vector3d(0.1, 0.2, -9.7));
  EXPECT_EQ(ds.imu[1].w_s, Eigen::Vector3d(0.01, 0.02, 0.03));
  EXPECT_TRUE(ds.mag.empty());
  EXPECT_TRUE(ds.gnss.empty());
  EXPECT_TRUE(ds.truth.empty());
  EXPECT_TRUE(ds.info.R_body_sensor.isIdentity());
  EXPECT_TRUE(ds.info.gnss_lever_arm_b.isZero());
  EXPECT_TRUE(ds.warnings.empty());
}

TEST_F(DatasetReader, AllFilesAnyColumnOrder) {
  write("imu.csv", "gz,gy,gx,az,ay,ax,t\n3,2,1,-9.8,0.2,0.1,10.0\n0,0,0,-9.8,0,0,10.01\n0,0,0,-9.8,0,0,10.02\n");
  write("mag.csv", "t,mz,my,mx\n10.0,40,5,20\n10.01,41,5,20\n");
  write("gnss.csv",
        "t,lat,lon,alt,h_acc,v_acc,vn,ve,vd,s_acc,fix\n"
        "10.0,40.1,-105.2,1580.5,0.014,0.02,1,2,3,0.07,6\n"
        "10.01,40.1,255.0,1580.5,,,,,,,\n");
  write("truth.csv", "t,lat,lon,alt,qw,qx,qy,qz,vn,ve,vd\n10.0,40.1,-105.2,1580.5,1,0,0,0,0.5,0,0\n");
  write("dataset.json", R"({"name": "n", "description": "d", "start_utc": "2025-08-28T17:30:22.961Z",
    "sensor_to_body": {"rpy_deg": [0, 0, 90]}, "gnss_lever_arm_m": [0.1, -0.05, 0.2], "time_origin": "boot"})");
  const Dataset ds = read_dataset(dir);
  ASSERT_EQ(ds.imu.size(), 3u);
  EXPECT_EQ(ds.imu[0].w_s, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(ds.imu[0].f_s, Eigen::Vector3d(0.1, 0.2, -9.8));
  ASSERT_EQ(ds.mag.size(), 2u);
  EXPECT_EQ(ds.mag[0].m_s, Eigen::Vector3d(20, 5, 40));
  ASSERT_EQ(ds.gnss.size(), 2u);
  const auto& g = ds.gnss[0];
  EXPECT_EQ(g.lat_deg, 40.1);
  EXPECT_EQ(g.lon_deg, -105.2);
  EXPECT_EQ(g.alt_m, 1580.5);
  EXPECT_EQ(g.h_acc_m, 0.014);
  EXPECT_EQ(g.v_acc_m, 0.02);
  EXPECT_EQ(g.v_ned, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(g.s_acc_m_s, 0.07);
  EXPECT_EQ(g.fix, 6);
  const auto& g1 = ds.gnss[1];  // empty optional cells: no value
  EXPECT_EQ(g1.lon_deg, 255.0);
  EXPECT_TRUE(std::isnan(g1.h_acc_m));
  EXPECT_TRUE(std::isnan(g1.v_acc_m));
  EXPECT_TRUE(g1.v_ned.array().isNaN().all());
  EXPECT_TRUE(std::isnan(g1.s_acc_m_s));
  EXPECT_EQ(g1.fix, -1);
  ASSERT_EQ(ds.truth.size(), 1u);
  EXPECT_EQ(ds.truth[0].q_nb, Eigen::Vector4d(1, 0, 0, 0));
  EXPECT_EQ(ds.truth[0].v_ned, Eigen::Vector3d(0.5, 0, 0));
  EXPECT_EQ(ds.info.name, "n");
  EXPECT_EQ(ds.info.description, "d");
  EXPECT_EQ(ds.info.start_utc, "2025-08-28T17:30:22.961Z");
  EXPECT_EQ(ds.info.time_origin, "boot");
  EXPECT_EQ(ds.info.gnss_lever_arm_b, Eigen::Vector3d(0.1, -0.05, 0.2));
  // yaw 90 deg: sensor x is body y.
  EXPECT_TRUE((ds.info.R_body_sensor * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE(ds.warnings.empty()) << ds.warnings.front();
}

TEST_F(DatasetReader, GnssWithoutOptionalColumns) {
  write_imu();
  write("gnss.csv", "t,lat,lon,alt\n0.0,1,2,3\n");
  write("truth.csv", "t,lat,lon,alt\n0.0,1,2,3\n");
  const Dataset ds = read_dataset(dir);
  ASSERT_EQ(ds.gnss.size(), 1u);
  EXPECT_EQ(ds.gnss[0].fix, -1);
  EXPECT_TRUE(std::isnan(ds.gnss[0].h_acc_m));
  EXPECT_TRUE(ds.gnss[0].v_ned.array().isNaN().all());
  EXPECT_TRUE(ds.truth[0].q_nb.array().isNaN().all());
  EXPECT_TRUE(ds.truth[0].v_ned.array().isNaN().all());
}

TEST_F(DatasetReader, MissingDirectoryAndImu) {
  EXPECT_EQ(error_of([&] { read_dataset(dir + "/nope"); }), dir + "/nope: dataset directory does not exist");
  write("mag.csv", "t,mx,my,mz\n");
  EXPECT_EQ(error_of([&] { read_dataset(path("mag.csv")); }),
            path("mag.csv") + ": not a directory (a dataset is a directory holding imu.csv)");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("imu.csv") + ": required file is missing (every dataset needs imu.csv with t,ax,ay,az,gx,gy,gz)");
  write("imu.csv", "t,ax,ay,az,gx,gy,gz\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), path("imu.csv") + ": no data rows (only a header)");
  write("imu.csv", "t,ax,ay,az,gx,gy\n0,1,2,3,4,5\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("imu.csv") + ":1: missing required column 'gz' (the header has: t,ax,ay,az,gx,gy)");
}

TEST_F(DatasetReader, CellErrorsNameFileLineColumn) {
  write("imu.csv", "t,ax,ay,az,gx,gy,gz\n0,0,0,0,0,0,0\n1,0,0,0,abc,0,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), path("imu.csv") + ":3: column 'gx': not a number: 'abc'");
  write("imu.csv", "t,ax,ay,az,gx,gy,gz\n0,0,0,0,0,0,0\n1,0,0,,0,0,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), path("imu.csv") + ":3: column 'az': empty cell (this column requires a value)");
  write("imu.csv", "t,ax,ay,az,gx,gy,gz\n0,0,0,0,0,0,0\n1,0,0,0,0,0,inf\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("imu.csv") + ":3: column 'gz': not a finite number: 'inf' (leave the cell empty for no value)");
}

TEST_F(DatasetReader, TimeMustIncrease) {
  write("imu.csv", "t,ax,ay,az,gx,gy,gz\n0.5,0,0,0,0,0,0\n0.4,0,0,0,0,0,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("imu.csv") + ":3: column 't': time goes backwards: 0.4 after 0.5 (line 2); t must be strictly increasing");
  write("imu.csv", "t,ax,ay,az,gx,gy,gz\n0.5,0,0,0,0,0,0\n\n0.5,0,0,0,0,0,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("imu.csv") + ":4: column 't': time repeats: 0.5 (same as line 2); t must be strictly increasing");
  write_imu();
  write("mag.csv", "t,mx,my,mz\n1,0,0,0\n2,0,0,0\n1.5,0,0,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("mag.csv") + ":4: column 't': time goes backwards: 1.5 after 2 (line 3); t must be strictly increasing");
  write("mag.csv", "t,mx,my,mz\n");
  write("gnss.csv", "t,lat,lon,alt\n1,0,0,0\n1,0,0,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("gnss.csv") + ":3: column 't': time repeats: 1 (same as line 2); t must be strictly increasing");
  write("gnss.csv", "t,lat,lon,alt\n");
  write("truth.csv", "t,lat,lon,alt\n1,0,0,0\n0,0,0,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("truth.csv") + ":3: column 't': time goes backwards: 0 after 1 (line 2); t must be strictly increasing");
}

TEST_F(DatasetReader, LatLonRanges) {
  write_imu();
  write("gnss.csv", "t,lat,lon,alt\n0,90,0,0\n1,90.5,0,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), path("gnss.csv") + ":3: column 'lat': latitude 90.5 deg is outside [-90, 90]");
  write("gnss.csv", "t,lat,lon,alt\n0,-90,-180,0\n1,0,360,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), path("gnss.csv") + ":3: column 'lon': longitude 360 deg is outside [-180, 360)");
  write("gnss.csv", "t,lat,lon,alt\n0,0,-180.1,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), path("gnss.csv") + ":2: column 'lon': longitude -180.1 deg is outside [-180, 360)");
  write("gnss.csv", "t,lat,lon,alt\n");
  write("truth.csv", "t,lat,lon,alt\n0,-91,0,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), path("truth.csv") + ":2: column 'lat': latitude -91 deg is outside [-90, 90]");
}

TEST_F(DatasetReader, GnssFixAndAccuracies) {
  write_imu();
  const std::string fix_msg =
      ":2: column 'fix': fix must be an integer 0..6 (0 none, 2 2D, 3 3D, 4 DGNSS, 5 RTK float, 6 RTK fixed), got ";
  write("gnss.csv", "t,lat,lon,alt,fix\n0,0,0,0,7\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), path("gnss.csv") + fix_msg + "7");
  write("gnss.csv", "t,lat,lon,alt,fix\n0,0,0,0,2.5\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), path("gnss.csv") + fix_msg + "2.5");
  write("gnss.csv", "t,lat,lon,alt,fix\n0,0,0,0,-1\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), path("gnss.csv") + fix_msg + "-1");
  write("gnss.csv", "t,lat,lon,alt,fix\n0,0,0,0,0\n1,0,0,0,3.0\n");
  EXPECT_EQ(read_dataset(dir).gnss[1].fix, 3);
  for (const char* c : {"h_acc", "v_acc", "s_acc"}) {
    write("gnss.csv", std::string("t,lat,lon,alt,") + c + "\n0,0,0,0,0\n1,0,0,0,-0.5\n");
    EXPECT_EQ(error_of([&] { read_dataset(dir); }),
              path("gnss.csv") + ":3: column '" + c + "': negative accuracy -0.5 (a 1-sigma must be >= 0)");
  }
}

TEST_F(DatasetReader, GroupsAllOrNone) {
  write_imu();
  // vn,ve go together; vd may be absent or empty (horizontal velocity only), never alone.
  write("gnss.csv", "t,lat,lon,alt,vn\n0,0,0,0,1\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), path("gnss.csv") + ":1: columns vn,ve must be given together: missing 've'");
  write("gnss.csv", "t,lat,lon,alt,vn,ve,vd\n0,0,0,0,1,,3\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("gnss.csv") + ":2: column 've': empty cell while 'vn' has a value: vn,ve must be all given or all empty");
  write("gnss.csv", "t,lat,lon,alt,vd\n0,0,0,0,1\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), path("gnss.csv") + ":1: column 'vd': vd given without vn,ve");
  write("gnss.csv", "t,lat,lon,alt,vn,ve,vd\n0,0,0,0,,,3\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), path("gnss.csv") + ":2: column 'vd': vd has a value while vn,ve are empty");
  write("gnss.csv", "t,lat,lon,alt,vn,ve\n0,0,0,0,1,2\n");
  {
    const Dataset ds = read_dataset(dir);
    EXPECT_EQ(ds.gnss[0].v_ned.head<2>(), Eigen::Vector2d(1, 2));
    EXPECT_TRUE(std::isnan(ds.gnss[0].v_ned.z()));
  }
  write("gnss.csv", "t,lat,lon,alt,vn,ve,vd\n0,0,0,0,1,2,\n1,0,0,0,1,2,3\n");
  {
    const Dataset ds = read_dataset(dir);
    EXPECT_TRUE(std::isnan(ds.gnss[0].v_ned.z()));
    EXPECT_EQ(ds.gnss[1].v_ned, Eigen::Vector3d(1, 2, 3));
  }
  write("gnss.csv", "t,lat,lon,alt\n");
  write("truth.csv", "t,lat,lon,alt,qw,qx,qy\n0,0,0,0,1,0,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("truth.csv") + ":1: columns qw,qx,qy,qz must be given together: missing 'qz'");
  write("truth.csv", "t,lat,lon,alt,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1,0,0,0,,0,0,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("truth.csv") + ":3: column 'qw': empty cell while 'qx' has a value: qw,qx,qy,qz must be all given or all empty");
  write("truth.csv", "t,lat,lon,alt,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1,0,0,0,,,,\n2,0,0,0,0.5,0.5,0.5,0.5\n");
  const Dataset ds = read_dataset(dir);
  EXPECT_TRUE(ds.truth[1].q_nb.array().isNaN().all());
  EXPECT_EQ(ds.truth[2].q_nb, Eigen::Vector4d(0.5, 0.5, 0.5, 0.5));
  write("truth.csv", "t,lat,lon,alt,qw,qx,qy,qz\n0,0,0,0,1,0,0,0.1\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("truth.csv") + ":2: column 'qw': quaternion qw,qx,qy,qz is not a unit quaternion (norm " +
                imunav::io::format_number(std::sqrt(1.01)) + ", need 1 within 1e-3)");
}

// A value no sensor can give is an input error naming file, line and column, not a number to
// integrate (one 1e300 in imu.csv used to run to the end and write NaN).
TEST_F(DatasetReader, ValuesBeyondAnySensorsRangeAreErrors) {
  write_imu();
  write("imu.csv", "t,ax,ay,az,gx,gy,gz\n0,0,0,-9.8,0,0,0\n0.01,1e300,0,-9.8,0,0,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("imu.csv") + ":3: column 'ax': value 1e+300 m/s^2 is beyond any accelerometer's range (|value| <= 20000 m/s^2)");
  write("imu.csv", "t,ax,ay,az,gx,gy,gz\n0,0,0,-9.8,0,0,0\n0.01,0,0,-9.8,0,-1e6,0\n");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            path("imu.csv") + ":3: column 'gy': value -1e+06 rad/s is beyond any gyroscope's range (|value| <= 1000 rad/s)");
  write("imu.csv", "t,ax,ay,az,gx,gy,gz\n0,0,0,-9.8,0,0,0\n1e300,0,0,-9.8,0,0,0\n");
  EXPECT_NE(error_of([&] { read_dataset(dir); }).find(path("imu.csv") + ":3: column 't': time 1e+300 s"), std::string::npos);
  write_imu();
  write("mag.csv", "t,mx,my,mz\n0,20,1,40\n0.01,20,1e5,40\n");
  EXPECT_NE(error_of([&] { read_dataset(dir); }).find(path("mag.csv") + ":3: column 'my': value 1e+05 uT"), std::string::npos);
  std::filesystem::remove(fs::path(dir) / "mag.csv");
  write("gnss.csv", "t,lat,lon,alt,vn,ve,vd\n0,49,16,300,0,0,0\n1,49,16,3e7,0,0,0\n");
  EXPECT_NE(error_of([&] { read_dataset(dir); }).find(path("gnss.csv") + ":3: column 'alt'"), std::string::npos);
  write("gnss.csv", "t,lat,lon,alt,vn,ve,vd\n0,49,16,300,0,0,0\n1,49,16,300,0,2e4,0\n");
  EXPECT_NE(error_of([&] { read_dataset(dir); }).find(path("gnss.csv") + ":3: column 've'"), std::string::npos);
  // The largest values real sensors give still read.
  write("imu.csv", "t,ax,ay,az,gx,gy,gz\n0,3900,0,-9.8,0,0,0\n0.01,0,-3900,-9.8,35,0,-35\n");
  write("gnss.csv", "t,lat,lon,alt,vn,ve,vd\n0,49,16,-100,0,0,0\n1,49,16,20000,500,0,-100\n");
  EXPECT_NO_THROW(read_dataset(dir));
}

// A misspelt optional column is named with the column it was probably meant to be.
TEST_F(DatasetReader, MisspeltOptionalColumnsAreNamedWithAHint) {
  write_imu();
  write("gnss.csv", "t,lat,lon,alt,hacc,V_ACC,numSV\n0,49,16,300,0.5,0.8,12\n");
  const Dataset ds = read_dataset(dir);
  ASSERT_EQ(ds.warnings.size(), 1u);
  EXPECT_EQ(ds.warnings[0], path("gnss.csv") + ": columns 'hacc', 'V_ACC', 'numSV' are not in the dataset contract and "
                            "were ignored; 'hacc': did you mean 'h_acc'?; 'V_ACC': did you mean 'v_acc'?");
}

TEST_F(DatasetReader, Warnings) {
  write("imu.csv", "t,ax,ay,az,gx,gy,gz,temp\n0,0,0,0,0,0,0,25\n\n1,0,0,0,0,0,0,25\n");
  write("gnss.csv", "t,lat,lon,alt,numSV,pdop\n100,0,0,0,12,1.1\n");
  write("mag.csv", "t,mx,my,mz\n");
  write("dataset.json", R"({"name": "x", "vendor": "acme"})");
  const Dataset ds = read_dataset(dir);
  ASSERT_EQ(ds.warnings.size(), 6u);
  EXPECT_EQ(ds.warnings[0], path("dataset.json") +
                                ": unknown key 'vendor' ignored (the contract defines name, description, start_utc, "
                                "sensor_to_body, gnss_lever_arm_m, time_origin, truth_source, truth_independent)");
  EXPECT_EQ(ds.warnings[1], path("imu.csv") + ": column 'temp' is not in the dataset contract and was ignored");
  EXPECT_EQ(ds.warnings[2], path("imu.csv") + ": 1 blank line between data rows skipped (first at line 3)");
  EXPECT_EQ(ds.warnings[3], path("mag.csv") + ": no data rows");
  EXPECT_EQ(ds.warnings[4],
            path("gnss.csv") + ": columns 'numSV', 'pdop' are not in the dataset contract and were ignored");
  EXPECT_EQ(ds.warnings[5], path("gnss.csv") +
                                ": all 1 samples (t = 100 .. 100) lie outside the IMU time span (t = 0 .. 1); the "
                                "files must share one clock");
  EXPECT_EQ(ds.imu.size(), 2u);
}

TEST_F(DatasetReader, DatasetJsonErrors) {
  write_imu();
  const std::string js = path("dataset.json");
  write("dataset.json", "{\n  \"name\": \"x\",\n  \"description\": \n}\n");
  {
    const std::string e = error_of([&] { read_dataset(dir); });
    EXPECT_EQ(e.rfind(js + ":4: invalid JSON: parse error at line 4, column 1", 0), 0u) << e;
  }
  write("dataset.json", "[1, 2]");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), js + ": expected a JSON object at the top level, got an array of 2");
  write("dataset.json", R"({"name": 3})");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), js + ": key 'name': expected a string, got number 3");
  write("dataset.json", R"({"name": "a", "name": "b"})");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), js + ": duplicate key 'name'");
  write("dataset.json", R"({"sensor_to_body": {"matrix": [[1,0,0],[0,1,0],[0,0,1]], "matrix": [[1,0,0],[0,1,0],[0,0,1]]}})");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), js + ": duplicate key 'sensor_to_body.matrix'");
  write("dataset.json", R"({"start_utc": "28.08.2025"})");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            js + ": key 'start_utc': not an ISO 8601 date/time: \"28.08.2025\" (e.g. \"2025-08-28T17:30:22Z\")");
  write("dataset.json", R"({"gnss_lever_arm_m": [1, 2]})");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), js + ": key 'gnss_lever_arm_m': expected an array of 3 numbers, got an array of 2");
  write("dataset.json", R"({"gnss_lever_arm_m": [1, "2", 3]})");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), js + ": key 'gnss_lever_arm_m[1]': expected a number, got string \"2\"");
  write("dataset.json", R"({"sensor_to_body": [0, 0, 90]})");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            js + ": key 'sensor_to_body': expected an object {\"rpy_deg\": [r, p, y]} or {\"matrix\": [[...], [...], [...]]}, got an array of 3");
  write("dataset.json", R"({"sensor_to_body": {}})");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), js + ": key 'sensor_to_body': give exactly one of 'rpy_deg' and 'matrix'");
  write("dataset.json", R"({"sensor_to_body": {"rpy_deg": [0,0,0], "matrix": [[1,0,0],[0,1,0],[0,0,1]]}})");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }), js + ": key 'sensor_to_body': give exactly one of 'rpy_deg' and 'matrix'");
  write("dataset.json", R"({"sensor_to_body": {"ypr_deg": [0,0,0]}})");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            js + ": key 'sensor_to_body.ypr_deg': unknown key (sensor_to_body takes either 'rpy_deg' or 'matrix')");
  write("dataset.json", R"({"sensor_to_body": {"matrix": [[1,0,0],[0,1,0]]}})");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            js + ": key 'sensor_to_body.matrix': expected an array of 3 rows of 3 numbers, got an array of 2");
  write("dataset.json", R"({"sensor_to_body": {"matrix": [[1,0,0],[0,1,0],[0,0]]}})");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            js + ": key 'sensor_to_body.matrix[2]': expected an array of 3 numbers, got an array of 2");
  // Not orthonormal.
  write("dataset.json", R"({"sensor_to_body": {"matrix": [[1,0,0],[0,1,0],[0,0,1.001]]}})");
  {
    const std::string e = error_of([&] { read_dataset(dir); });
    EXPECT_EQ(e.rfind(js + ": key 'sensor_to_body.matrix': not a rotation matrix: max |R^T R - I| = 0.002", 0), 0u) << e;
  }
  // A reflection (det -1).
  write("dataset.json", R"({"sensor_to_body": {"matrix": [[0,1,0],[1,0,0],[0,0,1]]}})");
  EXPECT_EQ(error_of([&] { read_dataset(dir); }),
            js + ": key 'sensor_to_body.matrix': not a rotation matrix: max |R^T R - I| = 0, det = -1 (need orthonormal "
                 "with det +1 within 1e-6)");
  // Within tolerance is accepted.
  write("dataset.json", R"({"sensor_to_body": {"matrix": [[1,0,0],[0,1,0],[0,0,1.0000001]]}})");
  EXPECT_NO_THROW(read_dataset(dir));
}

TEST_F(DatasetReader, ExampleRtkWalk) {
  const std::string example = std::string(IMUNAV_SOURCE_DIR) + "/examples/rtk-walk";
  const auto t0 = std::chrono::steady_clock::now();
  const Dataset ds = read_dataset(example);
  const auto t1 = std::chrono::steady_clock::now();
  std::printf("[ timing ] read_dataset(examples/rtk-walk): %.2f ms\n",
              std::chrono::duration<double, std::milli>(t1 - t0).count());
  EXPECT_EQ(ds.imu.size(), 20455u);
  EXPECT_EQ(ds.gnss.size(), 536u);
  EXPECT_EQ(ds.truth.size(), 536u);
  EXPECT_TRUE(ds.mag.empty());
  Eigen::Matrix3d M;
  M << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  EXPECT_EQ(ds.info.R_body_sensor, M);
  EXPECT_EQ(ds.info.gnss_lever_arm_b, Eigen::Vector3d(0, -0.05, 0));
  EXPECT_EQ(ds.info.name, "rtk-walk");
  EXPECT_EQ(ds.info.start_utc, "2025-08-28T17:30:22.961Z");
  EXPECT_TRUE(ds.warnings.empty());
  // First rows as in the files.
  EXPECT_DOUBLE_EQ(ds.imu[0].t, 408640.961);
  EXPECT_EQ(ds.imu[0].f_s, Eigen::Vector3d(-0.166713, -0.068647, 9.914523));
  EXPECT_EQ(ds.gnss[0].fix, 6);
  EXPECT_EQ(ds.gnss[0].h_acc_m, 0.014);
  EXPECT_EQ(ds.gnss[0].lat_deg, 40.0966916);
  EXPECT_TRUE(ds.truth[0].q_nb.array().isNaN().all());
  EXPECT_EQ(ds.truth[0].v_ned, Eigen::Vector3d(0.001, -0.002, -0.027));
  // Body frame at rest: z down reads about -9.9 m/s^2.
  EXPECT_LT((ds.info.R_body_sensor * ds.imu[0].f_s).z(), -9.5);
}
