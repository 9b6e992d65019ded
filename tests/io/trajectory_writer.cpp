// trajectory.csv writer and reader (io/include/imunav/io/trajectory_writer.hpp).
#include <imunav/io/trajectory_writer.hpp>

#include <imunav/io/csv.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <unistd.h>

namespace fs = std::filesystem;
using imunav::InputError;
using imunav::io::read_trajectory;
using imunav::TrajectoryRow;
using imunav::io::TrajectoryWriter;

namespace {

const char* const kContractHeader =
    "t,lat,lon,alt,n,e,d,vn,ve,vd,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,sigma_n,sigma_e,sigma_d,sigma_vn,sigma_ve,"
    "sigma_vd,sigma_roll_deg,sigma_pitch_deg,sigma_yaw_deg";

std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

class TrajectoryFile : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir = fs::temp_directory_path() / ("imunav_test_traj_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    path = (dir / "trajectory.csv").string();
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path dir;
  std::string path;
};

TrajectoryRow sample_row(double t, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  TrajectoryRow r;
  r.t = t;
  r.lat = 40.0966916 + 1e-4 * u(rng);
  r.lon = -105.1471665 + 1e-4 * u(rng);
  r.alt = 1580.048 + u(rng);
  r.p_ned = Eigen::Vector3d(100 * u(rng), 100 * u(rng), u(rng));
  r.v_ned = Eigen::Vector3d(u(rng), u(rng), 0.1 * u(rng));
  Eigen::Vector4d q(u(rng), u(rng), u(rng), u(rng));
  r.q_nb = q.normalized();
  r.rpy_deg = Eigen::Vector3d(10 * u(rng), 10 * u(rng), 180 * u(rng));
  r.sigma_p = Eigen::Vector3d(0.01, 0.02, 0.03) * (1.5 + u(rng));
  r.sigma_v = Eigen::Vector3d(0.001, 0.002, 0.003) * (1.5 + u(rng));
  r.sigma_rpy_deg = Eigen::Vector3d(0.1, 0.2, 1.5) * (1.5 + u(rng));
  r.b_g = Eigen::Vector3d(1e-4 * u(rng), 1e-4 * u(rng), 1e-4 * u(rng));
  r.b_a = Eigen::Vector3d(0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng));
  r.m_n = Eigen::Vector3d(20 + u(rng), 3 * u(rng), 45 + u(rng));
  r.b_m = Eigen::Vector3d(5 * u(rng), 5 * u(rng), 5 * u(rng));
  return r;
}

void expect_near3(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol, const char* what) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], tol) << what << "[" << i << "]";
}

}  // namespace

TEST_F(TrajectoryFile, HeaderHasExactlyTheContractColumns) {
  EXPECT_EQ(imunav::io::trajectory_header(false), kContractHeader);
  EXPECT_EQ(imunav::io::trajectory_header(true),
            std::string(kContractHeader) + ",bgx,bgy,bgz,bax,bay,baz,mn,me,md,bmx,bmy,bmz");
  EXPECT_EQ(imunav::io::trajectory_columns().size(), 26u);
  EXPECT_EQ(imunav::io::trajectory_extra_columns().size(), 12u);
}

TEST_F(TrajectoryFile, FormattingOfOneRow) {
  TrajectoryRow r;
  r.t = 408640.961;
  r.lat = 40.0966916;
  r.lon = -105.1471665;
  r.alt = 1580.048;
  r.p_ned = Eigen::Vector3d(1.23456, -0.00004, -0.00006);
  r.v_ned = Eigen::Vector3d(0.5, -1.25, 0.0);
  r.q_nb = Eigen::Vector4d(1, 0, 0, 0);
  r.rpy_deg = Eigen::Vector3d(0.1, -0.2, 179.999999);
  r.sigma_p = Eigen::Vector3d(0.01, 0.02, 0.03);
  r.sigma_v = Eigen::Vector3d(0.001, 0.002, 0.003);
  r.sigma_rpy_deg = Eigen::Vector3d(0.1, 0.2, 1.5);
  r.b_g = Eigen::Vector3d(1e-5, -2e-9, 0);
  r.b_a = Eigen::Vector3d(0.01, -0.02, 0.03);
  r.m_n = Eigen::Vector3d(20.5, -3.25, 45.125);
  r.b_m = Eigen::Vector3d(1, 2, 3);
  // -0.00004 rounds to "0.0000", not "-0.0000".
  {
    TrajectoryWriter w(path, true);
    w.write(r);
    w.close();
    EXPECT_EQ(w.rows_written(), 1u);
    EXPECT_EQ(w.nonfinite_cells(), 0u);
  }
  EXPECT_EQ(slurp(path), std::string(kContractHeader) + ",bgx,bgy,bgz,bax,bay,baz,mn,me,md,bmx,bmy,bmz\n" +
                             "408640.961000,40.096691600,-105.147166500,1580.0480,1.2346,0.0000,-0.0001,0.5000,-1.2500,"
                             "0.0000,1.000000000,0.000000000,0.000000000,0.000000000,0.10000,-0.20000,180.00000,"
                             "0.01000,0.02000,0.03000,0.00100,0.00200,0.00300,0.10000,0.20000,1.50000,"
                             "0.000010000,-0.000000002,0.000000000,0.010000,-0.020000,0.030000,"
                             "20.5000,-3.2500,45.1250,1.0000,2.0000,3.0000\n");
}

