// Reading a dataset directory (docs/dataset-format.md) with full validation.
#pragma once

#include <imunav/base/dataset.hpp>
#include <imunav/base/error.hpp>
#include <imunav/base/rpy_and_dates.hpp>

#include <Eigen/Core>
#include <string>

namespace imunav::io {

// Reads `dir`: imu.csv (required), mag.csv, gnss.csv, truth.csv and dataset.json (optional).
//
// Throws InputError (file, line, column) on any bad input:
//  - a missing directory or missing imu.csv, an imu.csv without data rows;
//  - any CSV problem of read_csv() (see csv.hpp): missing required columns, malformed or
//    non-finite numbers, wrong number of cells, empty cells in required columns;
//  - time `t` not strictly increasing within a file ("time goes backwards" / "time repeats",
//    with both values and lines);
//  - lat outside [-90, 90], lon outside [-180, 360);
//  - gnss `fix` not an integer in 0..6; negative h_acc, v_acc or s_acc;
//  - gnss vn,ve given only partly (columns, or cells of a row), vd without vn,ve (vd alone may be
//    absent or empty: horizontal velocity only); truth vn,ve,vd and qw,qx,qy,qz all or none
//    (all four or none), or a truth quaternion whose norm is not 1 within 1e-3;
//  - dataset.json: invalid JSON (with line), duplicate keys, a wrong type for a known key,
//    start_utc not ISO 8601, a sensor_to_body matrix that is not a rotation (orthonormal with
//    det +1 within 1e-6), gnss_lever_arm_m not 3 finite numbers.
//
// Not errors, reported in Dataset::warnings (nothing is dropped silently):
//  - unknown keys in dataset.json (ignored), CSV columns outside the contract (ignored),
//  - blank lines between data rows (skipped), an optional file with no data rows,
//  - a mag/gnss/truth file whose samples all lie outside the IMU time span.
//
// The samples are kept in the sensor axes exactly as read; info.R_body_sensor maps them to body.
Dataset read_dataset(const std::string& dir);


}  // namespace imunav::io
