// trajectory.csv (docs/dataset-format.md, "The fused trajectory"): writer and reader.
//
// Columns, exactly in this order (the contract):
//   t,lat,lon,alt,n,e,d,vn,ve,vd,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,
//   sigma_n,sigma_e,sigma_d,sigma_vn,sigma_ve,sigma_vd,sigma_roll_deg,sigma_pitch_deg,sigma_yaw_deg
// optionally followed by the extra columns
//   bgx,bgy,bgz (gyro bias, rad/s), bax,bay,baz (accel bias, m/s^2),
//   mn,me,md (geomagnetic field in NED, uT), bmx,bmy,bmz (magnetometer bias, uT).
//
// Decimals: t 6; lat, lon 9 (1e-9 deg); alt, n, e, d, vn, ve, vd 4; quaternion 9; degrees 5;
// sigmas 5; gyro bias 9; accel bias 6; field and mag bias 4. A NaN or infinite value is written
// as an empty cell ("no value" in the contract) and counted in nonfinite_cells().
#pragma once

#include <imunav/base/temp_files.hpp>
#include <imunav/base/trajectory_row.hpp>

#include <Eigen/Core>

#include <cstddef>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace imunav::io {

// The contract columns, in order; and the extra columns, in order.
const std::vector<std::string>& trajectory_columns();
const std::vector<std::string>& trajectory_extra_columns();
// The header line (without the newline).
std::string trajectory_header(bool extra_columns);

// Writes `path + ".tmp"` and renames it to `path` in close(), so an interrupted run never leaves a
// complete-looking trajectory.csv. Destroying the writer without close() removes the temporary file.
// Errors (cannot create, write or rename) throw OutputError naming the file.
class TrajectoryWriter {
 public:
  TrajectoryWriter(const std::string& path, bool extra_columns);
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;

  void write(const TrajectoryRow& row);  // std::logic_error after close()
  void close();                          // flush, close, rename; a second call does nothing

  const std::string& path() const noexcept { return path_; }
  bool extra_columns() const noexcept { return extra_; }
  std::size_t rows_written() const noexcept { return rows_; }
  std::size_t nonfinite_cells() const noexcept { return nonfinite_; }

 private:
  void flush();
  void fail(const char* what);

  std::string path_, tmp_path_;
  TempFileGuard tmp_guard_;  // removes the temporary file if the process is interrupted
  bool extra_;
  std::FILE* file_ = nullptr;
  std::vector<char> buf_;
  std::size_t used_ = 0;
  std::size_t rows_ = 0;
  std::size_t nonfinite_ = 0;
  bool closed_ = false;
};

// Reads a trajectory.csv (read_csv rules). The contract columns are required (empty cells read as
// NaN, except t); the extra columns are read when present, NaN otherwise. t must be strictly
// increasing. Throws InputError naming file, line and column.
std::vector<TrajectoryRow> read_trajectory(const std::string& path);

}  // namespace imunav::io
