// IMUnav logger .BIN / CSV: the real recording against the logger's own CSV export, round trips,
// the 16-bit counter (wrap-around, gaps), GNSS fixes, bad input, the CLI.
#include <gtest/gtest.h>

#include "support/logs_and_cli.hpp"

#include <imunav/io/csv.hpp>
#include <imunav/io/dataset_reader.hpp>
#include <imunav/io/dataset_writer.hpp>
#include <imunav/base/error.hpp>
#include <imunav/io/imunav_log.hpp>

#include <Eigen/LU>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <type_traits>

namespace fs = std::filesystem;
using namespace imunav;
using namespace imunav::io;

using namespace imunav::test;

namespace {

const std::string kData = IMUNAV_TEST_DATA_DIR;
const std::string kBin = kData + "/imunav/IMUDATA-ctverecRychlaChuze.BIN";
const std::string kCsv = kData + "/imunav/ctverecRychlaChuze.csv";

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("imunav_test_logs_imunav_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_bytes(const fs::path& p, const std::string& s) {
  std::ofstream os(p, std::ios::binary);
  os.write(s.data(), static_cast<std::streamsize>(s.size()));
}

// Encodes a record the way the logger does (little-endian, fields in order, padding 0xA5A5A5A5);
// fields of blocks marked absent are written as zeros.
std::string encode(const ImunavRecord& r) {
  std::string out;
  for_each_imunav_field(r, [&](const char*, ImunavBlock blk, const auto& field) {
    using T = std::remove_cv_t<std::remove_reference_t<decltype(field)>>;
    T v = r.has(blk) ? field : T(0);
    if (blk == ImunavBlock::pad) v = static_cast<T>(kImunavPadding);
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof v);  // the test host is little-endian (checked below)
    out.append(reinterpret_cast<const char*>(b), sizeof b);
  });
  return out;
}

ImunavRecord adis_record(std::uint32_t cnt) {
  ImunavRecord r;
  r.adis_accel[0] = -0.08;
  r.adis_accel[1] = 0.01;
  r.adis_accel[2] = 9.83;
  r.adis_gyro[2] = 0.001 * cnt;
  r.adis_temp = 30.3f;
  r.adis_cnt = cnt;
  r.mpu_accel[2] = 10.0f;
  r.mpu_gyro[0] = 0.5f;
  r.mpu_temp = 39.0f;
  r.present[0] = true;  // adis
  r.present[2] = true;  // mpu
  r.present[4] = true;  // pad
  return r;
}

void add_fix(ImunavRecord& r, std::uint32_t fix_type, float lat = 49.2239342f) {
  r.year = 2024;
  r.month = 5;
  r.day = 21;
  r.hour = 14;
  r.min = 53;
  r.sec = 45;
  r.fix_type = fix_type;
  r.lon = 16.5884953f;
  r.lat = lat;
  r.height = 300337;
  r.h_msl = 257968;
  r.h_acc = 2563;
  r.v_acc = 2655;
  r.g_speed = 22;
  r.head_mot = 3;
  r.present[3] = true;
}

}  // namespace

TEST(ImunavLog, HostIsLittleEndianForTheTestEncoder) {
  const std::uint32_t one = 1;
  unsigned char b[4];
  std::memcpy(b, &one, 4);
  ASSERT_EQ(b[0], 1) << "the synthetic-record encoder of this test assumes a little-endian host";
}

TEST(ImunavLog, FieldTableCoversThe160ByteRecord) {
  std::size_t bytes = 0;
  ImunavRecord r;
  for_each_imunav_field(r, [&](const char*, ImunavBlock, auto& f) { bytes += sizeof f; });
  EXPECT_EQ(bytes, kImunavRecordSize);
  EXPECT_EQ(imunav_csv_columns().size(), 34u);
  EXPECT_EQ(imunav_csv_columns().front(), "adisAccelX");
  EXPECT_EQ(imunav_csv_columns().back(), "padding");
}

