// The IMUnav logger's CSV export: read (header checked, a block's cells all empty or all given)
// and written back as the logger's Python exporter writes it.
#include <imunav/io/imunav_log.hpp>

#include <imunav/base/error.hpp>
#include <imunav/base/files.hpp>

#include "imunav_records.hpp"

#include <fast_float/fast_float.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <type_traits>

namespace imunav::io {
namespace {

using detail::clear_absent;
using detail::idx;
using detail::validate;

std::string where_csv(const std::string& name, std::size_t line) { return name + ":" + std::to_string(line); }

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
        throw InputError(name, 1, k < cols.size() ? cols[k] : std::string(),
                         "not an IMUnav logger CSV: header column " + std::to_string(k + 1) + " is '" +
                             shown(cell.data(), cell.data() + cell.size()) + "', expected " +
                             (k < cols.size() ? "'" + cols[k] + "'" : "the end of the line") +
                             " (the header is adisAccelX,adisAccelY,...,headMot,padding)",
                         FieldKind::none);
      if (ce == e) break;
      c = ce + 1;
    }
    if (k + 1 != cols.size())
      throw InputError(name, 1, cols[k + 1],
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
bool looks_like_imunav_csv(std::string_view head) {
  if (head.size() >= 3 && head.substr(0, 3) == "\xEF\xBB\xBF") head.remove_prefix(3);
  static const std::string start = "adisAccelX,adisAccelY,adisAccelZ,";
  return head.substr(0, start.size()) == start;
}

}  // namespace imunav::io
