// write_dataset -> read_dataset reproduces the data exactly (every double bit for bit, NaN where
// no value); data the contract cannot hold is refused before anything is written.
#include <gtest/gtest.h>

#include <imunav/io/csv.hpp>
#include <imunav/io/dataset_reader.hpp>
#include <imunav/io/dataset_writer.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <stdexcept>

namespace fs = std::filesystem;
using namespace imunav;
using namespace imunav::io;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("imunav_test_dataset_writer_" + name);
  fs::remove_all(d);
  return d;
}

// Bitwise equality, so that -0.0 != 0.0 and NaN == NaN.
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b)); }
template <class V>
bool same_v(const V& a, const V& b) {
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (!same(a[i], b[i])) return false;
  return true;
}

void expect_same(const Dataset& a, const Dataset& b) {
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t i = 0; i < a.imu.size(); ++i) {
    ASSERT_TRUE(same(a.imu[i].t, b.imu[i].t)) << i;
    ASSERT_TRUE(same_v(a.imu[i].f_s, b.imu[i].f_s)) << i;
    ASSERT_TRUE(same_v(a.imu[i].w_s, b.imu[i].w_s)) << i;
  }
  ASSERT_EQ(a.mag.size(), b.mag.size());
  for (std::size_t i = 0; i < a.mag.size(); ++i) {
    ASSERT_TRUE(same(a.mag[i].t, b.mag[i].t));
    ASSERT_TRUE(same_v(a.mag[i].m_s, b.mag[i].m_s));
  }
  ASSERT_EQ(a.gnss.size(), b.gnss.size());
  for (std::size_t i = 0; i < a.gnss.size(); ++i) {
    const GnssSample &x = a.gnss[i], &y = b.gnss[i];
    ASSERT_TRUE(same(x.t, y.t) && same(x.lat_deg, y.lat_deg) && same(x.lon_deg, y.lon_deg) && same(x.alt_m, y.alt_m)) << i;
    ASSERT_TRUE(same(x.h_acc_m, y.h_acc_m) && same(x.v_acc_m, y.v_acc_m) && same(x.s_acc_m_s, y.s_acc_m_s)) << i;
    ASSERT_TRUE(same_v(x.v_ned, y.v_ned)) << i;
    ASSERT_EQ(x.fix, y.fix) << i;
  }
  ASSERT_EQ(a.truth.size(), b.truth.size());
  for (std::size_t i = 0; i < a.truth.size(); ++i) {
    const TruthSample &x = a.truth[i], &y = b.truth[i];
    ASSERT_TRUE(same(x.t, y.t) && same(x.lat_deg, y.lat_deg) && same(x.lon_deg, y.lon_deg) && same(x.alt_m, y.alt_m)) << i;
    ASSERT_TRUE(same_v(x.v_ned, y.v_ned)) << i;
    ASSERT_TRUE(same_v(x.q_nb, y.q_nb)) << i;
  }
  EXPECT_EQ(a.info.name, b.info.name);
  EXPECT_EQ(a.info.description, b.info.description);
  EXPECT_EQ(a.info.start_utc, b.info.start_utc);
  EXPECT_EQ(a.info.time_origin, b.info.time_origin);
  EXPECT_TRUE(same_v(a.info.R_body_sensor.reshaped(), b.info.R_body_sensor.reshaped()));
  EXPECT_TRUE(same_v(a.info.gnss_lever_arm_b, b.info.gnss_lever_arm_b));
}