TEST(ImunavLog, PythonRepr) {
  EXPECT_EQ(python_repr(30.0), "30.0");
  EXPECT_EQ(python_repr(static_cast<double>(30.3f)), "30.299999237060547");
  EXPECT_EQ(python_repr(0.0001), "0.0001");
  EXPECT_EQ(python_repr(0.00001), "1e-05");
  EXPECT_EQ(python_repr(1.5e-7), "1.5e-07");
  EXPECT_EQ(python_repr(1e16), "1e+16");
  EXPECT_EQ(python_repr(1234567890123456.0), "1234567890123456.0");
  EXPECT_EQ(python_repr(-0.0), "-0.0");
  EXPECT_EQ(python_repr(-2.5), "-2.5");
  EXPECT_EQ(python_repr(0.1), "0.1");
  EXPECT_EQ(python_repr(1e22), "1e+22");
  EXPECT_EQ(python_repr(123.456e100), "1.23456e+102");
  EXPECT_EQ(python_repr(NAN), "nan");
  EXPECT_EQ(python_repr(-INFINITY), "-inf");
}

TEST(ImunavLog, RealBinEqualsTheLoggersCsv) {
  const ImunavLog bin = read_imunav_bin(kBin);
  const ImunavLog csv = read_imunav_csv(kCsv);
  EXPECT_EQ(bin.report.problems, 0u) << all_messages(bin.report);
  EXPECT_EQ(csv.report.problems, 0u) << all_messages(csv.report);
  ASSERT_EQ(bin.records.size(), 2308u);
  ASSERT_EQ(csv.records.size(), bin.records.size());
  std::size_t mag = 0, gnss = 0;
  for (std::size_t i = 0; i < bin.records.size(); ++i) {
    ASSERT_TRUE(same_imunav_record(bin.records[i], csv.records[i])) << "record " << i;
    EXPECT_EQ(bin.records[i].source, i);
    EXPECT_EQ(csv.records[i].source, i + 2);  // CSV line
    mag += bin.records[i].has(ImunavBlock::mag);
    gnss += bin.records[i].has(ImunavBlock::gnss);
  }
  EXPECT_EQ(mag, 589u);
  EXPECT_EQ(gnss, 3u);
  // Spot values from the CSV text (first data line).
  const ImunavRecord& r0 = bin.records[0];
  EXPECT_EQ(r0.adis_accel[0], -0.07566819915771485);
  EXPECT_EQ(r0.adis_temp, 29.899999618530273f);
  EXPECT_EQ(r0.adis_cnt, 50808u);
  EXPECT_EQ(r0.lsm_mag[1], -19.350000381469727f);
  EXPECT_EQ(r0.padding, kImunavPadding);
  // And the writer reproduces the logger's export byte for byte.
  EXPECT_TRUE(imunav_csv_text(bin) == read_file(kCsv));
}

TEST(ImunavLog, CsvWithRoundedValuesReadsToTheNearestFloat) {
  // A hand-edited export: float32 fields rounded to a few digits still give the same float32.
  const ImunavLog bin = read_imunav_bin(kBin);
  std::string text = read_file(kCsv);
  const std::string full = "29.899999618530273";
  const std::size_t at = text.find(full);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, full.size(), "29.9");
  const ImunavLog csv = parse_imunav_csv(text, "rounded.csv");
  ASSERT_EQ(csv.records.size(), bin.records.size());
  EXPECT_EQ(csv.records[0].adis_temp, bin.records[0].adis_temp);
  EXPECT_TRUE(same_imunav_record(csv.records[0], bin.records[0]));
}

TEST(ImunavLog, BinToCsvToReadGivesTheSameRecords) {
  const fs::path d = temp_dir("roundtrip");
  const ImunavLog bin = read_imunav_bin(kBin);
  write_imunav_csv(bin, (d / "out.csv").string());
  EXPECT_FALSE(fs::exists(d / "out.csv.tmp"));
  const ImunavLog back = read_imunav_csv((d / "out.csv").string());
  ASSERT_EQ(back.records.size(), bin.records.size());
  for (std::size_t i = 0; i < bin.records.size(); ++i)
    ASSERT_TRUE(same_imunav_record(back.records[i], bin.records[i])) << "record " << i;
  EXPECT_EQ(back.report.problems, 0u);
}

