// IMUnav logger .BIN / .csv: see imunav_log.hpp for the record layout (byte offsets).
#include <imunav/io/imunav_log.hpp>

#include <imunav/io/csv.hpp>
#include <imunav/io/dataset_reader.hpp>
#include <imunav/io/dataset_writer.hpp>
#include <imunav/base/error.hpp>
#include <imunav/io/large_buffer.hpp>

#include "bytes.hpp"

#include <fast_float/fast_float.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <type_traits>

namespace imunav::io {
namespace {

// Byte ranges of the blocks within a record: [begin, end).
constexpr std::size_t kBlockBegin[kImunavBlocks] = {0, 56, 68, 96, 156};
constexpr std::size_t kBlockEnd[kImunavBlocks] = {56, 68, 96, 156, 160};
constexpr std::size_t kPaddingOffset = 156;

constexpr double kMaxAccel = 2000.0;   // m/s^2 (ADIS16505-2: +-8 g; MPU6050: +-16 g)
constexpr double kMaxGyro = 100.0;     // rad/s (ADIS16505-2: +-500 deg/s; MPU6050: +-2000 deg/s)
constexpr double kMaxMag = 10000.0;    // uT (LSM303AGR: +-4915 uT)
constexpr double kMinTemp = -80.0, kMaxTemp = 150.0;

std::size_t idx(ImunavBlock b) { return static_cast<std::size_t>(b); }

std::string where_bin(const std::string& name, std::size_t record, std::size_t offset) {
  return name + ": record " + std::to_string(record) + " (byte " + std::to_string(offset) + ")";
}
std::string where_csv(const std::string& name, std::size_t line) { return name + ":" + std::to_string(line); }

std::string num(double v) { return python_repr(v); }

// Checks the present blocks of `r`; a block with a bad value is removed and reported.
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

// Fields of absent (or rejected) blocks are zero, as in the .BIN.
void clear_absent(ImunavRecord& r) {
  for_each_imunav_field(r, [&](const char*, ImunavBlock blk, auto& field) {
    if (!r.has(blk)) field = 0;
  });
}

// Decodes one 160-byte record at p.
ImunavRecord decode_record(const unsigned char* p) {
  ImunavRecord r;
  std::size_t off = 0;
  for_each_imunav_field(r, [&](const char*, ImunavBlock, auto& field) {
    using T = std::remove_reference_t<decltype(field)>;
    field = detail::load_le<T>(p + off);
    off += sizeof(T);
  });
  for (std::size_t b = 0; b < kImunavBlocks; ++b) {
    bool any = false;
    for (std::size_t i = kBlockBegin[b]; i < kBlockEnd[b] && !any; ++i) any = p[i] != 0;
    r.present[b] = any;
  }
  return r;
}

bool padding_at(const unsigned char* p, std::size_t size, std::size_t start) {
  return start + kImunavRecordSize <= size && detail::load_le<std::uint32_t>(p + start + kPaddingOffset) == kImunavPadding;
}

// The next record start > from whose padding word is right and whose successor is also framed
// (or which ends the data); size if there is none.
std::size_t resync(const unsigned char* p, std::size_t size, std::size_t from) {
  for (std::size_t s = from + 1; s + kImunavRecordSize <= size; ++s) {
    if (!padding_at(p, size, s)) continue;
    const std::size_t next = s + kImunavRecordSize;
    if (next + kImunavRecordSize > size || padding_at(p, size, next)) return s;
  }
  return size;
}

// --- CSV -----------------------------------------------------------------------------------------

inline bool is_space(char c) { return c == ' ' || c == '\t'; }

// A cell's text for a message: at most 40 characters, non-printable bytes as '?'.
std::string shown(const char* b, const char* e) {
  std::string s(b, std::min<std::size_t>(static_cast<std::size_t>(e - b), 40));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7F) c = '?';
  return e - b > 40 ? s + "..." : s;
}

// Parses one non-empty, trimmed cell into `field`; returns an error text or "".
template <class T>
std::string parse_cell(const char* b, const char* e, T& field) {
  if constexpr (std::is_integral_v<T>) {
    long long v = 0;
    const char* s = (b < e && *b == '+') ? b + 1 : b;
    const auto res = std::from_chars(s, e, v);
    if (res.ec != std::errc() || res.ptr != e) return "not an integer: '" + shown(b, e) + "'";
    if (v < static_cast<long long>(std::numeric_limits<T>::min()) ||
        v > static_cast<long long>(std::numeric_limits<T>::max()))
      return shown(b, e) + " is out of range for a " + (std::is_signed_v<T> ? "32-bit signed" : "32-bit unsigned") +
             " integer";
    field = static_cast<T>(v);
  } else {
    double v = 0;
    const char* s = (b < e && *b == '+') ? b + 1 : b;
    const auto res = fast_float::from_chars(s, e, v);
    if (res.ec != std::errc() || res.ptr != e || s == e) return "not a number: '" + shown(b, e) + "'";
    if constexpr (std::is_same_v<T, float>) {
      if (std::isfinite(v) && std::fabs(v) > static_cast<double>(std::numeric_limits<float>::max()))
        return shown(b, e) + " is out of the float32 range";
    }
    field = static_cast<T>(v);
  }
  return "";
}

constexpr std::size_t kColumns = 34;

}  // namespace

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

