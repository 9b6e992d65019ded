#include <imunav/io/kml_writer.hpp>

#include <imunav/io/dataset_writer.hpp>
#include <imunav/io/xml_escape.hpp>

#include <cstdio>

namespace imunav::io {
namespace {

void put_coord(std::string& s, const GeoPoint& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.9f,%.9f,%.3f", p.lon_deg, p.lat_deg, p.alt_m);
  s += buf;
}

void line_placemark(std::string& s, const std::string& name, const char* style, const std::vector<GeoPoint>& pts) {
  s += "  <Placemark>\n    <name>" + xml_escape(name) + "</name>\n    <styleUrl>#" + style +
       "</styleUrl>\n    <LineString>\n      <tessellate>1</tessellate>\n"
       "      <altitudeMode>clampToGround</altitudeMode>\n      <coordinates>\n";
  for (const GeoPoint& p : pts) {
    s += "        ";
    put_coord(s, p);
    s += '\n';
  }
  s += "      </coordinates>\n    </LineString>\n  </Placemark>\n";
}

}  // namespace

std::string kml_text(const MapTracks& m) {
  // KML colours are aabbggrr.
  std::string s =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n  <name>" +
      xml_escape(m.name) +
      "</name>\n"
      "  <Style id=\"fused\"><LineStyle><color>ffd77800</color><width>3</width></LineStyle></Style>\n"
      "  <Style id=\"reference\"><LineStyle><color>ff3c3c3c</color><width>2</width></LineStyle></Style>\n"
      "  <Style id=\"fix\"><IconStyle><color>ff0080ff</color><scale>0.4</scale><Icon>"
      "<href>http://maps.google.com/mapfiles/kml/shapes/shaded_dot.png</href></Icon></IconStyle>"
      "<LabelStyle><scale>0</scale></LabelStyle></Style>\n";
  if (m.fused.size() >= 2) line_placemark(s, "fused track", "fused", m.fused);
  if (m.reference.size() >= 2) line_placemark(s, "reference", "reference", m.reference);
  if (!m.fixes.empty()) {
    s += "  <Folder>\n    <name>GNSS fixes</name>\n";
    char buf[64];
    for (const MapFix& f : m.fixes) {
      std::snprintf(buf, sizeof buf, "%.3f", f.p.t);
      s += "    <Placemark><name>t " + std::string(buf) + "</name>";
      if (f.fix >= 0) s += "<description>fix " + std::to_string(f.fix) + "</description>";
      s += "<styleUrl>#fix</styleUrl><Point><coordinates>";
      put_coord(s, f.p);
      s += "</coordinates></Point></Placemark>\n";
    }
    s += "  </Folder>\n";
  }
  s += "</Document>\n</kml>\n";
  return s;
}

void write_kml(const MapTracks& m, const std::string& path) { write_file_atomic(path, kml_text(m)); }

}  // namespace imunav::io
