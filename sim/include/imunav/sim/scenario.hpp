// Simulation scenarios: a start (position, UTC time, attitude, speed, course), a list of motion
// segments mapped onto the analytic trajectory generator (trajectory.hpp), and the sensors.
// configs/scenarios/README.md documents every key; configs/scenarios/*.json are examples.
//
// Segments (each an object with exactly one key naming its kind):
//   hold        stand still (the speed must be 0; a walking sway fades out over 1 s)
//   accelerate  to a speed, over a time or with a peak acceleration (quintic smoothstep)
//   cruise      keep speed, course and attitude
//   turn        at a course rate or on a radius, by an angle or for a time; the rate (and an
//               optional bank) blends in and out over blend_s, so the course changes by exactly
//               rate * (duration - blend)
//   climb       to a flight-path angle and back to level, for a time
//   stop        decelerate to 0 over a time (a walking sway fades out with it)
//   walk        walk at a speed with a step cadence: vertical bounce and pitch sway at the step
//               frequency, lateral and roll sway at half of it (one sideways sway per stride)
//   attitude    change the body roll, pitch and yaw relative to the path (e.g. a handheld
//               device tilted or turned in the hand)
// Kinematics stay exact: position, velocity, attitude, specific force and angular rate are one
// consistent analytic motion in the NED tangent plane about the start (the filter's frame), with
// the filter's own gravity model (WGS84 normal gravity linearised about the start,
// earth::tangent_gravity) and without the earth's rotation (conventions.hpp).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "imunav/earth/earth.hpp"
#include "imunav/sim/sensors.hpp"
#include "imunav/sim/trajectory.hpp"

namespace imunav::sim {

// Where each scenario segment lies in time (for reports and tests).
struct ScenarioSegment {
  std::string kind;
  double t_start = 0, t_end = 0;
};

struct Scenario {
  std::string source;  // the file (as given), for messages
  std::string name, description;
  earth::Geodetic start;
  std::string start_utc;   // ISO 8601
  double decimal_year = 0;
  TrajectorySpec trajectory;  // NED tangent plane about `start`, t0 = 0
  std::vector<ScenarioSegment> segments;
  double truth_rate_hz = 0;  // truth.csv rate
  ImuModel imu;
  std::optional<MagModel> mag;
  std::optional<GnssModel> gnss;
  Eigen::Matrix3d R_body_sensor = Eigen::Matrix3d::Identity();  // v_body = R_body_sensor v_sensor
  Eigen::Vector3d gnss_lever_arm_b = Eigen::Vector3d::Zero();   // m, FRD body
  std::uint64_t seed = 1;  // used when the caller gives no seed

  double duration_s() const { return segments.empty() ? 0.0 : segments.back().t_end; }
};

// The preset directories of a scenario file: `extra` first, then the scenario's folder, its
// sibling "sensors" folder (configs/scenarios -> configs/sensors) and default_sensor_dir().
PresetDirs scenario_preset_dirs(const std::string& scenario_path, const PresetDirs& extra = {});

// Reads and validates a scenario file. Throws imunav::InputError naming the file and the key path
// ("drive.json: segments[3].turn.rate_deg_s: expected a number, got string \"x\"") for JSON
// syntax errors, unknown keys, wrong types, values out of range and inconsistent segments.
Scenario load_scenario(const std::string& path, const PresetDirs& extra = {});
// The same from parsed JSON; `source` names it in messages and relative preset paths resolve
// against its folder.
Scenario scenario_from_json(const nlohmann::json& j, const std::string& source, const PresetDirs& dirs);

}  // namespace imunav::sim
