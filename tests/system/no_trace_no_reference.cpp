// Never a silent bad answer, never a lost file, end to end through the CLI:
//   - a run without a geodetic reference (gnss.csv with a header only, no configured reference)
//     leaves lat / lon / alt empty, scores nothing against truth.csv and says why, is at least
//     degraded, and its map files hold no fused track;
//   - imunav fuse stopped by bad input leaves no output folder it created (and keeps one that was there);
//   - summary.json records how the run was made (command line, version, configuration).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "imunav/base/files.hpp"
#include "imunav/base/version.hpp"
#include "support/logs_and_cli.hpp"

namespace {

namespace fs = std::filesystem;
using imunav::read_file;
using imunav::test::run_cli;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("imunav_notrace_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

const fs::path kSimDrive = fs::path(IMUNAV_SOURCE_DIR) / "examples" / "sim-drive";

using imunav::test::split_csv_line;

TEST(NoGeodeticReference, LatLonAltEmptyNoScoreVerdictDegraded) {
  const fs::path dir = temp_dir("noref");
  const fs::path ds = dir / "ds", out = dir / "out";
  fs::create_directories(ds);
  for (const char* f : {"truth.csv", "dataset.json"}) fs::copy_file(kSimDrive / f, ds / f);
  {  // the first 30 s (100 Hz): dead reckoning that long is degraded, not lost
    std::istringstream imu(read_file((kSimDrive / "imu.csv").string()));
    std::ofstream os(ds / "imu.csv");
    std::string line;
    for (int i = 0; i <= 3000 && std::getline(imu, line); ++i) os << line << "\n";
  }
  std::ofstream(ds / "gnss.csv") << "t,lat,lon,alt,h_acc,v_acc,vn,ve,vd,s_acc,fix\n";  // no fix
  const fs::path log = dir / "fuse.log";
  ASSERT_EQ(run_cli("fuse \"" + ds.string() + "\" --out \"" + out.string() + "\" --no-smooth --output-rate 10 --report",
                    log),
            0)
      << read_file(log.string());
  const std::string text = read_file(log.string());
  EXPECT_NE(text.find("error against truth.csv: not available (no GNSS fix: no geodetic reference; position is "
                      "relative to the start)"),
            std::string::npos)
      << text;
  EXPECT_EQ(text.find("horizontal RMS"), std::string::npos) << text;  // no figure for nothing
  EXPECT_NE(text.find("verdict: degraded"), std::string::npos) << text;

  // trajectory.csv: lat, lon, alt are empty cells ("no value"), n, e, d are there.
  std::istringstream traj(read_file((out / "trajectory.csv").string()));
  std::string header, row;
  std::getline(traj, header);
  ASSERT_EQ(split_csv_line(header)[1], "lat");
  std::size_t rows = 0;
  while (std::getline(traj, row)) {
    const auto c = split_csv_line(row);
    ASSERT_GE(c.size(), 7u) << row;
    EXPECT_TRUE(c[1].empty() && c[2].empty() && c[3].empty()) << row;
    EXPECT_FALSE(c[4].empty() || c[5].empty() || c[6].empty()) << row;
    ++rows;
  }
  EXPECT_GT(rows, 250u);

  const nlohmann::json s = nlohmann::json::parse(read_file((out / "summary.json").string()));
  EXPECT_EQ(s["reference"], nlohmann::json({{"source", "none"}}));  // no coordinates to mistake for one
  EXPECT_EQ(s["verdict"]["status"], "degraded");
  const auto& reasons = s["verdict"]["reasons"];
  EXPECT_NE(std::find(reasons.begin(), reasons.end(), "no GNSS fix: no geodetic reference; position is relative to the start"),
            reasons.end())
      << reasons.dump();

  // The map files are valid and hold no fused track with made-up coordinates.
  const nlohmann::json geo = nlohmann::json::parse(read_file((out / "trajectory.geojson").string()));
  for (const auto& f : geo["features"]) EXPECT_NE(f["properties"]["role"], "fused") << f.dump().substr(0, 200);
  EXPECT_EQ(read_file((out / "trajectory.kml").string()).find("fused track"), std::string::npos);

  // The report says the same, and `imunav evaluate` refuses to score it (exit 3, the reason named).
  const std::string page = read_file((out / "report.html").string());
  EXPECT_NE(page.find("accuracy against the reference: not available (no GNSS fix: no geodetic reference"),
            std::string::npos);
  EXPECT_NE(page.find("horizontal 1-sigma (m): no reference to score against"), std::string::npos);
  EXPECT_EQ(run_cli("evaluate \"" + (out / "trajectory.csv").string() + "\" \"" + ds.string() + "\"", log), 3);
  EXPECT_NE(read_file(log.string()).find("no geodetic position"), std::string::npos) << read_file(log.string());
  fs::remove_all(dir);
}

// summary.json: the command line as typed, the version, and the configuration used (which loads
// back as a configuration).
TEST(NoGeodeticReference, SummaryRecordsHowTheRunWasMade) {
  const fs::path dir = temp_dir("cmdline");
  const fs::path out = dir / "out with space";
  const fs::path log = dir / "fuse.log";
  ASSERT_EQ(run_cli("fuse \"" + kSimDrive.string() + "\" --out \"" + out.string() + "\" --no-smooth --output-rate 5 -q",
                    log),
            0)
      << read_file(log.string());
  const nlohmann::json s = nlohmann::json::parse(read_file((out / "summary.json").string()));
  const std::string cmd = s.value("command_line", "");
  EXPECT_NE(cmd.find(" fuse " + kSimDrive.string() + " --out '" + out.string() + "' --no-smooth --output-rate 5 -q"),
            std::string::npos)
      << cmd;
  EXPECT_EQ(s.value("imunav_version", ""), imunav::version());
  ASSERT_TRUE(s["config"].is_object());
  EXPECT_EQ(s["config"]["output"]["rate_hz"], 5.0);
  EXPECT_EQ(s["config"]["smoother"]["enabled"], false);
  std::ofstream(dir / "config.json") << s["config"].dump();
  EXPECT_EQ(run_cli("fuse \"" + kSimDrive.string() + "\" --out \"" + (dir / "again").string() + "\" -q --config \"" +
                        (dir / "config.json").string() + "\"",
                    log),
            0)
      << read_file(log.string());
  fs::remove_all(dir);
}

TEST(RefusedInput, LeavesNoOutputFolderBehind) {
  const fs::path dir = temp_dir("trace");
  const fs::path log = dir / "fuse.log";
  // A dataset that does not exist, and one with a bad cell: exit 3, and no folder made for them.
  EXPECT_EQ(run_cli("fuse \"" + (dir / "nope").string() + "\" --out \"" + (dir / "new" / "run").string() + "\"", log), 3);
  EXPECT_FALSE(fs::exists(dir / "new")) << "the folders created for the output (new, new/run) must go again";
  const fs::path bad = dir / "bad";
  fs::create_directories(bad);
  std::ofstream(bad / "imu.csv") << "t,ax,ay,az,gx,gy,gz\n0.00,0,0,-9.8,0,0,0\n0.01,0,0,-9.8,abc,0,0\n";
  EXPECT_EQ(run_cli("fuse \"" + bad.string() + "\" --out \"" + (dir / "out-bad").string() + "\"", log), 3);
  EXPECT_FALSE(fs::exists(dir / "out-bad"));
  // Too few samples to fuse (found after the reading): the same.
  std::ofstream(bad / "imu.csv") << "t,ax,ay,az,gx,gy,gz\n0.00,0,0,-9.8,0,0,0\n";
  EXPECT_EQ(run_cli("fuse \"" + bad.string() + "\" --out \"" + (dir / "out-short").string() + "\"", log), 3)
      << read_file(log.string());
  EXPECT_FALSE(fs::exists(dir / "out-short"));
  // A folder that was there before stays, empty or not; a refused one (exit 4) keeps its files.
  fs::create_directories(dir / "mine");
  EXPECT_EQ(run_cli("fuse \"" + (dir / "nope").string() + "\" --out \"" + (dir / "mine").string() + "\"", log), 3);
  EXPECT_TRUE(fs::is_directory(dir / "mine"));
  std::ofstream(dir / "mine" / "notes.txt") << "mine";
  EXPECT_EQ(run_cli("fuse \"" + kSimDrive.string() + "\" --out \"" + (dir / "mine").string() + "\" -q", log), 4);
  EXPECT_EQ(read_file((dir / "mine" / "notes.txt").string()), "mine");
  // A bad configuration is found before any folder is made.
  std::ofstream(dir / "bad.json") << R"({"gnss": {"min_fix": "3"}})";
  EXPECT_EQ(run_cli("fuse \"" + kSimDrive.string() + "\" --config \"" + (dir / "bad.json").string() + "\" --out \"" +
                        (dir / "out-cfg").string() + "\"",
                    log),
            3);
  EXPECT_FALSE(fs::exists(dir / "out-cfg"));
  // simulate with a scenario that does not exist: no folder either.
  EXPECT_EQ(run_cli("simulate --scenario \"" + (dir / "nope.json").string() + "\" --out \"" + (dir / "sim").string() + "\"",
                    log),
            3);
  EXPECT_FALSE(fs::exists(dir / "sim"));
  fs::remove_all(dir);
}

}  // namespace