ImunavLog parse_imunav_bin(std::string_view bytes, const std::string& name) {
  ImunavLog log;
  log.path = name;
  if (bytes.empty()) throw InputError(name, 0, "", "file is empty (an IMUnav .BIN holds 160-byte records)", FieldKind::none);
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t size = bytes.size();
  ImunavReport& rep = log.report;
  reserve_large(log.records, size / kImunavRecordSize);
  std::size_t pos = 0;
  while (pos < size) {
    const std::size_t index = pos / kImunavRecordSize;
    if (pos + kImunavRecordSize > size) {
      rep.truncated_bytes = size - pos;
      rep.add(where_bin(name, index, pos) + ": truncated last record: " + std::to_string(size - pos) + " of " +
              std::to_string(kImunavRecordSize) + " bytes; dropped");
      break;
    }
    if (!padding_at(p, size, pos)) {
      const std::size_t next = resync(p, size, pos);
      ++rep.bad_records;
      rep.garbage_bytes += next - pos;
      rep.add(where_bin(name, index, pos) + ": field 'padding': " +
              "not 0xA5A5A5A5 (the record framing is broken); skipped " + std::to_string(next - pos) +
              " bytes to the next well-framed record" + (next < size ? " at byte " + std::to_string(next) : " (none)"));
      pos = next;
      continue;
    }
    ImunavRecord r = decode_record(p + pos);
    r.source = index;
    validate(r, where_bin(name, index, pos), rep);
    clear_absent(r);
    log.records.push_back(r);
    pos += kImunavRecordSize;
  }
  rep.records = log.records.size();
  return log;
}

ImunavLog read_imunav_bin(const std::string& path) { return parse_imunav_bin(read_file(path), path); }

