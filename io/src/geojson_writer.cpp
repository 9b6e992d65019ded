#include <imunav/io/geojson_writer.hpp>

#include <imunav/io/dataset_writer.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>

namespace imunav::io {
namespace {

void put_coord(std::string& s, const GeoPoint& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%.9f,%.9f,%.3f]", p.lon_deg, p.lat_deg, p.alt_m);
  s += buf;
}

void put_time(std::string& s, double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  s += buf;
}

void line_feature(std::string& s, const std::string& name, const char* role, const std::vector<GeoPoint>& pts) {
  s += "{\"type\":\"Feature\",\"properties\":{\"name\":" + nlohmann::json(name).dump() + ",\"role\":\"" + role +
       "\",\"t\":[";
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i) s += ',';
    put_time(s, pts[i].t);
  }
  s += "]},\"geometry\":{\"type\":\"LineString\",\"coordinates\":[";
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i) s += ',';
    put_coord(s, pts[i]);
  }
  s += "]}}";
}

}  // namespace

std::string geojson_text(const MapTracks& m) {
  std::string s = "{\"type\":\"FeatureCollection\",\"features\":[\n";
  bool first = true;
  auto sep = [&] {
    if (!first) s += ",\n";
    first = false;
  };
  // A LineString needs two or more positions (RFC 7946 section 3.1.4).
  if (m.fused.size() >= 2) {
    sep();
    line_feature(s, m.name + " fused track", "fused", m.fused);
  }
  if (m.reference.size() >= 2) {
    sep();
    line_feature(s, m.name + " reference", "reference", m.reference);
  }
  for (const MapFix& f : m.fixes) {
    sep();
    s += "{\"type\":\"Feature\",\"properties\":{\"name\":\"GNSS fix\",\"role\":\"gnss_fix\",\"t\":";
    put_time(s, f.p.t);
    s += ",\"fix\":" + (f.fix >= 0 ? std::to_string(f.fix) : std::string("null")) + ",\"h_acc\":";
    if (std::isfinite(f.h_acc_m)) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.4g", f.h_acc_m);
      s += buf;
    } else {
      s += "null";
    }
    s += "},\"geometry\":{\"type\":\"Point\",\"coordinates\":";
    put_coord(s, f.p);
    s += "}}";
  }
  s += "\n]}\n";
  return s;
}

void write_geojson(const MapTracks& m, const std::string& path) { write_file_atomic(path, geojson_text(m)); }

}  // namespace imunav::io
