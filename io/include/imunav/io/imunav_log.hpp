// IMUnav logger recordings (Brno University of Technology, 2024): the raw .BIN and the logger's
// CSV export, read into one in-memory form; the CSV written back; a conversion to a contract Dataset.
//
// The .BIN is a sequence of 160-byte little-endian records, no header, one per ADIS16505 sample
// (400 Hz). Byte offsets within a record (the record layout documented with the IMUnav thesis recordings; samples in tests/data/imunav):
//   block adis    0-47  adisAccelX..Z (m/s^2), adisGyroX..Z (rad/s)     6 x float64
//                48-51  adisTemp (deg C)                                  float32
//                52-55  adisDataCNT (sample counter, 16-bit range)        uint32
//   block mag    56-67  lsmMagX..Z (uT, uncalibrated; LSM303AGR)          3 x float32
//   block mpu    68-95  mpuAccelX..Z, mpuGyroX..Z, mpuTemp (MPU6050)      7 x float32
//   block gnss   96-123 year, month, day, hour, min, sec, fixType (NAV-PVT) 7 x uint32
//               124-131 fLon, fLat (deg)                                  2 x float32
//               132-139 height (above the ellipsoid), hMSL (mm)           2 x int32
//               140-147 hAcc, vAcc (mm)                                   2 x uint32
//               148-155 gSpeed (mm/s), headMot (1e-5 deg)                 2 x int32
//   block pad   156-159 padding, always 0xA5A5A5A5 (used to check and recover the framing)  uint32
// A block whose bytes are all zero means "no new sample in this record". The CSV export has the
// field names as its header, in this order, and empty cells for absent blocks.
//
// Problems never stop a read: a record whose framing is wrong (padding word not 0xA5A5A5A5) is
// dropped and the reader resynchronises on the next padding word; a truncated last record is
// dropped; a block with a non-finite or absurd value (|accel| > 2000 m/s^2, |gyro| > 100 rad/s,
// |mag| > 10000 uT, latitude outside +-90, a counter above 65535, a month of 13, ...) is removed from
// its record (the rest of the record is kept). Each is counted and described in the report.
// InputError only at the file edges: a file that cannot be read, an empty file, a CSV whose header
// is not the logger's.
#pragma once

