// The imunav command line end to end: fuse the bundled walk, the contract columns, the summary,
// the output rate, and clear errors with exit codes for bad input.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <csignal>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

extern char** environ;

namespace {

namespace fs = std::filesystem;

struct Result {
  int code;
  std::string out;  // stdout and stderr together
};

Result run(const std::string& args) {
  const std::string cmd = std::string(IMUNAV_CLI) + " " + args + " 2>&1";
  Result r{0, ""};
  FILE* p = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf;
  while (fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int status = pclose(p);
  r.code = WEXITSTATUS(status);
  return r;
}

std::string slurp(const fs::path& p) {
  std::ifstream is(p);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("imunav_cli_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

const std::string kWalk = std::string(IMUNAV_SOURCE_DIR) + "/examples/rtk-walk";

TEST(Cli, FuseWritesContractTrajectoryAndSummary) {
  const fs::path out = temp_dir("fuse");
  const Result r = run("fuse " + kWalk + " --out " + out.string() + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("trajectory: " + (out / "trajectory.csv").string()), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("error against truth.csv"), std::string::npos) << r.out;
  const std::string traj = slurp(out / "trajectory.csv");
  const std::string header = traj.substr(0, traj.find('\n'));
  EXPECT_EQ(header.rfind("t,lat,lon,alt,n,e,d,vn,ve,vd,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,sigma_n,sigma_e,sigma_d,"
                         "sigma_vn,sigma_ve,sigma_vd,sigma_roll_deg,sigma_pitch_deg,sigma_yaw_deg",
                         0),
            0u)
      << header;
  EXPECT_EQ(std::count(traj.begin(), traj.end(), '\n'), 20455 + 1);  // every IMU sample + header
  const nlohmann::json s = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(s["counts"]["imu"]["input"], 20455);
  EXPECT_EQ(s["counts"]["gnss_position"]["input"], 536);
  EXPECT_GT(s["counts"]["gnss_position"]["fused"].get<int>(), 500);
  EXPECT_EQ(s["reference"]["source"], "first_fix");
  EXPECT_NEAR(s["reference"]["lat_deg"].get<double>(), 40.0966916, 1e-7);
  EXPECT_FALSE(fs::exists(out / "trajectory.csv.tmp"));
  // The walk's reference is its receiver's own RTK solution, at the antenna 5 cm from the IMU
  // (dataset.json gnss_lever_arm_m): most of the error of the IMU's trajectory is that lever arm.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m,
                                std::regex("horizontal RMS ([0-9.]+) m[^\n]*\n  with the trajectory moved to the GNSS "
                                           "antenna \\(lever arm 0.050 m[^)]*\\): horizontal RMS ([0-9.]+) m")))
      << r.out;
  const double at_imu = std::stod(m[1]), at_antenna = std::stod(m[2]);
  EXPECT_LT(at_antenna, 0.5 * at_imu);
  // imunav evaluate gives the same two figures.
  const std::string traj_csv = (out / "trajectory.csv").string();
  const Result e0 = run("evaluate " + traj_csv + " " + kWalk), e1 = run("evaluate " + traj_csv + " " + kWalk + " --at-antenna");
  ASSERT_EQ(e0.code, 0) << e0.out;
  ASSERT_EQ(e1.code, 0) << e1.out;
  EXPECT_NEAR(nlohmann::json::parse(e0.out)["horizontal_rms_m"].get<double>(), at_imu, 6e-4);
  EXPECT_NEAR(nlohmann::json::parse(e1.out)["horizontal_rms_m"].get<double>(), at_antenna, 6e-4);
  fs::remove_all(out);
}

// imunav online: the walk through the online engine, the contract columns, counts that add up,
// the replay stream, and no overwriting without --force.
TEST(Cli, OnlineWritesTheContractTrajectoryAndTheReplayStream) {
  const fs::path out = temp_dir("online");
  const fs::path stream = temp_dir("online_stream").string() + ".bin";
  const Result r = run("online " + kWalk + " --out " + out.string() + " --stream " + stream.string() + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("error against the truth"), std::string::npos) << r.out;
  const std::string traj = slurp(out / "trajectory.csv");
  EXPECT_EQ(traj.rfind("t,lat,lon,alt,n,e,d,vn,ve,vd,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,sigma_n,sigma_e,sigma_d,", 0), 0u);
  const nlohmann::json s = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(s["engine"], "online");
  EXPECT_EQ(s["precision"], "float");  // --stream holds the float engine's outputs
  const nlohmann::json& g = s["counts"]["gnss_position"];
  EXPECT_EQ(g["received"], 536);
  // Every fix is accounted for: fused, gated, late, dropped (before the first IMU sample), taken
  // while leveling, used by the in-motion alignment only, or still queued at the end.
  const nlohmann::json& c = s["counts"];
  EXPECT_EQ(g["fused"].get<int>() + g["gated"].get<int>() + g["late"].get<int>() + g["dropped"].get<int>() +
                c["gnss_while_leveling"].get<int>() + c["alignment_only"].get<int>() + c["gnss_pending_at_end"].get<int>(),
            536);
  EXPECT_GT(g["fused"].get<int>(), 500);
  EXPECT_EQ(s["output_rows"].get<std::size_t>() + 1, static_cast<std::size_t>(std::count(traj.begin(), traj.end(), '\n')));
  // innovations.csv (fuse's format): a row per accepted or gated update, as summary.json counts them.
  const std::string inn = slurp(out / "innovations.csv");
  EXPECT_EQ(inn.rfind("t,sensor,nis,dof,gated\n", 0), 0u);
  const nlohmann::json& u = s["updates"];
  std::size_t updates = 0;
  for (const char* k : {"gnss_position", "gnss_velocity", "mag", "zupt", "zaru", "vehicle", "steps"})
    updates += u[k]["fused"].get<std::size_t>() + u[k]["gated"].get<std::size_t>();
  EXPECT_EQ(static_cast<std::size_t>(std::count(inn.begin(), inn.end(), '\n')), updates + 1);
  EXPECT_EQ(u["gnss_position"]["fused"], g["fused"]);
  EXPECT_GT(u["gnss_position"]["mean_nis"].get<double>(), 0.0);
  EXPECT_EQ(slurp(out / "events.csv").rfind("t,sensor,event,nis\n", 0), 0u);
  // The stream: a header and 64-byte records, one per push and per expected output.
  const auto bytes = fs::file_size(stream);
  EXPECT_GT(bytes, 20455u * 64u);
  const Result again = run("online " + kWalk + " --out " + out.string() + " -q");
  EXPECT_NE(again.code, 0);
  EXPECT_NE(again.out.find("--force"), std::string::npos) << again.out;
  fs::remove_all(out);
  fs::remove(stream);
}

// --scale-factors: the 27-state filter, its estimates and sigmas in summary.json; refused with the
// replay stream (the C API runs the 22 states), before anything is written.
TEST(Cli, OnlineScaleFactorsReportsTheEstimatesAndRefusesTheStream) {
  const fs::path out = temp_dir("online_sf");
  const Result r = run("online " + kWalk + " --out " + out.string() + " --scale-factors -q");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json s = nlohmann::json::parse(slurp(out / "summary.json"));
  ASSERT_TRUE(s.contains("scale_factors")) << s.dump(1);
  for (const char* k : {"gyro", "gyro_sigma", "accel", "accel_sigma"}) {
    ASSERT_EQ(s["scale_factors"][k].size(), 3u) << k;
    for (const auto& v : s["scale_factors"][k]) EXPECT_TRUE(std::isfinite(v.get<double>())) << k;
  }
  // The sigmas start at 1 % and can only shrink (the random walk is tiny against them).
  for (const auto& v : s["scale_factors"]["gyro_sigma"]) EXPECT_LE(v.get<double>(), 0.0101);
  // imu.scale_sigma_gyro and scale_noise_gyro set the prior and the walk (a tactical-grade IMU: 100 ppm).
  const fs::path cfg = out.string() + "-config.json";
  std::ofstream(cfg) << R"({"imu": {"scale_sigma_gyro": 1e-4, "scale_noise_gyro": 0}})";
  const fs::path out_tight = out.string() + "-tight";
  const Result tight = run("online " + kWalk + " --out " + out_tight.string() + " --scale-factors --config " +
                           cfg.string() + " -q");
  ASSERT_EQ(tight.code, 0) << tight.out;
  const nlohmann::json t = nlohmann::json::parse(slurp(out_tight / "summary.json"));
  for (const auto& v : t["scale_factors"]["gyro_sigma"]) EXPECT_LE(v.get<double>(), 1.0001e-4);
  for (const auto& v : t["scale_factors"]["accel_sigma"]) EXPECT_GT(v.get<double>(), 1e-3);  // still 1 %
  fs::remove_all(out);
  fs::remove_all(out_tight);
  fs::remove(cfg);
  const fs::path out2 = temp_dir("online_sf_stream");
  const fs::path stream = out2.string() + ".bin";
  const Result refused = run("online " + kWalk + " --out " + out2.string() + " --scale-factors --stream " +
                             stream.string() + " -q");
  EXPECT_NE(refused.code, 0);
  EXPECT_NE(refused.out.find("22-state"), std::string::npos) << refused.out;
  EXPECT_FALSE(fs::exists(stream));
  fs::remove_all(out2);
}

// fuse --scale-factors (or imu.scale_factor_states in the configuration): the 27-state filter,
// forward and smoothed, its estimates in summary.json; without it summary.json has none.
TEST(Cli, FuseScaleFactorsReportsTheEstimates) {
  const fs::path out = temp_dir("fuse_sf");
  for (const std::string how : {" --scale-factors", " --no-smooth --config CFG"}) {
    const fs::path cfg = out.string() + "-config.json";
    std::ofstream(cfg) << R"({"imu": {"scale_factor_states": true, "scale_sigma_gyro": 1e-4, "scale_noise_gyro": 0}})";
    std::string args = how;
    if (const auto at = args.find("CFG"); at != std::string::npos) args.replace(at, 3, cfg.string());
    const Result r = run("fuse " + kWalk + " --out " + out.string() + args + " --force -q");
    ASSERT_EQ(r.code, 0) << r.out;
    const nlohmann::json s = nlohmann::json::parse(slurp(out / "summary.json"));
    ASSERT_TRUE(s.contains("scale_factors")) << how;
    for (const char* k : {"gyro", "gyro_sigma", "accel", "accel_sigma"}) {
      ASSERT_EQ(s["scale_factors"][k].size(), 3u) << k;
      for (const auto& v : s["scale_factors"][k]) EXPECT_TRUE(std::isfinite(v.get<double>())) << k;
    }
    // The configured prior and walk reach the filter: 100 ppm for the gyro, the default 1 % for the
    // accelerometer.
    const double prior = how == " --scale-factors" ? 0.0101 : 1.0001e-4;
    for (const auto& v : s["scale_factors"]["gyro_sigma"]) EXPECT_LE(v.get<double>(), prior) << how;
    for (const auto& v : s["scale_factors"]["accel_sigma"]) EXPECT_GT(v.get<double>(), 1e-3) << how;
    fs::remove(cfg);
  }
  const Result plain = run("fuse " + kWalk + " --out " + out.string() + " --no-smooth --force -q");
  ASSERT_EQ(plain.code, 0) << plain.out;
  EXPECT_FALSE(nlohmann::json::parse(slurp(out / "summary.json")).contains("scale_factors"));
  fs::remove_all(out);
}

// imunav calibrate scale: the file it writes (a tactical-grade walk: nothing stands out, the
// matrices are the identity, every axis reported), that it does not replace another calibration's
// IMU sections, that it composes with one given as --calibration and keeps a magnetometer section.
TEST(Cli, CalibrateScaleWritesComposesAndReplacesNothingSilently) {
  const fs::path dir = temp_dir("calibrate_scale");
  fs::create_directories(dir);
  const fs::path cal = dir / "scale.json";
  const Result r = run("calibrate scale " + kWalk + " --out " + cal.string() + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("corrects nothing"), std::string::npos) << r.out;
  const nlohmann::json c = nlohmann::json::parse(slurp(cal));
  for (const char* sec : {"gyro", "accel"}) {
    ASSERT_TRUE(c.contains(sec)) << c.dump(1);
    ASSERT_EQ(c[sec]["report"]["axes"].size(), 3u);
    for (const auto& a : c[sec]["report"]["axes"]) {
      EXPECT_FALSE(a["corrected"].get<bool>());
      EXPECT_LE(std::abs(a["scale_error"].get<double>()), 3 * a["sigma"].get<double>());
    }
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_EQ(c[sec]["matrix"][i][j].get<double>(), i == j ? 1.0 : 0.0);
  }
  // An accelerometer calibration (and a magnetometer section) already in the output file: refused, file unchanged.
  const fs::path given = dir / "given.json";
  const std::string given_text =
      R"({"accel": {"matrix": [[1.01, 0, 0], [0, 0.99, 0], [0, 0, 1.0]], "bias": [0.1, -0.2, 0.05]},)"
      R"( "mag": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "bias": [3, 4, 5]}})";
  std::ofstream(given) << given_text;
  const Result refused = run("calibrate scale " + kWalk + " --out " + given.string() + " -q");
  EXPECT_NE(refused.code, 0);
  EXPECT_NE(refused.out.find("--calibration"), std::string::npos) << refused.out;
  EXPECT_EQ(slurp(given), given_text);
  // Given as --calibration it is applied first and composed: nothing corrected here, so its
  // accelerometer matrix and bias come out as they were, and its magnetometer section is kept.
  const fs::path composed = dir / "composed.json";
  const Result ok = run("calibrate scale " + kWalk + " --calibration " + given.string() + " --out " + composed.string() + " -q");
  ASSERT_EQ(ok.code, 0) << ok.out;
  const nlohmann::json k = nlohmann::json::parse(slurp(composed));
  EXPECT_NEAR(k["accel"]["matrix"][0][0].get<double>(), 1.01, 1e-12);
  EXPECT_NEAR(k["accel"]["matrix"][1][1].get<double>(), 0.99, 1e-12);
  EXPECT_NEAR(k["accel"]["bias"][1].get<double>(), -0.2, 1e-12);
  ASSERT_TRUE(k.contains("mag"));
  EXPECT_NEAR(k["mag"]["bias"][2].get<double>(), 5.0, 1e-12);
  // The result is what imunav fuse --calibration reads.
  const Result fused = run("fuse " + kWalk + " --calibration " + composed.string() + " --no-smooth --out " +
                           (dir / "run").string() + " -q");
  EXPECT_EQ(fused.code, 0) << fused.out;
  fs::remove_all(dir);
}

// --version prints the CMake project version (the one in the top-level CMakeLists.txt).
TEST(Cli, VersionIsTheProjectVersion) {
  const Result r = run("--version");
  EXPECT_EQ(r.code, 0) << r.out;
  const std::string cmake = slurp(fs::path(IMUNAV_SOURCE_DIR) / "CMakeLists.txt");
  const auto at = cmake.find("project(imunav VERSION ");
  ASSERT_NE(at, std::string::npos);
  const std::string v = cmake.substr(at + 23, cmake.find(' ', at + 23) - at - 23);
  EXPECT_EQ(r.out, "imunav " + v + "\n");
}

// SIGTERM in the middle of a run: the process ends by the signal and leaves no temporary file.
TEST(Cli, AnInterruptedRunLeavesNoTemporaryFile) {
  const fs::path out = temp_dir("sigterm");
  const std::string cli = IMUNAV_CLI, walk = kWalk, out_s = out.string();
  const char* argv[] = {cli.c_str(), "fuse", walk.c_str(), "--out", out_s.c_str(), "-q", nullptr};
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, cli.c_str(), nullptr, nullptr, const_cast<char* const*>(argv), environ), 0);
  const fs::path tmp = out / "trajectory.csv.tmp";
  bool seen = false;
  for (int i = 0; i < 20000 && !seen; ++i) {  // up to 20 s
    seen = fs::exists(tmp);
    if (!seen) usleep(1000);
  }
  ASSERT_TRUE(seen) << "the run never wrote " << tmp;
  kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before the signal; status " << status;
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_NE(e.path().extension(), ".tmp") << e.path() << " left behind";
  fs::remove_all(out);
}