TEST(ImunavLog, DecodeSpeed) {
  const std::string bytes = read_file(kBin);
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t n = 0;
  for (int k = 0; k < 20; ++k) n += parse_imunav_bin(bytes, "x.BIN").records.size();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ speed    ] IMUnav .BIN decode: %.2f M records/s (%.0f MB/s)\n", n / s / 1e6, n * 160.0 / s / 1e6);
  EXPECT_GT(n / s, 1e5);  // generous: a Debug build on a slow machine
}

TEST(ImunavLog, RealRecordingToDataset) {
  const ImunavLog log = read_imunav_bin(kBin);
  ImunavConversion c;
  const Dataset ds = imunav_to_dataset(log, {}, &c);
  EXPECT_EQ(ds.imu.size(), 2308u);
  EXPECT_EQ(ds.mag.size(), 589u);
  EXPECT_EQ(ds.gnss.size(), 0u);  // its three GNSS blocks have fixType 0
  EXPECT_EQ(c.gnss_no_fix, 3u);
  EXPECT_TRUE(ds.info.start_utc.empty());
  // The counter jumps from 50818 to 50821 at record 11: one gap of two missing samples.
  EXPECT_EQ(c.gaps, 1u);
  EXPECT_EQ(c.missing_samples, 2u);
  EXPECT_EQ(c.largest_gap_record, 11u);
  EXPECT_EQ(c.largest_gap_from, 50818u);
  EXPECT_EQ(c.largest_gap_to, 50821u);
  EXPECT_EQ(c.wraps, 0u);
  EXPECT_DOUBLE_EQ(ds.imu.front().t, 50808 / 400.0);
  EXPECT_DOUBLE_EQ(ds.imu[10].t, 50818 / 400.0);
  EXPECT_DOUBLE_EQ(ds.imu[11].t, 50821 / 400.0);
  bool warned = false;
  for (const auto& w : ds.warnings) warned = warned || w.find("gap") != std::string::npos;
  EXPECT_TRUE(warned);
  EXPECT_NE(ds.info.time_origin.find("adisDataCNT / 400"), std::string::npos);
  // Sensor axes kept as recorded; the default rotation levels the device: z_body down.
  EXPECT_EQ(ds.imu[0].f_s[0], log.records[0].adis_accel[0]);
  const Eigen::Matrix3d& R = ds.info.R_body_sensor;
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(R.isApprox(rotation_from_rpy_deg(180, 0, 90), 1e-12));
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  for (int i = 0; i < 40; ++i) f += R * ds.imu[static_cast<std::size_t>(i)].f_s / 40.0;
  EXPECT_LT(f.z(), -9.0);
  EXPECT_LT(f.head<2>().norm(), 2.0);
  // Body x = sensor y, body y = sensor x.
  EXPECT_DOUBLE_EQ((R * ds.imu[0].f_s).x(), ds.imu[0].f_s.y());
  EXPECT_DOUBLE_EQ((R * ds.imu[0].f_s).y(), ds.imu[0].f_s.x());
}

TEST(ImunavLog, DatasetWrittenAndReadBackExactly) {
  const fs::path d = temp_dir("dataset");
  const Dataset ds = imunav_to_dataset(read_imunav_bin(kBin));
  write_dataset(ds, d.string());
  const Dataset back = read_dataset(d.string());
  ASSERT_EQ(back.imu.size(), ds.imu.size());
  for (std::size_t i = 0; i < ds.imu.size(); ++i) {
    ASSERT_EQ(back.imu[i].t, ds.imu[i].t);
    ASSERT_EQ(back.imu[i].f_s, ds.imu[i].f_s);
    ASSERT_EQ(back.imu[i].w_s, ds.imu[i].w_s);
  }
  ASSERT_EQ(back.mag.size(), ds.mag.size());
  EXPECT_EQ(back.mag.back().m_s, ds.mag.back().m_s);
  EXPECT_FALSE(fs::exists(d / "gnss.csv"));
  EXPECT_EQ(back.info.R_body_sensor, ds.info.R_body_sensor);
  EXPECT_EQ(back.info.time_origin, ds.info.time_origin);
  EXPECT_TRUE(back.warnings.empty()) << back.warnings.front();
}

