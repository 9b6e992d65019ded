// UBX frames and NAV-PVT: see ubx.hpp (u-blox M8 protocol specification UBX-13003221, sections
// "UBX Frame Structure", "UBX Checksum" and "UBX-NAV-PVT").
#include <imunav/io/ubx.hpp>

#include <imunav/io/csv.hpp>
#include <imunav/base/error.hpp>

#include "bytes.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace imunav::io {
namespace {

using detail::load_le;

constexpr unsigned char kSync1 = 0xB5, kSync2 = 0x62;
constexpr std::size_t kHeader = 6;  // sync (2), class, id, length (2)
constexpr std::size_t kChecksum = 2;

std::string at(const std::string& name, std::size_t offset) { return name + ": byte " + std::to_string(offset); }

// First sync pair at or after `from`, or `size`.
std::size_t find_sync(const unsigned char* p, std::size_t size, std::size_t from) {
  while (from + 1 < size) {
    const void* s = std::memchr(p + from, kSync1, size - from - 1);
    if (!s) return size;
    const std::size_t i = static_cast<std::size_t>(static_cast<const unsigned char*>(s) - p);
    if (p[i + 1] == kSync2) return i;
    from = i + 1;
  }
  return size;
}

// An NMEA sentence line starting at p[d] and ending before `end`: "$" + 5 letters/digits + "," ...
// printable ... "\n". Returns the offset after the line, or 0.
std::size_t nmea_line(const unsigned char* p, std::size_t d, std::size_t end) {
  if (d + 8 > end || p[d] != '$') return 0;
  for (std::size_t i = d + 1; i < d + 6; ++i)
    if (!((p[i] >= 'A' && p[i] <= 'Z') || (p[i] >= '0' && p[i] <= '9'))) return 0;
  if (p[d + 6] != ',') return 0;
  for (std::size_t i = d + 7; i < end; ++i) {
    if (p[i] == '\n') return i + 1;
    if (!((p[i] >= 0x20 && p[i] < 0x7F) || p[i] == '\r')) return 0;
  }
  return 0;
}

// The bytes [pos, s) between frames: NMEA lines are counted (and kept in log.nmea), the rest is
// garbage, reported once per gap.
void skip_gap(const unsigned char* p, std::size_t pos, std::size_t s, std::size_t size, const std::string& name,
              UbxLog& log) {
  UbxReport& rep = log.report;
  std::size_t garbage = 0, first = s;
  for (std::size_t q = pos; q < s;) {
    const void* dollar = std::memchr(p + q, '$', s - q);
    const std::size_t d = dollar ? static_cast<std::size_t>(static_cast<const unsigned char*>(dollar) - p) : s;
    if (d > q) {
      garbage += d - q;
      first = std::min(first, q);
    }
    if (d >= s) break;
    const std::size_t e = nmea_line(p, d, s);
    if (e) {
      ++rep.nmea_sentences;
      rep.nmea_bytes += e - d;
      log.nmea.append(reinterpret_cast<const char*>(p + d), e - d);
      q = e;
    } else {
      ++garbage;
      first = std::min(first, d);
      q = d + 1;
    }
  }
  if (garbage == 0) return;
  rep.garbage_bytes += garbage;
  rep.add(at(name, first) + ": " + std::to_string(garbage) + " bytes that are not UBX frames skipped" +
          (s < size ? " (next sync pair 0xB5 0x62 at byte " + std::to_string(s) + ")" : " (no sync pair follows)"));
}

}  // namespace

std::size_t UbxReport::skipped_total() const {
  std::size_t n = 0;
  for (const auto& [k, v] : skipped) n += v;
  return n;
}

std::size_t UbxReport::skipped_count(std::uint8_t cls, std::uint8_t id) const {
  const auto it = skipped.find(static_cast<std::uint16_t>(cls << 8 | id));
  return it == skipped.end() ? 0 : it->second;
}

