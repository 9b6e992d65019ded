// The online engine's navigation frame: a local projection about a datum, computed from the
// receiver's integer coordinates in any scalar type (float on the Cortex-M4, no double).
//
// Coordinates come as the receivers give them: latitude/longitude in 1e-7 deg (int32, UBX
// NAV-PVT lat/lon), height above the ellipsoid in metres. With phi0, lambda0, h0 the datum,
// M0, N0 the meridian and prime-vertical radii of WGS84 there (Groves 2013 eq. 2.105-2.106):
//   north = (M0 + h0) dphi (1 + 3/2 e'' dphi)     e'' = e^2 sin(phi0) cos(phi0) / (1 - e^2 sin^2 phi0)
//   east  = (N(phi) + h0) cos(phi) dlambda        phi = phi0 + dphi
//   down  = -(h - h0)
// i.e. arc lengths along the meridian and the parallel, and the height: a curvilinear frame
// in which gravity stays along "down" (no horizontal gravity gradient) and the axes are the
// local north, east and down wherever the vehicle is; the rate of the coordinates differs from
// the local NED velocity by the meridians' convergence only (grid_velocity below, 1e-3 of the
// speed at 10 km from the datum). The first-order term in dphi carries the change
// of M with latitude. Against the tangent plane of the host engine (earth::LocalFrame) it
// differs by the curvatures that plane does not follow: e^2 tan(phi) / 2R to the north for e
// metres east (the parallel bends towards the pole; 0.09 m at 1 km, 49 deg N) and r^2 / 2R in
// height; latitude, longitude and height come back through the exact inverse below. The
// integer differences are exact, so float keeps centimetres out to ~100 km.
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "imunav/fusion/process_noise.hpp"

namespace imunav::online {

template <typename T>
class LocalProjection {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  static constexpr T kA = T(6378137.0);            // WGS84 semi-major axis, m
  static constexpr T kE2 = T(6.69437999014e-3);    // first eccentricity squared
  static constexpr T kRadPer1e7Deg = T(3.14159265358979323846 / 180.0 * 1e-7);

  bool valid() const { return valid_; }
  std::int32_t lat0_1e7() const { return lat0_; }
  std::int32_t lon0_1e7() const { return lon0_; }
  T h0() const { return h0_; }

  void set_datum(std::int32_t lat_1e7, std::int32_t lon_1e7, T h) {
    lat0_ = lat_1e7;
    lon0_ = lon_1e7;
    h0_ = h;
    const T phi = T(lat_1e7) * kRadPer1e7Deg;
    const T s = std::sin(phi), c = std::cos(phi);
    const T w2 = T(1) - kE2 * s * s;
    M0_ = kA * (T(1) - kE2) / (w2 * std::sqrt(w2));
    k_ = T(1.5) * kE2 * s * c / w2;
    valid_ = true;
  }

  Vec3 to_ned(std::int32_t lat_1e7, std::int32_t lon_1e7, T h) const {
    const T dphi = T(std::int64_t(lat_1e7) - lat0_) * kRadPer1e7Deg;
    const T dlam = T(wrap_lon(std::int64_t(lon_1e7) - lon0_)) * kRadPer1e7Deg;
    const T phi = T(lat0_) * kRadPer1e7Deg + dphi;
    return Vec3((M0_ + h0_) * dphi * (T(1) + k_ * dphi), (prime_vertical(phi) + h0_) * std::cos(phi) * dlam, h0_ - h);
  }

  // The inverse: latitude and longitude relative to the datum (rad), height (m).
  void offsets_from_ned(const Vec3& p_n, T& dphi, T& dlam, T& h) const {
    // dphi (1 + k dphi) = n / (M0 + h0), solved to second order.
    const T u = p_n.x() / (M0_ + h0_);
    dphi = u * (T(1) - k_ * u);
    const T phi = T(lat0_) * kRadPer1e7Deg + dphi;
    dlam = p_n.y() / ((prime_vertical(phi) + h0_) * std::cos(phi));
    h = h0_ - p_n.z();
  }
  // The inverse (outputs): latitude/longitude in 1e-7 deg, height in m.
  void from_ned(const Vec3& p_n, std::int32_t& lat_1e7, std::int32_t& lon_1e7, T& h) const {
    T dphi, dlam;
    offsets_from_ned(p_n, dphi, dlam, h);
    lat_1e7 = lat0_ + static_cast<std::int32_t>(std::lround(dphi / kRadPer1e7Deg));
    lon_1e7 = static_cast<std::int32_t>(wrap_lon(std::int64_t(lon0_) + std::lround(dlam / kRadPer1e7Deg)));
  }

  // The grid velocity: the rate of the coordinates above for a local NED velocity v at grid
  // position p, which the filter's velocity state is (its position integrates it). Moving north
  // at an east offset E changes E too, as the parallels shorten towards the pole (the meridians
  // converge on it): d(east)/dt = v_e - E tan(phi) v_n / (M + h). 1.3e-3 of v_n at 10 km east of
  // the datum at 40 deg: 3 cm/s at highway speed, a drift the fixes must otherwise take out.
  // GNSS velocities go in through grid_velocity, the output comes back through local_velocity.
  Vec3 grid_velocity(const Vec3& p_n, const Vec3& v) const { return Vec3(v.x(), v.y() - shear(p_n) * v.x(), v.z()); }
  Vec3 local_velocity(const Vec3& p_n, const Vec3& v_grid) const {
    return Vec3(v_grid.x(), v_grid.y() + shear(p_n) * v_grid.x(), v_grid.z());
  }

  // Normal gravity at the datum (Somigliana, WGS84) with the free-air gradient downwards:
  // g_n(p) = (0, 0, g(phi0, h0) + 3.086e-6 p_d) in this curvilinear frame.
  fusion::Gravity<T> gravity() const {
    const T phi = T(lat0_) * kRadPer1e7Deg;
    const T s2 = std::sin(phi) * std::sin(phi);
    const T g_phi = T(9.7803253359) * (T(1) + T(1.931852652458e-3) * s2) / std::sqrt(T(1) - kE2 * s2);
    fusion::Gravity<T> g;
    g.g0_n = Vec3(T(0), T(0), g_phi - T(3.086e-6) * h0_);
    g.gradient = Vec3(T(0), T(0), T(3.086e-6));
    return g;
  }

 private:
  // E tan(phi) / (M + h): the east coordinate's change per metre moved north at p.
  T shear(const Vec3& p_n) const {
    const T u = p_n.x() / (M0_ + h0_);
    const T phi = T(lat0_) * kRadPer1e7Deg + u * (T(1) - k_ * u);
    return p_n.y() * std::tan(phi) / (M0_ + h0_ - p_n.z());
  }
  static T prime_vertical(T phi) {
    const T s = std::sin(phi);
    return kA / std::sqrt(T(1) - kE2 * s * s);
  }
  static std::int64_t wrap_lon(std::int64_t d) {
    constexpr std::int64_t full = 3600000000LL, half = 1800000000LL;
    while (d > half) d -= full;
    while (d < -half) d += full;
    return d;
  }

  bool valid_ = false;
  std::int32_t lat0_ = 0, lon0_ = 0;
  T h0_ = T(0), M0_ = T(0), k_ = T(0);
};

}  // namespace imunav::online