Dataset random_dataset(unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::uniform_int_distribution<int> e(-300, 30);
  // Values spread over many magnitudes (up to 1e3: inside every sensor's range, which the reader
  // enforces), with awkward ones mixed in.
  auto wild = [&] {
    const double v = u(rng) * std::pow(10.0, e(rng) / 10.0);
    switch (rng() % 16) {
      case 0: return -0.0;
      case 1: return 0.1;
      case 2: return 5e-324;  // the smallest subnormal
      case 3: return std::nextafter(1.0, 2.0);
      default: return v;
    }
  };
  Dataset ds;
  double t = 12345.678;
  for (int i = 0; i < 500; ++i) {
    t = std::nextafter(t + std::abs(u(rng)) * 0.01, 1e300);
    ds.imu.push_back({t, Eigen::Vector3d(wild(), wild(), wild()), Eigen::Vector3d(wild(), wild(), wild())});
    if (i % 4 == 0) ds.mag.push_back({t, Eigen::Vector3d(wild(), wild(), wild())});
    if (i % 10 == 0) {
      GnssSample g;
      g.t = t;
      g.lat_deg = u(rng) * 90;
      g.lon_deg = u(rng) * 180;
      g.alt_m = wild();
      if (i % 20) g.h_acc_m = std::abs(wild());
      g.v_acc_m = std::abs(wild());
      if (i % 30) g.v_ned = Eigen::Vector3d(wild(), wild(), wild());
      if (i % 40) g.s_acc_m_s = std::abs(u(rng));
      g.fix = i % 3 ? static_cast<int>(rng() % 7) : -1;
      ds.gnss.push_back(g);
      TruthSample s;
      s.t = t;
      s.lat_deg = u(rng) * 90;
      s.lon_deg = u(rng) * 180;
      s.alt_m = wild();
      if (i % 20) s.v_ned = Eigen::Vector3d(u(rng), u(rng), u(rng));
      if (i % 30) s.q_nb = Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized();
      ds.truth.push_back(s);
    }
  }
  ds.info.name = "random \"quoted\" name";
  ds.info.description = "line one\nline two, with unicode: \xC2\xB5T";
  ds.info.start_utc = "2025-08-28T17:30:22.961Z";
  ds.info.time_origin = "seconds since the start";
  ds.info.R_body_sensor = rotation_from_rpy_deg(12.3, -45.6, 178.9);
  ds.info.gnss_lever_arm_b = Eigen::Vector3d(0.1, -0.05, 1e-9);
  return ds;
}

}  // namespace

TEST(DatasetWriter, RoundTripIsExact) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const Dataset ds = random_dataset(seed);
    const fs::path d = temp_dir("random" + std::to_string(seed));
    write_dataset(ds, d.string());
    for (const auto& f : fs::directory_iterator(d)) EXPECT_NE(f.path().extension(), ".tmp") << f.path();
    const Dataset back = read_dataset(d.string());
    expect_same(ds, back);
    EXPECT_TRUE(back.warnings.empty()) << back.warnings.front();
  }
}

TEST(DatasetWriter, BundledExampleRoundTrips) {
  const Dataset ds = read_dataset(std::string(IMUNAV_SOURCE_DIR) + "/examples/rtk-walk");
  const fs::path d = temp_dir("example");
  write_dataset(ds, d.string());
  expect_same(ds, read_dataset(d.string()));
}

TEST(DatasetWriter, OptionalColumnsOnlyWhenGiven) {
  Dataset ds;
  ds.imu = {{0.0, Eigen::Vector3d(0, 0, -9.8), Eigen::Vector3d::Zero()}, {0.01, Eigen::Vector3d(0, 0, -9.8), Eigen::Vector3d::Zero()}};
  GnssSample g;
  g.t = 0.005;
  g.lat_deg = 49;
  g.lon_deg = 16;
  g.alt_m = 300;
  ds.gnss = {g};
  EXPECT_EQ(gnss_csv_text(ds.gnss), "t,lat,lon,alt\n0.005,49,16,300\n");
  ds.gnss[0].fix = 3;
  ds.gnss[0].h_acc_m = 2.5;
  EXPECT_EQ(gnss_csv_text(ds.gnss), "t,lat,lon,alt,h_acc,fix\n0.005,49,16,300,2.5,3\n");
  EXPECT_EQ(imu_csv_text(ds.imu), "t,ax,ay,az,gx,gy,gz\n0,0,0,-9.8,0,0,0\n0.01,0,0,-9.8,0,0,0\n");
}