TEST(Cli, OutputRateThinsTheRows) {
  const fs::path out = temp_dir("rate");
  const Result r = run("fuse " + kWalk + " --out " + out.string() + " -q --output-rate 10");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string traj = slurp(out / "trajectory.csv");
  const long rows = std::count(traj.begin(), traj.end(), '\n') - 1;
  EXPECT_NEAR(rows, 1343, 2);  // 134.27 s at 10 Hz, the first sample included
  fs::remove_all(out);
}

TEST(Cli, StateinfoListsTheTwentyTwoStatesInOrder) {
  const Result r = run("stateinfo");
  ASSERT_EQ(r.code, 0);
  const char* in_order[] = {"Orientation (quaternion parts)    1:4", "Position (NED)                    5:7",
                            "Velocity (NED)                    8:10", "Delta Angle Bias (XYZ)           11:13",
                            "Delta Velocity Bias (XYZ)        14:16", "Geomagnetic Field Vector (NED)   17:19",
                            "Magnetometer Bias (XYZ)          20:22"};
  std::size_t at = 0;
  for (const char* line : in_order) {
    const std::size_t pos = r.out.find(line, at);
    ASSERT_NE(pos, std::string::npos) << line << "\n" << r.out;
    at = pos;
  }
  EXPECT_NE(r.out.find("22     bmz"), std::string::npos) << r.out;
  // The optional scale-factor states follow the 22 (elements 23:28, error states 22:27).
  const std::size_t g = r.out.find("Gyroscope Scale Factor Error (XYZ)");
  const std::size_t a = r.out.find("Accelerometer Scale Factor Error (XYZ)");
  ASSERT_NE(g, std::string::npos) << r.out;
  ASSERT_NE(a, std::string::npos) << r.out;
  EXPECT_NE(r.out.find("23:25", g), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("26:28", a), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("25:27", a), std::string::npos) << r.out;
}