#include <imunav/base/dataset.hpp>
#include <imunav/io/decode_report.hpp>

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace imunav::io {

constexpr std::size_t kImunavRecordSize = 160;
constexpr std::uint32_t kImunavPadding = 0xA5A5A5A5u;
constexpr double kImunavCounterRateHz = 400.0;

enum class ImunavBlock : int { adis = 0, mag = 1, mpu = 2, gnss = 3, pad = 4 };
constexpr std::size_t kImunavBlocks = 5;
const char* imunav_block_name(ImunavBlock b);  // "adis", "mag", "mpu", "gnss", "pad"

struct ImunavRecord {
  // adis: ADIS16505-2
  double adis_accel[3] = {0, 0, 0};  // adisAccelX..Z, m/s^2 (specific force)
  double adis_gyro[3] = {0, 0, 0};   // adisGyroX..Z, rad/s
  float adis_temp = 0;               // adisTemp, deg C
  std::uint32_t adis_cnt = 0;        // adisDataCNT, 0..65535, +1 per sample at 400 Hz
  // mag: LSM303AGR
  float lsm_mag[3] = {0, 0, 0};      // lsmMagX..Z, uT
  // mpu: MPU6050
  float mpu_accel[3] = {0, 0, 0};    // mpuAccelX..Z, m/s^2
  float mpu_gyro[3] = {0, 0, 0};     // mpuGyroX..Z, rad/s
  float mpu_temp = 0;                // mpuTemp, deg C
  // gnss: u-blox NEO-M8U NAV-PVT excerpt
  std::uint32_t year = 0, month = 0, day = 0, hour = 0, min = 0, sec = 0;  // UTC
  std::uint32_t fix_type = 0;        // fixType: 0 none, 1 DR only, 2 2D, 3 3D, 4 GNSS+DR, 5 time only
  float lon = 0, lat = 0;            // fLon, fLat, degrees
  std::int32_t height = 0, h_msl = 0;  // mm above the ellipsoid / mean sea level
  std::uint32_t h_acc = 0, v_acc = 0;  // mm
  std::int32_t g_speed = 0;          // mm/s
  std::int32_t head_mot = 0;         // 1e-5 deg
  // pad
  std::uint32_t padding = 0;         // 0xA5A5A5A5 in every .BIN record

  // Which blocks hold a sample (and passed validation).
  std::array<bool, kImunavBlocks> present{};
  bool has(ImunavBlock b) const { return present[static_cast<std::size_t>(b)]; }

  // Where the record came from: record index in the .BIN (0-based, counted in 160-byte steps from
  // the start of the file) or line number in the .csv (1-based). Not part of the record's value.
  std::size_t source = 0;
};

// Calls f(name, block, field) for every field in record / CSV column order (34 fields); `field` is
// a reference to the member (double, float, std::uint32_t or std::int32_t).
template <class Record, class F>
void for_each_imunav_field(Record& r, F&& f) {
  using B = ImunavBlock;
  f("adisAccelX", B::adis, r.adis_accel[0]);
  f("adisAccelY", B::adis, r.adis_accel[1]);
  f("adisAccelZ", B::adis, r.adis_accel[2]);
  f("adisGyroX", B::adis, r.adis_gyro[0]);
  f("adisGyroY", B::adis, r.adis_gyro[1]);
  f("adisGyroZ", B::adis, r.adis_gyro[2]);
  f("adisTemp", B::adis, r.adis_temp);
  f("adisDataCNT", B::adis, r.adis_cnt);
  f("lsmMagX", B::mag, r.lsm_mag[0]);
  f("lsmMagY", B::mag, r.lsm_mag[1]);
  f("lsmMagZ", B::mag, r.lsm_mag[2]);
  f("mpuAccelX", B::mpu, r.mpu_accel[0]);
  f("mpuAccelY", B::mpu, r.mpu_accel[1]);
  f("mpuAccelZ", B::mpu, r.mpu_accel[2]);
  f("mpuGyroX", B::mpu, r.mpu_gyro[0]);
  f("mpuGyroY", B::mpu, r.mpu_gyro[1]);
  f("mpuGyroZ", B::mpu, r.mpu_gyro[2]);
  f("mpuTemp", B::mpu, r.mpu_temp);
  f("year", B::gnss, r.year);
  f("month", B::gnss, r.month);
  f("day", B::gnss, r.day);
  f("hour", B::gnss, r.hour);
  f("min", B::gnss, r.min);
  f("sec", B::gnss, r.sec);
  f("fixType", B::gnss, r.fix_type);
  f("fLon", B::gnss, r.lon);
  f("fLat", B::gnss, r.lat);
  f("height", B::gnss, r.height);
  f("hMSL", B::gnss, r.h_msl);
  f("hAcc", B::gnss, r.h_acc);
  f("vAcc", B::gnss, r.v_acc);
  f("gSpeed", B::gnss, r.g_speed);
  f("headMot", B::gnss, r.head_mot);
  f("padding", B::pad, r.padding);
}

// The CSV header names, in order.
const std::vector<std::string>& imunav_csv_columns();

// True if the two records hold the same blocks with the same values (bitwise; `source` ignored).
bool same_imunav_record(const ImunavRecord& a, const ImunavRecord& b);

struct ImunavReport : DecodeReport {
  std::size_t records = 0;        // records kept
  std::size_t bad_records = 0;    // dropped whole: bad framing (.BIN) or a malformed line (.csv)
  std::array<std::size_t, kImunavBlocks> rejected_blocks{};  // blocks removed for bad values, by block
  std::size_t garbage_bytes = 0;  // .BIN: bytes skipped to find the framing again (incl. dropped records)
  std::size_t truncated_bytes = 0;  // .BIN: bytes of an incomplete last record
  std::size_t rejected_total() const;
};

struct ImunavLog {
  std::string path;  // as given (used in messages and as the dataset name)
  std::vector<ImunavRecord> records;
  ImunavReport report;
};

// The .BIN from memory (`name` is used in messages) or from a file.
ImunavLog parse_imunav_bin(std::string_view bytes, const std::string& name);
ImunavLog read_imunav_bin(const std::string& path);

// The logger's CSV export from memory or from a file. The header must be the logger's (the 34
// names of imunav_csv_columns() in order). A block's cells are all empty (absent) or all given;
// integer fields must be integers in range; float32 fields are rounded to float32.
ImunavLog parse_imunav_csv(std::string_view text, const std::string& name);
ImunavLog read_imunav_csv(const std::string& path);

// The logger's CSV layout: header, one row per record, empty cells for absent blocks, "\n" line
// ends. Numbers are written as Python's repr() writes them (the logger's exporter is Python):
// shortest round-trip digits of the double value, float32 fields widened to double first
// (30.30000114440918), integers as integers. For the .BIN the output is byte-identical to the
// logger's own export.
std::string imunav_csv_text(const ImunavLog& log);
// Writes imunav_csv_text() to `path` atomically (temporary file + rename).
void write_imunav_csv(const ImunavLog& log, const std::string& path);

// Python repr() of a double: "30.0", "0.0001", "1e-05", "1.5e+16", "nan", "-inf".
std::string python_repr(double v);

// Content sniffing for the CLI: the first record's padding word, or the CSV header.
bool looks_like_imunav_bin(std::string_view head);
bool looks_like_imunav_csv(std::string_view head);

// ---------------------------------------------------------------------------------------------
// Conversion to a contract dataset.

enum class ImunavImu { adis, mpu };

// Default sensor -> FRD body rotation: x_body = y_sensor (forward), y_body = x_sensor (right),
// z_body = -z_sensor (down); det +1; the same as rotation_from_rpy_deg(180, 0, 90).
// Evidence (the five hand-carried walks of the thesis data): at rest the sensor reads about
// (-0.08, 0.01, +9.83) m/s^2, i.e. (0.01, -0.08, -9.83) in FRD after the rotation; while turning,
// the low-passed sensor x acceleration follows -wz * v (correlation -0.38 .. -0.81 with the z rate
// over the four rectangle walks): the centripetal acceleration of a walker moving along +y with
// +x to its right. So +y is forward and +x right, as the logger's "ENU" naming suggests.
Eigen::Matrix3d imunav_default_R_body_sensor();

struct ImunavOptions {
  ImunavImu imu = ImunavImu::adis;  // IMU samples from the ADIS16505 (default) or the MPU6050 block
  Eigen::Matrix3d R_body_sensor = imunav_default_R_body_sensor();  // v_body = R * v_sensor
};

// What the conversion did with the records (nothing dropped without a count).
struct ImunavConversion {
  std::size_t imu_samples = 0, mag_samples = 0, gnss_fixes = 0;
  std::size_t gnss_no_fix = 0;       // GNSS blocks with fixType not 3 or 4 (not 3D fixes): not used
  std::size_t untimed_records = 0;   // records without an ADIS block (no counter): all their blocks dropped
  std::size_t repeated_counts = 0;   // records whose counter equals the previous one: dropped
  std::size_t no_imu_block = 0;      // timed records without the chosen IMU block (--imu mpu)
  std::size_t wraps = 0;             // 65535 -> 0 wrap-arounds of adisDataCNT
  std::size_t gaps = 0;              // places where counts are missing
  std::uint64_t missing_samples = 0; // counts missing in total
  std::uint64_t largest_gap = 0;     // most counts missing at one place
  std::size_t largest_gap_record = 0;  // source (record / line) of the record after the largest gap
  std::uint32_t largest_gap_from = 0, largest_gap_to = 0;  // counter values around it
  double largest_gap_t = 0;            // time of the record after it
  double t_first = 0, t_last = 0;
  std::string first_fix_utc;           // ISO 8601 UTC of the first 3D fix, empty if none
  double first_fix_t = 0;
};

// The dataset of a recording. Time: t = (adisDataCNT of the first record + counts since then,
// with 16-bit wrap-arounds unwrapped) / 400 Hz, so t is the device's own ADIS sample clock (not
// UTC; info.time_origin says so). IMU from the chosen block; magnetometer from the LSM303AGR block;
// GNSS from blocks with fixType 3 or 4 (3D fix): lat/lon = fLat/fLon, alt = height / 1000,
// h_acc/v_acc = hAcc/vAcc / 1000, fix = 3, no velocity (the record has gSpeed and headMot but no
// vertical speed, and the contract takes vn,ve,vd only together). The time of a fix is its
// record's time (GNSS blocks come about every 800th record). info.start_utc from the first 3D fix.
// Gaps of the counter are reported in `conv` and in Dataset::warnings, never filled in.
Dataset imunav_to_dataset(const ImunavLog& log, const ImunavOptions& options = {},
                          ImunavConversion* conv = nullptr);

}  // namespace imunav::io