ImunavLog parse_imunav_csv(std::string_view text, const std::string& name) {
  ImunavLog log;
  log.path = name;
  ImunavReport& rep = log.report;
  const char* p = text.data();
  const char* const end = p + text.size();
  if (text.size() >= 3 && std::memcmp(p, "\xEF\xBB\xBF", 3) == 0) p += 3;
  if (p == end) throw InputError(name, 0, "", "file is empty (the IMUnav logger CSV starts with its header row)", FieldKind::none);

  auto next_line = [&](const char*& b, const char*& e) {
    b = p;
    const void* nl = std::memchr(p, '\n', static_cast<std::size_t>(end - p));
    e = nl ? static_cast<const char*>(nl) : end;
    p = nl ? e + 1 : end;
    if (e > b && e[-1] == '\r') --e;
  };
  // Header.
  {
    const char *b, *e;
    next_line(b, e);
    const auto& cols = imunav_csv_columns();
    std::size_t k = 0;
    for (const char* c = b;; ++k) {
      const char* ce = static_cast<const char*>(std::memchr(c, ',', static_cast<std::size_t>(e - c)));
      if (!ce) ce = e;
      std::string_view cell(c, static_cast<std::size_t>(ce - c));
      while (!cell.empty() && is_space(cell.front())) cell.remove_prefix(1);
      while (!cell.empty() && is_space(cell.back())) cell.remove_suffix(1);
      if (k >= cols.size() || cell != cols[k])
        throw InputError(name, 1, "",
                         "not an IMUnav logger CSV: header column " + std::to_string(k + 1) + " is '" +
                             shown(cell.data(), cell.data() + cell.size()) + "', expected " +
                             (k < cols.size() ? "'" + cols[k] + "'" : "the end of the line") +
                             " (the header is adisAccelX,adisAccelY,...,headMot,padding)",
                         FieldKind::none);
      if (ce == e) break;
      c = ce + 1;
    }
    if (k + 1 != cols.size())
      throw InputError(name, 1, "",
                       "not an IMUnav logger CSV: the header has " + std::to_string(k + 1) + " of the " +
                           std::to_string(cols.size()) + " columns",
                       FieldKind::none);
  }

  const auto& cols = imunav_csv_columns();
  std::size_t lineno = 1;
  const char* cell_b[kColumns];
  const char* cell_e[kColumns];
  while (p < end) {
    ++lineno;
    const char *b, *e;
    next_line(b, e);
    const char* tb = b;
    while (tb < e && is_space(*tb)) ++tb;
    if (tb == e) continue;  // blank line
    std::size_t n = 0;
    for (const char* c = b;;) {
      const char* ce = static_cast<const char*>(std::memchr(c, ',', static_cast<std::size_t>(e - c)));
      if (!ce) ce = e;
      if (n < kColumns) {
        const char* x = c;
        const char* y = ce;
        while (x < y && is_space(*x)) ++x;
        while (y > x && is_space(y[-1])) --y;
        cell_b[n] = x;
        cell_e[n] = y;
      }
      ++n;
      if (ce == e) break;
      c = ce + 1;
    }
    if (n != kColumns) {
      ++rep.bad_records;
      rep.add(where_csv(name, lineno) + ": expected " + std::to_string(kColumns) + " cells as in the header, found " +
              std::to_string(n) + "; line skipped");
      continue;
    }
    ImunavRecord r;
    r.source = lineno;
    // Presence: any non-empty cell; then every cell of the block must be given and parse.
    std::size_t k = 0;
    for_each_imunav_field(r, [&](const char*, ImunavBlock blk, auto&) {
      if (cell_b[k] != cell_e[k]) r.present[idx(blk)] = true;
      ++k;
    });
    std::array<bool, kImunavBlocks> bad{};
    k = 0;
    for_each_imunav_field(r, [&](const char*, ImunavBlock blk, auto& field) {
      const std::size_t c = k++;
      if (!r.has(blk) || bad[idx(blk)]) return;
      std::string err = cell_b[c] == cell_e[c]
                            ? std::string("empty cell while other cells of the ") + imunav_block_name(blk) +
                                  " block have values"
                            : parse_cell(cell_b[c], cell_e[c], field);
      if (!err.empty()) {
        bad[idx(blk)] = true;
        ++rep.rejected_blocks[idx(blk)];
        rep.add(where_csv(name, lineno) + ": field '" + cols[c] + "': " + err + "; " + imunav_block_name(blk) +
                " block rejected");
      }
    });
    for (std::size_t bl = 0; bl < kImunavBlocks; ++bl)
      if (bad[bl]) r.present[bl] = false;
    validate(r, where_csv(name, lineno), rep);
    clear_absent(r);
    log.records.push_back(r);
  }
  rep.records = log.records.size();
  return log;
}

ImunavLog read_imunav_csv(const std::string& path) { return parse_imunav_csv(read_file(path), path); }

std::string python_repr(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v < 0 ? "-inf" : "inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific);  // shortest round trip
  // buf: [-]d[.ddd]e(+|-)xx
  const char* s = buf;
  std::string out;
  if (*s == '-') {
    out += '-';
    ++s;
  }
  std::string digits;
  const char* c = s;
  for (; c < r.ptr && *c != 'e'; ++c)
    if (*c != '.') digits += *c;
  int exp10 = 0;
  std::from_chars(c + 1 + (c[1] == '+' ? 1 : 0), r.ptr, exp10);
  const int decpt = exp10 + 1;  // value = 0.DIGITS * 10^decpt
  const int nd = static_cast<int>(digits.size());
  if (decpt > -4 && decpt <= 16) {  // Python's repr: fixed notation for 1e-4 <= |v| < 1e16
    if (decpt <= 0) {
      out += "0.";
      out.append(static_cast<std::size_t>(-decpt), '0');
      out += digits;
    } else if (decpt >= nd) {
      out += digits;
      out.append(static_cast<std::size_t>(decpt - nd), '0');
      out += ".0";
    } else {
      out += digits.substr(0, static_cast<std::size_t>(decpt));
      out += '.';
      out += digits.substr(static_cast<std::size_t>(decpt));
    }
  } else {
    out += digits[0];
    if (nd > 1) {
      out += '.';
      out += digits.substr(1);
    }
    char e[16];
    std::snprintf(e, sizeof e, "e%c%02d", exp10 < 0 ? '-' : '+', exp10 < 0 ? -exp10 : exp10);
    out += e;
  }
  return out;
}

