// UBX: the rtk-walk capture against its gnss.csv (every field, at the printed precision), frame
// recovery (garbage, bad checksums, truncation, bad lengths), the fix code, the CLI.
#include <gtest/gtest.h>

#include "support/logs_and_cli.hpp"

#include <imunav/io/csv.hpp>
#include <imunav/io/dataset_writer.hpp>
#include <imunav/base/error.hpp>
#include <imunav/io/imunav_log.hpp>
#include <imunav/io/log_type.hpp>
#include <imunav/io/ubx.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace imunav;
using namespace imunav::io;

using namespace imunav::test;

namespace {

const std::string kData = IMUNAV_TEST_DATA_DIR;
const std::string kUbx = kData + "/rtk-walk/gnss_1730.ubx";
const std::string kGnssCsv = kData + "/rtk-walk/gnss.csv";

std::vector<std::vector<std::string>> csv_cells(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::size_t p = 0;
  while (p < text.size()) {
    std::size_t e = text.find('\n', p);
    if (e == std::string::npos) e = text.size();
    std::string line = text.substr(p, e - p);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::vector<std::string> cells;
    std::size_t q = 0;
    for (;;) {
      const std::size_t c = line.find(',', q);
      cells.push_back(line.substr(q, c == std::string::npos ? std::string::npos : c - q));
      if (c == std::string::npos) break;
      q = c + 1;
    }
    rows.push_back(cells);
    p = e + 1;
  }
  return rows;
}

// Our value printed with as many decimals as the reference cell has.
std::string like(double v, const std::string& ref) {
  const std::size_t dot = ref.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(ref.size() - dot - 1);
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

std::string frame(std::uint8_t cls, std::uint8_t id, const std::string& payload) {
  std::string f = "\xB5\x62";
  f += static_cast<char>(cls);
  f += static_cast<char>(id);
  f += static_cast<char>(payload.size() & 0xFF);
  f += static_cast<char>(payload.size() >> 8);
  f += payload;
  std::uint8_t a = 0, b = 0;
  for (std::size_t i = 2; i < f.size(); ++i) {
    a = static_cast<std::uint8_t>(a + static_cast<std::uint8_t>(f[i]));
    b = static_cast<std::uint8_t>(b + a);
  }
  f += static_cast<char>(a);
  f += static_cast<char>(b);
  return f;
}

void put32(std::string& s, std::size_t off, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) s[off + static_cast<std::size_t>(k)] = static_cast<char>((v >> (8 * k)) & 0xFF);
}

std::string nav_pvt(std::uint32_t itow, std::uint8_t fix_type, std::uint8_t flags, std::int32_t lat_e7 = 400966916) {
  std::string p(92, '\0');
  put32(p, 0, itow);
  p[20] = static_cast<char>(fix_type);
  p[21] = static_cast<char>(flags);
  put32(p, 24, static_cast<std::uint32_t>(-1051471665));
  put32(p, 28, static_cast<std::uint32_t>(lat_e7));
  put32(p, 32, 1580048);
  return p;
}

}  // namespace

TEST(Ubx, RtkWalkCaptureCounts) {
  const UbxLog log = read_ubx(kUbx);
  const UbxReport& r = log.report;
  EXPECT_EQ(log.nav_pvt.size(), 536u);
  EXPECT_EQ(r.nav_pvt, 536u);
  EXPECT_EQ(r.skipped_count(0x02, 0x15), 536u);   // RXM-RAWX
  EXPECT_EQ(r.skipped_count(0x02, 0x13), 2328u);  // RXM-SFRBX
  EXPECT_EQ(r.skipped_total(), 536u + 2328u);
  EXPECT_EQ(r.frames, 536u * 2 + 2328u);
  EXPECT_EQ(r.bad_checksum, 0u);
  EXPECT_EQ(r.truncated, 0u);
  EXPECT_EQ(r.garbage_bytes, 0u);
  EXPECT_EQ(r.nmea_sentences, 2010u);  // the receiver's NMEA output between the frames
  EXPECT_EQ(r.problems, 0u) << all_messages(r);
  EXPECT_EQ(ubx_message_name(0x02, 0x15), "RXM-RAWX");
}

