// The conventions of base/rpy_and_dates.hpp: roll-pitch-yaw in degrees to a rotation matrix
// (Z-Y-X), and which ISO 8601 dates and times are accepted.
#include <imunav/base/rpy_and_dates.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace {

TEST(RotationFromRpy, ZyxConventionAndTheRtkWalkMounting) {
  using imunav::rotation_from_rpy_deg;
  const double d = 3.14159265358979323846 / 180;
  const Eigen::Matrix3d R = rotation_from_rpy_deg(10, 20, 30);
  const Eigen::Matrix3d expect = (Eigen::AngleAxisd(30 * d, Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(20 * d, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(10 * d, Eigen::Vector3d::UnitX()))
                                     .toRotationMatrix();
  EXPECT_TRUE(R.isApprox(expect, 1e-14));
  // roll 180, yaw -90 (as rtk-walk's imu_misalign) and its transpose is the matrix of its dataset.json.
  Eigen::Matrix3d M;
  M << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  EXPECT_TRUE(rotation_from_rpy_deg(180, 0, -90).transpose().isApprox(M, 1e-12));
  // Pure roll 90: sensor y goes to body z.
  EXPECT_TRUE((rotation_from_rpy_deg(90, 0, 0) * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
}

TEST(IsIso8601, AcceptsValidDatesAndTimesOnly) {
  using imunav::is_iso8601;
  for (const char* s : {"2025-08-28", "2025-08-28T17:30", "2025-08-28T17:30:22", "2025-08-28T17:30:22.961Z",
                        "2025-08-28 17:30:22", "2024-02-29T00:00:00+02:00", "2025-08-28T17:30:22-0700", "2016-12-31T23:59:60Z"})
    EXPECT_TRUE(is_iso8601(s)) << s;
  for (const char* s : {"", "2025", "2025-13-01", "2025-02-29", "2025-08-32", "2025/08/28", "2025-08-28T25:00",
                        "2025-08-28T17:30:22.Z", "2025-08-28T17:30:22ZZ", "yesterday", "2025-08-28T17"})
    EXPECT_FALSE(is_iso8601(s)) << s;
}

}  // namespace
