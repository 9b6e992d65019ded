// Geomagnetic field: the shipped World Magnetic Models (WMM2015v2, WMM2020, WMM2025) through
// GeographicLib against independent check values, the choice of the model of a date, and the
// WMM.COF -> GeographicLib conversion of the shipped model files.
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "imunav/earth/magnetic.hpp"
#include "imunav/earth/wmm_convert.hpp"

namespace {

namespace fs = std::filesystem;
using imunav::earth::Geodetic;
using imunav::earth::MagneticField;

const std::string kShippedDir = std::string(IMUNAV_SOURCE_DIR) + "/earth/data/magnetic";

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A scratch directory, removed with its contents when the test ends.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("imunav_" + std::string(info->name()) + "_" +
             std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no std::runtime_error thrown";
  return {};
}

struct Crosscheck {
  double year, lat, lon, height_km, north, east, down, decl, incl;
};

std::vector<Crosscheck> read_crosscheck(const std::string& model) {
  const std::string path = std::string(IMUNAV_TEST_DATA_DIR) + "/wmm/" + model + "_crosscheck.csv";
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "decimal_year,lat_deg,lon_deg,height_km,north_nT,east_nT,down_nT,decl_deg,incl_deg");
  std::vector<Crosscheck> rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::istringstream s(line);
    Crosscheck r{};
    char c1, c2, c3, c4, c5, c6, c7, c8;
    s >> r.year >> c1 >> r.lat >> c2 >> r.lon >> c3 >> r.height_km >> c4 >> r.north >> c5 >>
        r.east >> c6 >> r.down >> c7 >> r.decl >> c8 >> r.incl;
    EXPECT_TRUE(s && c1 == ',' && c8 == ',') << "bad row: " << line;
    rows.push_back(r);
  }
  return rows;
}

// Every row of each model's check values: field components within 10 nT, angles within 0.01 deg.
void expect_matches_crosscheck(const MagneticField& field, const std::vector<Crosscheck>& rows) {
  ASSERT_EQ(rows.size(), 30u);
  for (const auto& r : rows) {
    const Geodetic at{r.lat, r.lon, r.height_km * 1000};
    const Eigen::Vector3d b_nT = field.field_ned_ut(at, r.year) * 1000;
    const std::string where = "year " + std::to_string(r.year) + " lat " + std::to_string(r.lat) +
                              " lon " + std::to_string(r.lon);
    EXPECT_NEAR(b_nT.x(), r.north, 10.0) << where;
    EXPECT_NEAR(b_nT.y(), r.east, 10.0) << where;
    EXPECT_NEAR(b_nT.z(), r.down, 10.0) << where;
    EXPECT_NEAR(field.declination_deg(at, r.year), r.decl, 0.01) << where;
    EXPECT_NEAR(field.inclination_deg(at, r.year), r.incl, 0.01) << where;
  }
}

TEST(MagneticField, MatchesWmm2025TestValues) {
  expect_matches_crosscheck(MagneticField(), read_crosscheck("wmm2025"));  // the default model
}
TEST(MagneticField, MatchesWmm2020TestValues) {
  expect_matches_crosscheck(MagneticField("wmm2020", kShippedDir), read_crosscheck("wmm2020"));
}
TEST(MagneticField, MatchesWmm2015v2TestValues) {
  expect_matches_crosscheck(MagneticField("wmm2015", kShippedDir), read_crosscheck("wmm2015v2"));
}