TEST(Ubx, RtkWalkNavPvtEqualsGnssCsvFieldByField) {
  const UbxLog log = read_ubx(kUbx);
  DecodeReport rep;
  const std::vector<GnssSample> rows = ubx_to_gnss(log, rep);
  EXPECT_EQ(rep.problems, 0u) << all_messages(rep);
  const auto ref = csv_cells(read_file(kGnssCsv));
  ASSERT_EQ(ref[0], (std::vector<std::string>{"t", "lat", "lon", "alt", "h_acc", "v_acc", "vn", "ve", "vd", "s_acc", "fix"}));
  ASSERT_EQ(rows.size(), 536u);
  ASSERT_EQ(ref.size(), rows.size() + 1);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const GnssSample& g = rows[i];
    const auto& c = ref[i + 1];
    const double ours[] = {g.t, g.lat_deg, g.lon_deg, g.alt_m, g.h_acc_m, g.v_acc_m,
                           g.v_ned[0], g.v_ned[1], g.v_ned[2], g.s_acc_m_s, static_cast<double>(g.fix)};
    for (std::size_t k = 0; k < 11; ++k) ASSERT_EQ(like(ours[k], c[k]), c[k]) << "row " << i + 2 << " column " << ref[0][k];
  }
  // t is iTOW / 1000 exactly; NAV-PVT fields decoded fully.
  const UbxNavPvt& p = log.nav_pvt.front();
  EXPECT_EQ(p.iTOW, 408639750u);
  EXPECT_EQ(p.year, 2025);
  EXPECT_EQ(p.month, 8);
  EXPECT_EQ(p.day, 28);
  EXPECT_EQ(p.hour, 17);
  EXPECT_EQ(p.min, 30);
  EXPECT_EQ(p.sec, 21);
  EXPECT_EQ(p.fixType, 3);
  EXPECT_TRUE(p.gnss_fix_ok());
  EXPECT_EQ(p.carr_soln(), 2);
  EXPECT_EQ(p.height - p.hMSL, -21387);  // the receiver's geoid separation, as in rtk-walk/README.md
  EXPECT_GT(p.numSV, 4);
  EXPECT_GT(p.pDOP, 0);
  EXPECT_EQ(p.offset, log.nav_pvt.front().offset);
  // Seconds of UTC from the NAV-PVT UTC fields: iTOW - UTC = 18 s (+ nano), as the README says.
  const double utc_sod = p.hour * 3600.0 + p.min * 60.0 + p.sec + p.nano * 1e-9;
  EXPECT_NEAR(std::fmod(p.iTOW / 1000.0, 86400.0) - utc_sod, 18.0, 0.001);
}

TEST(Ubx, DecodeSpeed) {
  const std::string bytes = read_file(kUbx);
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t n = 0;
  for (int k = 0; k < 10; ++k) n += parse_ubx(bytes, "x.ubx").nav_pvt.size();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ speed    ] UBX scan + NAV-PVT decode: %.0f MB/s\n", 10.0 * bytes.size() / s / 1e6);
  EXPECT_EQ(n, 5360u);
}

TEST(Ubx, FixCodes) {
  auto code = [](std::uint8_t fix_type, std::uint8_t flags) {
    return ubx_fix_code(decode_nav_pvt(reinterpret_cast<const unsigned char*>(nav_pvt(1000, fix_type, flags).data())));
  };
  EXPECT_EQ(code(3, 0x00), 0);         // gnssFixOK clear
  EXPECT_EQ(code(3, 0x01 | 0x80), 6);  // carrSoln 2: fixed
  EXPECT_EQ(code(3, 0x01 | 0x40), 5);  // carrSoln 1: float
  EXPECT_EQ(code(3, 0x01 | 0x02), 4);  // diffSoln
  EXPECT_EQ(code(3, 0x01), 3);
  EXPECT_EQ(code(4, 0x01), 3);  // GNSS + dead reckoning
  EXPECT_EQ(code(2, 0x01), 2);
  EXPECT_EQ(code(1, 0x01), 0);  // dead reckoning only
  EXPECT_EQ(code(5, 0x01), 0);  // time only
}

TEST(UbxBadInput, EmptyIsAnError) {
  EXPECT_THROW(parse_ubx("", "empty.ubx"), InputError);
}