std::string ubx_message_name(std::uint8_t cls, std::uint8_t id) {
  struct Name {
    std::uint8_t cls, id;
    const char* name;
  };
  static const Name kNames[] = {
      {0x01, 0x01, "NAV-POSECEF"}, {0x01, 0x02, "NAV-POSLLH"}, {0x01, 0x03, "NAV-STATUS"}, {0x01, 0x04, "NAV-DOP"},
      {0x01, 0x07, "NAV-PVT"},     {0x01, 0x11, "NAV-VELECEF"}, {0x01, 0x12, "NAV-VELNED"}, {0x01, 0x14, "NAV-HPPOSLLH"},
      {0x01, 0x20, "NAV-TIMEGPS"}, {0x01, 0x21, "NAV-TIMEUTC"}, {0x01, 0x35, "NAV-SAT"},    {0x01, 0x3C, "NAV-RELPOSNED"},
      {0x01, 0x43, "NAV-SIG"},     {0x02, 0x13, "RXM-SFRBX"},  {0x02, 0x15, "RXM-RAWX"},   {0x02, 0x32, "RXM-RTCM"},
      {0x05, 0x00, "ACK-NAK"},     {0x05, 0x01, "ACK-ACK"},    {0x06, 0x8A, "CFG-VALSET"}, {0x0A, 0x04, "MON-VER"},
      {0x0A, 0x09, "MON-HW"},      {0x10, 0x02, "ESF-MEAS"},   {0x10, 0x03, "ESF-RAW"},    {0x10, 0x10, "ESF-STATUS"},
      {0x0D, 0x01, "TIM-TP"}};
  for (const Name& n : kNames)
    if (n.cls == cls && n.id == id) return n.name;
  char b[16];
  std::snprintf(b, sizeof b, "0x%02x-0x%02x", cls, id);
  return b;
}

UbxNavPvt decode_nav_pvt(const unsigned char* q) {
  UbxNavPvt v;
  v.iTOW = load_le<std::uint32_t>(q + 0);
  v.year = load_le<std::uint16_t>(q + 4);
  v.month = q[6];
  v.day = q[7];
  v.hour = q[8];
  v.min = q[9];
  v.sec = q[10];
  v.valid = q[11];
  v.tAcc = load_le<std::uint32_t>(q + 12);
  v.nano = load_le<std::int32_t>(q + 16);
  v.fixType = q[20];
  v.flags = q[21];
  v.flags2 = q[22];
  v.numSV = q[23];
  v.lon = load_le<std::int32_t>(q + 24);
  v.lat = load_le<std::int32_t>(q + 28);
  v.height = load_le<std::int32_t>(q + 32);
  v.hMSL = load_le<std::int32_t>(q + 36);
  v.hAcc = load_le<std::uint32_t>(q + 40);
  v.vAcc = load_le<std::uint32_t>(q + 44);
  v.velN = load_le<std::int32_t>(q + 48);
  v.velE = load_le<std::int32_t>(q + 52);
  v.velD = load_le<std::int32_t>(q + 56);
  v.gSpeed = load_le<std::int32_t>(q + 60);
  v.headMot = load_le<std::int32_t>(q + 64);
  v.sAcc = load_le<std::uint32_t>(q + 68);
  v.headAcc = load_le<std::uint32_t>(q + 72);
  v.pDOP = load_le<std::uint16_t>(q + 76);
  v.flags3 = q[78];  // 79-83 reserved
  v.headVeh = load_le<std::int32_t>(q + 84);
  v.magDec = load_le<std::int16_t>(q + 88);
  v.magAcc = load_le<std::uint16_t>(q + 90);
  return v;
}

