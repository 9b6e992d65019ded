// The online engine's navigation frame (online/local_projection.hpp) against the exact
// tangent plane of earth/ (GeographicLib).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "imunav/earth/earth.hpp"
#include "imunav/online/local_projection.hpp"

namespace {

using imunav::online::LocalProjection;

constexpr double kLat = 49.2240, kLon = 16.5880, kH = 250.0;

template <typename T>
void round_trip(double tol_units, double tol_h) {
  LocalProjection<T> proj;
  proj.set_datum(static_cast<std::int32_t>(std::lround(kLat * 1e7)), static_cast<std::int32_t>(std::lround(kLon * 1e7)), T(kH));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 0.2);  // deg: +-22 km north, +-15 km east
  for (int i = 0; i < 200; ++i) {
    const std::int32_t lat = static_cast<std::int32_t>(std::lround((kLat + u(rng)) * 1e7));
    const std::int32_t lon = static_cast<std::int32_t>(std::lround((kLon + u(rng)) * 1e7));
    const T h = T(kH + 100 * u(rng));
    const auto p = proj.to_ned(lat, lon, h);
    std::int32_t lat2 = 0, lon2 = 0;
    T h2 = 0;
    proj.from_ned(p, lat2, lon2, h2);
    EXPECT_LE(std::abs(lat2 - lat), tol_units) << i;
    EXPECT_LE(std::abs(lon2 - lon), tol_units) << i;
    EXPECT_NEAR(double(h2), double(h), tol_h) << i;
  }
}

TEST(LocalProjection, RoundTripsThroughTheReceiversIntegerCoordinates) {
  round_trip<double>(1, 1e-9);  // 1e-7 deg: the rounding of the output
  round_trip<float>(2, 2e-3);   // float keeps centimetres (1e-7 deg = 1.1 cm) out to 20 km
}

// North and east are arc lengths along the meridian and the parallel, down is the height. Against
// the tangent plane that differs by the two curvatures the tangent plane does not follow: a
// point e metres east on the plane lies e^2 tan(phi) / 2R north of the parallel through the
// datum (the parallel bends towards the pole), and every point r metres out lies r^2 / 2R above
// the ellipsoid. Checked to 1 cm + 0.5 % out to 3 km: the frame is what its header says.
TEST(LocalProjection, DiffersFromTheTangentPlaneByTheEarthsCurvatureOnly) {
  LocalProjection<double> proj;
  proj.set_datum(static_cast<std::int32_t>(std::lround(kLat * 1e7)), static_cast<std::int32_t>(std::lround(kLon * 1e7)), kH);
  const imunav::earth::LocalFrame frame({proj.lat0_1e7() * 1e-7, proj.lon0_1e7() * 1e-7, kH});
  const double R = 6.371e6, tan_phi = std::tan(kLat * M_PI / 180);
  for (double az : {0.0, 0.7, 1.9, 3.5, 5.0}) {
    for (double r : {100.0, 1000.0, 3000.0}) {
      const Eigen::Vector3d p_tp(r * std::cos(az), r * std::sin(az), 0.0);
      const imunav::earth::Geodetic g = frame.to_geodetic(p_tp);
      const Eigen::Vector3d p = proj.to_ned(static_cast<std::int32_t>(std::lround(g.lat_deg * 1e7)),
                                            static_cast<std::int32_t>(std::lround(g.lon_deg * 1e7)), g.alt_m);
      const double north_shift = -p_tp.y() * p_tp.y() * tan_phi / (2 * R), drop = r * r / (2 * R);
      EXPECT_NEAR(p.x() - p_tp.x(), north_shift, 0.01 + 0.005 * std::abs(north_shift)) << "r " << r << " az " << az;
      EXPECT_NEAR(p.y(), p_tp.y(), 0.01) << "r " << r << " az " << az;
      EXPECT_NEAR(p_tp.z() - p.z(), drop, 0.01 + 0.005 * drop) << "r " << r << " az " << az;
    }
  }
}

// The velocity state is the rate of the frame's coordinates (its position integrates it), and
// a receiver's velocity is local NED: grid_velocity maps one to the other. Checked against the
// central difference of to_ned() along a path moved on the ellipsoid with a constant local NED
// velocity (dphi = v_n dt / (M + h), dlambda = v_e dt / ((N + h) cos phi)), 15 km around the
// datum: within 2e-5 of the speed. The velocity itself is off by up to 2e-3 of it there (moving
// north, the east coordinate changes as the parallels shorten), 6 cm/s at highway speed.
TEST(LocalProjection, GridVelocityIsTheRateOfTheCoordinates) {
  LocalProjection<double> proj;
  proj.set_datum(static_cast<std::int32_t>(std::lround(kLat * 1e7)), static_cast<std::int32_t>(std::lround(kLon * 1e7)), kH);
  const double a = 6378137.0, e2 = 6.69437999014e-3, deg = M_PI / 180;
  auto at = [&](double lat, double lon) {
    return proj.to_ned(static_cast<std::int32_t>(std::lround(lat * 1e7)), static_cast<std::int32_t>(std::lround(lon * 1e7)), kH);
  };
  double worst_raw = 0;
  for (double east_km : {-15.0, 0.0, 5.0, 15.0})
    for (double north_km : {-10.0, 0.0, 10.0})
      for (double az : {0.0, 0.6, 1.6, 2.5, 4.0}) {
        const double phi = kLat * deg + north_km * 1e3 / 6.37e6;
        const double w = 1 - e2 * std::sin(phi) * std::sin(phi);
        const double M = a * (1 - e2) / (w * std::sqrt(w)), N = a / std::sqrt(w);
        const double lat = phi / deg, lon = kLon + east_km * 1e3 / ((N + kH) * std::cos(phi)) / deg;
        const Eigen::Vector3d v(30 * std::cos(az), 30 * std::sin(az), 0);  // local NED, m/s
        const double dt = 10;
        const double dlat = v.x() * dt / (M + kH) / deg, dlon = v.y() * dt / ((N + kH) * std::cos(phi)) / deg;
        const Eigen::Vector3d rate = (at(lat + dlat, lon + dlon) - at(lat - dlat, lon - dlon)) / (2 * dt);
        const Eigen::Vector3d p = at(lat, lon);
        const Eigen::Vector3d grid = proj.grid_velocity(p, v);
        EXPECT_LT((rate - grid).norm(), 2e-5 * v.norm() + 1e-3 / dt) << east_km << " km east, " << north_km << " km north, az " << az;
        EXPECT_LT((proj.local_velocity(p, grid) - v).norm(), 1e-12 * v.norm());
        worst_raw = std::max(worst_raw, (rate - v).norm() / v.norm());
      }
  EXPECT_GT(worst_raw, 1.5e-3);  // what taking the local velocity for the rate would cost
}

TEST(LocalProjection, GravityIsWgs84NormalGravityAtTheDatum) {
  LocalProjection<double> proj;
  proj.set_datum(static_cast<std::int32_t>(std::lround(kLat * 1e7)), static_cast<std::int32_t>(std::lround(kLon * 1e7)), kH);
  const auto g = proj.gravity();
  const imunav::earth::TangentGravity tg = imunav::earth::tangent_gravity({proj.lat0_1e7() * 1e-7, proj.lon0_1e7() * 1e-7, kH});
  EXPECT_NEAR(g.g0_n.z(), tg.g0, 2e-5);
  EXPECT_NEAR(g.gradient.z(), tg.gradient.z(), 2e-8);  // free-air gradient, down
  EXPECT_EQ(g.gradient.x(), 0.0);                       // gravity stays along "down"
}

}  // namespace