TEST(UbxBadInput, FlippedByteGivesABadChecksumAndEverythingElseIsKept) {
  std::string bytes = read_file(kUbx);
  const UbxLog ref = parse_ubx(bytes, "ref.ubx");
  const std::size_t at = ref.nav_pvt[100].offset;
  bytes[at + 6 + 30] = static_cast<char>(bytes[at + 6 + 30] ^ 0x10);  // a latitude byte
  const UbxLog log = parse_ubx(bytes, "flip.ubx");
  EXPECT_EQ(log.nav_pvt.size(), 535u);
  EXPECT_EQ(log.report.bad_checksum, 1u);
  EXPECT_TRUE(mentions(log.report, "flip.ubx: byte " + std::to_string(at) + ": field 'checksum'", "NAV-PVT"))
      << all_messages(log.report);
  EXPECT_EQ(log.report.skipped_count(0x02, 0x15), 536u);
  EXPECT_EQ(log.report.skipped_count(0x02, 0x13), 2328u);
  EXPECT_EQ(log.nav_pvt[100].iTOW, ref.nav_pvt[101].iTOW);
  EXPECT_EQ(log.report.garbage_bytes, 100u);  // the bad frame: 6 + 92 + 2 bytes
}

TEST(UbxBadInput, GarbageBetweenFramesIsCountedAndSkipped) {
  std::string bytes = read_file(kUbx);
  const UbxLog ref = parse_ubx(bytes, "ref.ubx");
  const std::size_t at = ref.nav_pvt[10].offset;
  std::string junk(77, '\x00');
  for (std::size_t i = 0; i < junk.size(); ++i) junk[i] = static_cast<char>((i * 37 + 11) & 0x7F);  // no 0xB5
  junk[40] = '\xB5';  // a lone first sync byte inside the garbage
  bytes.insert(at, junk);
  const UbxLog log = parse_ubx(bytes, "junk.ubx");
  EXPECT_EQ(log.nav_pvt.size(), 536u);
  EXPECT_EQ(log.report.garbage_bytes, 77u);
  EXPECT_TRUE(mentions(log.report, "junk.ubx: byte " + std::to_string(at) + ": 77 bytes that are not UBX frames"))
      << all_messages(log.report);
}

TEST(UbxBadInput, TruncatedLastFrame) {
  std::string bytes = read_file(kUbx);
  const UbxLog ref = parse_ubx(bytes, "ref.ubx");
  const std::size_t at = ref.nav_pvt.back().offset;
  bytes.resize(at + 50);
  const UbxLog log = parse_ubx(bytes, "cut.ubx");
  EXPECT_EQ(log.nav_pvt.size(), 535u);
  EXPECT_EQ(log.report.truncated, 1u);
  EXPECT_TRUE(mentions(log.report, "cut.ubx: byte " + std::to_string(at) + ": truncated NAV-PVT frame", "50 of 100"))
      << all_messages(log.report);
  // Cut inside the 6-byte header too.
  bytes.resize(at + 3);
  EXPECT_EQ(parse_ubx(bytes, "cut3.ubx").report.truncated, 1u);
}

TEST(UbxBadInput, BadLengthsAndAbsurdValues) {
  // A NAV-PVT of the wrong length (valid checksum), a frame whose length runs past the end while
  // more frames follow (a flipped length byte), a NAV-PVT with latitude 200 deg, a repeated epoch.
  std::string bytes = frame(0x01, 0x07, nav_pvt(1000, 3, 0x01)) + frame(0x01, 0x07, std::string(84, '\0'));
  std::string bad_len = frame(0x01, 0x07, nav_pvt(1250, 3, 0x01));
  bad_len[5] = '\x7F';  // length 0x7F5C
  bytes += bad_len + frame(0x01, 0x07, nav_pvt(1500, 3, 0x01)) + frame(0x01, 0x07, nav_pvt(1750, 3, 0x01, 2000000000))
           + frame(0x01, 0x07, nav_pvt(1500, 3, 0x01)) + frame(0x0A, 0x04, "hello");
  const UbxLog log = parse_ubx(bytes, "syn.ubx");
  EXPECT_EQ(log.nav_pvt.size(), 4u);
  EXPECT_EQ(log.report.bad_length, 2u);
  EXPECT_EQ(log.report.skipped_count(0x0A, 0x04), 1u);
  EXPECT_TRUE(mentions(log.report, "field 'length': NAV-PVT with length 84")) << all_messages(log.report);
  EXPECT_TRUE(mentions(log.report, "field 'length'", "runs past the end"));
  DecodeReport rep;
  const auto rows = ubx_to_gnss(log, rep);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].t, 1.0);
  EXPECT_EQ(rows[1].t, 1.5);
  EXPECT_EQ(rep.problems, 2u);
  EXPECT_TRUE(mentions(rep, "iTOW 1750: field 'lat'", "outside [-90, 90]")) << all_messages(rep);
  EXPECT_TRUE(mentions(rep, "iTOW 1500: field 'iTOW'", "does not increase"));
}