TEST_F(TrajectoryFile, MatchesPrintfOnRandomValues) {
  // The fast formatter agrees with "%.*f" except possibly in the last digit at exact ties.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-2000.0, 2000.0);
  TrajectoryWriter w(path, false);
  std::vector<double> values;
  for (int i = 0; i < 2000; ++i) {
    TrajectoryRow r;
    r.t = 1e9 + i;
    r.lat = u(rng) / 30;
    r.lon = u(rng) / 10;
    r.alt = u(rng);
    values.push_back(r.lat);
    w.write(r);
  }
  w.close();
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  int mismatches = 0;
  for (double v : values) {
    std::getline(f, line);
    const std::string cell = line.substr(line.find(',') + 1, line.find(',', line.find(',') + 1) - line.find(',') - 1);
    char expect[64];
    std::snprintf(expect, sizeof expect, "%.9f", v);
    if (cell != expect) ++mismatches;
  }
  EXPECT_EQ(mismatches, 0);
}

TEST_F(TrajectoryFile, RoundTripWithExtras) {
  std::mt19937_64 rng(42);
  std::vector<TrajectoryRow> rows;
  for (int i = 0; i < 500; ++i) rows.push_back(sample_row(408640.0 + 0.01 * i, rng));
  {
    TrajectoryWriter w(path, true);
    for (const auto& r : rows) w.write(r);
    w.close();
  }
  const auto back = read_trajectory(path);
  ASSERT_EQ(back.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto &a = rows[i], &b = back[i];
    EXPECT_NEAR(a.t, b.t, 5e-7);
    EXPECT_NEAR(a.lat, b.lat, 5e-10);
    EXPECT_NEAR(a.lon, b.lon, 5e-10);
    EXPECT_NEAR(a.alt, b.alt, 5e-5);
    expect_near3(a.p_ned, b.p_ned, 5e-5, "p_ned");
    expect_near3(a.v_ned, b.v_ned, 5e-5, "v_ned");
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(a.q_nb[k], b.q_nb[k], 5e-10);
    expect_near3(a.rpy_deg, b.rpy_deg, 5e-6, "rpy");
    expect_near3(a.sigma_p, b.sigma_p, 5e-6, "sigma_p");
    expect_near3(a.sigma_v, b.sigma_v, 5e-6, "sigma_v");
    expect_near3(a.sigma_rpy_deg, b.sigma_rpy_deg, 5e-6, "sigma_rpy");
    expect_near3(a.b_g, b.b_g, 5e-10, "b_g");
    expect_near3(a.b_a, b.b_a, 5e-7, "b_a");
    expect_near3(a.m_n, b.m_n, 5e-5, "m_n");
    expect_near3(a.b_m, b.b_m, 5e-5, "b_m");
  }
}

