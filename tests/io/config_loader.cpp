// Run configuration: loading, validation, defaults, and configs/default.json + configs/README.md.
#include <imunav/io/config_loader.hpp>

#include <gtest/gtest.h>

#include "support/input_error.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

namespace fs = std::filesystem;
using imunav::Config;
using imunav::io::config_from_json;
using imunav::io::config_to_json;
using imunav::io::default_config;
using imunav::InputError;
using imunav::io::load_config;
using nlohmann::json;

namespace {

using imunav::test::error_of;

std::string err(const std::string& text) {
  return error_of([&] { config_from_json(json::parse(text), "config.json"); });
}

Config cfg(const std::string& text) { return config_from_json(json::parse(text), "config.json"); }

std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

const std::string kSource = IMUNAV_SOURCE_DIR;

}  // namespace

TEST(ConfigLoader, EmptyObjectGivesDefaults) {
  const Config c = cfg("{}");
  EXPECT_EQ(config_to_json(c), config_to_json(default_config()));
  EXPECT_EQ(c.frame, "NED");
  EXPECT_EQ(c.gnss.min_fix, 3);
  EXPECT_FALSE(c.reference.set);
}

TEST(ConfigLoader, DefaultJsonFileMatches) {
  const std::string expected = config_to_json(default_config()).dump(2) + "\n";
  EXPECT_EQ(slurp(kSource + "/configs/default.json"), expected)
      << "configs/default.json is out of date; it must be exactly:\n"
      << expected;
  // And it loads back to the defaults.
  const Config c = load_config(kSource + "/configs/default.json");
  EXPECT_EQ(config_to_json(c), config_to_json(default_config()));
  EXPECT_FALSE(c.reference.set);
}

TEST(ConfigLoader, ReadmeDocumentsEveryKey) {
  const std::string readme = slurp(kSource + "/configs/README.md");
  ASSERT_FALSE(readme.empty());
  for (const auto& k : imunav::io::config_keys())
    EXPECT_NE(readme.find("| `" + k.key + "` |"), std::string::npos) << "configs/README.md lacks key " << k.key;
  const std::string table = imunav::io::config_reference_markdown();
  EXPECT_NE(readme.find(table), std::string::npos) << "configs/README.md must contain this table verbatim:\n" << table;
}

TEST(ConfigLoader, KeyTableCoversTheJson) {
  // Every leaf of config_to_json is in the key table, and vice versa.
  const json j = config_to_json(default_config());
  std::size_t leaves = 0;
  for (const auto& [k, v] : j.items()) {
    if (v.is_object()) {
      for (const auto& [sk, sv] : v.items()) {
        ++leaves;
        const std::string full = k + "." + sk;
        bool found = false;
        for (const auto& e : imunav::io::config_keys()) found = found || e.key == full;
        EXPECT_TRUE(found) << full;
      }
    } else {
      ++leaves;
    }
  }
  EXPECT_EQ(leaves, imunav::io::config_keys().size());
  for (const auto& e : imunav::io::config_keys()) {
    EXPECT_FALSE(e.type.empty()) << e.key;
    EXPECT_FALSE(e.description.empty()) << e.key;
  }
}

TEST(ConfigLoader, RoundTripOfEveryKey) {
  Config c;
  c.imu_sample_rate_hz = 100;
  c.frame = "ENU";
  c.start_utc = "2025-08-28T17:30:22Z";
  c.process_noise.gyroscope_noise = Eigen::Vector3d(1e-6, 2e-6, 3e-6);
  c.process_noise.magnetometer_bias_noise.setConstant(0.1);
  c.gnss.enabled = false;
  c.gnss.use_velocity = false;
  c.gnss.min_fix = 5;
  c.gnss.position_noise_scale = 2;
  c.gnss.gate_probability = 1.0;
  c.mag.noise_ut = 3.5;
  c.init.heading_source = "fixed";
  c.init.heading_deg = -45;
  c.reference.set = true;
  c.reference.lat_deg = 40.1;
  c.reference.lon_deg = -105.1;
  c.reference.alt_m = 1580;
  c.output.rate_hz = 10;
  c.output.extra_columns = false;
  const json j = config_to_json(c);
  EXPECT_EQ(j["process_noise"]["gyroscope_noise"], json::array({1e-6, 2e-6, 3e-6}));
  EXPECT_EQ(j["process_noise"]["magnetometer_bias_noise"], json(0.1));
  const Config back = config_from_json(j, "x");
  EXPECT_EQ(config_to_json(back), j);
  EXPECT_EQ(back.process_noise.gyroscope_noise, c.process_noise.gyroscope_noise);
  EXPECT_TRUE(back.reference.set);
}