TEST(UbxCli, DecodeToGnssCsv) {
  const fs::path d = fs::temp_directory_path() / "imunav_test_logs_ubx_cli";
  fs::remove_all(d);
  fs::create_directories(d);
  ASSERT_EQ(run_cli("decode \"" + kUbx + "\" --out \"" + (d / "gnss.csv").string() + "\"", d / "log.txt"), 0)
      << read_file((d / "log.txt").string());
  const std::string log = read_file((d / "log.txt").string());
  EXPECT_NE(log.find("536 NAV-PVT"), std::string::npos) << log;
  EXPECT_NE(log.find("RXM-RAWX 536"), std::string::npos) << log;
  EXPECT_NE(log.find("RXM-SFRBX 2328"), std::string::npos) << log;
  const CsvTable ours = read_csv((d / "gnss.csv").string(), {"t", "lat", "lon", "alt"}, {"h_acc", "vn", "fix"});
  const CsvTable ref = read_csv(kGnssCsv, {"t", "lat", "lon", "alt"}, {"h_acc", "vn", "fix"});
  ASSERT_EQ(ours.rows(), ref.rows());
  for (const char* c : {"t", "lat", "lon", "alt", "h_acc", "vn", "fix"})
    for (std::size_t i = 0; i < ref.rows(); ++i) ASSERT_EQ(ours.col(c)[i], ref.col(c)[i]) << c << " row " << i;
  // A GNSS log cannot make a dataset (options that do not fit the input: exit 2).
  EXPECT_EQ(run_cli("decode \"" + kUbx + "\" --dataset \"" + (d / "ds").string() + "\"", d / "log2.txt"), 2);
  EXPECT_NE(read_file((d / "log2.txt").string()).find("has no IMU data"), std::string::npos);
}

TEST(LogType, DetectedByContentWithTheExtensionAsAHint) {
  const std::string ubx = read_file(kUbx).substr(0, 1 << 16);
  const std::string bin = read_file(kData + "/imunav/IMUDATA-ctverecRychlaChuze.BIN").substr(0, 1600);
  const std::string logger_csv = read_file(kData + "/imunav/ctverecRychlaChuze.csv").substr(0, 4096);
  const std::string nmea = read_file(kData + "/nmea/handmade.nmea");
  EXPECT_EQ(detect_log_type(ubx, "capture.dat"), LogType::ubx);
  EXPECT_EQ(detect_log_type(bin, "x.dat"), LogType::imunav_bin);
  EXPECT_EQ(detect_log_type(logger_csv, "x.txt"), LogType::imunav_csv);
  EXPECT_EQ(detect_log_type(nmea, "x.bin"), LogType::nmea);  // content beats the extension
  // A receiver's mixed output that starts with NMEA text is UBX (the NMEA text is kept too).
  const std::string mixed = "$GNTXT,01,01,02,u-blox*5E\r\n" + frame(0x01, 0x07, nav_pvt(1000, 3, 0x01));
  EXPECT_EQ(detect_log_type(mixed, "x.log"), LogType::ubx);
  EXPECT_EQ(parse_ubx(mixed, "m").report.nmea_sentences, 1u);
  // A .BIN whose first record is damaged is still a .BIN by its extension.
  std::string damaged = bin;
  damaged[156] = 0;
  EXPECT_EQ(detect_log_type(damaged, "IMUDATA-x.BIN"), LogType::imunav_bin);
  EXPECT_EQ(detect_log_type(damaged, "x.dat"), LogType::unknown);
  EXPECT_EQ(detect_log_type("", "x.BIN"), LogType::unknown);
  EXPECT_EQ(detect_log_type("hello world\n", "x.txt"), LogType::unknown);
}
