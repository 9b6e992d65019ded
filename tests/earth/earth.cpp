// Earth models: local NED frame, WGS84 normal gravity and its tangent-plane model, decimal years.
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/Math.hpp>
#include <GeographicLib/NormalGravity.hpp>
#include <GeographicLib/Utility.hpp>
#include <gtest/gtest.h>

#include "imunav/earth/earth.hpp"

namespace {

using imunav::earth::Geodetic;
using imunav::earth::LocalFrame;

// Reference points: equator, Brno, Sydney (south), high Arctic, north pole; some above the ellipsoid.
const Geodetic kRefs[] = {{0.0, 0.0, 0.0},         {49.2265, 16.5762, 250.0},
                          {-33.87, 151.21, 40.0},  {80.0, -120.0, 1500.0},
                          {90.0, 0.0, 0.0}};

// Distance (m) between two geodetic points, through ECEF.
double distance_m(const Geodetic& a, const Geodetic& b) {
  const LocalFrame frame(a);
  return frame.to_ned(b).norm();
}

TEST(LocalFrame, ReferenceMapsToOrigin) {
  for (const auto& ref : kRefs) {
    const LocalFrame frame(ref);
    EXPECT_LT(frame.to_ned(ref).norm(), 1e-9);
    EXPECT_EQ(frame.reference().lat_deg, ref.lat_deg);
    EXPECT_EQ(frame.reference().lon_deg, ref.lon_deg);
    EXPECT_EQ(frame.reference().alt_m, ref.alt_m);
  }
}

// Round trips over +-10 km horizontally and +-1 km vertically. The bound is 1e-8 m, not
// 1e-9 m: the conversions go through ECEF coordinates of ~6.4e6 m, whose double-precision
// spacing is 0.93e-9 m, and the observed worst case is ~5e-9 m.
TEST(LocalFrame, RoundTripWithin10km) {
  for (const auto& ref : kRefs) {
    const LocalFrame frame(ref);
    for (double n = -10000; n <= 10000; n += 2500)
      for (double e = -10000; e <= 10000; e += 2500)
        for (double d = -1000; d <= 1000; d += 500) {
          const Eigen::Vector3d p(n, e, d);
          const Geodetic g = frame.to_geodetic(p);
          EXPECT_LT((frame.to_ned(g) - p).norm(), 1e-8) << "NED->geodetic->NED at " << p.transpose();
          const Geodetic g2 = frame.to_geodetic(frame.to_ned(g));
          EXPECT_LT(distance_m(g, g2), 1e-8) << "geodetic->NED->geodetic at " << p.transpose();
        }
  }
}

TEST(LocalFrame, AxesPointNorthEastDown) {
  const LocalFrame frame({49.2265, 16.5762, 250.0});
  const Eigen::Vector3d north = frame.to_ned({49.2365, 16.5762, 250.0});
  const Eigen::Vector3d east = frame.to_ned({49.2265, 16.5862, 250.0});
  const Eigen::Vector3d up = frame.to_ned({49.2265, 16.5762, 350.0});
  EXPECT_NEAR(north.x(), 1112.0, 2.0);  // 0.01 deg of latitude
  EXPECT_NEAR(north.y(), 0.0, 1e-9);
  EXPECT_NEAR(east.y(), 727.0, 2.0);  // 0.01 deg of longitude at 49 deg
  // The parallel curves poleward of the east axis: x = y^2 tan(lat) / 2N.
  EXPECT_NEAR(east.x(), east.y() * east.y() * GeographicLib::Math::tand(49.2265) / (2 * 6.3904e6), 1e-4);
  EXPECT_NEAR(up.z(), -100.0, 1e-9);
  EXPECT_NEAR(up.head<2>().norm(), 0.0, 1e-9);
}

TEST(LocalFrame, NedEnuSwap) {
  const Eigen::Vector3d ned(1.0, 2.0, 3.0);
  EXPECT_EQ(imunav::earth::ned_to_enu(ned), Eigen::Vector3d(2.0, 1.0, -3.0));
  EXPECT_EQ(imunav::earth::enu_to_ned(imunav::earth::ned_to_enu(ned)), ned);
}

TEST(LocalFrame, RotationMatchesGeographicLib) {
  for (const auto& ref : kRefs) {
    // GeographicLib's Geocentric::Forward M (row-major) takes ENU components at the point
    // to ECEF components.
    double x, y, z;
    std::vector<double> M(9);
    GeographicLib::Geocentric::WGS84().Forward(ref.lat_deg, ref.lon_deg, ref.alt_m, x, y, z, M);
    Eigen::Matrix3d R_ecef_enu;
    R_ecef_enu << M[0], M[1], M[2], M[3], M[4], M[5], M[6], M[7], M[8];
    Eigen::Matrix3d R_ned_enu;
    R_ned_enu << 0, 1, 0, 1, 0, 0, 0, 0, -1;
    const Eigen::Matrix3d expected = R_ned_enu * R_ecef_enu.transpose();
    EXPECT_LT((imunav::earth::R_ned_ecef(ref) - expected).norm(), 1e-15);
  }
}

// WGS84 normal gravity on the ellipsoid (NIMA TR8350.2, table 3.4).
TEST(Gravity, KnownWgs84Values) {
  EXPECT_NEAR(imunav::earth::tangent_gravity({0.0, 0.0, 0.0}).g0, 9.7803253359, 1e-10);
  EXPECT_NEAR(imunav::earth::tangent_gravity({90.0, 0.0, 0.0}).g0, 9.8321849378, 1e-9);
  EXPECT_NEAR(imunav::earth::tangent_gravity({-90.0, 0.0, 0.0}).g0, 9.8321849378, 1e-9);
  for (const Geodetic ref : {Geodetic{0, 0, 0}, Geodetic{90, 0, 0}}) {
    const Eigen::Vector3d g = imunav::earth::normal_gravity_ned(ref, LocalFrame(ref));
    EXPECT_NEAR(g.z(), imunav::earth::tangent_gravity(ref).g0, 1e-12);
    EXPECT_NEAR(g.head<2>().norm(), 0.0, 1e-12);
  }
}

TEST(Gravity, GradientMagnitudes) {
  for (const auto& ref : kRefs) {
    const auto tg = imunav::earth::tangent_gravity(ref);
    // Horizontal: -g0 / R with R the radius of curvature, 6.33e6..6.40e6 m.
    EXPECT_NEAR(tg.gradient(0), -tg.g0 / 6.37e6, 0.02e-6);
    EXPECT_NEAR(tg.gradient(1), -tg.g0 / 6.37e6, 0.02e-6);
    EXPECT_LE(tg.gradient(0), tg.gradient(1) + 1e-15);  // M <= N
    // Vertical: the free-air gradient, against its series to first order in f (NIMA TR8350.2
    // eq. 4-3: gamma_h = gamma [1 - 2 (1 + f + m - 2 f sin^2 lat) h / a + 3 h^2 / a^2]),
    // whose O(f^2) truncation is ~1e-10 1/s^2.
    const auto& ng = GeographicLib::NormalGravity::WGS84();
    const double a = ng.EquatorialRadius(), f = ng.Flattening();
    const double m = ng.AngularVelocity() * ng.AngularVelocity() * a * a * a * (1 - f) /
                     ng.MassConstant();
    const double s = GeographicLib::Math::sind(ref.lat_deg);
    const double series = ng.SurfaceGravity(ref.lat_deg) *
                          (2 / a * (1 + f + m - 2 * f * s * s) - 6 * ref.alt_m / (a * a));
    EXPECT_NEAR(tg.gradient(2), series, 2e-10) << "lat " << ref.lat_deg;
    EXPECT_NEAR(tg.gradient(2), 3.086e-6, 0.006e-6);
  }
  // At the pole M = N.
  const auto pole = imunav::earth::tangent_gravity({90.0, 0.0, 0.0});
  EXPECT_NEAR(pole.gradient(0), pole.gradient(1), 1e-18);
}

// Gravity of the tangent-plane model at NED position p about ref.
Eigen::Vector3d linear_model(const Geodetic& ref, const Eigen::Vector3d& p) {
  const auto tg = imunav::earth::tangent_gravity(ref);
  return Eigen::Vector3d(0, 0, tg.g0) + tg.gradient.cwiseProduct(p);
}

const Eigen::Vector3d kSteps[] = {{1000.0, 0.0, 0.0}, {0.0, 1000.0, 0.0}, {0.0, 0.0, -100.0}};

// At the equator and the poles the normal field is symmetric about the axes, the neglected
// off-diagonal gradient vanishes, and the linear model holds to 1e-6 m/s^2 at 1 km
// (the remaining error, ~3.6e-7 m/s^2 in down at 1 km, is second order: the tangent plane
// rises above the ellipsoid by x^2 / 2R).
TEST(Gravity, LinearModelAtEquatorAndPole) {
  for (const Geodetic ref : {Geodetic{0, 0, 0}, Geodetic{0, 100, 0}, Geodetic{90, 0, 0}}) {
    const LocalFrame frame(ref);
    for (const auto& p : kSteps) {
      const Eigen::Vector3d truth = imunav::earth::normal_gravity_ned(frame.to_geodetic(p), frame);
      EXPECT_LT((truth - linear_model(ref, p)).norm(), 1e-6)
          << "lat " << ref.lat_deg << " step " << p.transpose();
    }
  }
}

// Elsewhere each modelled (diagonal) term holds to 1e-6 m/s^2 at 1 km / 100 m: the change of
// the displaced component along the step. The whole vector differs by the off-diagonal
// d g_down / d north = d g_north / d down, ~8e-9 sin(2 lat) 1/s^2 (below 1e-5 m/s^2 at 1 km),
// which the diagonal model neglects; that includes the north component of normal gravity
// above the ellipsoid (plumb-line curvature, ~8e-9 sin(2 lat) * h).
TEST(Gravity, LinearModelDiagonalTerms) {
  for (const auto& ref : kRefs) {
    const LocalFrame frame(ref);
    const auto tg = imunav::earth::tangent_gravity(ref);
    const Eigen::Vector3d at_ref = imunav::earth::normal_gravity_ned(ref, frame);
    EXPECT_NEAR(at_ref.norm(), tg.g0, 1e-12);
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Vector3d& p = kSteps[axis];
      const Eigen::Vector3d truth = imunav::earth::normal_gravity_ned(frame.to_geodetic(p), frame);
      EXPECT_NEAR(truth(axis) - at_ref(axis), tg.gradient(axis) * p(axis), 1e-6)
          << "lat " << ref.lat_deg << " axis " << axis;
      const double off_diagonal_bound =
          8.5e-9 * std::abs(GeographicLib::Math::sind(2 * ref.lat_deg)) * (p.norm() + ref.alt_m);
      EXPECT_LT((truth - linear_model(ref, p)).norm(), 1e-6 + off_diagonal_bound)
          << "lat " << ref.lat_deg << " step " << p.transpose();
    }
  }
}

