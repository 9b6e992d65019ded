// The tracks drawn on a map (trajectory.geojson, trajectory.kml): the fused track decimated by
// distance, the GNSS fixes and the reference (truth.csv) track, all WGS84 geodetic.
#pragma once

#include <imunav/base/dataset.hpp>

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace imunav::io {

struct GeoPoint {
  double t = 0;
  double lat_deg = 0, lon_deg = 0, alt_m = 0;  // WGS84, height above the ellipsoid
};

struct MapFix {
  GeoPoint p;
  int fix = -1;         // gnss.csv fix, -1: no value
  double h_acc_m = NAN;  // 1-sigma, NaN: no value
};

struct MapTracks {
  std::string name;                 // the dataset's name
  std::vector<GeoPoint> fused;      // decimated, in time order
  std::vector<MapFix> fixes;        // at most kMaxMapFixes (every k-th fix beyond)
  std::vector<GeoPoint> reference;  // decimated, in time order; empty without truth.csv
};

constexpr std::size_t kMaxMapTrackPoints = 20000;
constexpr std::size_t kMaxMapFixes = 10000;

// Keeps the first point, then each point at least `spacing` metres (horizontal, local flat earth)
// from the last kept one, and the last point; spacing = max(min_spacing_m, length / max_points) so
// that at most about max_points remain whatever the length. Points with a non-finite coordinate
// are dropped. The kept points are copies of input points (same t and coordinates).
std::vector<GeoPoint> decimate_track(const std::vector<GeoPoint>& track, double min_spacing_m = 0.2,
                                     std::size_t max_points = kMaxMapTrackPoints);

// The map tracks of a fused run: `fused` decimated, the GNSS fixes with finite coordinates (every
// k-th when more than kMaxMapFixes), the truth track decimated.
MapTracks map_tracks(const std::string& name, const std::vector<GeoPoint>& fused, const std::vector<GnssSample>& gnss,
                     const std::vector<TruthSample>& truth);

}  // namespace imunav::io
