// trajectory.kml: the map tracks (map_track.hpp) as a KML 2.2 document (OGC 07-147r2).
//
// A <Document> with line / point styles and three parts: Placemark "fused track" (LineString),
// Placemark "reference" (LineString, when there is a truth.csv) and Folder "GNSS fixes" (one Point
// Placemark per fix, named by its time t in seconds, fix type in <description>). KML coordinates are
// "lon,lat,alt" tuples separated by spaces (lon first), 9 decimals for lon / lat, 3 for alt;
// altitudeMode clampToGround, since the heights are ellipsoidal and map tools expect heights
// above the geoid.
#pragma once

#include <imunav/io/map_track.hpp>

#include <string>

namespace imunav::io {

std::string kml_text(const MapTracks& m);

// Writes kml_text(m) to path + ".tmp" and renames it to `path`; std::runtime_error on failure.
void write_kml(const MapTracks& m, const std::string& path);

}  // namespace imunav::io