TEST(ImunavLog, MpuImuOnRequest) {
  const ImunavLog log = read_imunav_bin(kBin);
  ImunavOptions opt;
  opt.imu = ImunavImu::mpu;
  const Dataset ds = imunav_to_dataset(log, opt);
  ASSERT_EQ(ds.imu.size(), 2308u);
  EXPECT_EQ(ds.imu[0].f_s[2], static_cast<double>(log.records[0].mpu_accel[2]));
  EXPECT_EQ(ds.imu[0].w_s[0], static_cast<double>(log.records[0].mpu_gyro[0]));
  EXPECT_NE(ds.info.description.find("MPU6050"), std::string::npos);
}

TEST(ImunavLog, CounterWrapAroundAndGapsFromASyntheticBin) {
  // 65533, 65534, 65535, 0, 1, (2, 3 missing) 4, 5, then 9 (3 missing): 2 gaps, 5 missing, 1 wrap.
  const std::uint32_t counts[] = {65533, 65534, 65535, 0, 1, 4, 5, 9};
  std::string bytes;
  for (std::uint32_t c : counts) bytes += encode(adis_record(c));
  const ImunavLog log = parse_imunav_bin(bytes, "wrap.BIN");
  ASSERT_EQ(log.records.size(), 8u);
  EXPECT_EQ(log.report.problems, 0u) << all_messages(log.report);
  ImunavConversion c;
  const Dataset ds = imunav_to_dataset(log, {}, &c);
  ASSERT_EQ(ds.imu.size(), 8u);
  const double expect[] = {65533, 65534, 65535, 65536, 65537, 65540, 65541, 65545};
  for (std::size_t i = 0; i < 8; ++i) EXPECT_DOUBLE_EQ(ds.imu[i].t, expect[i] / 400.0) << i;
  EXPECT_EQ(c.wraps, 1u);
  EXPECT_EQ(c.gaps, 2u);
  EXPECT_EQ(c.missing_samples, 5u);
  EXPECT_EQ(c.largest_gap, 3u);
  EXPECT_EQ(c.largest_gap_record, 7u);
  EXPECT_EQ(c.largest_gap_from, 5u);
  EXPECT_EQ(c.largest_gap_to, 9u);
  // The dataset is valid (strictly increasing time) and reads back.
  const fs::path d = temp_dir("wrap");
  write_dataset(ds, d.string());
  EXPECT_EQ(read_dataset(d.string()).imu.size(), 8u);
}

TEST(ImunavLog, RepeatedCounterIsDroppedAndReported) {
  std::string bytes = encode(adis_record(10)) + encode(adis_record(11)) + encode(adis_record(11)) + encode(adis_record(12));
  ImunavConversion c;
  const Dataset ds = imunav_to_dataset(parse_imunav_bin(bytes, "rep.BIN"), {}, &c);
  EXPECT_EQ(ds.imu.size(), 3u);
  EXPECT_EQ(c.repeated_counts, 1u);
  EXPECT_EQ(c.gaps, 0u);
}

TEST(ImunavLog, GnssOnlyFrom3dFixes) {
  std::string bytes;
  for (std::uint32_t k = 0; k < 10; ++k) {
    ImunavRecord r = adis_record(100 + k);
    if (k == 2) add_fix(r, 0);
    if (k == 4) add_fix(r, 2);
    if (k == 6) add_fix(r, 3);
    if (k == 8) add_fix(r, 4);
    if (k == 9) add_fix(r, 5);
    bytes += encode(r);
  }
  ImunavConversion c;
  const Dataset ds = imunav_to_dataset(parse_imunav_bin(bytes, "fix.BIN"), {}, &c);
  ASSERT_EQ(ds.gnss.size(), 2u);
  EXPECT_EQ(c.gnss_no_fix, 3u);
  const GnssSample& g = ds.gnss[0];
  EXPECT_DOUBLE_EQ(g.t, 106 / 400.0);
  EXPECT_EQ(g.lat_deg, static_cast<double>(49.2239342f));
  EXPECT_EQ(g.lon_deg, static_cast<double>(16.5884953f));
  EXPECT_DOUBLE_EQ(g.alt_m, 300.337);
  EXPECT_DOUBLE_EQ(g.h_acc_m, 2.563);
  EXPECT_DOUBLE_EQ(g.v_acc_m, 2.655);
  EXPECT_EQ(g.fix, 3);
  EXPECT_TRUE(g.v_ned.array().isNaN().all());
  EXPECT_EQ(ds.info.start_utc, "2024-05-21T14:53:45Z");
  EXPECT_DOUBLE_EQ(c.first_fix_t, 106 / 400.0);
  // The dataset with GNSS reads back exactly.
  const fs::path d = temp_dir("fix");
  write_dataset(ds, d.string());
  const Dataset back = read_dataset(d.string());
  ASSERT_EQ(back.gnss.size(), 2u);
  EXPECT_EQ(back.gnss[1].lat_deg, ds.gnss[1].lat_deg);
  EXPECT_EQ(back.gnss[1].fix, 3);
  EXPECT_EQ(back.info.start_utc, ds.info.start_utc);
}

