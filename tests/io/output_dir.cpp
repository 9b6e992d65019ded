// Output folders: a folder that holds a dataset, a run or other files is refused unless forced;
// forced, only the files of the kind written are removed.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>
#include <unistd.h>

#include "imunav/base/error.hpp"
#include "imunav/io/output_dir.hpp"

namespace {

namespace fs = std::filesystem;
using imunav::OutputError;
using imunav::io::OutputKind;
using imunav::io::prepare_output_dir;

class OutputDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("imunav_output_dir_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void touch(const std::string& name) const {
    fs::create_directories(dir_);
    std::ofstream(dir_ / name) << "x\n";
  }
  std::string refused(OutputKind kind) const {
    try {
      prepare_output_dir(dir_.string(), kind, false);
    } catch (const OutputError& e) {
      EXPECT_EQ(e.path(), dir_.string());
      return e.what();
    }
    ADD_FAILURE() << "not refused";
    return {};
  }
  fs::path dir_;
};

TEST_F(OutputDir, CreatesAMissingFolderAndAcceptsAnEmptyOne) {
  prepare_output_dir((dir_ / "a" / "b").string(), OutputKind::run, false);
  EXPECT_TRUE(fs::is_directory(dir_ / "a" / "b"));
  EXPECT_NO_THROW(prepare_output_dir((dir_ / "a" / "b").string(), OutputKind::dataset, false));
}

TEST_F(OutputDir, RefusesAFolderThatHoldsADatasetARunOrOtherFiles) {
  touch("imu.csv");
  touch("gnss.csv");
  EXPECT_EQ(refused(OutputKind::dataset), dir_.string() + ": already holds a dataset (gnss.csv, imu.csv); pass --force "
                                          "to write into it (the dataset's own files are replaced, others kept)");
  touch("summary.json");
  touch("trajectory.csv.tmp");
  touch("notes.txt");
  const std::string msg = refused(OutputKind::run);
  EXPECT_NE(msg.find("a run's files (summary.json, trajectory.csv.tmp)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("other files (notes.txt)"), std::string::npos) << msg;
  // Nothing was removed by the refusals.
  for (const char* f : {"imu.csv", "gnss.csv", "summary.json", "trajectory.csv.tmp", "notes.txt"})
    EXPECT_TRUE(fs::exists(dir_ / f)) << f;
}

TEST_F(OutputDir, ForcedRemovesOnlyTheFilesOfTheKindWritten) {
  for (const char* f : {"imu.csv", "truth.csv", "report.html", "trajectory.csv", "events.csv.tmp", "notes.txt"}) touch(f);
  prepare_output_dir(dir_.string(), OutputKind::run, true);
  for (const char* f : {"report.html", "trajectory.csv", "events.csv.tmp"}) EXPECT_FALSE(fs::exists(dir_ / f)) << f;
  for (const char* f : {"imu.csv", "truth.csv", "notes.txt"}) EXPECT_TRUE(fs::exists(dir_ / f)) << f;
  touch("summary.json");
  prepare_output_dir(dir_.string(), OutputKind::dataset, true);
  for (const char* f : {"imu.csv", "truth.csv"}) EXPECT_FALSE(fs::exists(dir_ / f)) << f;
  for (const char* f : {"summary.json", "notes.txt"}) EXPECT_TRUE(fs::exists(dir_ / f)) << f;
}

// io::OutputDir: the folders it created go again while empty; written-into ones and those that
// were there before stay.
TEST_F(OutputDir, TheFoldersItCreatedGoAgainWhileEmpty) {
  fs::create_directories(dir_);
  {
    const imunav::io::OutputDir out((dir_ / "a" / "b" / "c").string(), OutputKind::run, false);
    EXPECT_EQ(out.created(), (std::vector<std::string>{(dir_ / "a").string(), (dir_ / "a" / "b").string(),
                                                       (dir_ / "a" / "b" / "c").string()}));
    EXPECT_TRUE(fs::is_directory(dir_ / "a" / "b" / "c"));
  }
  EXPECT_FALSE(fs::exists(dir_ / "a"));
  EXPECT_TRUE(fs::is_directory(dir_));  // there before
  {
    const imunav::io::OutputDir out((dir_ / "a" / "b/").string(), OutputKind::run, false);
    EXPECT_EQ(out.created().size(), 2u);
    std::ofstream(dir_ / "a" / "b" / "trajectory.csv") << "t\n";  // written: kept with its folders
  }
  EXPECT_TRUE(fs::exists(dir_ / "a" / "b" / "trajectory.csv"));
  {
    const imunav::io::OutputDir out((dir_ / "a" / "x").string(), OutputKind::run, false);
    EXPECT_EQ(out.created(), std::vector<std::string>{(dir_ / "a" / "x").string()});
  }
  EXPECT_FALSE(fs::exists(dir_ / "a" / "x"));
  EXPECT_TRUE(fs::is_directory(dir_ / "a"));  // holds b
  // A refusal creates nothing and removes nothing.
  EXPECT_THROW(imunav::io::OutputDir((dir_ / "a" / "b").string(), OutputKind::run, false), OutputError);
  EXPECT_TRUE(fs::exists(dir_ / "a" / "b" / "trajectory.csv"));
  // The hint names how to force it.
  try {
    prepare_output_dir((dir_ / "a" / "b").string(), OutputKind::dataset, false, "force=True");
    ADD_FAILURE() << "not refused";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("pass force=True to write into it"), std::string::npos) << e.what();
  }
}

TEST_F(OutputDir, AFileIsNotAFolder) {
  fs::create_directories(dir_.parent_path());
  std::ofstream(dir_) << "x";
  EXPECT_THROW(prepare_output_dir(dir_.string(), OutputKind::run, true), OutputError);
  fs::remove(dir_);
}

}  // namespace
