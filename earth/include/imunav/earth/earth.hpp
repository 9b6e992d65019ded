// Earth models: WGS84 geodesy, the local NED tangent frame and WGS84 normal gravity.
//
// Ellipsoid and normal gravity are those of WGS84 (NIMA TR8350.2, 3rd ed., 2000), evaluated
// with GeographicLib (LocalCartesian, Geocentric, NormalGravity:
// https://geographiclib.sourceforge.io/C++/doc/). Heights are above the ellipsoid.
#pragma once

#include <string>

#include <Eigen/Core>
#include <GeographicLib/LocalCartesian.hpp>

namespace imunav::earth {

// A WGS84 position: geodetic latitude and longitude (degrees), height above the ellipsoid (m).
struct Geodetic {
  double lat_deg = 0;
  double lon_deg = 0;
  double alt_m = 0;
};

// The local tangent frame about a reference position, NED (x north, y east, z down),
// origin at the reference. Exact (not a flat-earth approximation): points are mapped
// through earth-centred earth-fixed coordinates.
class LocalFrame {
 public:
  explicit LocalFrame(const Geodetic& ref);

  Eigen::Vector3d to_ned(const Geodetic& p) const;
  Geodetic to_geodetic(const Eigen::Vector3d& p_ned) const;
  const Geodetic& reference() const { return ref_; }

 private:
  Geodetic ref_;
  GeographicLib::LocalCartesian enu_;  // GeographicLib's local frame is ENU.
};

// NED <-> ENU: swap the horizontal axes and negate the vertical one (its own inverse).
Eigen::Vector3d ned_to_enu(const Eigen::Vector3d& v_ned);
Eigen::Vector3d enu_to_ned(const Eigen::Vector3d& v_enu);

// Rotation taking earth-centred earth-fixed vector components to the NED axes at `at`
// (v_ned = R_ned_ecef(at) * v_ecef); uses the geodetic latitude and longitude.
Eigen::Matrix3d R_ned_ecef(const Geodetic& at);

// The filter's gravity model in the NED tangent plane about a reference:
//   g_n(p) = (0, 0, g0) + diag(gradient) * p,   p = NED position relative to the reference.
// g0 is the magnitude of WGS84 normal gravity (gravitation plus centrifugal) at the
// reference. gradient(0) = -g0/(M+h) and gradient(1) = -g0/(N+h), with M and N the
// meridian and prime-vertical radii of curvature, tilt gravity toward the earth's centre
// away from the reference; gradient(2) = d g_down / d down (about +3.086e-6 1/s^2, the
// free-air gradient) from a central difference of |gamma| over +-10 m of height.
// Off-diagonal terms are not modelled: the largest, d g_down / d north, is about
// 8e-9 sin(2 lat) 1/s^2 (the latitude variation of normal gravity).
struct TangentGravity {
  double g0;                // m/s^2
  Eigen::Vector3d gradient; // 1/s^2, diagonal of the gravity gradient in NED
};
TangentGravity tangent_gravity(const Geodetic& ref);

// WGS84 normal gravity vector (gravitation plus centrifugal, m/s^2) at the point `at`,
// expressed in the NED axes of `frame`'s reference. The reference field for simulators
// and tests of the tangent-plane model.
Eigen::Vector3d normal_gravity_ned(const Geodetic& at, const LocalFrame& frame);

// Decimal (fractional) year of a UTC time "YYYY-MM-DDThh:mm:ss[.fff][Z]" or a date
// "YYYY-MM-DD": year + (elapsed time since 1 January 00:00) / (length of the year, 365 or
// 366 days). The same convention as GeographicLib::Utility::fractionalyear and the WMM.
// Throws std::invalid_argument naming the string when it is not of that form or not a
// valid date and time.
double decimal_year_from_iso8601(const std::string& utc);

}  // namespace imunav::earth