// The model of a date: the newest whose interval holds it; outside all, the nearest edge.
TEST(WmmForDate, PicksTheModelOfTheDate) {
  using imunav::earth::wmm_for_date;
  const struct {
    double year;
    const char* name;
    double used;
    bool clamped;
  } cases[] = {{2018.3, "wmm2015", 2018.3, false}, {2020.0, "wmm2020", 2020.0, false},
               {2024.99, "wmm2020", 2024.99, false}, {2025.0, "wmm2025", 2025.0, false},
               {2029.5, "wmm2025", 2029.5, false}, {2030.0, "wmm2025", 2030.0, false},
               {2012.0, "wmm2015", 2015.0, true}, {2031.2, "wmm2025", 2030.0, true}};
  for (const auto& c : cases) {
    const auto w = wmm_for_date(c.year);
    EXPECT_EQ(w.name, c.name) << c.year;
    EXPECT_EQ(w.decimal_year, c.used) << c.year;
    EXPECT_EQ(w.clamped, c.clamped) << c.year;
    // The chosen model's own file agrees with the table and can evaluate the date it is given.
    const MagneticField f(w.name, kShippedDir);
    EXPECT_LE(f.min_year(), w.decimal_year) << w.name;
    EXPECT_GE(f.max_year(), w.decimal_year) << w.name;
    EXPECT_NO_THROW(f.field_ned_ut({49.2, 16.6, 250}, w.decimal_year));
  }
  EXPECT_EQ(wmm_for_date(2018.3).title, "WMM2015v2");
}

// A recording of 2018 evaluated with WMM2025 at 2025.0 (what a single model would do) is
// measurably off; with the model of its date it matches the check values (Brno, 2018).
TEST(WmmForDate, TheModelOfTheDateDiffersFromTheNewestOne) {
  const Geodetic brno{49.2265, 16.5762, 0};
  const auto w = imunav::earth::wmm_for_date(2018.0);
  const Eigen::Vector3d b_2018 = MagneticField(w.name, kShippedDir).field_ned_ut(brno, 2018.0);
  const Eigen::Vector3d b_2025 = MagneticField("wmm2025", kShippedDir).field_ned_ut(brno, 2025.0);
  EXPECT_GT((b_2018 - b_2025).norm(), 0.1);  // uT: secular variation over seven years
}

TEST(MagneticField, ValidityInterval) {
  const MagneticField field("wmm2025", kShippedDir);
  EXPECT_EQ(field.min_year(), 2025.0);
  EXPECT_EQ(field.max_year(), 2030.0);
  const Geodetic brno{49.2265, 16.5762, 250};
  EXPECT_NO_THROW(field.field_ned_ut(brno, 2025.0));
  EXPECT_NO_THROW(field.field_ned_ut(brno, 2030.0));
  for (const auto& [year, text] : {std::pair{2024.5, "2024.5"}, std::pair{2030.25, "2030.25"}}) {
    const std::string msg = error_of([&, y = year] { field.field_ned_ut(brno, y); });
    EXPECT_NE(msg.find(text), std::string::npos) << msg;
    EXPECT_NE(msg.find("[2025, 2030]"), std::string::npos) << msg;
  }
  EXPECT_THROW(field.declination_deg(brno, 2031.0), std::runtime_error);
  EXPECT_THROW(field.inclination_deg(brno, 2024.0), std::runtime_error);
}

TEST(MagneticField, MissingFilesAreNamed) {
  const ScratchDir dir;
  const std::string meta = (dir.path() / "wmm2025.wmm").string();
  std::string msg = error_of([&] { MagneticField("wmm2025", dir.path().string()); });
  EXPECT_NE(msg.find(meta), std::string::npos) << msg;

  // Metadata present, coefficients missing: the coefficient file is named.
  fs::copy_file(kShippedDir + "/wmm2025.wmm", meta);
  msg = error_of([&] { MagneticField("wmm2025", dir.path().string()); });
  EXPECT_NE(msg.find(meta + ".cof"), std::string::npos) << msg;
}

// Sets an environment variable for the scope, restoring the previous state afterwards.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    const char* old = std::getenv(name);
    had_ = old != nullptr;
    if (had_) old_ = old;
    setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (had_)
      setenv(name_, old_.c_str(), 1);
    else
      unsetenv(name_);
  }

 private:
  const char* name_;
  bool had_ = false;
  std::string old_;
};

