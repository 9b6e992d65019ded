// Initial alignment (engine internal): leveling from the first still window, the initial
// heading (magnetometer, GNSS in-motion alignment or fixed) and the initial position. The
// in-motion alignment itself runs inside a pass (Pass::try_align(), initial_alignment.cpp).
#pragma once

#include <string>

#include <Eigen/Geometry>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/engine/fuse.hpp"
#include "setup.hpp"

namespace imunav::engine {

struct InitialHeading {
  std::string source;  // mag | course | fixed
  double yaw = 0;      // rad
  double sigma = 0;    // rad
  bool known = false;  // false: in-motion GNSS alignment during the pass
};

// Where a pass that stopped at its in-motion alignment puts the initial heading it found.
struct AlignmentResult {
  bool aligned = false;
  double t = 0;
  double yaw0 = 0, sigma_yaw0 = 0;  // heading at the first IMU sample, rad
};

// Attitude covariance (body-frame error) from 1-sigma roll/pitch/yaw-like errors about the nav axes.
Eigen::Matrix3d attitude_covariance(const Eigen::Quaterniond& q_nb, double s_rp, double s_yaw);

// Leveling: roll and pitch from the mean specific force over init.still_window_s. When that
// window does not look stationary and the first fixes carry a velocity, from those velocities
// against the gyro-integrated specific force instead (the start's accelerations, a curve's
// included); else the mean specific force anyway. A warning in `sum` when not stationary;
// sum.alignment.leveling says which.
void level(const imunav::Dataset& data, const imunav::Config& config, Setup& su, FuseSummary& sum);

// The heading source (init.heading_source, "auto" resolved) and, unless it is the in-motion
// alignment, the heading itself. Throws std::runtime_error for a source without its data.
InitialHeading initial_heading(const imunav::Dataset& data, const imunav::Config& config, const Setup& su,
                               FuseSummary& sum);

// The initial position and velocity (GNSS on only). The velocity is that of the first fixes
// (their own, or a straight-line fit over the first 3.5 s; sum.alignment.velocity_source
// "gnss") when they move clearly (speed above 3 sigma of their noise and
// init.course_min_speed_m_s); else zero, with a horizontal sigma that covers the speed they show
// when the leveling window was not still. The position is the usable fix
// closest in time to the first IMU sample carried back to it with that velocity, its
// uncertainty grown by the velocity's (2 m/s of motion at rest) over the time between them.
void initial_position(const imunav::Dataset& data, const imunav::Config& config, Setup& su, FuseSummary& sum);

// Records the alignment in sum.alignment; for an in-motion alignment, first runs a pass to it
// and carries the heading found back to the first IMU sample (or falls back to the
// magnetometer when the heading source is "auto").
void align(const imunav::Dataset& data, const imunav::Config& config, const Setup& su, FuseSummary& sum,
           InitialHeading& heading);

}  // namespace imunav::engine
