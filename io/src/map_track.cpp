#include <imunav/io/map_track.hpp>

#include <algorithm>
#include <cmath>

namespace imunav::io {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kEarthRadius = 6371008.8;  // mean radius, m: enough for decimation distances

bool finite(const GeoPoint& p) {
  return std::isfinite(p.t) && std::isfinite(p.lat_deg) && std::isfinite(p.lon_deg) && std::isfinite(p.alt_m);
}

double distance_m(const GeoPoint& a, const GeoPoint& b) {
  const double dn = (b.lat_deg - a.lat_deg) * kDeg * kEarthRadius;
  const double de = (b.lon_deg - a.lon_deg) * kDeg * kEarthRadius * std::cos(0.5 * (a.lat_deg + b.lat_deg) * kDeg);
  return std::hypot(dn, de);
}

}  // namespace

std::vector<GeoPoint> decimate_track(const std::vector<GeoPoint>& track, double min_spacing_m, std::size_t max_points) {
  std::vector<GeoPoint> pts;
  pts.reserve(track.size());
  for (const GeoPoint& p : track)
    if (finite(p)) pts.push_back(p);
  if (pts.size() <= 2) return pts;
  double length = 0;
  for (std::size_t i = 1; i < pts.size(); ++i) length += distance_m(pts[i - 1], pts[i]);
  const double spacing = std::max(min_spacing_m, length / static_cast<double>(std::max<std::size_t>(max_points, 2)));
  std::vector<GeoPoint> out{pts.front()};
  for (std::size_t i = 1; i + 1 < pts.size(); ++i)
    if (distance_m(out.back(), pts[i]) >= spacing) out.push_back(pts[i]);
  out.push_back(pts.back());
  return out;
}

MapTracks map_tracks(const std::string& name, const std::vector<GeoPoint>& fused, const std::vector<GnssSample>& gnss,
                     const std::vector<TruthSample>& truth) {
  MapTracks m;
  m.name = name;
  m.fused = decimate_track(fused);
  std::vector<MapFix> fixes;
  for (const GnssSample& g : gnss) {
    const MapFix f{{g.t, g.lat_deg, g.lon_deg, g.alt_m}, g.fix, g.h_acc_m};
    if (finite(f.p)) fixes.push_back(f);
  }
  const std::size_t every = fixes.size() / kMaxMapFixes + 1;
  for (std::size_t i = 0; i < fixes.size(); i += every) m.fixes.push_back(fixes[i]);
  std::vector<GeoPoint> ref;
  ref.reserve(truth.size());
  for (const TruthSample& s : truth) ref.push_back({s.t, s.lat_deg, s.lon_deg, s.alt_m});
  m.reference = decimate_track(ref);
  return m;
}

}  // namespace imunav::io