TEST(ConfigLoader, Vector3NumberOrArray) {
  Config c = cfg(R"({"process_noise": {"gyroscope_noise": 2e-5, "accelerometer_noise": [1, 2, 3]}})");
  EXPECT_EQ(c.process_noise.gyroscope_noise, Eigen::Vector3d::Constant(2e-5));
  EXPECT_EQ(c.process_noise.accelerometer_noise, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(err(R"({"process_noise": {"gyroscope_noise": [1, 2]}})"),
            "config.json: key 'process_noise.gyroscope_noise': expected a number or an array of 3 numbers, got an array of 2");
  EXPECT_EQ(err(R"({"process_noise": {"gyroscope_noise": [1, "2", 3]}})"),
            "config.json: key 'process_noise.gyroscope_noise[1]': expected a number, got string \"2\"");
  EXPECT_EQ(err(R"({"process_noise": {"gyroscope_noise": [1, -2, 3]}})"),
            "config.json: key 'process_noise.gyroscope_noise[1]': must be >= 0, got -2");
  EXPECT_EQ(err(R"({"process_noise": {"accelerometer_bias_noise": -1e-7}})"),
            "config.json: key 'process_noise.accelerometer_bias_noise': must be >= 0, got -1e-07");
}

TEST(ConfigLoader, UnknownKeys) {
  EXPECT_EQ(err(R"({"gnss": {"positon_noise_scale": 2}})"),
            "config.json: unknown key 'gnss.positon_noise_scale' (did you mean 'gnss.position_noise_scale'?)");
  EXPECT_EQ(err(R"({"gnss": {"zzz": 2}})"), "config.json: unknown key 'gnss.zzz'");
  EXPECT_EQ(err(R"({"min_fix": 2})"), "config.json: unknown key 'min_fix' (did you mean 'gnss.min_fix'?)");
  EXPECT_EQ(err(R"({"output_rate_hz": 2})"), "config.json: unknown key 'output_rate_hz' (did you mean 'output.rate_hz'?)");
  EXPECT_EQ(err(R"({"gnss": {"enabled": true}, "magnetometer": {}})"), "config.json: unknown key 'magnetometer'");
  try {
    cfg(R"({"gnss": {"positon_noise_scale": 2}})");
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "config.json");
    EXPECT_EQ(e.line(), 0u);
    EXPECT_EQ(e.field(), "gnss.positon_noise_scale");
  }
}

TEST(ConfigLoader, WrongTypes) {
  EXPECT_EQ(err("[]"), "config.json: expected a JSON object at the top level, got an array of 0");
  EXPECT_EQ(err(R"({"gnss": 3})"), "config.json: key 'gnss': expected an object, got number 3");
  EXPECT_EQ(err(R"({"gnss": {"min_fix": "3"}})"), "config.json: key 'gnss.min_fix': expected an integer, got string \"3\"");
  EXPECT_EQ(err(R"({"gnss": {"min_fix": 3.5}})"), "config.json: key 'gnss.min_fix': expected an integer, got number 3.5");
  EXPECT_EQ(cfg(R"({"gnss": {"min_fix": 4.0}})").gnss.min_fix, 4);
  EXPECT_EQ(err(R"({"gnss": {"enabled": 1}})"),
            "config.json: key 'gnss.enabled': expected a boolean (true or false), got number 1");
  EXPECT_EQ(err(R"({"imu_sample_rate_hz": "100"})"),
            "config.json: key 'imu_sample_rate_hz': expected a number, got string \"100\"");
  EXPECT_EQ(err(R"({"imu_sample_rate_hz": null})"), "config.json: key 'imu_sample_rate_hz': expected a number, got null");
  EXPECT_EQ(err(R"({"frame": 1})"), "config.json: key 'frame': expected one of \"NED\" | \"ENU\", got number 1");
  EXPECT_EQ(err(R"({"start_utc": false})"), "config.json: key 'start_utc': expected a string, got boolean false");
}

