// Stress: the whole `imunav fuse` path on hundreds of corrupted datasets made by a seeded
// generator (non-finite and huge values, jumps, gaps, duplicates, reordering, truncation,
// mixed-up columns, garbage cells, empty files). Whatever the damage, the run either refuses the
// input (exit 3, a message naming the file) or ends with a verdict consistent with its exit code
// (0: ok / degraded, 5: failed), every output parses and holds no non-finite number, no temporary
// file is left, and nothing outside the run's folder is touched.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "imunav/base/files.hpp"
#include "imunav/io/dataset_writer.hpp"
#include "imunav/io/trajectory_writer.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"
#include "support/logs_and_cli.hpp"

namespace {

namespace fs = std::filesystem;

using Lines = std::vector<std::string>;

Lines split_lines(const std::string& text) {
  Lines out;
  std::istringstream s(text);
  for (std::string l; std::getline(s, l);) out.push_back(l);
  return out;
}

std::string join_lines(const Lines& lines, bool final_newline = true) {
  std::string s;
  for (std::size_t i = 0; i < lines.size(); ++i) s += lines[i] + (i + 1 < lines.size() || final_newline ? "\n" : "");
  return s;
}

using imunav::test::split_csv_line;

std::string join_cells(const std::vector<std::string>& c) {
  std::string s;
  for (std::size_t i = 0; i < c.size(); ++i) s += (i ? "," : "") + c[i];
  return s;
}

// A clean 40 s simulated drive (IMU at 100 Hz, magnetometer, GNSS at 1 Hz, truth), as file texts.
const std::map<std::string, std::string>& clean_files() {
  static const std::map<std::string, std::string> files = [] {
    imunav::sim::Scenario sc =
        imunav::sim::load_scenario(std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/car-drive-short.json");
    imunav::Dataset ds = imunav::sim::simulate(sc, 7);
    const auto cut = [](auto& v, double t_end) {
      v.erase(std::remove_if(v.begin(), v.end(), [&](const auto& s) { return s.t > t_end; }), v.end());
    };
    cut(ds.imu, 40.0);
    cut(ds.mag, 40.0);
    cut(ds.gnss, 40.0);
    cut(ds.truth, 40.0);
    std::map<std::string, std::string> f;
    f["imu.csv"] = imunav::io::imu_csv_text(ds.imu);
    if (!ds.mag.empty()) f["mag.csv"] = imunav::io::mag_csv_text(ds.mag);
    f["gnss.csv"] = imunav::io::gnss_csv_text(ds.gnss);
    f["truth.csv"] = imunav::io::truth_csv_text(ds.truth);
    f["dataset.json"] = imunav::io::dataset_json_text(ds.info);
    return f;
  }();
  return files;
}

// One corruption of the clean dataset, chosen and placed by the generator.
std::string corrupt(std::map<std::string, std::string>& files, std::mt19937_64& rng) {
  const auto pick = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
  static const char* kCsv[] = {"imu.csv", "gnss.csv", "mag.csv", "truth.csv"};
  std::string file = kCsv[pick(4)];
  if (!files.count(file)) file = "imu.csv";
  Lines lines = split_lines(files[file]);
  if (lines.size() < 3) return "none";
  const std::size_t row = 1 + pick(lines.size() - 1);
  std::vector<std::string> c = split_csv_line(lines[row]);
  const std::size_t col = pick(c.size());
  const int kind = static_cast<int>(pick(13));
  std::string what;
  switch (kind) {
    case 0: c[col] = std::array<const char*, 4>{"nan", "inf", "-inf", "NaN"}[pick(4)]; what = "non-finite"; break;
    case 1: c[col] = std::array<const char*, 4>{"1e300", "-1e300", "1e6", "3e38"}[pick(4)]; what = "huge"; break;
    case 2: {  // a jump of a whole column from this row on
      const double d = std::array<double, 4>{1e3, -50.0, 0.01, 30.0}[pick(4)];
      for (std::size_t r = row; r < lines.size(); ++r) {
        auto rc = split_csv_line(lines[r]);
        if (col < rc.size() && col > 0 && !rc[col].empty()) rc[col] = std::to_string(std::stod(rc[col]) + d);
        lines[r] = join_cells(rc);
      }
      files[file] = join_lines(lines);
      return file + ": jump";
    }
    case 3: {  // a gap: rows removed
      const std::size_t n = std::min<std::size_t>(1 + pick(600), lines.size() - row);
      lines.erase(lines.begin() + static_cast<long>(row), lines.begin() + static_cast<long>(row + n));
      files[file] = join_lines(lines);
      return file + ": gap";
    }
    case 4: lines.insert(lines.begin() + static_cast<long>(row), lines[row]); files[file] = join_lines(lines); return file + ": duplicate";
    case 5: if (row + 1 < lines.size()) std::swap(lines[row], lines[row + 1]); files[file] = join_lines(lines); return file + ": reorder";
    case 6: {  // truncated mid-file, maybe mid-line
      std::string t = files[file];
      t.resize(pick(t.size()));
      files[file] = t;
      return file + ": truncated";
    }
    case 7: {  // two header names swapped
      auto h = split_csv_line(lines[0]);
      if (h.size() > 2) std::swap(h[1 + pick(h.size() - 1)], h[1 + pick(h.size() - 1)]);
      lines[0] = join_cells(h);
      files[file] = join_lines(lines);
      return file + ": columns mixed up";
    }
    case 8: c[col] = std::array<const char*, 4>{"abc", "1.2.3", "--", "0x1p3"}[pick(4)]; what = "garbage"; break;
    case 9: files[file] = pick(2) ? "" : lines[0] + "\n"; return file + ": empty";
    case 10: files.erase(file == "imu.csv" ? "gnss.csv" : file); return file + ": removed";
    case 11: c.push_back("1"); what = "extra cell"; break;
    default: {  // a large but finite spike (saturation-like)
      if (col == 0) return "none";
      c[col] = std::array<const char*, 3>{"900", "-35", "19000"}[pick(3)];
      what = "spike";
      break;
    }
  }
  lines[row] = join_cells(c);
  files[file] = join_lines(lines);
  return file + ": " + what;
}

// No "nan" / "inf" text anywhere in a written file (an empty cell is the contract's "no value").
bool has_nonfinite_text(const std::string& text) {
  std::string low(text);
  std::transform(low.begin(), low.end(), low.begin(), [](unsigned char ch) { return std::tolower(ch); });
  return low.find("nan") != std::string::npos || low.find("inf") != std::string::npos;
}

TEST(StressCorruptedDatasets, EveryRunRefusesOrEndsWithAConsistentVerdict) {
  const fs::path root = fs::temp_directory_path() / ("imunav_stress_" + std::to_string(::getpid()));
  fs::remove_all(root);
  std::mt19937_64 rng(20261221);
  std::map<int, int> codes;
  const int kRuns = 200;
  std::size_t expected_entries = 0;  // in<i> for every run, out<i> for those that wrote a run
  for (int i = 0; i < kRuns; ++i) {
    auto files = clean_files();
    std::string what = corrupt(files, rng);
    if (rng() % 3 == 0) what += " + " + corrupt(files, rng);
    const fs::path in = root / ("in" + std::to_string(i)), out = root / ("out" + std::to_string(i));
    fs::create_directories(in);
    for (const auto& [name, text] : files) std::ofstream(in / name, std::ios::binary) << text;
    const fs::path log = fs::temp_directory_path() / ("imunav_stress_" + std::to_string(::getpid()) + ".log");
    struct {
      int code;
      std::string out;
    } r;
    r.code = imunav::test::run_cli("fuse " + in.string() + " --out " + out.string() + " -q", log);
    r.out = imunav::read_file(log.string());
    ++codes[r.code];
    SCOPED_TRACE("run " + std::to_string(i) + " (" + what + "): exit " + std::to_string(r.code) + "\n" + r.out);

    ASSERT_TRUE(r.code == 0 || r.code == 3 || r.code == 5) << "unexpected exit code";
    // Nothing outside the run's folder touched: the input is as written, no stray files.
    for (const auto& [name, text] : files) {
      EXPECT_EQ(imunav::read_file((in / name).string()), text) << name;
    }
    std::size_t entries = 0;
    for (const auto& e : fs::directory_iterator(root)) (void)e, ++entries;
    expected_entries += fs::exists(out) ? 2 : 1;
    EXPECT_EQ(entries, expected_entries);
    if (fs::exists(out)) {
      for (const auto& e : fs::directory_iterator(out)) {
        EXPECT_NE(e.path().extension(), ".tmp") << e.path();
      }
    }
    if (r.code == 3) {
      EXPECT_NE(r.out.find("imunav: error: " + in.string()), std::string::npos) << "the message names the input";
      EXPECT_FALSE(fs::exists(out)) << "a refused input leaves no output folder behind";
    } else {
      // A verdict consistent with the exit code, and every output parses without a non-finite number.
      const nlohmann::json s = nlohmann::json::parse(imunav::read_file((out / "summary.json").string()));
      const std::string verdict = s.at("verdict").at("status");
      EXPECT_EQ(r.code == 0, verdict == "ok" || verdict == "degraded") << verdict;
      EXPECT_EQ(r.code == 5, verdict == "failed") << verdict;
      EXPECT_NE(r.out.find("verdict: " + verdict), std::string::npos);
      for (const char* f : {"trajectory.csv", "summary.json", "events.csv", "innovations.csv", "trajectory.geojson",
                            "trajectory.kml"}) {
        const std::string text = imunav::read_file((out / f).string());
        EXPECT_FALSE(has_nonfinite_text(text)) << f;
      }
      EXPECT_NO_THROW(imunav::io::read_trajectory((out / "trajectory.csv").string()));
      EXPECT_NO_THROW({
        const nlohmann::json g = nlohmann::json::parse(imunav::read_file((out / "trajectory.geojson").string()));
        EXPECT_TRUE(g.is_object());
      });
      const std::string kml = imunav::read_file((out / "trajectory.kml").string());
      EXPECT_EQ(kml.rfind("</kml>\n"), kml.size() - 7);
      EXPECT_EQ(imunav::read_file((out / "events.csv").string()).rfind("t,sensor,event,nis\n", 0), 0u);
      EXPECT_EQ(imunav::read_file((out / "innovations.csv").string()).rfind("t,sensor,nis,dof,gated\n", 0), 0u);
    }
    if (HasFailure()) break;  // one failing run explains itself; the rest would repeat it
  }
  std::printf("exit codes over %d corrupted datasets: 0 x%d, 3 x%d, 5 x%d\n", kRuns, codes[0], codes[3], codes[5]);
  // The generator reached both sides: refused inputs and runs that ended with a verdict.
  EXPECT_GT(codes[3], kRuns / 10);
  EXPECT_GT(codes[0] + codes[5], kRuns / 10);
  fs::remove_all(root);
  fs::remove(fs::temp_directory_path() / ("imunav_stress_" + std::to_string(::getpid()) + ".log"));
}

}  // namespace