TEST_F(TrajectoryFile, RoundTripWithoutExtrasAndNaN) {
  std::mt19937_64 rng(1);
  TrajectoryRow r = sample_row(1.0, rng);
  r.sigma_rpy_deg[2] = std::numeric_limits<double>::quiet_NaN();
  r.lat = std::numeric_limits<double>::infinity();
  {
    TrajectoryWriter w(path, false);
    w.write(r);
    w.close();
    EXPECT_EQ(w.nonfinite_cells(), 2u);
  }
  const std::string text = slurp(path);
  EXPECT_EQ(text.substr(0, text.find('\n')), kContractHeader);
  EXPECT_EQ(text.compare(text.size() - 2, 2, ",\n"), 0) << text;  // empty last cell
  const auto back = read_trajectory(path);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_TRUE(std::isnan(back[0].lat));
  EXPECT_TRUE(std::isnan(back[0].sigma_rpy_deg[2]));
  EXPECT_NEAR(back[0].sigma_rpy_deg[1], r.sigma_rpy_deg[1], 5e-6);
  EXPECT_TRUE(back[0].b_g.array().isNaN().all());
  EXPECT_TRUE(back[0].b_m.array().isNaN().all());
}

TEST_F(TrajectoryFile, TempFileUntilClose) {
  std::mt19937_64 rng(3);
  {
    TrajectoryWriter w(path, true);
    w.write(sample_row(0.0, rng));
    EXPECT_TRUE(fs::exists(path + ".tmp"));
    EXPECT_FALSE(fs::exists(path));
    w.close();
    EXPECT_FALSE(fs::exists(path + ".tmp"));
    EXPECT_TRUE(fs::exists(path));
    w.close();  // a second close does nothing
    EXPECT_THROW(w.write(sample_row(1.0, rng)), std::logic_error);
  }
  EXPECT_TRUE(fs::exists(path));
  EXPECT_EQ(read_trajectory(path).size(), 1u);
}

TEST_F(TrajectoryFile, DestructorWithoutCloseRemovesTemp) {
  std::mt19937_64 rng(3);
  {
    TrajectoryWriter w(path, true);
    for (int i = 0; i < 10000; ++i) w.write(sample_row(i, rng));  // more than one buffer
  }
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_FALSE(fs::exists(path));
}

TEST_F(TrajectoryFile, CloseReplacesAnOldFile) {
  std::ofstream(path) << "old\n";
  std::mt19937_64 rng(3);
  {
    TrajectoryWriter w(path, false);
    w.write(sample_row(0.0, rng));
    // Until close(), the old file is untouched.
    EXPECT_EQ(slurp(path), "old\n");
    w.close();
  }
  EXPECT_EQ(read_trajectory(path).size(), 1u);
}

TEST_F(TrajectoryFile, CannotOpen) {
  try {
    TrajectoryWriter w((dir / "no" / "such" / "trajectory.csv").string(), false);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "no" / "such" / "trajectory.csv.tmp").string() +
                                         ": cannot open for writing: No such file or directory");
  }
}

TEST_F(TrajectoryFile, ReaderErrors) {
  std::ofstream(path) << "t,lat,lon\n1,2,3\n";
  try {
    read_trajectory(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ":1: missing required columns 'alt', 'n',", 0), 0u) << e.what();
  }
  std::mt19937_64 rng(3);
  {
    TrajectoryWriter w(path, false);
    w.write(sample_row(2.0, rng));
    w.write(sample_row(1.0, rng));
    w.close();
  }
  try {
    read_trajectory(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ":3: column 't': time goes backwards: 1 after 2 (line 2); t must be strictly increasing");
  }
}

TEST_F(TrajectoryFile, WriteSpeed) {
  // Prints the time for 200000 rows with extra columns (not asserted).
  std::mt19937_64 rng(5);
  const TrajectoryRow base = sample_row(0.0, rng);
  const int n = 200000;
  const auto t0 = std::chrono::steady_clock::now();
  {
    TrajectoryWriter w(path, true);
    TrajectoryRow r = base;
    for (int i = 0; i < n; ++i) {
      r.t = 408640.0 + 0.01 * i;
      r.p_ned[0] = 1e-3 * i;
      w.write(r);
    }
    w.close();
  }
  const auto t1 = std::chrono::steady_clock::now();
  const auto rows = read_trajectory(path);
  const auto t2 = std::chrono::steady_clock::now();
  EXPECT_EQ(rows.size(), static_cast<std::size_t>(n));
  std::printf("[ timing ] TrajectoryWriter: %d rows (38 columns, %.0f MB) in %.3f s; read_trajectory: %.3f s\n", n,
              fs::file_size(path) / 1e6, std::chrono::duration<double>(t1 - t0).count(),
              std::chrono::duration<double>(t2 - t1).count());
}