UbxLog parse_ubx(std::string_view bytes, const std::string& name) {
  UbxLog log;
  log.path = name;
  if (bytes.empty()) throw InputError(name, 0, "", "file is empty (expected UBX frames starting with 0xB5 0x62)", FieldKind::none);
  UbxReport& rep = log.report;
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t size = bytes.size();
  std::size_t pos = 0;
  while (pos < size) {
    const std::size_t s = find_sync(p, size, pos);
    if (s > pos) skip_gap(p, pos, s, size, name, log);
    if (s >= size) break;
    pos = s;
    if (size - s < kHeader + kChecksum) {
      ++rep.truncated;
      rep.garbage_bytes += size - s;
      rep.add(at(name, s) + ": truncated frame at the end of the data (" + std::to_string(size - s) + " bytes)");
      break;
    }
    const std::uint8_t cls = p[s + 2], id = p[s + 3];
    const std::size_t len = load_le<std::uint16_t>(p + s + 4);
    const std::size_t total = kHeader + len + kChecksum;
    if (total > size - s) {
      if (find_sync(p, size, s + 2) >= size) {
        ++rep.truncated;
        rep.garbage_bytes += size - s;
        rep.add(at(name, s) + ": truncated " + ubx_message_name(cls, id) + " frame at the end of the data (" +
                std::to_string(size - s) + " of " + std::to_string(total) + " bytes)");
        break;
      }
      ++rep.bad_length;
      rep.garbage_bytes += 2;
      rep.add(at(name, s) + ": field 'length': " + std::to_string(len) + " runs past the end of the data (" +
              ubx_message_name(cls, id) + "); resynchronising");
      pos = s + 2;
      continue;
    }
    std::uint8_t a = 0, b = 0;
    for (std::size_t i = s + 2; i < s + kHeader + len; ++i) {
      a = static_cast<std::uint8_t>(a + p[i]);
      b = static_cast<std::uint8_t>(b + a);
    }
    if (a != p[s + kHeader + len] || b != p[s + kHeader + len + 1]) {
      ++rep.bad_checksum;
      rep.garbage_bytes += 2;
      char ck[64];
      std::snprintf(ck, sizeof ck, "computed %02X %02X, frame has %02X %02X", a, b, p[s + kHeader + len],
                    p[s + kHeader + len + 1]);
      rep.add(at(name, s) + ": field 'checksum': bad checksum of a " + ubx_message_name(cls, id) + " frame (" + ck +
              "); resynchronising");
      pos = s + 2;
      continue;
    }
    ++rep.frames;
    if (cls == 0x01 && id == 0x07) {
      if (len == kUbxNavPvtLength) {
        UbxNavPvt v = decode_nav_pvt(p + s + kHeader);
        v.offset = s;
        log.nav_pvt.push_back(v);
        ++rep.nav_pvt;
      } else {
        ++rep.bad_length;
        rep.add(at(name, s) + ": field 'length': NAV-PVT with length " + std::to_string(len) + ", expected 92; skipped");
      }
    } else {
      ++rep.skipped[static_cast<std::uint16_t>(cls << 8 | id)];
    }
    pos = s + total;
  }
  return log;
}

UbxLog read_ubx(const std::string& path) { return parse_ubx(read_file(path), path); }

bool looks_like_ubx(std::string_view head) {
  const auto* p = reinterpret_cast<const unsigned char*>(head.data());
  return head.size() >= 2 && p[0] == kSync1 && p[1] == kSync2;
}

int ubx_fix_code(const UbxNavPvt& v) {
  if (!v.gnss_fix_ok()) return 0;
  if (v.carr_soln() == 2) return 6;
  if (v.carr_soln() == 1) return 5;
  if (v.diff_soln()) return 4;
  if (v.fixType == 3 || v.fixType == 4) return 3;
  if (v.fixType == 2) return 2;
  return 0;
}

std::vector<GnssSample> ubx_to_gnss(const UbxLog& log, DecodeReport& report) {
  std::vector<GnssSample> out;
  out.reserve(log.nav_pvt.size());
  for (const UbxNavPvt& v : log.nav_pvt) {
    GnssSample g;
    g.t = v.iTOW / 1000.0;
    g.lat_deg = v.lat / 1e7;
    g.lon_deg = v.lon / 1e7;
    g.alt_m = v.height / 1000.0;
    g.h_acc_m = v.hAcc / 1000.0;
    g.v_acc_m = v.vAcc / 1000.0;
    g.v_ned = Eigen::Vector3d(v.velN / 1000.0, v.velE / 1000.0, v.velD / 1000.0);
    g.s_acc_m_s = v.sAcc / 1000.0;
    g.fix = ubx_fix_code(v);
    const std::string where = at(log.path, v.offset) + ": NAV-PVT iTOW " + std::to_string(v.iTOW) + ": ";
    if (!(g.lat_deg >= -90 && g.lat_deg <= 90)) {
      report.add(where + "field 'lat': " + format_number(g.lat_deg) + " deg is outside [-90, 90]; epoch dropped");
      continue;
    }
    if (!(g.lon_deg >= -180 && g.lon_deg <= 180)) {
      report.add(where + "field 'lon': " + format_number(g.lon_deg) + " deg is outside [-180, 180]; epoch dropped");
      continue;
    }
    if (!out.empty() && !(g.t > out.back().t)) {
      report.add(where + "field 'iTOW': time " + format_number(g.t) + " s does not increase (previous " +
                 format_number(out.back().t) + " s; repeated epoch or week rollover); epoch dropped");
      continue;
    }
    out.push_back(g);
  }
  return out;
}

}  // namespace imunav::io