TEST(ImunavBadInput, EmptyFileIsAnError) {
  EXPECT_THROW(parse_imunav_bin("", "empty.BIN"), InputError);
  EXPECT_THROW(parse_imunav_csv("", "empty.csv"), InputError);
  EXPECT_THROW(read_imunav_bin(kData + "/imunav/does-not-exist.BIN"), InputError);
}

TEST(ImunavBadInput, TruncatedLastRecord) {
  const std::string full = read_file(kBin);
  const std::string cut = full.substr(0, full.size() - 80);
  const ImunavLog log = parse_imunav_bin(cut, "cut.BIN");
  EXPECT_EQ(log.records.size(), 2307u);
  EXPECT_EQ(log.report.truncated_bytes, 80u);
  EXPECT_EQ(log.report.problems, 1u);
  EXPECT_TRUE(mentions(log.report, "cut.BIN: record 2307 (byte 369120)", "truncated")) << all_messages(log.report);
}

TEST(ImunavBadInput, RecordCutInHalfInTheMiddleIsSkippedAndFramingRecovered) {
  const std::string full = read_file(kBin);
  // Record 5 loses its second half: records 0-4 and 6.. are kept.
  const std::string cut = full.substr(0, 5 * 160 + 80) + full.substr(6 * 160);
  const ImunavLog log = parse_imunav_bin(cut, "half.BIN");
  const ImunavLog ref = parse_imunav_bin(full, "full.BIN");
  ASSERT_EQ(log.records.size(), 2307u);
  EXPECT_EQ(log.report.bad_records, 1u);
  EXPECT_EQ(log.report.garbage_bytes, 80u);
  EXPECT_TRUE(mentions(log.report, "record 5 (byte 800)", "field 'padding'")) << all_messages(log.report);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_TRUE(same_imunav_record(log.records[i], ref.records[i]));
  for (std::size_t i = 5; i < log.records.size(); ++i)
    ASSERT_TRUE(same_imunav_record(log.records[i], ref.records[i + 1])) << i;
  // The counter shows the lost record as a gap in the dataset.
  ImunavConversion c;
  imunav_to_dataset(log, {}, &c);
  EXPECT_EQ(c.gaps, 2u);  // the recording's own gap at record 11 and the lost record 5
  EXPECT_EQ(c.missing_samples, 3u);
}

