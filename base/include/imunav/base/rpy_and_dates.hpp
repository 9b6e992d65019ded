// Small parsers of the dataset contract's fields shared by every reader of it: the
// sensor_to_body angles and ISO 8601 time stamps.
#pragma once

#include <Eigen/Core>

#include <string>

namespace imunav {

// sensor_to_body {"rpy_deg": [r, p, y]}: R_body_sensor = Rz(y) * Ry(p) * Rx(r) (angles in degrees,
// right-handed rotations about the body axes), so that v_body = R_body_sensor * v_sensor.
Eigen::Matrix3d rotation_from_rpy_deg(double roll_deg, double pitch_deg, double yaw_deg);

// True for "YYYY-MM-DD", optionally followed by "THH:MM", ":SS", ".fraction" and "Z" or "+HH:MM"/"-HH:MM"
// (a space may replace the 'T'); the calendar fields are range-checked.
bool is_iso8601(const std::string& s);

}  // namespace imunav
