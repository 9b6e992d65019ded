// trajectory.geojson: the map tracks (map_track.hpp) as an RFC 7946 FeatureCollection.
//
// Coordinates are [longitude, latitude, altitude] (RFC 7946 section 3.1.1: lon first; altitude in
// metres above the WGS84 ellipsoid) with 9 decimals for lon / lat (as trajectory.csv) and 3 for
// the altitude. Features, each with a "name" and a "role" property:
//   role "fused":     LineString of the fused track, property "t" (s) one time per coordinate;
//   role "reference": LineString of truth.csv (when there is one), property "t" likewise;
//   role "gnss_fix":  one Point per GNSS fix, properties "t", "fix" (null: no value), "h_acc" (m or null).
#pragma once

#include <imunav/io/map_track.hpp>

#include <string>

namespace imunav::io {

std::string geojson_text(const MapTracks& m);

// Writes geojson_text(m) to path + ".tmp" and renames it to `path`; std::runtime_error on failure.
void write_geojson(const MapTracks& m, const std::string& path);

}  // namespace imunav::io
