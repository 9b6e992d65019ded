// imunav batch / engine::run_batch: a folder with two good recordings (a dataset directory and an
// IMUnav .BIN) and one broken dataset. The good ones give exactly what `imunav fuse` gives, the
// broken one is reported with its file and line and does not stop the others; results do not
// depend on the number of worker threads.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "imunav/engine/batch.hpp"
#include "imunav/io/config_loader.hpp"
#include "support/logs_and_cli.hpp"

namespace fs = std::filesystem;
using namespace imunav;

namespace {

const fs::path kSource = IMUNAV_SOURCE_DIR;

std::string slurp(const fs::path& p) {
  std::ifstream is(p, std::ios::binary);
  std::ostringstream os;
  os << is.rdbuf();
  return os.str();
}

std::vector<std::vector<std::string>> read_rows(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream is(slurp(p));
  for (std::string line; std::getline(is, line);) {
    std::vector<std::string> cells;
    std::string cell;
    bool quoted = false;
    for (char c : line) {
      if (c == '"') quoted = !quoted;
      else if (c == ',' && !quoted) cells.push_back(cell), cell.clear();
      else cell += c;
    }
    cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

class Batch : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("imunav_batch_test_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_ / "in" / "walks");
    fs::copy(kSource / "examples" / "rtk-walk", root_ / "in" / "walks" / "rtk-walk");
    fs::copy_file(kSource / "tests" / "data" / "imunav" / "IMUDATA-ctverecRychlaChuze.BIN", root_ / "in" / "walk.BIN");
    // A dataset whose imu.csv has a bad cell on line 3.
    fs::create_directories(root_ / "in" / "broken");
    std::ofstream(root_ / "in" / "broken" / "imu.csv") << "t,ax,ay,az,gx,gy,gz\n0,0,0,-9.8,0,0,0\n0.01,0,0,-9.8,x,0,0\n";
    std::ofstream(root_ / "in" / "notes.txt") << "not a recording\n";
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
};

TEST_F(Batch, FindsDatasetsAndLogsInPathOrder) {
  std::ofstream(root_ / "in" / "flight.ulg") << "ULog";  // found by its name (a PX4 ULog)
  const auto inputs = engine::find_batch_inputs({(root_ / "in").string()});
  ASSERT_EQ(inputs.size(), 4u);
  EXPECT_EQ(inputs[0].path, (root_ / "in" / "broken").string());
  EXPECT_EQ(inputs[0].kind, engine::RecordingKind::dataset);
  EXPECT_EQ(inputs[1].path, (root_ / "in" / "flight.ulg").string());
  EXPECT_EQ(inputs[1].kind, engine::RecordingKind::imunav_log);
  EXPECT_EQ(inputs[2].path, (root_ / "in" / "walk.BIN").string());
  EXPECT_EQ(inputs[2].kind, engine::RecordingKind::imunav_log);
  EXPECT_EQ(inputs[3].path, (root_ / "in" / "walks" / "rtk-walk").string());
  EXPECT_EQ(engine::batch_output_names(inputs), (std::vector<std::string>{"broken", "flight", "walk", "rtk-walk"}));
  EXPECT_THROW(engine::find_batch_inputs({(root_ / "nope").string()}), std::invalid_argument);
}

TEST_F(Batch, OutputNamesStayUnique) {
  const std::vector<engine::BatchInput> in = {{"a/x", engine::RecordingKind::dataset},
                                              {"b/x.BIN", engine::RecordingKind::imunav_log},
                                              {"c/x/", engine::RecordingKind::dataset}};
  EXPECT_EQ(engine::batch_output_names(in), (std::vector<std::string>{"x", "x-2", "x-3"}));
}

TEST_F(Batch, CliFusesTheGoodOnesLikeFuseAndReportsTheBrokenOne) {
  const fs::path out = root_ / "out";
  EXPECT_EQ(test::run_cli("batch \"" + (root_ / "in").string() + "\" --out \"" + out.string() + "\" --jobs 2",
                          root_ / "batch.log"),
            1)
      << slurp(root_ / "batch.log");
  const auto rows = read_rows(out / "batch.csv");
  ASSERT_EQ(rows.size(), 4u);
  ASSERT_EQ(rows[0].size(), 20u);
  EXPECT_EQ(rows[0][0], "input");
  // broken: failed, the message names the file, line and column.
  EXPECT_EQ(rows[1][2], "failed");
  EXPECT_NE(rows[1][3].find("imu.csv:3: column 'gx'"), std::string::npos) << rows[1][3];
  EXPECT_EQ(rows[1][5], "");  // no counts
  EXPECT_FALSE(fs::exists(out / "broken" / "trajectory.csv"));
  // The good ones: ok, and the same files as `imunav fuse`.
  for (std::size_t r : {2u, 3u}) {
    ASSERT_EQ(rows[r].size(), 20u);
    EXPECT_EQ(rows[r][2], "ok") << rows[r][3];
    EXPECT_GT(std::stoul(rows[r][6]), 100u);  // output_rows
    const fs::path fused = root_ / ("fuse" + std::to_string(r));
    ASSERT_EQ(test::run_cli("fuse \"" + rows[r][0] + "\" --out \"" + fused.string() + "\" -q", root_ / "fuse.log"), 0)
        << slurp(root_ / "fuse.log");
    EXPECT_EQ(slurp(fs::path(rows[r][4]) / "trajectory.csv"), slurp(fused / "trajectory.csv")) << rows[r][0];
    EXPECT_EQ(slurp(fs::path(rows[r][4]) / "events.csv"), slurp(fused / "events.csv"));
  }
  // Truth: error figures only for rtk-walk (the .BIN has none).
  EXPECT_EQ(rows[2][15], "");
  EXPECT_GT(std::stoul(rows[3][15]), 100u);
  EXPECT_LT(std::stod(rows[3][16]), 1.0);  // rtk-walk against its own RTK solution: well under a metre
  const std::string log = slurp(root_ / "batch.log");
  EXPECT_NE(log.find("3 input(s), 2 ok, 1 failed"), std::string::npos) << log;
}

TEST_F(Batch, ResultsDoNotDependOnTheNumberOfThreads) {
  auto inputs = engine::find_batch_inputs({(root_ / "in").string()});
  inputs.push_back(inputs[1]);  // the same log twice: two runs of it at the same time
  imunav::Config cfg = io::default_config();
  cfg.output.rate_hz = 10;
  std::size_t calls = 0;
  engine::BatchOptions one;
  one.jobs = 1;
  one.on_done = [&](const engine::BatchResult&, std::size_t done, std::size_t total) {
    ++calls;
    EXPECT_EQ(done, calls);
    EXPECT_EQ(total, 4u);
  };
  const auto a = engine::run_batch(inputs, cfg, (root_ / "one").string(), one);
  EXPECT_EQ(calls, 4u);
  engine::BatchOptions three;
  three.jobs = 3;
  const auto b = engine::run_batch(inputs, cfg, (root_ / "three").string(), three);
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), 4u);
  EXPECT_FALSE(a[0].ok);
  EXPECT_EQ(a[0].error, b[0].error);
  for (std::size_t i = 1; i < 4; ++i) {
    ASSERT_TRUE(a[i].ok && b[i].ok) << a[i].error << b[i].error;
    EXPECT_EQ(a[i].summary.output_rows, b[i].summary.output_rows);
    EXPECT_EQ(slurp(fs::path(a[i].out_dir) / "trajectory.csv"), slurp(fs::path(b[i].out_dir) / "trajectory.csv"));
  }
  EXPECT_EQ(slurp(fs::path(b[1].out_dir) / "trajectory.csv"), slurp(fs::path(b[3].out_dir) / "trajectory.csv"));
  EXPECT_EQ(fs::path(b[3].out_dir).filename(), "walk-2");
}

}  // namespace