TEST(DatasetWriter, StaleOptionalFilesAreRemoved) {
  const fs::path d = temp_dir("stale");
  Dataset ds = random_dataset(4);
  write_dataset(ds, d.string());
  ASSERT_TRUE(fs::exists(d / "truth.csv"));
  ds.truth.clear();
  ds.mag.clear();
  write_dataset(ds, d.string());
  EXPECT_FALSE(fs::exists(d / "truth.csv"));
  EXPECT_FALSE(fs::exists(d / "mag.csv"));
  EXPECT_TRUE(fs::exists(d / "gnss.csv"));
}

TEST(DatasetWriter, RefusesDataTheContractCannotHold) {
  const fs::path d = temp_dir("refuse");
  Dataset ds = random_dataset(5);
  Dataset a = ds;
  a.gnss[1].v_ned[1] = NAN;  // vn given, ve not
  EXPECT_THROW(write_dataset(a, d.string()), std::invalid_argument);
  Dataset a2 = ds;
  a2.gnss[1].v_ned.head<2>().setConstant(NAN);  // vd without vn,ve
  EXPECT_THROW(write_dataset(a2, d.string()), std::invalid_argument);
  EXPECT_FALSE(fs::exists(d));  // nothing written
  Dataset b = ds;
  b.imu[3].f_s[0] = INFINITY;
  EXPECT_THROW(write_dataset(b, d.string()), std::invalid_argument);
  Dataset c = ds;
  c.imu[3].t = NAN;
  EXPECT_THROW(write_dataset(c, d.string()), std::invalid_argument);
  Dataset e = ds;
  e.info.R_body_sensor(0, 0) = 2;
  EXPECT_THROW(write_dataset(e, d.string()), std::invalid_argument);
  Dataset f = ds;
  f.truth[1].q_nb[3] = NAN;
  EXPECT_THROW(write_dataset(f, d.string()), std::invalid_argument);
  try {
    write_dataset(a, d.string());
  } catch (const std::invalid_argument& x) {
    EXPECT_NE(std::string(x.what()).find("gnss.csv row 2: column 'vn'"), std::string::npos) << x.what();
  }
}

// Horizontal-only velocity (vd empty, as NMEA and phones give it) reads back as written.
TEST(DatasetWriter, HorizontalOnlyVelocityRoundTrips) {
  const fs::path d = temp_dir("horizontal");
  Dataset ds = random_dataset(5);
  for (auto& g : ds.gnss) g.v_ned.z() = NAN;
  ds.gnss[2].v_ned.setConstant(NAN);  // and one row without any velocity
  write_dataset(ds, d.string());
  const Dataset back = imunav::io::read_dataset(d.string());
  ASSERT_EQ(back.gnss.size(), ds.gnss.size());
  for (std::size_t i = 0; i < ds.gnss.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(std::isnan(back.gnss[i].v_ned[k]), std::isnan(ds.gnss[i].v_ned[k])) << i << " " << k;
      if (!std::isnan(ds.gnss[i].v_ned[k])) {
        EXPECT_EQ(back.gnss[i].v_ned[k], ds.gnss[i].v_ned[k]);
      }
    }
  }
}

TEST(DatasetWriter, AtomicFileWrite) {
  const fs::path d = temp_dir("atomic");
  fs::create_directories(d);
  write_file_atomic((d / "a.txt").string(), "hello\n");
  EXPECT_EQ(read_file((d / "a.txt").string()), "hello\n");
  EXPECT_FALSE(fs::exists(d / "a.txt.tmp"));
  EXPECT_THROW(write_file_atomic((d / "missing-dir" / "a.txt").string(), "x"), std::runtime_error);
}
