// Run configuration files (JSON): loading with strict validation, saving, and the key table that
// configs/default.json and configs/README.md are generated from and checked against.
//
// Rules: every key is optional (defaults in config.hpp); an unknown key, a wrong type or an
// out-of-range value is an InputError naming the source and the full key path, e.g.
//   "config.json: unknown key 'gnss.positon_noise_scale' (did you mean 'gnss.position_noise_scale'?)"
//   "config.json: key 'gnss.gate_probability': must be in (0, 1], got 1.5"
// Vector keys (process_noise.*) take a number (the same for all three axes) or an array of 3 numbers.
// reference: "set" is implied true when lat_deg, lon_deg and alt_m are all given; giving only some
// of them is an error; an explicit "set": false keeps the values but does not use them.
#pragma once

#include <imunav/base/config.hpp>
#include <imunav/base/error.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace imunav::io {

// One row of the key table (the documentation view).
struct ConfigKey {
  std::string key;           // full path, e.g. "gnss.min_fix"
  std::string type;          // e.g. "number > 0", "integer 0..6", "boolean", "\"NED\" | \"ENU\""
  std::string unit;          // e.g. "m", "(rad/s)^2", "" if none
  std::string description;   // one sentence
  nlohmann::json default_value;
};

const std::vector<ConfigKey>& config_keys();

// The markdown table of every key (| key | type | default | unit | meaning |), as in configs/README.md.
std::string config_reference_markdown();

Config default_config();

// Reads and validates a JSON config file (it must exist). JSON syntax errors name the file and line.
Config load_config(const std::string& path);

// Validates `j` on top of the defaults; `source_name` is used in messages (e.g. the file name).
Config config_from_json(const nlohmann::json& j, const std::string& source_name);

// Every key of the table with its value (vectors with three equal components as one number).
nlohmann::json config_to_json(const Config& config);

}  // namespace imunav::io
