// NMEA 0183 GGA / RMC / VTG / GNS: see nmea.hpp for the field numbers.
#include <imunav/io/nmea.hpp>

#include <imunav/io/csv.hpp>
#include <imunav/base/error.hpp>

#include <fast_float/fast_float.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <optional>

namespace imunav::io {
namespace {

constexpr double kKnot = 1852.0 / 3600.0;  // m/s
constexpr double kPi = 3.14159265358979323846;

struct BadField {
  std::size_t index;
  std::string message;
};

// The fields of one sentence (index 0 is the address, e.g. "GPGGA").
struct Fields {
  std::vector<std::string_view> f;
  std::string type;  // "GGA"
  std::string_view operator[](std::size_t i) const { return i < f.size() ? f[i] : std::string_view(); }
};

// Text for a message: at most 24 characters, non-printable bytes as '?'.
std::string printable(std::string_view t) {
  std::string s(t.substr(0, 24));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7F) c = '?';
  return t.size() > 24 ? s + "..." : s;
}

bool parse_double(std::string_view s, double& v) {
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+') ++b;
  if (b == e || !((*b >= '0' && *b <= '9') || *b == '.' || *b == '-')) return false;
  const auto r = fast_float::from_chars(b, e, v);
  return r.ec == std::errc() && r.ptr == e && std::isfinite(v);
}

// Optional number: empty -> NaN; malformed -> BadField.
double number(const Fields& s, std::size_t i, const char* what) {
  const std::string_view t = s[i];
  if (t.empty()) return NAN;
  double v;
  if (!parse_double(t, v)) throw BadField{i, std::string(what) + ": not a number: '" + printable(t) + "'"};
  return v;
}

// hhmmss[.sss] -> seconds of the day; empty -> NaN.
double utc_time(const Fields& s, std::size_t i) {
  const std::string_view t = s[i];
  if (t.empty()) return NAN;
  auto digit2 = [&](std::size_t k) { return (t[k] - '0') * 10 + (t[k + 1] - '0'); };
  bool ok = t.size() >= 6;
  for (std::size_t k = 0; ok && k < 6; ++k) ok = t[k] >= '0' && t[k] <= '9';
  double frac = 0;
  if (ok && t.size() > 6) {
    ok = t[6] == '.' && t.size() > 7;
    for (std::size_t k = 7; ok && k < t.size(); ++k) ok = t[k] >= '0' && t[k] <= '9';
    if (ok) ok = parse_double(t.substr(6), frac);  // ".ss
  }
  if (!ok) throw BadField{i, "UTC time: expected hhmmss[.ss], got '" + printable(t) + "'"};
  const int h = digit2(0), m = digit2(2), sec = digit2(4);
  if (h > 23 || m > 59 || sec > 60)
    throw BadField{i, "UTC time: " + printable(t) + " is not a time of day"};
  return h * 3600.0 + m * 60.0 + sec + frac;
}

// ddmm.mm / dddmm.mm + hemisphere -> degrees; both empty -> NaN. Degrees and minutes are split in
// the text (the last two integer digits start the minutes), so no rounding is added.
double angle(const Fields& s, std::size_t i, int max_deg, char pos, char neg) {
  const std::string_view t = s[i], h = s[i + 1];
  const char* what = max_deg == 90 ? "latitude" : "longitude";
  if (t.empty() && h.empty()) return NAN;
  const std::size_t dot = std::min(t.find('.'), t.size());
  bool ok = dot >= 3 && dot <= 5;
  int deg = 0;
  for (std::size_t k = 0; ok && k < dot - 2; ++k) {
    ok = t[k] >= '0' && t[k] <= '9';
    deg = deg * 10 + (t[k] - '0');
  }
  double min = 0;
  ok = ok && t[dot - 2] >= '0' && t[dot - 2] <= '9' && parse_double(t.substr(dot - 2), min) && min >= 0;
  if (!ok)
    throw BadField{i, std::string(what) + ": expected " + (max_deg == 90 ? "ddmm.mm" : "dddmm.mm") + ", got '" +
                          printable(t) + "'"};
  if (min >= 60.0) throw BadField{i, std::string(what) + ": minutes " + format_number(min) + " >= 60"};
  const double a = deg + min / 60.0;
  if (a > max_deg)
    throw BadField{i, std::string(what) + " " + format_number(a) + " deg is outside +-" + std::to_string(max_deg)};
  if (h.size() != 1 || (h[0] != pos && h[0] != neg))
    throw BadField{i + 1, std::string(what) + " hemisphere: expected " + pos + " or " + neg + ", got '" +
                              printable(h) + "'"};
  return h[0] == neg ? -a : a;
}

int integer(const Fields& s, std::size_t i, const char* what, int lo, int hi) {
  const std::string_view t = s[i];
  if (t.empty()) return -1;
  int v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (r.ec != std::errc() || r.ptr != t.data() + t.size() || v < lo || v > hi)
    throw BadField{i, std::string(what) + ": expected an integer " + std::to_string(lo) + ".." + std::to_string(hi) +
                          ", got '" + printable(t) + "'"};
  return v;
}

void need(const Fields& s, std::size_t n) {
  if (s.f.size() < n + 1)
    throw BadField{s.f.size(), s.type + " needs " + std::to_string(n) + " fields, found " + std::to_string(s.f.size() - 1)};
}

int hex(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// Position-source ranks: a better source replaces lat/lon of a worse one.
enum Rank { kNone = 0, kRmc = 1, kGns = 2, kGga = 3 };

struct Builder {
  NmeaLog& log;
  bool open = false;  // an epoch is being assembled in `cur`
  NmeaEpoch cur;
  int pos_rank = kNone;

  NmeaEpoch& epoch_at(double sod, std::size_t line) {
    if (open && cur.sod != sod) flush();
    if (!open) {
      cur = NmeaEpoch{};
      cur.sod = sod;
      cur.line = line;
      pos_rank = kNone;
      open = true;
    }
    return cur;
  }
  void flush() {
    if (open) log.epochs.push_back(cur);
    open = false;
  }
  void position(NmeaEpoch& e, double lat, double lon, int rank) {
    if (std::isnan(lat) || std::isnan(lon) || rank < pos_rank) return;
    e.lat_deg = lat;
    e.lon_deg = lon;
    pos_rank = rank;
  }
  static void add_type(NmeaEpoch& e, const std::string& type) { e.sentences += (e.sentences.empty() ? "" : ",") + type; }
};

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's days_from_civil).
long long days_from_civil(int y, int m, int d) {
  y -= m <= 2;
  const long long era = (y >= 0 ? y : y - 399) / 400;
  const long long yoe = y - era * 400;
  const long long doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const long long doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

}  // namespace

std::size_t NmeaReport::skipped_total() const {
  std::size_t n = 0;
  for (const auto& [k, v] : skipped) n += v;
  return n;
}

int nmea_fix_from_gga_quality(int q) {
  switch (q) {
    case 1: return 3;
    case 2: return 4;
    case 3: return 3;
    case 4: return 6;
    case 5: return 5;
    default: return 0;  // 0 invalid, 6 dead reckoning, 7 manual input, 8 simulator
  }
}

int nmea_fix_from_gns_mode(const std::string& mode) {
  int best = 0;
  for (char c : mode) {
    const int f = c == 'R' ? 6 : c == 'F' ? 5 : c == 'D' ? 4 : (c == 'A' || c == 'P') ? 3 : 0;
    best = std::max(best, f);
  }
  return best;
}

NmeaLog parse_nmea(std::string_view text, const std::string& name, const NmeaOptions& options) {
  NmeaLog log;
  log.path = name;
  if (text.empty()) throw InputError(name, 0, "", "file is empty (expected NMEA 0183 sentences starting with '$')", FieldKind::none);
  NmeaReport& rep = log.report;
  Builder bld{log, false, NmeaEpoch{}, kNone};
  const char* p = text.data();
  const char* const end = p + text.size();
  std::size_t lineno = 0;
  while (p < end) {
    ++lineno;
    const char* b = p;
    const void* nl = std::memchr(p, '\n', static_cast<std::size_t>(end - p));
    const char* e = nl ? static_cast<const char*>(nl) : end;
    p = nl ? e + 1 : end;
    while (e > b && (e[-1] == '\r' || e[-1] == ' ' || e[-1] == '\t')) --e;
    while (b < e && (*b == ' ' || *b == '\t')) ++b;
    if (b == e) continue;
    ++rep.lines;
    const std::string where = name + ":" + std::to_string(lineno);
    const std::string_view line(b, static_cast<std::size_t>(e - b));
    if (line[0] != '$') {
      ++rep.not_sentences;
      rep.add(where + ": not an NMEA sentence (does not start with '$'): '" + printable(line) + "'");
      continue;
    }
    // Checksum.
    std::string_view body = line.substr(1);
    const std::size_t star = body.rfind('*');
    if (star == std::string_view::npos) {
      ++rep.missing_checksum;
      if (!options.allow_missing_checksum) {
        rep.add(where + ": field 'checksum': missing (no '*hh'); sentence rejected (allow with --allow-no-checksum)");
        continue;
      }
    } else {
      const std::string_view ck = body.substr(star + 1);
      unsigned x = 0;
      for (char c : body.substr(0, star)) x ^= static_cast<unsigned char>(c);
      if (ck.size() != 2 || hex(ck[0]) < 0 || hex(ck[1]) < 0) {
        ++rep.bad_checksum;
        rep.add(where + ": field 'checksum': '" + printable(ck) + "' is not two hex digits; sentence rejected");
        continue;
      }
      const unsigned given = static_cast<unsigned>(hex(ck[0]) * 16 + hex(ck[1]));
      if (given != x) {
        ++rep.bad_checksum;
        char m[96];
        std::snprintf(m, sizeof m, ": field 'checksum': *%02X given, computed %02X; sentence rejected", given, x);
        rep.add(where + m);
        continue;
      }
      body = body.substr(0, star);
    }
    Fields s;
    for (std::size_t i = 0;;) {
      const std::size_t c = body.find(',', i);
      s.f.push_back(body.substr(i, c == std::string_view::npos ? std::string_view::npos : c - i));
      if (c == std::string_view::npos) break;
      i = c + 1;
    }
    const std::string_view addr = s.f[0];
    if (!addr.empty() && addr[0] == 'P') {
      ++rep.skipped["P"];  // proprietary
      continue;
    }
    bool addr_ok = addr.size() == 5;
    for (std::size_t k = 0; addr_ok && k < 5; ++k) addr_ok = addr[k] >= 'A' && addr[k] <= 'Z';
    if (!addr_ok) {
      ++rep.malformed;
      rep.add(where + ": field 'address': '" + printable(addr) +
              "' is not a talker + sentence type (e.g. GPGGA); sentence rejected");
      continue;
    }
    s.type = std::string(addr.substr(2));
    if (s.type != "GGA" && s.type != "RMC" && s.type != "VTG" && s.type != "GNS") {
      ++rep.skipped[s.type];
      continue;
    }
    try {
      if (s.type == "GGA" || s.type == "GNS") {
        need(s, s.type == "GGA" ? 12 : 10);
        const double sod = utc_time(s, 1);
        const double lat = angle(s, 2, 90, 'N', 'S');
        const double lon = angle(s, 4, 180, 'E', 'W');
        int quality = -1;
        std::string mode;
        if (s.type == "GGA") {
          quality = integer(s, 6, "quality", 0, 8);
        } else {
          mode = std::string(s[6]);
          for (char c : mode)
            if (!std::strchr("NADPRFEMS", c)) throw BadField{6, "mode: unknown letter '" + std::string(1, c) + "'"};
        }
        const int sats = integer(s, 7, "satellites", 0, 999);
        const double hdop = number(s, 8, "HDOP");
        if (hdop < 0) throw BadField{8, "HDOP: negative"};
        const double alt = number(s, 9, "altitude");
        const double sep = number(s, s.type == "GGA" ? 11 : 10, "geoid separation");
        if (std::isnan(sod)) {
          ++rep.untimed;
          rep.add(where + ": field 'time': " + s.type + " without a UTC time; sentence not used");
          continue;
        }
        NmeaEpoch& ep = bld.epoch_at(sod, lineno);
        bld.position(ep, lat, lon, s.type == "GGA" ? kGga : kGns);
        if (s.type == "GGA") ep.gga_quality = quality;
        else ep.gns_mode = mode;
        if (sats >= 0) ep.satellites = sats;
        if (!std::isnan(hdop) && (s.type == "GGA" || std::isnan(ep.hdop))) ep.hdop = hdop;
        if (!std::isnan(alt) && (s.type == "GGA" || std::isnan(ep.alt_msl_m))) {
          ep.alt_msl_m = alt;
          ep.geoid_sep_m = sep;
        }
        Builder::add_type(ep, s.type);
      } else if (s.type == "RMC") {
        need(s, 9);
        const double sod = utc_time(s, 1);
        const std::string_view status = s[2];
        if (status != "A" && status != "V") throw BadField{2, "status: expected A or V, got '" + printable(status) + "'"};
        const double lat = angle(s, 3, 90, 'N', 'S');
        const double lon = angle(s, 5, 180, 'E', 'W');
        const double speed = number(s, 7, "speed");
        const double course = number(s, 8, "course");
        const std::string_view date = s[9];
        int y = 0, mo = 0, d = 0;
        if (!date.empty()) {
          bool ok = date.size() == 6;
          for (char c : date) ok = ok && c >= '0' && c <= '9';
          if (ok) {
            d = (date[0] - '0') * 10 + (date[1] - '0');
            mo = (date[2] - '0') * 10 + (date[3] - '0');
            const int yy = (date[4] - '0') * 10 + (date[5] - '0');
            y = yy < 80 ? 2000 + yy : 1900 + yy;  // two-digit year of the GPS era (1980-2079)
            static const int kDays[12] = {31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
            ok = mo >= 1 && mo <= 12 && d >= 1 && d <= kDays[mo - 1];
          }
          if (!ok) throw BadField{9, "date: expected ddmmyy, got '" + printable(date) + "'"};
        }
        if (std::isnan(sod)) {
          ++rep.untimed;
          rep.add(where + ": field 'time': RMC without a UTC time; sentence not used");
          continue;
        }
        NmeaEpoch& ep = bld.epoch_at(sod, lineno);
        if (status == "A") {
          bld.position(ep, lat, lon, kRmc);
          if (!std::isnan(speed)) ep.speed_m_s = speed * kKnot;
          if (!std::isnan(course)) ep.course_deg = course;
        } else {
          ep.rmc_void = true;
        }
        if (y) {
          ep.year = y;
          ep.month = mo;
          ep.day = d;
        }
        Builder::add_type(ep, s.type);
      } else {  // VTG
        need(s, 8);
        const double course = number(s, 1, "course");
        const double knots = number(s, 5, "speed (knots)");
        const double kmh = number(s, 7, "speed (km/h)");
        if (!bld.open) {
          ++rep.untimed;
          rep.add(where + ": VTG before any sentence with a UTC time; not used");
          continue;
        }
        NmeaEpoch& ep = bld.cur;
        if (!std::isnan(knots)) ep.speed_m_s = knots * kKnot;
        else if (!std::isnan(kmh)) ep.speed_m_s = kmh / 3.6;
        if (!std::isnan(course)) ep.course_deg = course;
        Builder::add_type(ep, s.type);
      }
      ++rep.sentences;
    } catch (const BadField& bf) {
      ++rep.malformed;
      rep.add(where + ": " + s.type + " field " + std::to_string(bf.index) + ": " + bf.message + "; sentence rejected");
    }
  }
  bld.flush();
  return log;
}

NmeaLog read_nmea(const std::string& path, const NmeaOptions& options) { return parse_nmea(read_file(path), path, options); }

bool looks_like_nmea(std::string_view head) {
  std::size_t i = 0;
  if (head.size() >= 3 && head.substr(0, 3) == "\xEF\xBB\xBF") i = 3;
  if (i >= head.size() || head[i] != '$') return false;
  std::size_t k = i + 1;
  while (k < head.size() && k < i + 6 && head[k] >= 'A' && head[k] <= 'Z') ++k;
  return k >= i + 3 && k < head.size() && head[k] == ',';
}

NmeaGnss nmea_to_gnss(const NmeaLog& log, const NmeaOptions& options) {
  NmeaGnss out;
  const std::string name = log.path;
  // Day count along the file: +1 whenever the time of day drops by more than 12 h (midnight).
  std::vector<long long> day(log.epochs.size(), 0);
  std::optional<long long> offset;  // UNIX day of day count 0, from the first RMC date
  for (std::size_t i = 0; i < log.epochs.size(); ++i) {
    const NmeaEpoch& e = log.epochs[i];
    day[i] = i == 0 ? 0 : day[i - 1] + (e.sod < log.epochs[i - 1].sod - 43200.0 ? 1 : 0);
    if (e.has_date() && !offset) offset = days_from_civil(e.year, e.month, e.day) - day[i];
  }
  out.unix_time = offset.has_value();
  out.time_origin = out.unix_time
                        ? "UNIX time: UTC seconds since 1970-01-01T00:00:00Z (time of day from the sentences, date from RMC)"
                        : "seconds since 00:00 UTC of the first epoch's day (no RMC date in the file; the date is unknown)";
  std::size_t date_mismatch = 0;
  for (std::size_t i = 0; i < log.epochs.size(); ++i) {
    const NmeaEpoch& e = log.epochs[i];
    if (std::isnan(e.lat_deg) || std::isnan(e.lon_deg)) {
      ++out.no_position;
      continue;
    }
    if (std::isnan(e.alt_msl_m)) {
      ++out.no_altitude;
      continue;
    }
    long long d = day[i] + (offset ? *offset : 0);
    if (offset && e.has_date()) {
      const long long own = days_from_civil(e.year, e.month, e.day);
      if (own != d) ++date_mismatch;
      d = own;
    }
    GnssSample g;
    g.t = static_cast<double>(d) * 86400.0 + e.sod;
    g.lat_deg = e.lat_deg;
    g.lon_deg = e.lon_deg;
    g.alt_m = e.alt_msl_m;
    if (std::isnan(e.geoid_sep_m)) ++out.msl_only;
    else g.alt_m += e.geoid_sep_m;
    g.h_acc_m = e.hdop * options.uere_m;
    g.fix = e.gga_quality >= 0 ? nmea_fix_from_gga_quality(e.gga_quality) : nmea_fix_from_gns_mode(e.gns_mode);
    // Speed and course over ground give the horizontal velocity; NMEA has no vertical rate (vd empty).
    // At a standstill receivers leave the course empty: the velocity is zero whatever it is.
    if (!std::isnan(e.speed_m_s) && (!std::isnan(e.course_deg) || e.speed_m_s == 0.0)) {
      const double c = std::isnan(e.course_deg) ? 0.0 : e.course_deg * (kPi / 180.0);
      g.v_ned = Eigen::Vector3d(e.speed_m_s * std::cos(c), e.speed_m_s * std::sin(c), NAN);
    }
    if (!out.rows.empty() && !(g.t > out.rows.back().t)) {
      ++out.not_increasing;
      if (out.not_increasing == 1)
        out.warnings.push_back(name + ":" + std::to_string(e.line) + ": epoch time " + format_number(g.t) +
                               " s does not increase (previous " + format_number(out.rows.back().t) +
                               " s); such epochs are dropped");
      continue;
    }
    out.rows.push_back(g);
  }
  if (out.no_position)
    out.warnings.push_back(name + ": " + std::to_string(out.no_position) + " epoch(s) without a position (no fix) dropped");
  if (out.no_altitude)
    out.warnings.push_back(name + ": " + std::to_string(out.no_altitude) +
                           " epoch(s) with a position but no altitude (RMC without GGA/GNS) dropped: alt is required");
  if (out.msl_only)
    out.warnings.push_back(name + ": " + std::to_string(out.msl_only) +
                           " epoch(s) without a geoid separation: alt is the altitude above MEAN SEA LEVEL there, "
                           "not above the ellipsoid (the error is the local geoid height, tens of metres)");
  if (out.not_increasing)
    out.warnings.push_back(name + ": " + std::to_string(out.not_increasing) + " epoch(s) with non-increasing time dropped");
  if (date_mismatch)
    out.warnings.push_back(name + ": " + std::to_string(date_mismatch) +
                           " RMC date(s) disagree with the date carried from the first RMC over midnight rollovers");
  return out;
}

}  // namespace imunav::io