TEST(Cli, BadConfigKeyIsAnErrorNamingTheKey) {
  const fs::path dir = temp_dir("cfg");
  fs::create_directories(dir);
  std::ofstream(dir / "bad.json") << R"({"gnss": {"positon_noise_scale": 2}})";
  const Result r = run("fuse " + kWalk + " --out " + (dir / "out").string() + " --config " + (dir / "bad.json").string());
  EXPECT_EQ(r.code, 3);  // bad input
  EXPECT_NE(r.out.find("gnss.positon_noise_scale"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "out" / "trajectory.csv"));
  fs::remove_all(dir);
}

TEST(Cli, BadDatasetCellNamesFileLineAndColumn) {
  const fs::path dir = temp_dir("bad");
  fs::create_directories(dir);
  std::ofstream(dir / "imu.csv") << "t,ax,ay,az,gx,gy,gz\n0.00,0,0,-9.8,0,0,0\n0.01,0,0,-9.8,abc,0,0\n";
  const Result r = run("fuse " + dir.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.code, 3);  // bad input
  EXPECT_NE(r.out.find("imu.csv:3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("'gx'"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

TEST(Cli, MissingDatasetAndUsageErrors) {
  EXPECT_EQ(run("fuse /nonexistent/dataset").code, 3);  // bad input
  EXPECT_NE(run("fuse /nonexistent/dataset").out.find("/nonexistent/dataset"), std::string::npos);
  EXPECT_EQ(run("fuse").code, 2);  // usage: DATASET_DIR is required
  EXPECT_EQ(run("no-such-command").code, 2);
  EXPECT_EQ(run("--help").code, 0);
}

// decode and simulate never replace a user's files unless told to (exit 4, the folder named).
TEST(Cli, OutputsThatWouldReplaceFilesAreRefusedUnlessForced) {
  const fs::path dir = temp_dir("refuse");
  const std::string bin = std::string(IMUNAV_SOURCE_DIR) + "/examples/logger/IMUDATA-ctverecChuze.BIN";
  const std::string ds = (dir / "ds").string();
  ASSERT_EQ(run("decode " + bin + " --dataset " + ds + " -q").code, 0);
  const std::string imu = slurp(dir / "ds" / "imu.csv");
  std::ofstream(dir / "ds" / "truth.csv") << "t,lat,lon,alt\n0,49,16,300\n";
  Result r = run("decode " + bin + " --dataset " + ds + " -q");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find(ds + ": already holds a dataset"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir / "ds" / "truth.csv"));  // nothing deleted
  r = run("simulate --scenario " + std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/static.json --out " + ds + " -q");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_EQ(slurp(dir / "ds" / "imu.csv"), imu);
  r = run("decode " + bin + " --out " + (dir / "ds" / "imu.csv").string() + " -q");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_EQ(slurp(dir / "ds" / "imu.csv"), imu);
  EXPECT_EQ(run("decode " + bin + " --dataset " + ds + " -q --force").code, 0);
  EXPECT_FALSE(fs::exists(dir / "ds" / "truth.csv"));  // forced: the dataset's own files replaced
  fs::remove_all(dir);
}

}  // namespace