std::string imunav_csv_text(const ImunavLog& log) {
  std::string out;
  out.reserve((log.records.size() + 1) * 320);
  for (const auto& c : imunav_csv_columns()) out += (out.empty() ? "" : ",") + c;
  out += '\n';
  for (const ImunavRecord& r : log.records) {
    bool first = true;
    for_each_imunav_field(r, [&](const char*, ImunavBlock blk, const auto& field) {
      if (!first) out += ',';
      first = false;
      if (!r.has(blk)) return;
      using T = std::remove_cv_t<std::remove_reference_t<decltype(field)>>;
      if constexpr (std::is_integral_v<T>) {
        char b[24];
        out.append(b, std::to_chars(b, b + sizeof b, field).ptr);
      } else {
        out += python_repr(static_cast<double>(field));
      }
    });
    out += '\n';
  }
  return out;
}

void write_imunav_csv(const ImunavLog& log, const std::string& path) { write_file_atomic(path, imunav_csv_text(log)); }

bool looks_like_imunav_bin(std::string_view head) {
  return head.size() >= kImunavRecordSize &&
         detail::load_le<std::uint32_t>(reinterpret_cast<const unsigned char*>(head.data()) + kPaddingOffset) ==
             kImunavPadding;
}

bool looks_like_imunav_csv(std::string_view head) {
  if (head.size() >= 3 && head.substr(0, 3) == "\xEF\xBB\xBF") head.remove_prefix(3);
  static const std::string start = "adisAccelX,adisAccelY,adisAccelZ,";
  return head.substr(0, start.size()) == start;
}

// --- conversion ----------------------------------------------------------------------------------

Eigen::Matrix3d imunav_default_R_body_sensor() {
  Eigen::Matrix3d R;
  R << 0, 1, 0,  //
      1, 0, 0,   //
      0, 0, -1;
  return R;
}