TEST(ConfigLoader, Ranges) {
  EXPECT_EQ(err(R"({"gnss": {"gate_probability": 1.5}})"),
            "config.json: key 'gnss.gate_probability': must be in (0, 1], got 1.5");
  EXPECT_EQ(err(R"({"mag": {"gate_probability": 0}})"),
            "config.json: key 'mag.gate_probability': must be in (0, 1], got 0");
  EXPECT_EQ(cfg(R"({"mag": {"gate_probability": 1}})").mag.gate_probability, 1.0);
  EXPECT_EQ(err(R"({"gnss": {"min_fix": 7}})"), "config.json: key 'gnss.min_fix': must be 0..6, got 7");
  EXPECT_EQ(err(R"({"gnss": {"default_h_acc_m": 0}})"), "config.json: key 'gnss.default_h_acc_m': must be > 0, got 0");
  EXPECT_EQ(err(R"({"mag": {"noise_ut": -2}})"), "config.json: key 'mag.noise_ut': must be > 0, got -2");
  EXPECT_EQ(err(R"({"imu_sample_rate_hz": -100})"), "config.json: key 'imu_sample_rate_hz': must be >= 0, got -100");
  EXPECT_EQ(err(R"({"init": {"heading_source": "gps"}})"),
            "config.json: key 'init.heading_source': must be one of \"auto\" | \"mag\" | \"course\" | \"fixed\", got \"gps\"");
  for (const char* h : {"auto", "mag", "course", "fixed"})
    EXPECT_EQ(cfg(std::string(R"({"init": {"heading_source": ")") + h + "\"}}").init.heading_source, h);
  EXPECT_EQ(err(R"({"frame": "ned"})"), "config.json: key 'frame': must be one of \"NED\" | \"ENU\", got \"ned\"");
  EXPECT_EQ(cfg(R"({"frame": "ENU"})").frame, "ENU");
  EXPECT_EQ(err(R"({"start_utc": "yesterday"})"),
            "config.json: key 'start_utc': not an ISO 8601 date/time: \"yesterday\" (e.g. \"2025-08-28T17:30:22Z\")");
  EXPECT_EQ(err(R"({"reference": {"lat_deg": 91, "lon_deg": 0, "alt_m": 0}})"),
            "config.json: key 'reference.lat_deg': must be in [-90, 90], got 91");
  EXPECT_EQ(err(R"({"reference": {"lat_deg": 0, "lon_deg": 360, "alt_m": 0}})"),
            "config.json: key 'reference.lon_deg': must be in [-180, 360), got 360");
  EXPECT_EQ(err(R"({"init": {"heading_deg": 400}})"), "config.json: key 'init.heading_deg': must be in [-360, 360], got 400");
}

TEST(ConfigLoader, ReferenceSetIsImplied) {
  const Config c = cfg(R"({"reference": {"lat_deg": 40.1, "lon_deg": -105.1, "alt_m": 1580}})");
  EXPECT_TRUE(c.reference.set);
  EXPECT_EQ(c.reference.lat_deg, 40.1);
  EXPECT_EQ(c.reference.lon_deg, -105.1);
  EXPECT_EQ(c.reference.alt_m, 1580);
  EXPECT_EQ(err(R"({"reference": {"lat_deg": 40.1, "lon_deg": -105.1}})"),
            "config.json: key 'reference': give all of lat_deg, lon_deg and alt_m (missing 'alt_m')");
  EXPECT_EQ(err(R"({"reference": {"set": true, "lat_deg": 40.1}})"),
            "config.json: key 'reference': \"set\": true needs lat_deg, lon_deg and alt_m (missing 'lon_deg', 'alt_m')");
  EXPECT_FALSE(cfg(R"({"reference": {"set": false, "lat_deg": 40.1, "lon_deg": -105.1, "alt_m": 1}})").reference.set);
  EXPECT_FALSE(cfg(R"({"reference": {}})").reference.set);
}

TEST(ConfigLoader, LoadConfigFiles) {
  const fs::path d = fs::temp_directory_path() / ("imunav_test_config_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string p = (d / "config.json").string();
  EXPECT_EQ(error_of([&] { load_config(p); }), p + ": config file does not exist");
  std::ofstream(p) << "{\n  \"gnss\": {\n    \"min_fix\": 4,\n  }\n}\n";
  {
    const std::string e = error_of([&] { load_config(p); });
    EXPECT_EQ(e.rfind(p + ":4: invalid JSON: parse error at line 4, column 3: syntax error while parsing object key", 0), 0u) << e;
  }
  std::ofstream(p) << "{\"gnss\": {\"min_fix\": 4, \"min_fix\": 5}}";
  EXPECT_EQ(error_of([&] { load_config(p); }), p + ": duplicate key 'gnss.min_fix'");
  std::ofstream(p) << "{\"gnss\": {\"positon_noise_scale\": 2}}";
  EXPECT_EQ(error_of([&] { load_config(p); }),
            p + ": unknown key 'gnss.positon_noise_scale' (did you mean 'gnss.position_noise_scale'?)");
  std::ofstream(p) << "{\"gnss\": {\"min_fix\": 4}, \"mag\": {\"enabled\": false}}";
  const Config c = load_config(p);
  EXPECT_EQ(c.gnss.min_fix, 4);
  EXPECT_FALSE(c.mag.enabled);
  EXPECT_TRUE(c.gnss.enabled);
  fs::remove_all(d);
}
