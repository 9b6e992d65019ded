// IMUnav logger records (imunav_log.hpp): block names, the CSV column names, comparing records,
// and the value checks both readers apply (imunav_bin.cpp, imunav_csv.cpp); the conversion to a
// dataset is imunav_dataset.cpp.
#include <imunav/io/imunav_log.hpp>

#include "imunav_records.hpp"

#include <cmath>
#include <cstring>
#include <type_traits>

namespace imunav::io {
namespace {

constexpr double kMaxAccel = 2000.0;   // m/s^2 (ADIS16505-2: +-8 g; MPU6050: +-16 g)
constexpr double kMaxGyro = 100.0;     // rad/s (ADIS16505-2: +-500 deg/s; MPU6050: +-2000 deg/s)
constexpr double kMaxMag = 10000.0;    // uT (LSM303AGR: +-4915 uT)
constexpr double kMinTemp = -80.0, kMaxTemp = 150.0;

std::string num(double v) { return python_repr(v); }

}  // namespace

namespace detail {

void validate(ImunavRecord& r, const std::string& where, ImunavReport& rep) {
  auto reject = [&](ImunavBlock b, const char* field, const std::string& why) {
    r.present[idx(b)] = false;
    ++rep.rejected_blocks[idx(b)];
    rep.add(where + ": field '" + field + "': " + why + "; " + imunav_block_name(b) + " block rejected");
  };
  auto finite = [&](ImunavBlock b, const char* name, double v) {
    if (std::isfinite(v)) return true;
    reject(b, name, "not a finite number (" + num(v) + ")");
    return false;
  };
  auto bounded = [&](ImunavBlock b, const char* name, double v, double lo, double hi, const char* unit) {
    if (!finite(b, name, v)) return false;
    if (v >= lo && v <= hi) return true;
    reject(b, name, num(v) + " " + unit + " is outside [" + num(lo) + ", " + num(hi) + "]");
    return false;
  };
  static const char* kAdisAccel[3] = {"adisAccelX", "adisAccelY", "adisAccelZ"};
  static const char* kAdisGyro[3] = {"adisGyroX", "adisGyroY", "adisGyroZ"};
  static const char* kMag[3] = {"lsmMagX", "lsmMagY", "lsmMagZ"};
  static const char* kMpuAccel[3] = {"mpuAccelX", "mpuAccelY", "mpuAccelZ"};
  static const char* kMpuGyro[3] = {"mpuGyroX", "mpuGyroY", "mpuGyroZ"};
  using B = ImunavBlock;
  if (r.has(B::adis)) {
    bool ok = true;
    for (int k = 0; k < 3 && ok; ++k) ok = bounded(B::adis, kAdisAccel[k], r.adis_accel[k], -kMaxAccel, kMaxAccel, "m/s^2");
    for (int k = 0; k < 3 && ok; ++k) ok = bounded(B::adis, kAdisGyro[k], r.adis_gyro[k], -kMaxGyro, kMaxGyro, "rad/s");
    if (ok) ok = bounded(B::adis, "adisTemp", r.adis_temp, kMinTemp, kMaxTemp, "deg C");
    if (ok && r.adis_cnt > 65535u)
      reject(B::adis, "adisDataCNT", std::to_string(r.adis_cnt) + " is outside the counter's 16-bit range 0..65535");
  }
  if (r.has(B::mag)) {
    bool ok = true;
    for (int k = 0; k < 3 && ok; ++k) ok = bounded(B::mag, kMag[k], r.lsm_mag[k], -kMaxMag, kMaxMag, "uT");
  }
  if (r.has(B::mpu)) {
    bool ok = true;
    for (int k = 0; k < 3 && ok; ++k) ok = bounded(B::mpu, kMpuAccel[k], r.mpu_accel[k], -kMaxAccel, kMaxAccel, "m/s^2");
    for (int k = 0; k < 3 && ok; ++k) ok = bounded(B::mpu, kMpuGyro[k], r.mpu_gyro[k], -kMaxGyro, kMaxGyro, "rad/s");
    if (ok) bounded(B::mpu, "mpuTemp", r.mpu_temp, kMinTemp, kMaxTemp, "deg C");
  }
  if (r.has(B::gnss)) {
    struct Range {
      const char* name;
      std::uint32_t value, lo, hi;
    };
    const Range ranges[] = {{"year", r.year, 1980, 2200}, {"month", r.month, 1, 12}, {"day", r.day, 1, 31},
                            {"hour", r.hour, 0, 23},      {"min", r.min, 0, 59},     {"sec", r.sec, 0, 60},
                            {"fixType", r.fix_type, 0, 5}};
    bool ok = true;
    for (const Range& x : ranges)
      if (ok && (x.value < x.lo || x.value > x.hi)) {
        reject(B::gnss, x.name,
               std::to_string(x.value) + " is outside " + std::to_string(x.lo) + ".." + std::to_string(x.hi));
        ok = false;
      }
    if (ok) ok = bounded(B::gnss, "fLat", r.lat, -90, 90, "deg");
    if (ok) ok = bounded(B::gnss, "fLon", r.lon, -180, 180, "deg");
    if (ok) ok = bounded(B::gnss, "height", r.height, -1e7, 1e8, "mm");  // -10 km .. 100 km
    if (ok) bounded(B::gnss, "hMSL", r.h_msl, -1e7, 1e8, "mm");
  }
}

void clear_absent(ImunavRecord& r) {
  for_each_imunav_field(r, [&](const char*, ImunavBlock blk, auto& field) {
    if (!r.has(blk)) field = 0;
  });
}

}  // namespace detail

using detail::idx;

const char* imunav_block_name(ImunavBlock b) {
  static const char* kNames[kImunavBlocks] = {"adis", "mag", "mpu", "gnss", "pad"};
  return kNames[idx(b)];
}

const std::vector<std::string>& imunav_csv_columns() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    ImunavRecord r;
    for_each_imunav_field(r, [&](const char* name, ImunavBlock, auto&) { n.emplace_back(name); });
    return n;
  }();
  return names;
}

std::size_t ImunavReport::rejected_total() const {
  std::size_t n = 0;
  for (std::size_t k : rejected_blocks) n += k;
  return n;
}

bool same_imunav_record(const ImunavRecord& a, const ImunavRecord& b) {
  if (a.present != b.present) return false;
  bool same = true;
  // Walk both records in step: collect a's fields, compare with b's.
  std::vector<std::pair<const void*, std::size_t>> fa;
  for_each_imunav_field(a, [&](const char*, ImunavBlock blk, const auto& f) {
    if (a.has(blk)) fa.emplace_back(&f, sizeof f);
  });
  std::size_t i = 0;
  for_each_imunav_field(b, [&](const char*, ImunavBlock blk, const auto& f) {
    if (!b.has(blk)) return;
    if (std::memcmp(fa[i].first, &f, sizeof f) != 0) same = false;
    ++i;
  });
  return same;
}

}  // namespace imunav::io