TEST(ImunavBadInput, FlippedBytesAndAbsurdValuesRejectTheirBlockOnly) {
  std::string bytes = read_file(kBin).substr(0, 100 * 160);
  auto put_double = [&](std::size_t record, std::size_t offset, double v) {
    std::memcpy(&bytes[record * 160 + offset], &v, 8);
  };
  auto put_float = [&](std::size_t record, std::size_t offset, float v) { std::memcpy(&bytes[record * 160 + offset], &v, 4); };
  put_double(3, 0, NAN);                   // adisAccelX = NaN
  put_double(7, 32, 1e30);                 // adisGyroY absurd
  put_float(12, 60, 3.0e5f);               // lsmMagY absurd (record 12 has a mag block)
  bytes[20 * 160 + 52 + 2] = 0x7F;         // adisDataCNT above 65535 (flipped byte)
  bytes[30 * 160 + 156] = 0x00;            // padding broken: the record is dropped
  ImunavRecord gnss = adis_record(1);
  add_fix(gnss, 3, 400.0f);                // latitude of 400 degrees
  bytes += encode(gnss);
  const ImunavLog log = parse_imunav_bin(bytes, "flip.BIN");
  const ImunavReport& rep = log.report;
  EXPECT_EQ(log.records.size(), 100u);  // 101 records, one dropped for its framing
  EXPECT_EQ(rep.bad_records, 1u);
  EXPECT_EQ(rep.rejected_blocks[0], 3u);  // adis: NaN, gyro, counter
  EXPECT_EQ(rep.rejected_blocks[1], 1u);  // mag
  EXPECT_EQ(rep.rejected_blocks[3], 1u);  // gnss
  EXPECT_TRUE(mentions(rep, "flip.BIN: record 3 (byte 480): field 'adisAccelX'", "not a finite number")) << all_messages(rep);
  EXPECT_TRUE(mentions(rep, "record 7 (byte 1120): field 'adisGyroY'", "outside"));
  EXPECT_TRUE(mentions(rep, "record 12 (byte 1920): field 'lsmMagY'", "mag block rejected"));
  EXPECT_TRUE(mentions(rep, "record 20 (byte 3200): field 'adisDataCNT'", "16-bit"));
  EXPECT_TRUE(mentions(rep, "record 30 (byte 4800): field 'padding'"));
  EXPECT_TRUE(mentions(rep, "record 100 (byte 16000): field 'fLat'", "400"));
  // The other blocks of those records are kept.
  EXPECT_FALSE(log.records[3].has(ImunavBlock::adis));
  EXPECT_TRUE(log.records[3].has(ImunavBlock::mpu));
  EXPECT_FALSE(log.records[12].has(ImunavBlock::mag));
  EXPECT_TRUE(log.records[12].has(ImunavBlock::adis));
  EXPECT_TRUE(log.records.back().has(ImunavBlock::adis));
  EXPECT_FALSE(log.records.back().has(ImunavBlock::gnss));
  // Records without an ADIS block cannot be timed: counted, not silently lost.
  ImunavConversion c;
  const Dataset ds = imunav_to_dataset(log, {}, &c);
  EXPECT_EQ(c.untimed_records, 3u);
  EXPECT_EQ(ds.imu.size(), 97u);
}

TEST(ImunavBadInput, CsvLinesAndCellsWithErrors) {
  const std::string full = read_file(kCsv);
  std::vector<std::string> lines;
  for (std::size_t p = 0; p < full.size();) {
    const std::size_t e = full.find('\n', p);
    lines.push_back(full.substr(p, e - p));
    p = e + 1;
  }
  ASSERT_GT(lines.size(), 20u);
  auto cell_replace = [&](std::size_t line_index, std::size_t column, const std::string& v) {
    std::string& l = lines[line_index];
    std::size_t b = 0;
    for (std::size_t k = 0; k < column; ++k) b = l.find(',', b) + 1;
    const std::size_t e = l.find(',', b);
    l.replace(b, e - b, v);
  };
  cell_replace(1, 0, "abc");           // line 2: adisAccelX not a number -> adis block rejected
  cell_replace(5, 9, "");              // line 6: lsmMagY empty while X, Z given -> mag block rejected
  cell_replace(9, 3, "nan");           // line 10: adisGyroX NaN
  lines[14] += ",17";                  // line 15: 35 cells -> line skipped
  cell_replace(20, 7, "70000");        // line 21: counter beyond 16 bits
  cell_replace(22, 7, "12.5");         // line 23: counter not an integer
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  const ImunavLog log = parse_imunav_csv(text, "bad.csv");
  const ImunavReport& rep = log.report;
  EXPECT_EQ(log.records.size(), 2307u);
  EXPECT_EQ(rep.bad_records, 1u);
  EXPECT_EQ(rep.rejected_blocks[0], 4u);
  EXPECT_EQ(rep.rejected_blocks[1], 1u);
  EXPECT_TRUE(mentions(rep, "bad.csv:2: field 'adisAccelX'", "not a number")) << all_messages(rep);
  EXPECT_TRUE(mentions(rep, "bad.csv:6: field 'lsmMagY'", "empty cell"));
  EXPECT_TRUE(mentions(rep, "bad.csv:10: field 'adisGyroX'", "not a finite number"));
  EXPECT_TRUE(mentions(rep, "bad.csv:15", "found 35"));
  EXPECT_TRUE(mentions(rep, "bad.csv:21: field 'adisDataCNT'"));
  EXPECT_TRUE(mentions(rep, "bad.csv:23: field 'adisDataCNT'", "not an integer"));
  EXPECT_TRUE(log.records[0].has(ImunavBlock::mpu));
  EXPECT_FALSE(log.records[0].has(ImunavBlock::adis));
}