Dataset imunav_to_dataset(const ImunavLog& log, const ImunavOptions& options, ImunavConversion* conv_out) {
  using B = ImunavBlock;
  Dataset ds;
  ImunavConversion c;
  const std::string name = std::filesystem::path(log.path).filename().string();
  ds.dir = log.path;
  ds.info.name = std::filesystem::path(log.path).stem().string();
  ds.info.R_body_sensor = options.R_body_sensor;
  const bool mpu = options.imu == ImunavImu::mpu;
  const ImunavBlock imu_block = mpu ? B::mpu : B::adis;

  bool have_prev = false;
  std::uint32_t prev_cnt = 0;
  std::uint64_t unwrapped = 0;
  for (const ImunavRecord& r : log.records) {
    if (!r.has(B::adis)) {
      ++c.untimed_records;
      continue;
    }
    const std::uint32_t cnt = r.adis_cnt & 0xFFFFu;
    if (!have_prev) {
      unwrapped = cnt;
      have_prev = true;
    } else {
      const std::uint32_t d = (cnt - prev_cnt) & 0xFFFFu;
      if (d == 0) {
        ++c.repeated_counts;
        ds.warnings.push_back(name + ": record " + std::to_string(r.source) + ": adisDataCNT " + std::to_string(cnt) +
                              " repeats the previous record's; record dropped");
        continue;
      }
      if (cnt < prev_cnt) ++c.wraps;
      if (d > 1) {
        ++c.gaps;
        c.missing_samples += d - 1;
        if (d - 1 > c.largest_gap) {
          c.largest_gap = d - 1;
          c.largest_gap_record = r.source;
          c.largest_gap_from = prev_cnt;
          c.largest_gap_to = cnt;
          c.largest_gap_t = static_cast<double>(unwrapped + d) / kImunavCounterRateHz;
        }
      }
      unwrapped += d;
    }
    prev_cnt = cnt;
    const double t = static_cast<double>(unwrapped) / kImunavCounterRateHz;
    if (ds.imu.empty() && ds.mag.empty() && ds.gnss.empty()) c.t_first = t;
    c.t_last = t;

    if (r.has(imu_block)) {
      ImuSample s;
      s.t = t;
      if (mpu) {
        s.f_s = Eigen::Vector3d(r.mpu_accel[0], r.mpu_accel[1], r.mpu_accel[2]);
        s.w_s = Eigen::Vector3d(r.mpu_gyro[0], r.mpu_gyro[1], r.mpu_gyro[2]);
      } else {
        s.f_s = Eigen::Vector3d(r.adis_accel[0], r.adis_accel[1], r.adis_accel[2]);
        s.w_s = Eigen::Vector3d(r.adis_gyro[0], r.adis_gyro[1], r.adis_gyro[2]);
      }
      ds.imu.push_back(s);
    } else {
      ++c.no_imu_block;
    }
    if (r.has(B::mag)) ds.mag.push_back({t, Eigen::Vector3d(r.lsm_mag[0], r.lsm_mag[1], r.lsm_mag[2])});
    if (r.has(B::gnss)) {
      if (r.fix_type != 3 && r.fix_type != 4) {
        ++c.gnss_no_fix;
      } else {
        GnssSample g;
        g.t = t;
        g.lat_deg = r.lat;
        g.lon_deg = r.lon;
        g.alt_m = r.height / 1000.0;
        g.h_acc_m = r.h_acc / 1000.0;
        g.v_acc_m = r.v_acc / 1000.0;
        g.fix = 3;
        ds.gnss.push_back(g);
        if (c.first_fix_utc.empty()) {
          char b[32];
          std::snprintf(b, sizeof b, "%04u-%02u-%02uT%02u:%02u:%02uZ", static_cast<unsigned>(r.year),
                        static_cast<unsigned>(r.month), static_cast<unsigned>(r.day), static_cast<unsigned>(r.hour),
                        static_cast<unsigned>(r.min), static_cast<unsigned>(std::min<std::uint32_t>(r.sec, 59)));
          if (is_iso8601(b)) {
            c.first_fix_utc = b;
            c.first_fix_t = t;
          } else {
            ds.warnings.push_back(name + ": record " + std::to_string(r.source) + ": the first 3D fix has no valid UTC date (" +
                                  b + "); start_utc not set");
          }
        }
      }
    }
  }
  c.imu_samples = ds.imu.size();
  c.mag_samples = ds.mag.size();
  c.gnss_fixes = ds.gnss.size();

  ds.info.start_utc = c.first_fix_utc;
  char b[512];
  std::snprintf(b, sizeof b,
                "ADIS16505 sample counter: t = adisDataCNT / 400 Hz, unwrapped over its 16-bit wrap-around (65535 -> 0) "
                "and continued across missing counts, starting from the first record's counter (t = %.4f s). "
                "A device clock, not UTC.",
                c.t_first);
  ds.info.time_origin = b;
  if (!c.first_fix_utc.empty()) {
    std::snprintf(b, sizeof b, " The first 3D fix (UTC %s) is in the record at t = %.4f s.", c.first_fix_utc.c_str(),
                  c.first_fix_t);
    ds.info.time_origin += b;
  }
  ds.info.description = "IMUnav logger recording " + name + " decoded by imunav decode: IMU = " +
                        (mpu ? "MPU6050" : "ADIS16505-2") +
                        " (400 Hz records), magnetometer = LSM303AGR (uT, uncalibrated), GNSS = u-blox NEO-M8U 3D fixes "
                        "(fixType 3 or 4; fLat/fLon are float32, about 0.4 m resolution; alt = height above the ellipsoid; no velocity: the record has gSpeed and headMot "
                        "but no vertical speed). Sensor axes as recorded; sensor_to_body maps them to FRD.";

  if (c.gaps > 0) {
    std::snprintf(b, sizeof b,
                  "%s: adisDataCNT has %zu gap%s, %llu sample%s missing in total; the largest, %llu missing, before record %zu "
                  "(counter %u -> %u, t = %.4f s). Missing samples are not filled in.",
                  name.c_str(), c.gaps, c.gaps > 1 ? "s" : "", static_cast<unsigned long long>(c.missing_samples),
                  c.missing_samples > 1 ? "s" : "", static_cast<unsigned long long>(c.largest_gap), c.largest_gap_record,
                  c.largest_gap_from, c.largest_gap_to, c.largest_gap_t);
    ds.warnings.push_back(b);
  }
  if (c.untimed_records)
    ds.warnings.push_back(name + ": " + std::to_string(c.untimed_records) +
                          " record(s) without an ADIS block (no counter, so no time): their other blocks were dropped");
  if (c.no_imu_block)
    ds.warnings.push_back(name + ": " + std::to_string(c.no_imu_block) + " record(s) without the " +
                          imunav_block_name(imu_block) + " block: no IMU sample there");
  if (c.gnss_no_fix)
    ds.warnings.push_back(name + ": " + std::to_string(c.gnss_no_fix) +
                          " GNSS block(s) without a 3D fix (fixType not 3 or 4) were not used");
  if (conv_out) *conv_out = c;
  return ds;
}

}  // namespace imunav::io
