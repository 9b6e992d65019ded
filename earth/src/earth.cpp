#include "imunav/earth/earth.hpp"

#include <cctype>
#include <cmath>
#include <stdexcept>

#include <GeographicLib/Constants.hpp>
#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/Math.hpp>
#include <GeographicLib/NormalGravity.hpp>

namespace imunav::earth {

LocalFrame::LocalFrame(const Geodetic& ref)
    : ref_(ref), enu_(ref.lat_deg, ref.lon_deg, ref.alt_m, GeographicLib::Geocentric::WGS84()) {}

Eigen::Vector3d LocalFrame::to_ned(const Geodetic& p) const {
  Eigen::Vector3d enu;
  enu_.Forward(p.lat_deg, p.lon_deg, p.alt_m, enu.x(), enu.y(), enu.z());
  return enu_to_ned(enu);
}

Geodetic LocalFrame::to_geodetic(const Eigen::Vector3d& p_ned) const {
  const Eigen::Vector3d enu = ned_to_enu(p_ned);
  Geodetic p;
  enu_.Reverse(enu.x(), enu.y(), enu.z(), p.lat_deg, p.lon_deg, p.alt_m);
  return p;
}

Eigen::Vector3d ned_to_enu(const Eigen::Vector3d& v_ned) {
  return {v_ned.y(), v_ned.x(), -v_ned.z()};
}

Eigen::Vector3d enu_to_ned(const Eigen::Vector3d& v_enu) {
  return {v_enu.y(), v_enu.x(), -v_enu.z()};
}

Eigen::Matrix3d R_ned_ecef(const Geodetic& at) {
  double slat, clat, slon, clon;
  GeographicLib::Math::sincosd(at.lat_deg, slat, clat);
  GeographicLib::Math::sincosd(at.lon_deg, slon, clon);
  Eigen::Matrix3d R;
  // Rows: the north, east and down unit vectors in ECEF components.
  R << -slat * clon, -slat * slon, clat,
       -slon,        clon,         0.0,
       -clat * clon, -clat * slon, -slat;
  return R;
}

namespace {

// Magnitude of WGS84 normal gravity at geodetic latitude lat (deg) and height h (m).
double normal_gravity_magnitude(double lat_deg, double h) {
  double gamma_north, gamma_up;
  GeographicLib::NormalGravity::WGS84().Gravity(lat_deg, h, gamma_north, gamma_up);
  return std::hypot(gamma_north, gamma_up);
}

}  // namespace

TangentGravity tangent_gravity(const Geodetic& ref) {
  const double a = GeographicLib::Constants::WGS84_a();
  const double f = GeographicLib::Constants::WGS84_f();
  const double e2 = f * (2 - f);
  const double slat = std::sin(ref.lat_deg * GeographicLib::Math::degree());
  const double w = 1 - e2 * slat * slat;
  const double N = a / std::sqrt(w);          // prime-vertical radius of curvature
  const double M = a * (1 - e2) / (w * std::sqrt(w));  // meridian radius of curvature

  TangentGravity tg;
  tg.g0 = normal_gravity_magnitude(ref.lat_deg, ref.alt_m);
  constexpr double dh = 10.0;  // m; |gamma| is smooth in height, the difference is O(dh^2)
  const double dg_dup = (normal_gravity_magnitude(ref.lat_deg, ref.alt_m + dh) -
                         normal_gravity_magnitude(ref.lat_deg, ref.alt_m - dh)) /
                        (2 * dh);
  tg.gradient = Eigen::Vector3d(-tg.g0 / (M + ref.alt_m), -tg.g0 / (N + ref.alt_m), -dg_dup);
  return tg;
}

Eigen::Vector3d normal_gravity_ned(const Geodetic& at, const LocalFrame& frame) {
  double X, Y, Z;
  GeographicLib::Geocentric::WGS84().Forward(at.lat_deg, at.lon_deg, at.alt_m, X, Y, Z);
  Eigen::Vector3d gamma_ecef;
  // U() returns the gradient of the normal potential U = V0 + Phi (gravitation plus
  // centrifugal), i.e. the normal gravity vector, in ECEF components.
  GeographicLib::NormalGravity::WGS84().U(X, Y, Z, gamma_ecef.x(), gamma_ecef.y(),
                                          gamma_ecef.z());
  return R_ned_ecef(frame.reference()) * gamma_ecef;
}

namespace {

bool is_leap(int year) { return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0; }

int days_in_month(int year, int month) {
  static constexpr int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return month == 2 && is_leap(year) ? 29 : kDays[month - 1];
}

[[noreturn]] void bad_time(const std::string& utc, const std::string& why) {
  throw std::invalid_argument("decimal_year_from_iso8601: cannot parse \"" + utc +
                              "\" as YYYY-MM-DD[Thh:mm:ss[.fff][Z]] (" + why + ")");
}

// Reads `count` decimal digits at s[pos] as a non-negative integer.
int digits(const std::string& utc, std::size_t pos, std::size_t count) {
  if (pos + count > utc.size()) bad_time(utc, "too short");
  int v = 0;
  for (std::size_t i = pos; i < pos + count; ++i) {
    if (!std::isdigit(static_cast<unsigned char>(utc[i]))) bad_time(utc, "expected a digit");
    v = 10 * v + (utc[i] - '0');
  }
  return v;
}

void expect(const std::string& utc, std::size_t pos, char c) {
  if (pos >= utc.size() || utc[pos] != c)
    bad_time(utc, std::string("expected '") + c + "' at position " + std::to_string(pos));
}

}  // namespace

double decimal_year_from_iso8601(const std::string& utc) {
  const int year = digits(utc, 0, 4);
  expect(utc, 4, '-');
  const int month = digits(utc, 5, 2);
  expect(utc, 7, '-');
  const int day = digits(utc, 8, 2);
  if (month < 1 || month > 12) bad_time(utc, "month out of range");
  if (day < 1 || day > days_in_month(year, month)) bad_time(utc, "day out of range");

  double seconds_of_day = 0;
  std::size_t pos = 10;
  if (pos < utc.size()) {
    expect(utc, pos, 'T');
    const int hh = digits(utc, 11, 2);
    expect(utc, 13, ':');
    const int mm = digits(utc, 14, 2);
    expect(utc, 16, ':');
    const int ss = digits(utc, 17, 2);
    if (hh > 23 || mm > 59 || ss > 59) bad_time(utc, "time of day out of range");
    double fraction = 0;
    pos = 19;
    if (pos < utc.size() && utc[pos] == '.') {
      ++pos;
      double scale = 0.1;
      const std::size_t first = pos;
      while (pos < utc.size() && std::isdigit(static_cast<unsigned char>(utc[pos]))) {
        fraction += scale * (utc[pos] - '0');
        scale /= 10;
        ++pos;
      }
      if (pos == first) bad_time(utc, "no digits after the decimal point");
    }
    if (pos < utc.size() && utc[pos] == 'Z') ++pos;
    if (pos != utc.size()) bad_time(utc, "unexpected trailing characters");
    seconds_of_day = 3600.0 * hh + 60.0 * mm + ss + fraction;
  }

  int day_of_year = day - 1;  // whole days elapsed since 1 January
  for (int m = 1; m < month; ++m) day_of_year += days_in_month(year, m);
  const double days_in_year = is_leap(year) ? 366.0 : 365.0;
  return year + (day_of_year + seconds_of_day / 86400.0) / days_in_year;
}

}  // namespace imunav::earth