TEST(ImunavBadInput, CsvWithAnotherHeaderIsAnError) {
  try {
    parse_imunav_csv("t,ax,ay,az\n1,2,3,4\n", "other.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("other.csv:1: not an IMUnav logger CSV"), std::string::npos) << e.what();
  }
}

TEST(ImunavCli, DecodeBinToCsvAndDataset) {
  const fs::path d = temp_dir("cli");
  ASSERT_EQ(run_cli("decode \"" + kBin + "\" --out \"" + (d / "out.csv").string() + "\" --dataset \"" +
                        (d / "ds").string() + "\"",
                    d / "log.txt"),
            0)
      << read_file((d / "log.txt").string());
  EXPECT_TRUE(read_file((d / "out.csv").string()) == read_file(kCsv));
  const std::string log = read_file((d / "log.txt").string());
  EXPECT_NE(log.find("2308 records"), std::string::npos) << log;
  EXPECT_NE(log.find("1 gap(s), 2 missing"), std::string::npos) << log;
  const Dataset ds = read_dataset((d / "ds").string());
  EXPECT_EQ(ds.imu.size(), 2308u);
  EXPECT_EQ(ds.mag.size(), 589u);
  // The logger CSV decodes to the same dataset; --imu and --sensor-to-body-rpy are applied.
  ASSERT_EQ(run_cli("decode \"" + kCsv + "\" --dataset \"" + (d / "ds2").string() +
                        "\" --imu mpu --sensor-to-body-rpy=0,0,90",
                    d / "log2.txt"),
            0)
      << read_file((d / "log2.txt").string());
  const Dataset ds2 = read_dataset((d / "ds2").string());
  EXPECT_EQ(ds2.imu.size(), 2308u);
  EXPECT_TRUE(ds2.info.R_body_sensor.isApprox(rotation_from_rpy_deg(0, 0, 90), 1e-12));
  EXPECT_NE(ds2.info.description.find("MPU6050"), std::string::npos);
}

TEST(ImunavCli, WrongOrEmptyFilesAreClearErrors) {
  const fs::path d = temp_dir("cli_bad");
  write_bytes(d / "empty.BIN", "");
  write_bytes(d / "text.dat", "hello, world\n");
  EXPECT_EQ(run_cli("decode \"" + (d / "empty.BIN").string() + "\" --out x.csv", d / "a.txt"), 3);  // bad input
  EXPECT_NE(read_file((d / "a.txt").string()).find("empty.BIN: file is empty"), std::string::npos)
      << read_file((d / "a.txt").string());
  EXPECT_EQ(run_cli("decode \"" + (d / "text.dat").string() + "\"", d / "b.txt"), 3);
  EXPECT_NE(read_file((d / "b.txt").string()).find("not a known device log"), std::string::npos);
  EXPECT_EQ(run_cli("decode \"" + kBin + "\" --dataset \"" + (d / "x").string() + "\" --sensor-to-body-rpy 1,2",
                    d / "c.txt"),
            2);  // usage
  EXPECT_NE(read_file((d / "c.txt").string()).find("--sensor-to-body-rpy"), std::string::npos);
}

TEST(ImunavCli, FuseTakesABinDirectly) {
  const fs::path d = temp_dir("cli_fuse");
  ASSERT_EQ(run_cli("fuse \"" + kBin + "\" --out \"" + (d / "out").string() + "\" -q", d / "log.txt"), 0)
      << read_file((d / "log.txt").string());
  EXPECT_TRUE(fs::exists(d / "out" / "trajectory.csv"));
  EXPECT_TRUE(fs::exists(d / "out" / "summary.json"));
  EXPECT_NE(read_file((d / "out" / "summary.json").string()).find("IMUDATA-ctverecRychlaChuze.BIN"), std::string::npos);
}
