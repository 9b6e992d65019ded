// What imunav fuse writes besides trajectory.csv for people and tools to look at:
// trajectory.geojson and trajectory.kml (map_track.hpp, geojson_writer.hpp, kml_writer.hpp) and
// innovations.csv (engine/fuse.hpp). Round trips against trajectory.csv, gnss.csv and truth.csv
// of the bundled real walk (examples/rtk-walk), fused forward at 10 Hz.
#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "imunav/engine/fuse.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/csv.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/io/geojson_writer.hpp"
#include "imunav/io/kml_writer.hpp"
#include "imunav/io/map_track.hpp"
#include "imunav/io/trajectory_writer.hpp"

namespace {

using namespace imunav;
namespace fs = std::filesystem;

constexpr double kDeg = M_PI / 180.0;

double metres(const io::GeoPoint& a, const io::GeoPoint& b) {
  const double dn = (b.lat_deg - a.lat_deg) * kDeg * 6371008.8;
  const double de = (b.lon_deg - a.lon_deg) * kDeg * 6371008.8 * std::cos(0.5 * (a.lat_deg + b.lat_deg) * kDeg);
  return std::hypot(dn, de);
}

struct WalkRun {
  fs::path dir;
  imunav::Dataset data;
  engine::FuseSummary summary;
  std::vector<imunav::TrajectoryRow> rows;
};

const WalkRun& walk_run() {
  static const WalkRun r = [] {
    WalkRun run;
    run.dir = fs::temp_directory_path() / ("imunav_test_outputs_" + std::to_string(::getpid()));
    fs::remove_all(run.dir);
    run.data = io::read_dataset(std::string(IMUNAV_SOURCE_DIR) + "/examples/rtk-walk");
    imunav::Config c = io::default_config();
    c.smoother.enabled = false;
    c.output.rate_hz = 10;
    run.summary = engine::fuse_dataset_to_directory(run.data, "rtk-walk", c, run.dir.string());
    run.rows = io::read_trajectory((run.dir / "trajectory.csv").string());
    return run;
  }();
  return r;
}

// The run directory goes when the tests are done.
struct RemoveRunDir : ::testing::Environment {
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("imunav_test_outputs_" + std::to_string(::getpid())), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const kRemoveRunDir = ::testing::AddGlobalTestEnvironment(new RemoveRunDir);

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

// The features of a FeatureCollection with properties.role == role.
std::vector<nlohmann::json> features(const nlohmann::json& fc, const std::string& role) {
  std::vector<nlohmann::json> out;
  for (const auto& f : fc["features"])
    if (f["properties"]["role"] == role) out.push_back(f);
  return out;
}

TEST(MapTrack, DecimationKeepsInputPointsSpacedAndTheEnds) {
  std::vector<io::GeoPoint> line;
  for (int i = 0; i <= 10000; ++i) line.push_back({i * 0.01, 40.0 + i * 0.01 / 111195.0, -105.0, 1500.0});  // 1 cm steps north
  line[5000].lat_deg = NAN;  // dropped
  const auto kept = io::decimate_track(line, 0.2);
  ASSERT_GE(kept.size(), 2u);
  EXPECT_EQ(kept.front().t, line.front().t);
  EXPECT_EQ(kept.back().t, line.back().t);
  // 100 m at >= 0.2 m spacing: about 500 points.
  EXPECT_NEAR(static_cast<double>(kept.size()), 501.0, 3.0);
  for (std::size_t i = 1; i + 1 < kept.size(); ++i) {
    EXPECT_GE(metres(kept[i - 1], kept[i]), 0.2 - 1e-9) << i;
    EXPECT_LT(metres(kept[i - 1], kept[i]), 0.2 + 0.011 + 0.01) << i;  // at most one step (or the NaN gap) more
  }
  for (const auto& p : kept) {
    const auto k = static_cast<std::size_t>(std::lround(p.t / 0.01));
    EXPECT_EQ(p.lat_deg, line[k].lat_deg);
  }
  // A long track is capped at about max_points whatever its length.
  std::vector<io::GeoPoint> longer;
  for (int i = 0; i <= 200000; ++i) longer.push_back({double(i), 40.0 + i * 1.0 / 111195.0, -105.0, 0.0});  // 200 km
  EXPECT_LE(io::decimate_track(longer, 0.2, 1000).size(), 1002u);
  EXPECT_GE(io::decimate_track(longer, 0.2, 1000).size(), 990u);
}

TEST(MapFiles, GeoJsonCoordinatesAreTrajectoryRowsLonLatAlt) {
  const WalkRun& r = walk_run();
  const nlohmann::json fc = read_json(r.dir / "trajectory.geojson");
  EXPECT_EQ(fc["type"], "FeatureCollection");
  const auto fused = features(fc, "fused");
  ASSERT_EQ(fused.size(), 1u);
  EXPECT_EQ(fused[0]["type"], "Feature");
  EXPECT_EQ(fused[0]["geometry"]["type"], "LineString");
  const auto& coords = fused[0]["geometry"]["coordinates"];
  const auto& times = fused[0]["properties"]["t"];
  ASSERT_EQ(coords.size(), times.size());
  ASSERT_GE(coords.size(), 100u);
  EXPECT_LT(coords.size(), r.rows.size());  // decimated
  std::map<long long, const imunav::TrajectoryRow*> by_t;  // keyed by t in microseconds
  for (const auto& row : r.rows) by_t[std::llround(row.t * 1e6)] = &row;
  for (std::size_t i = 0; i < coords.size(); ++i) {
    const auto it = by_t.find(std::llround(times[i].get<double>() * 1e6));
    ASSERT_NE(it, by_t.end()) << "coordinate " << i << " has no trajectory row at t " << times[i];
    ASSERT_EQ(coords[i].size(), 3u);
    // RFC 7946: longitude first. The walk is at about 40.1 N, 105.1 W.
    EXPECT_NEAR(coords[i][0].get<double>(), it->second->lon, 1e-9) << i;
    EXPECT_NEAR(coords[i][1].get<double>(), it->second->lat, 1e-9) << i;
    EXPECT_NEAR(coords[i][2].get<double>(), it->second->alt, 1e-3) << i;
    EXPECT_LT(coords[i][0].get<double>(), -105.0);
    EXPECT_GT(coords[i][1].get<double>(), 40.0);
  }
  EXPECT_NEAR(times.front().get<double>(), r.rows.front().t, 1e-6);
  EXPECT_NEAR(times.back().get<double>(), r.rows.back().t, 1e-6);

  // The GNSS fixes as points, the RTK reference as a line.
  const auto fixes = features(fc, "gnss_fix");
  ASSERT_EQ(fixes.size(), r.data.gnss.size());
  for (std::size_t i = 0; i < fixes.size(); ++i) {
    EXPECT_EQ(fixes[i]["geometry"]["type"], "Point");
    EXPECT_NEAR(fixes[i]["geometry"]["coordinates"][0].get<double>(), r.data.gnss[i].lon_deg, 1e-9);
    EXPECT_NEAR(fixes[i]["geometry"]["coordinates"][1].get<double>(), r.data.gnss[i].lat_deg, 1e-9);
    EXPECT_EQ(fixes[i]["properties"]["fix"].get<int>(), r.data.gnss[i].fix);
  }
  const auto ref = features(fc, "reference");
  ASSERT_EQ(ref.size(), 1u);
  const auto& rc = ref[0]["geometry"]["coordinates"];
  ASSERT_GE(rc.size(), 2u);
  EXPECT_NEAR(rc[0][0].get<double>(), r.data.truth.front().lon_deg, 1e-9);
  EXPECT_NEAR(rc[0][1].get<double>(), r.data.truth.front().lat_deg, 1e-9);
  EXPECT_NEAR(rc[rc.size() - 1][1].get<double>(), r.data.truth.back().lat_deg, 1e-9);
}

// Tags balance (a stack of element names; <?..?> and self-closing tags skipped): well-formed enough
// for a document this writer produces (no comments, CDATA or '>' in text).
bool tags_balance(const std::string& xml, std::string& why) {
  std::vector<std::string> stack;
  const std::regex tag("<(/?)([A-Za-z_][A-Za-z0-9_:.-]*)[^>]*?(/?)>");
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), tag); it != std::sregex_iterator(); ++it) {
    const auto& m = *it;
    if (m[3] == "/") continue;
    if (m[1] == "/") {
      if (stack.empty() || stack.back() != m[2]) {
        why = "</" + m[2].str() + "> closes " + (stack.empty() ? "nothing" : "<" + stack.back() + ">");
        return false;
      }
      stack.pop_back();
    } else {
      stack.push_back(m[2]);
    }
  }
  if (!stack.empty()) why = "<" + stack.back() + "> not closed";
  return stack.empty();
}