TEST(DecimalYear, DatesAndTimes) {
  using imunav::earth::decimal_year_from_iso8601;
  EXPECT_DOUBLE_EQ(decimal_year_from_iso8601("2025-01-01"), 2025.0);
  EXPECT_DOUBLE_EQ(decimal_year_from_iso8601("2025-01-01T00:00:00Z"), 2025.0);
  EXPECT_DOUBLE_EQ(decimal_year_from_iso8601("2025-07-02T12:00:00Z"), 2025.0 + 182.5 / 365);
  EXPECT_DOUBLE_EQ(decimal_year_from_iso8601("2025-07-02T12:00:00"), 2025.0 + 182.5 / 365);
  EXPECT_DOUBLE_EQ(decimal_year_from_iso8601("2025-12-31T23:59:59.5Z"),
                   2025.0 + (364 + 86399.5 / 86400) / 365);
  EXPECT_DOUBLE_EQ(decimal_year_from_iso8601("2026-03-15T06:30:15.250Z"),
                   2026.0 + (73 + (6 * 3600 + 30 * 60 + 15.25) / 86400) / 365);
  // The crosscheck epochs of the WMM test values: 12 December 2026, 1 June 2029.
  EXPECT_NEAR(decimal_year_from_iso8601("2026-12-12"), 2026.9452, 5e-5);
  EXPECT_NEAR(decimal_year_from_iso8601("2029-06-01"), 2029.4137, 5e-5);
}

