// A consumer IMU on the simulated 10-minute car drive (configs/scenarios/car-drive-outages.json
// with its "imu" replaced), and the batch engine's horizontal error on a recording with truth.
#pragma once

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "imunav/io/config_loader.hpp"
#include "imunav/sim/scenario.hpp"
#include "support/fuse_scored.hpp"

namespace imunav::test {

inline const std::string kConsumerDriveScenario = std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/car-drive-outages.json";

inline sim::Scenario consumer_drive(const nlohmann::json& imu) {
  std::ifstream in(kConsumerDriveScenario);
  nlohmann::json j = nlohmann::json::parse(in);
  j["imu"] = imu;
  return sim::scenario_from_json(j, kConsumerDriveScenario, sim::scenario_preset_dirs(kConsumerDriveScenario));
}

// Default configuration, smoothed or forward; the summary into `out` when given.
inline double horizontal_rms(const imunav::Dataset& d, bool smooth, engine::FuseSummary* out = nullptr) {
  imunav::Config c = io::default_config();
  c.smoother.enabled = smooth;
  return fuse_and_score(d, c, d.truth, out).horizontal_rms_m;
}

}  // namespace imunav::test
