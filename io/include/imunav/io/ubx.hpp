// u-blox UBX binary protocol: frame scanner with checksum check and resynchronisation, NAV-PVT
// decoder, conversion of NAV-PVT to contract gnss.csv rows.
//
// Frame (u-blox 8 / M8 receiver description incl. protocol specification, UBX-13003221,
// "UBX Protocol" / "UBX Frame Structure"; the same in the F9 interface descriptions, e.g.
// UBX-18010854):
//   0xB5 0x62 | class (1) | id (1) | length (2, little-endian) | payload (length) | CK_A CK_B
// with the 8-bit Fletcher checksum over class, id, length and payload.
//
// NMEA sentences between frames (a receiver's mixed output) are counted and skipped.
// Recovery: anything else that is not a valid frame (garbage, a frame with a bad checksum or a
// length running past the end) is skipped by scanning for the next 0xB5 0x62;
// the bytes are counted (garbage_bytes) and every bad frame is reported with its byte offset.
#pragma once

#include <imunav/base/dataset.hpp>
#include <imunav/io/decode_report.hpp>

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace imunav::io {

// UBX-NAV-PVT (class 0x01, id 0x07), 92-byte payload; field = payload byte offset.
struct UbxNavPvt {
  std::uint32_t iTOW = 0;     // 0  GPS time of week of the navigation epoch, ms
  std::uint16_t year = 0;     // 4  UTC
  std::uint8_t month = 0;     // 6
  std::uint8_t day = 0;       // 7
  std::uint8_t hour = 0;      // 8
  std::uint8_t min = 0;       // 9
  std::uint8_t sec = 0;       // 10
  std::uint8_t valid = 0;     // 11 bit0 validDate, bit1 validTime, bit2 fullyResolved, bit3 validMag
  std::uint32_t tAcc = 0;     // 12 time accuracy, ns
  std::int32_t nano = 0;      // 16 fraction of the second, ns (-1e9..1e9)
  std::uint8_t fixType = 0;   // 20 0 none, 1 DR only, 2 2D, 3 3D, 4 GNSS+DR, 5 time only
  std::uint8_t flags = 0;     // 21 bit0 gnssFixOK, bit1 diffSoln, bits2-4 psmState, bit5 headVehValid, bits6-7 carrSoln
  std::uint8_t flags2 = 0;    // 22 bit5 confirmedAvai, bit6 confirmedDate, bit7 confirmedTime
  std::uint8_t numSV = 0;     // 23
  std::int32_t lon = 0;       // 24 1e-7 deg
  std::int32_t lat = 0;       // 28 1e-7 deg
  std::int32_t height = 0;    // 32 mm above the ellipsoid
  std::int32_t hMSL = 0;      // 36 mm above mean sea level
  std::uint32_t hAcc = 0;     // 40 mm
  std::uint32_t vAcc = 0;     // 44 mm
  std::int32_t velN = 0;      // 48 mm/s
  std::int32_t velE = 0;      // 52 mm/s
  std::int32_t velD = 0;      // 56 mm/s
  std::int32_t gSpeed = 0;    // 60 mm/s
  std::int32_t headMot = 0;   // 64 1e-5 deg
  std::uint32_t sAcc = 0;     // 68 mm/s
  std::uint32_t headAcc = 0;  // 72 1e-5 deg
  std::uint16_t pDOP = 0;     // 76 0.01
  std::uint8_t flags3 = 0;    // 78 bit0 invalidLlh (newer firmware; reserved before)
  std::int32_t headVeh = 0;   // 84 1e-5 deg
  std::int16_t magDec = 0;    // 88 1e-2 deg
  std::uint16_t magAcc = 0;   // 90 1e-2 deg

  std::size_t offset = 0;     // byte offset of the frame's sync bytes in the input

  bool gnss_fix_ok() const { return flags & 0x01; }
  bool diff_soln() const { return flags & 0x02; }
  int carr_soln() const { return (flags >> 6) & 0x03; }  // 0 none, 1 float, 2 fixed
};

constexpr std::size_t kUbxNavPvtLength = 92;

// Decodes a NAV-PVT payload (at least 92 bytes).
UbxNavPvt decode_nav_pvt(const unsigned char* payload);

struct UbxReport : DecodeReport {
  std::size_t frames = 0;          // frames with a valid checksum
  std::size_t nav_pvt = 0;         // NAV-PVT decoded
  std::map<std::uint16_t, std::size_t> skipped;  // other valid frames by (class << 8 | id)
  std::size_t bad_checksum = 0;    // frames with a wrong CK_A / CK_B
  std::size_t bad_length = 0;      // NAV-PVT with a length other than 92, or a length past the end mid-stream
  std::size_t truncated = 0;       // an incomplete frame at the end of the data (0 or 1)
  std::size_t garbage_bytes = 0;   // bytes outside valid frames and NMEA lines (also those of bad frames)
  std::size_t nmea_sentences = 0;  // NMEA lines ("$...\n") between frames: skipped, not a problem
  std::size_t nmea_bytes = 0;
  std::size_t skipped_total() const;
  std::size_t skipped_count(std::uint8_t cls, std::uint8_t id) const;
};

// "NAV-PVT", "RXM-RAWX", "RXM-SFRBX", ... or "0x0a-0x04" for classes/ids without a name here.
std::string ubx_message_name(std::uint8_t cls, std::uint8_t id);

struct UbxLog {
  std::string path;
  std::vector<UbxNavPvt> nav_pvt;
  std::string nmea;  // the NMEA lines found between frames, concatenated (parse with parse_nmea)
  UbxReport report;
};

// Scans a UBX byte stream from memory (`name` is used in messages) or a file. Never throws for bad
// content; InputError if the file cannot be read or is empty.
UbxLog parse_ubx(std::string_view bytes, const std::string& name);
UbxLog read_ubx(const std::string& path);

bool looks_like_ubx(std::string_view head);  // starts with 0xB5 0x62 (or has a sync pair early on)

// Contract fix code of a NAV-PVT (as rtk-walk/README.md): 0 when gnssFixOK is clear, else 6 for
// carrSoln 2 (RTK fixed), 5 for carrSoln 1 (float), 4 for diffSoln, 3 for fixType 3 or 4 (3D,
// GNSS+DR), 2 for fixType 2, 0 otherwise (no fix, dead reckoning only, time only).
int ubx_fix_code(const UbxNavPvt& p);

// Contract gnss rows, one per NAV-PVT: t = iTOW / 1000 (GPS time of week, s), lat/lon (deg),
// alt = height / 1000 (m above the ellipsoid), h_acc/v_acc = hAcc/vAcc (m), vn,ve,vd = velN/E/D
// (m/s), s_acc = sAcc (m/s), fix = ubx_fix_code(). Epochs whose time does not increase (a repeated
// epoch, a week rollover) and positions outside +-90 / +-180 deg are dropped and added to `report`.
std::vector<GnssSample> ubx_to_gnss(const UbxLog& log, DecodeReport& report);

}  // namespace imunav::io