TEST(MapFiles, KmlIsWellFormedWithTheGeoJsonCoordinates) {
  const WalkRun& r = walk_run();
  const std::string kml = imunav::read_file((r.dir / "trajectory.kml").string());
  EXPECT_EQ(kml.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<kml xmlns=\"http://www.opengis.net/kml/2.2\">", 0), 0u);
  std::string why;
  EXPECT_TRUE(tags_balance(kml, why)) << why;
  // <coordinates> blocks: the fused line, the reference line, then one per GNSS fix.
  std::vector<std::vector<std::array<double, 3>>> blocks;
  const std::string open = "<coordinates>", close = "</coordinates>";
  for (std::size_t a = kml.find(open); a != std::string::npos; a = kml.find(open, a + 1)) {
    const std::size_t b = kml.find(close, a);
    ASSERT_NE(b, std::string::npos);
    std::istringstream in(kml.substr(a + open.size(), b - a - open.size()));
    std::vector<std::array<double, 3>> tuples;
    for (std::string tup; in >> tup;) {
      std::array<double, 3> v{};
      ASSERT_EQ(std::sscanf(tup.c_str(), "%lf,%lf,%lf", &v[0], &v[1], &v[2]), 3) << tup;
      tuples.push_back(v);
    }
    blocks.push_back(tuples);
  }
  ASSERT_EQ(blocks.size(), 2 + r.data.gnss.size());
  const nlohmann::json fc = read_json(r.dir / "trajectory.geojson");
  const auto fused = features(fc, "fused");
  ASSERT_EQ(fused.size(), 1u);
  const auto& gj = fused[0]["geometry"]["coordinates"];
  ASSERT_EQ(blocks[0].size(), gj.size());
  for (std::size_t i = 0; i < gj.size(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(blocks[0][i][k], gj[i][k].get<double>()) << i << " " << k;  // lon,lat,alt
  for (std::size_t i = 0; i < r.data.gnss.size(); ++i) {
    ASSERT_EQ(blocks[2 + i].size(), 1u);
    EXPECT_NEAR(blocks[2 + i][0][0], r.data.gnss[i].lon_deg, 1e-9);
    EXPECT_NEAR(blocks[2 + i][0][1], r.data.gnss[i].lat_deg, 1e-9);
  }
}

TEST(MapFiles, NamesAreEscapedAndShortTracksOmitted) {
  io::MapTracks m;
  m.name = "a<b>&\"c\"";
  m.fused = {{0, 1, 2, 3}};  // one point: no LineString (RFC 7946 needs two)
  const nlohmann::json fc = nlohmann::json::parse(io::geojson_text(m));
  EXPECT_TRUE(fc["features"].empty());
  m.fused.push_back({1, 1.1, 2.1, 3});
  const nlohmann::json fc2 = nlohmann::json::parse(io::geojson_text(m));
  EXPECT_EQ(fc2["features"][0]["properties"]["name"], "a<b>&\"c\" fused track");
  const std::string kml = io::kml_text(m);
  EXPECT_NE(kml.find("<name>a&lt;b&gt;&amp;&quot;c&quot;</name>"), std::string::npos);
  std::string why;
  EXPECT_TRUE(tags_balance(kml, why)) << why;
}

TEST(Innovations, OneRowPerFusedOrGatedUpdateMatchingTheCounts) {
  const WalkRun& r = walk_run();
  std::ifstream in(r.dir / "innovations.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t,sensor,nis,dof,gated");
  std::map<std::string, std::size_t> fused, gated;
  std::map<std::string, double> nis_sum;
  double t_prev = -1e300;
  while (std::getline(in, line)) {
    char sensor[32];
    double t, nis;
    int dof, g;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%31[^,],%lf,%d,%d", &t, sensor, &nis, &dof, &g), 5) << line;
    EXPECT_EQ(dof, 3);
    EXPECT_GE(nis, 0.0);
    EXPECT_GE(t, t_prev) << line;  // time order
    t_prev = t;
    (g ? gated : fused)[sensor]++;
    if (!g) nis_sum[sensor] += nis;
  }
  const auto& s = r.summary;
  EXPECT_EQ(fused["gnss_position"], s.gnss_position.fused);
  EXPECT_EQ(gated["gnss_position"], s.gnss_position.gated);
  EXPECT_EQ(fused["gnss_velocity"], s.gnss_velocity.fused);
  EXPECT_EQ(gated["gnss_velocity"], s.gnss_velocity.gated);
  EXPECT_EQ(fused["mag"], s.mag.fused);
  for (const auto& [name, c] : {std::pair<const char*, const engine::StreamCounts*>{"zupt", &s.zupt},
                                {"zaru", &s.zaru}, {"nhc", &s.nhc}, {"step", &s.steps}}) {
    EXPECT_EQ(fused[name], c->fused) << name;
    EXPECT_EQ(gated[name], c->gated) << name;
  }
  EXPECT_GT(s.gnss_position.fused, 100u);
  // The NIS written (6 significant digits) add up to the summary's sum.
  EXPECT_NEAR(nis_sum["gnss_position"], s.gnss_position.nis_sum, 1e-5 * s.gnss_position.nis_sum);
  std::size_t rows = 0;
  for (const engine::StreamCounts* n : {&s.gnss_position, &s.gnss_velocity, &s.mag, &s.zupt, &s.zaru, &s.nhc, &s.steps})
    rows += n->fused + n->gated;
  EXPECT_EQ(s.innovations.size(), rows);
}

TEST(Innovations, SmootherRecordsEachUpdateOnce) {
  const WalkRun& r = walk_run();
  imunav::Config c = io::default_config();
  c.smoother.enabled = true;
  c.output.rate_hz = 10;
  const engine::FuseSummary s = engine::fuse(r.data, c, [](const imunav::TrajectoryRow&) {});
  // Counted once despite the replays: every fix as in the forward run (the online engine there,
  // which fuses or gates each fix of the walk as the smoother's pass does).
  EXPECT_EQ(s.gnss_position.fused + s.gnss_position.gated, r.summary.gnss_position.fused + r.summary.gnss_position.gated);
  EXPECT_EQ(s.gnss_velocity.fused + s.gnss_velocity.gated, r.summary.gnss_velocity.fused + r.summary.gnss_velocity.gated);
  std::size_t rows = 0;
  for (const engine::StreamCounts* n : {&s.gnss_position, &s.gnss_velocity, &s.mag, &s.zupt, &s.zaru, &s.nhc, &s.steps})
    rows += n->fused + n->gated;
  EXPECT_EQ(s.innovations.size(), rows);
}

}  // namespace
