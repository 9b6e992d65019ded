// The benchmark drive: a generated one-hour vehicle log (400 Hz IMU, 100 Hz magnetometer,
// 1 Hz GNSS) in the dataset contract, written once into a cache directory.
//
// Truth comes from the analytic trajectory generator (sim/trajectory.hpp): a 10 s stop for
// the leveling, then repeated 2-minute blocks of acceleration, turns both ways, a climb and
// descent, braking to a stop, with a small body sway. The sensors are the exact IMU averages
// (exact_imu) plus constant biases and white noise, the magnetometer R_nb^T m_n (WMM2025 at
// the reference and start_utc) plus hard iron and noise, offset by 1 ms from the IMU stamps
// (so every magnetometer sample splits an IMU interval, as in a real log), and GNSS antenna
// position/velocity (lever arm) plus noise. Numbers are written with the resolution of a
// typical MEMS log (t 1 us, accel 1e-6 m/s^2, gyro 1e-8 rad/s, mag 1e-3 uT).
#pragma once

#include <string>

#include "imunav/base/config.hpp"

namespace imunav::bench {

struct DriveLogInfo {
  std::string dir;          // the dataset directory
  std::size_t imu_rows = 0, mag_rows = 0, gnss_rows = 0;
  double generate_s = 0;    // time spent generating (0 when taken from the cache)
};

// Returns the dataset directory of the drive, generating it first unless a complete copy is
// already there. The cache root is $IMUNAV_BENCH_CACHE, else the build's bench/cache.
// duration_s: one hour by default (a shorter drive for quick checks gets its own directory).
DriveLogInfo drive_log(double duration_s = 3600.0);

// The configuration the benchmarks fuse the drive with: defaults, output at 10 Hz, process
// noise matching the generated sensor noise.
// The benchmark configuration: 10 Hz output; forward filter unless smooth (RTS smoother).
imunav::Config drive_config(bool smooth = false);

}  // namespace imunav::bench