TEST(DecimalYear, LeapYears) {
  using imunav::earth::decimal_year_from_iso8601;
  EXPECT_DOUBLE_EQ(decimal_year_from_iso8601("2024-02-29"), 2024.0 + 59.0 / 366);
  EXPECT_DOUBLE_EQ(decimal_year_from_iso8601("2024-03-01"), 2024.0 + 60.0 / 366);
  EXPECT_DOUBLE_EQ(decimal_year_from_iso8601("2024-12-31T12:00:00Z"), 2024.0 + 365.5 / 366);
  EXPECT_DOUBLE_EQ(decimal_year_from_iso8601("2000-02-29"), 2000.0 + 59.0 / 366);  // 400 rule
  EXPECT_DOUBLE_EQ(decimal_year_from_iso8601("2100-03-01"), 2100.0 + 59.0 / 365);  // 100 rule
  EXPECT_THROW(decimal_year_from_iso8601("2025-02-29"), std::invalid_argument);
  EXPECT_THROW(decimal_year_from_iso8601("2100-02-29"), std::invalid_argument);
}

TEST(DecimalYear, AgreesWithGeographicLib) {
  for (const char* date : {"2024-01-01", "2024-02-29", "2024-12-31", "2025-06-15", "2030-01-01"})
    EXPECT_NEAR(imunav::earth::decimal_year_from_iso8601(date),
                GeographicLib::Utility::fractionalyear<double>(date), 1e-12)
        << date;
}

TEST(DecimalYear, RejectsMalformedInput) {
  using imunav::earth::decimal_year_from_iso8601;
  for (const char* bad : {"", "2025", "2025-1-01", "2025-13-01", "2025-00-10", "2025-04-31",
                          "2025-01-01T", "2025-01-01 12:00:00", "2025-01-01T24:00:00Z",
                          "2025-01-01T12:60:00Z", "2025-01-01T12:00:60Z", "2025-01-01T12:00Z",
                          "2025-01-01T12:00:00.Z", "2025-01-01T12:00:00+01:00",
                          "2025-01-01T12:00:00ZZ", "year-01-01"}) {
    try {
      decimal_year_from_iso8601(bad);
      ADD_FAILURE() << "accepted \"" << bad << "\"";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("\"") + bad + "\""), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