TEST(MagneticField, DataDirFromEnvironment) {
  const ScratchDir dir;
  const fs::path magnetic = dir.path() / "magnetic";
  fs::create_directories(magnetic);
  for (const char* file : {"wmm2025.wmm", "wmm2025.wmm.cof"})
    fs::copy_file(fs::path(kShippedDir) / file, magnetic / file);
  const ScopedEnv env("IMUNAV_DATA_DIR", dir.path().string());
  EXPECT_EQ(imunav::earth::default_data_dir(), dir.path().string());
  EXPECT_NO_THROW(MagneticField());
  fs::remove(magnetic / "wmm2025.wmm.cof");
  const std::string msg = error_of([] { MagneticField(); });
  EXPECT_NE(msg.find((magnetic / "wmm2025.wmm.cof").string()), std::string::npos) << msg;
}

TEST(MagneticField, MovesKeepTheModel) {
  MagneticField a("wmm2025", kShippedDir);
  const Geodetic at{-33.87, 151.21, 0};
  const Eigen::Vector3d b = a.field_ned_ut(at, 2027.0);
  const MagneticField moved(std::move(a));
  EXPECT_EQ(moved.field_ned_ut(at, 2027.0), b);
  EXPECT_NEAR(b.norm(), 57.0, 3.0);  // microtesla
}

// The committed NAME.wmm / NAME.wmm.cof are exactly what the converter makes from the committed
// WMM*.COF of each shipped model.
TEST(WmmConversion, ShippedFilesAreReproducible) {
  for (const auto& [cof, name] : {std::pair{"WMM2025.COF", "wmm2025"}, std::pair{"WMM2020.COF", "wmm2020"},
                                  std::pair{"WMM2015v2.COF", "wmm2015"}}) {
    const ScratchDir dir;
    imunav::earth::convert_wmm_cof(kShippedDir + "/" + cof, dir.path().string(), name);
    for (const std::string& file : {std::string(name) + ".wmm", std::string(name) + ".wmm.cof"}) {
      const std::string fresh = read_bytes(dir.path() / file);
      EXPECT_FALSE(fresh.empty()) << file;
      EXPECT_TRUE(fresh == read_bytes(fs::path(kShippedDir) / file))
          << file << " differs from a fresh conversion; rerun imunav_wmm_convert";
    }
    // 8-byte ID + 2 x (N, M, 91 cosine + 78 sine doubles) for degree 12.
    EXPECT_EQ(fs::file_size(dir.path() / (std::string(name) + ".wmm.cof")), 8u + 2 * (8 + (91 + 78) * 8));
    const MagneticField fresh(name, dir.path().string());
    const MagneticField shipped(name, kShippedDir);
    const Geodetic at{64.15, -21.94, 100};
    const double year = shipped.min_year() + 3.0;
    EXPECT_EQ(fresh.field_ned_ut(at, year), shipped.field_ned_ut(at, year));
  }
}

TEST(WmmConversion, RejectsBadInput) {
  const ScratchDir dir;
  const std::string missing = (dir.path() / "nope.COF").string();
  std::string msg = error_of(
      [&] { imunav::earth::convert_wmm_cof(missing, dir.path().string(), "x"); });
  EXPECT_NE(msg.find(missing), std::string::npos) << msg;

  // Truncated: the header and the first rows only, no terminating line.
  const std::string truncated = (dir.path() / "truncated.COF").string();
  {
    std::ofstream out(truncated);
    out << "    2025.0            WMM-2025        11/13/2024\n"
        << "  1  0  -29351.8       0.0       12.0        0.0\n";
  }
  msg = error_of([&] { imunav::earth::convert_wmm_cof(truncated, dir.path().string(), "x"); });
  EXPECT_NE(msg.find(truncated), std::string::npos) << msg;

  // A model name that does not fit the 8-byte ID.
  EXPECT_THROW(imunav::earth::convert_wmm_cof(kShippedDir + "/WMM2025.COF",
                                               dir.path().string(), "wmm2025long"),
               std::runtime_error);
}

}  // namespace
