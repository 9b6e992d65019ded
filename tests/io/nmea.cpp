// NMEA 0183: a hand-made file (GGA, RMC, VTG, GNS of several talkers), the error cases, epochs
// and time, and the rtk-walk receiver's own NMEA output against its UBX NAV-PVT.
#include <gtest/gtest.h>

#include "support/logs_and_cli.hpp"

#include <imunav/io/csv.hpp>
#include <imunav/io/dataset_writer.hpp>
#include <imunav/base/error.hpp>
#include <imunav/io/nmea.hpp>
#include <imunav/io/ubx.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using namespace imunav;
using namespace imunav::io;

using namespace imunav::test;

namespace {

const std::string kData = IMUNAV_TEST_DATA_DIR;
const std::string kGood = kData + "/nmea/handmade.nmea";
const std::string kErrors = kData + "/nmea/errors.nmea";

// "$body*hh" with the checksum computed here.
std::string sentence(const std::string& body) {
  unsigned x = 0;
  for (char c : body) x ^= static_cast<unsigned char>(c);
  char ck[8];
  std::snprintf(ck, sizeof ck, "*%02X", x);
  return "$" + body + ck;
}

const double kUnix20250828 = 1756339200.0;  // 2025-08-28T00:00:00Z

}  // namespace

TEST(Nmea, ChecksumOfTheTextbookGga) {
  // The classic GGA example of the NMEA literature carries *47.
  EXPECT_EQ(sentence("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
            "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47");
  const NmeaLog log = parse_nmea("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\n", "x");
  EXPECT_EQ(log.report.problems, 0u) << all_messages(log.report);
  ASSERT_EQ(log.epochs.size(), 1u);
  EXPECT_EQ(log.epochs[0].sod, 12 * 3600 + 35 * 60 + 19);
}

TEST(Nmea, HandMadeFile) {
  const NmeaLog log = read_nmea(kGood);
  const NmeaReport& r = log.report;
  EXPECT_EQ(r.problems, 0u) << all_messages(r);
  EXPECT_EQ(r.lines, 11u);
  EXPECT_EQ(r.sentences, 9u);
  EXPECT_EQ(r.skipped.at("GSV"), 1u);
  EXPECT_EQ(r.skipped.at("P"), 1u);  // $PUBX
  ASSERT_EQ(log.epochs.size(), 6u);
  const NmeaEpoch& e0 = log.epochs[0];
  EXPECT_EQ(e0.sentences, "RMC,GGA,VTG");
  EXPECT_EQ(e0.year, 2025);
  EXPECT_EQ(e0.month, 8);
  EXPECT_EQ(e0.day, 28);
  EXPECT_DOUBLE_EQ(e0.lat_deg, 48 + 7.038 / 60);
  EXPECT_DOUBLE_EQ(e0.lon_deg, 11 + 31.0 / 60);
  EXPECT_EQ(e0.gga_quality, 1);
  EXPECT_EQ(e0.satellites, 8);
  EXPECT_DOUBLE_EQ(e0.speed_m_s, 22.4 * 1852 / 3600);
  EXPECT_DOUBLE_EQ(e0.course_deg, 84.4);
  EXPECT_EQ(log.epochs[1].gns_mode, "RR");
  EXPECT_TRUE(log.epochs[5].rmc_void);

  const NmeaGnss g = nmea_to_gnss(log);
  EXPECT_TRUE(g.unix_time);
  EXPECT_EQ(g.no_position, 2u);  // GGA quality 0 without position; RMC status V
  EXPECT_EQ(g.msl_only, 1u);     // the GAGGA has no geoid separation
  ASSERT_EQ(g.rows.size(), 4u);
  const GnssSample& a = g.rows[0];
  EXPECT_DOUBLE_EQ(a.t, kUnix20250828 + 12 * 3600 + 35 * 60 + 19);
  EXPECT_DOUBLE_EQ(a.alt_m, 545.4 + 46.9);  // height above the ellipsoid
  EXPECT_DOUBLE_EQ(a.h_acc_m, 0.9 * 2.5);
  EXPECT_TRUE(std::isnan(a.v_acc_m));
  // Speed and course over ground (22.4 kn at 84.4 deg) give vn,ve; NMEA has no vertical rate.
  const double v = 22.4 * 1852 / 3600, c = 84.4 * M_PI / 180;
  EXPECT_NEAR(a.v_ned.x(), v * std::cos(c), 1e-12);
  EXPECT_NEAR(a.v_ned.y(), v * std::sin(c), 1e-12);
  EXPECT_TRUE(std::isnan(a.v_ned.z()));
  EXPECT_EQ(a.fix, 3);
  EXPECT_EQ(g.rows[1].fix, 6);  // GNS mode RR
  EXPECT_DOUBLE_EQ(g.rows[1].alt_m, 545.5 + 46.9);
  EXPECT_DOUBLE_EQ(g.rows[1].h_acc_m, 0.6 * 2.5);
  EXPECT_EQ(g.rows[2].fix, 5);  // BDGGA quality 5: RTK float
  EXPECT_EQ(g.rows[3].fix, 4);  // GAGGA quality 2: DGNSS
  EXPECT_LT(g.rows[3].lat_deg, 0);
  EXPECT_LT(g.rows[3].lon_deg, 0);
  EXPECT_DOUBLE_EQ(g.rows[3].alt_m, 545.7);  // MSL: no separation given
  bool warned = false;
  for (const auto& w : g.warnings) warned = warned || w.find("MEAN SEA LEVEL") != std::string::npos;
  EXPECT_TRUE(warned);
  // A custom UERE.
  NmeaOptions opt;
  opt.uere_m = 5;
  EXPECT_DOUBLE_EQ(nmea_to_gnss(log, opt).rows[0].h_acc_m, 4.5);
}

TEST(Nmea, FixCodes) {
  EXPECT_EQ(nmea_fix_from_gga_quality(0), 0);
  EXPECT_EQ(nmea_fix_from_gga_quality(1), 3);
  EXPECT_EQ(nmea_fix_from_gga_quality(2), 4);
  EXPECT_EQ(nmea_fix_from_gga_quality(4), 6);
  EXPECT_EQ(nmea_fix_from_gga_quality(5), 5);
  EXPECT_EQ(nmea_fix_from_gga_quality(6), 0);  // dead reckoning is not a GNSS fix
  EXPECT_EQ(nmea_fix_from_gns_mode("AN"), 3);
  EXPECT_EQ(nmea_fix_from_gns_mode("FR"), 6);
  EXPECT_EQ(nmea_fix_from_gns_mode("NN"), 0);
}

TEST(Nmea, TimeWithoutDateIsSecondsOfDayAndMidnightRollsOver) {
  std::string text;
  text += sentence("GNGGA,235959.50,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,") + "\r\n";
  text += sentence("GNGGA,000000.50,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,") + "\r\n";
  NmeaGnss g = nmea_to_gnss(parse_nmea(text, "a"));
  EXPECT_FALSE(g.unix_time);
  ASSERT_EQ(g.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(g.rows[0].t, 86399.5);
  EXPECT_DOUBLE_EQ(g.rows[1].t, 86400.5);
  // With an RMC date after the rollover only: the earlier epoch gets the day before.
  text += sentence("GNRMC,000001.50,A,4807.038,N,01131.000,E,0.1,,010925,,,A") + "\r\n";
  text += sentence("GNGGA,000001.50,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,") + "\r\n";
  g = nmea_to_gnss(parse_nmea(text, "b"));
  EXPECT_TRUE(g.unix_time);
  ASSERT_EQ(g.rows.size(), 3u);
  EXPECT_DOUBLE_EQ(g.rows[0].t, kUnix20250828 + 3 * 86400.0 + 86399.5);  // 2025-08-31 23:59:59.5
  EXPECT_DOUBLE_EQ(g.rows[2].t, kUnix20250828 + 4 * 86400.0 + 1.5);      // 2025-09-01 00:00:01.5
}

TEST(NmeaBadInput, ErrorsAreCountedAndReportedWithLineAndField) {
  const NmeaLog log = read_nmea(kErrors);
  const NmeaReport& r = log.report;
  EXPECT_EQ(r.bad_checksum, 1u);
  EXPECT_EQ(r.missing_checksum, 1u);
  EXPECT_EQ(r.not_sentences, 1u);
  EXPECT_EQ(r.malformed, 9u);
  EXPECT_EQ(r.problems, 12u) << all_messages(r);
  EXPECT_TRUE(mentions(r, "errors.nmea:2: field 'checksum'", "*00 given")) << all_messages(r);
  EXPECT_TRUE(mentions(r, "errors.nmea:3: field 'checksum': missing"));
  EXPECT_TRUE(mentions(r, "errors.nmea:4: GGA field 2: latitude", "48O7.038"));
  EXPECT_TRUE(mentions(r, "errors.nmea:5: GGA field 2: latitude: minutes"));
  EXPECT_TRUE(mentions(r, "errors.nmea:6: GGA field 3: latitude hemisphere"));
  EXPECT_TRUE(mentions(r, "errors.nmea:7: not an NMEA sentence"));
  EXPECT_TRUE(mentions(r, "errors.nmea:8: GGA field", "needs 12 fields"));
  EXPECT_TRUE(mentions(r, "errors.nmea:9: GGA field 1: UTC time"));
  EXPECT_TRUE(mentions(r, "errors.nmea:10: RMC field 9: date"));
  EXPECT_TRUE(mentions(r, "errors.nmea:11: GGA field 6: quality"));
  EXPECT_TRUE(mentions(r, "errors.nmea:12: GGA field 2: latitude", "outside"));
  EXPECT_TRUE(mentions(r, "errors.nmea:13: GGA field 9: altitude"));
  // The good sentences (lines 1 and 14) are kept.
  ASSERT_EQ(log.epochs.size(), 2u);
  EXPECT_EQ(log.epochs[0].line, 1u);
  EXPECT_EQ(log.epochs[1].line, 14u);
  const NmeaGnss g = nmea_to_gnss(log);
  EXPECT_FALSE(g.unix_time);  // the only RMC was malformed
  ASSERT_EQ(g.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(g.rows[1].t, 12 * 3600 + 35 * 60 + 31);
  // Sentences without checksum on request.
  NmeaOptions opt;
  opt.allow_missing_checksum = true;
  const NmeaLog lax = read_nmea(kErrors, opt);
  EXPECT_EQ(lax.epochs.size(), 3u);
  EXPECT_EQ(lax.report.missing_checksum, 1u);
}

TEST(NmeaBadInput, EmptyAndBinary) {
  EXPECT_THROW(parse_nmea("", "e.nmea"), InputError);
  const NmeaLog log = parse_nmea(std::string("\xB5\x62\x01\x07\x00\x00\n\n$GPG", 13), "bin");
  EXPECT_EQ(log.epochs.size(), 0u);
  EXPECT_EQ(log.report.not_sentences, 1u);
  EXPECT_EQ(log.report.missing_checksum, 1u);
  const NmeaLog cut = parse_nmea(sentence("GPGGA,123519.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,").substr(0, 30),
                                 "cut");
  EXPECT_EQ(cut.report.missing_checksum, 1u);  // a sentence cut short loses its checksum
}

TEST(Nmea, RtkWalkReceiverNmeaAgreesWithItsNavPvt) {
  // The rtk-walk receiver interleaved RMC/GGA/GLL with its UBX frames; the same 536 epochs.
  const UbxLog ubx = read_ubx(kData + "/rtk-walk/gnss_1730.ubx");
  const NmeaLog log = parse_nmea(ubx.nmea, "rtk-walk.nmea");
  EXPECT_EQ(log.report.problems, 0u) << all_messages(log.report);
  EXPECT_EQ(log.report.skipped.at("GLL"), 536u);
  const NmeaGnss g = nmea_to_gnss(log);
  ASSERT_EQ(g.rows.size(), 536u);
  ASSERT_EQ(ubx.nav_pvt.size(), 536u);
  for (std::size_t i = 0; i < 536; ++i) {
    const UbxNavPvt& p = ubx.nav_pvt[i];
    const GnssSample& n = g.rows[i];
    const double utc = std::fmod(p.iTOW / 1000.0 - 18.0, 86400.0);  // GPST - 18 s leap seconds
    ASSERT_NEAR(std::fmod(n.t, 86400.0), utc, 1e-6) << i;
    EXPECT_NEAR(n.lat_deg, p.lat / 1e7, 0.6e-7) << i;
    EXPECT_NEAR(n.lon_deg, p.lon / 1e7, 0.6e-7) << i;
    EXPECT_NEAR(n.alt_m, p.height / 1000.0, 0.0011) << i;
    EXPECT_EQ(n.fix, ubx_fix_code(p)) << i;
  }
  EXPECT_DOUBLE_EQ(g.rows[0].t, kUnix20250828 + 17 * 3600 + 30 * 60 + 21.75);
}

TEST(NmeaCli, DecodeToGnssCsv) {
  const fs::path d = fs::temp_directory_path() / "imunav_test_logs_nmea_cli";
  fs::remove_all(d);
  fs::create_directories(d);
  ASSERT_EQ(run_cli("decode \"" + kGood + "\" --out \"" + (d / "gnss.csv").string() + "\" --uere 4", d / "log.txt"), 0)
      << read_file((d / "log.txt").string());
  const CsvTable t = read_csv((d / "gnss.csv").string(), {"t", "lat", "lon", "alt", "h_acc", "fix"});
  ASSERT_EQ(t.rows(), 4u);
  EXPECT_DOUBLE_EQ(t.col("h_acc")[0], 0.9 * 4);
  const std::string log = read_file((d / "log.txt").string());
  EXPECT_NE(log.find("UNIX time"), std::string::npos) << log;
  ASSERT_EQ(run_cli("decode \"" + kErrors + "\" --out \"" + (d / "e.csv").string() + "\"", d / "log2.txt"), 0);
  const std::string log2 = read_file((d / "log2.txt").string());
  EXPECT_NE(log2.find("errors.nmea:4: GGA field 2"), std::string::npos) << log2;
  EXPECT_NE(log2.find("1 bad checksum(s), 1 without checksum (rejected), 9 malformed"), std::string::npos) << log2;
}
