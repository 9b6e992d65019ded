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
