#include <imunav/io/csv.hpp>
#include <imunav/base/files.hpp>
#include <imunav/io/large_buffer.hpp>

#include <fast_float/fast_float.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <stdexcept>
#include <system_error>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

namespace imunav::io {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline bool is_space(char c) { return c == ' ' || c == '\t'; }

inline void trim(const char*& b, const char*& e) {
  while (b < e && is_space(*b)) ++b;
  while (e > b && is_space(e[-1])) --e;
}

inline bool is_digit(char c) { return c >= '0' && c <= '9'; }

// Text of a cell for a message, shortened if long.
std::string shown(const char* b, const char* e) {
  constexpr std::size_t kMax = 40;
  const auto n = static_cast<std::size_t>(e - b);
  if (n <= kMax) return std::string(b, n);
  return std::string(b, kMax) + "...";
}

bool starts_with_nocase(const char* b, const char* e, const char* word) {
  for (; *word; ++word, ++b) {
    if (b == e) return false;
    char c = *b;
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    if (c != *word) return false;
  }
  return true;
}

enum class CellStatus { ok, empty, not_a_number, not_finite };

// Parses one trimmed cell. On failure the caller builds the message.
inline CellStatus parse_number(const char* b, const char* e, double& v) {
  if (b == e) {
    v = kNaN;
    return CellStatus::empty;
  }
  const char* s = b;
  if (*s == '+') {
    ++s;
    if (s == e || !(is_digit(*s) || *s == '.')) return CellStatus::not_a_number;
  }
  const char* x = (*s == '-') ? s + 1 : s;
  if (x == e || !(is_digit(*x) || *x == '.')) {
    if (starts_with_nocase(x, e, "nan") || starts_with_nocase(x, e, "inf"))
      return CellStatus::not_finite;
    return CellStatus::not_a_number;
  }
  const auto r = fast_float::from_chars(s, e, v);
  if (r.ec != std::errc() || r.ptr != e) return CellStatus::not_a_number;
  if (!std::isfinite(v)) return CellStatus::not_finite;
  return CellStatus::ok;
}

struct Line {
  const char* begin;
  const char* end;   // without "\r\n" / "\n"
  const char* next;  // start of the following line (or the end of the text)
};

inline Line next_line(const char* p, const char* end) {
  const void* nl = std::memchr(p, '\n', static_cast<std::size_t>(end - p));
  const char* eol = nl ? static_cast<const char*>(nl) : end;
  const char* le = eol;
  if (le > p && le[-1] == '\r') --le;
  return {p, le, nl ? eol + 1 : end};
}

// Reads one data row starting at p if it is in the plain form "num,num,...\n": every cell
// read is empty or a number starting with a digit, '-' or '.', every separator directly after
// a cell. Returns the start of the next line, or nullptr (with nothing appended) when the row
// needs the general path: spaces, '+', a blank line, a wrong cell count, anything malformed.
inline const char* fast_row(const char* p, const char* end, std::size_t ncols, const std::vector<int>& slot,
                            const std::vector<char>& slot_required, bool required_values,
                            std::vector<std::vector<double>>& data) {
  if (ncols < 2) return nullptr;  // a one-column file: blank lines and rows look alike
  const char* c = p;
  std::size_t j = 0;
  for (; j < ncols; ++j) {
    const int s = slot[j];
    if (s >= 0) {
      double v = kNaN;
      const char ch = c < end ? *c : '\n';
      if (is_digit(ch) || ch == '-' || ch == '.') {
        const auto r = fast_float::from_chars(c, end, v);
        if (r.ec != std::errc() || !std::isfinite(v)) break;
        c = r.ptr;
      } else if (!(ch == ',' || ch == '\n' || ch == '\r') ||
                 (slot_required[static_cast<std::size_t>(s)] && required_values)) {
        break;  // an empty required cell is an error: the general path says which
      }
      data[static_cast<std::size_t>(s)].push_back(v);
    } else {
      while (c < end && *c != ',' && *c != '\n') ++c;
    }
    if (j + 1 < ncols) {
      if (c >= end || *c != ',') {
        ++j;
        break;
      }
      ++c;
    } else {
      if (c < end && *c == '\r') ++c;
      if (c < end && *c != '\n') {
        ++j;
        break;
      }
      return c < end ? c + 1 : end;
    }
  }
  // Take back the cells of this row appended before the failure.
  for (std::size_t k = 0; k < j && k < ncols; ++k)
    if (slot[k] >= 0) data[static_cast<std::size_t>(slot[k])].pop_back();
  return nullptr;
}

}  // namespace

std::string format_number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

const std::vector<double>* CsvTable::find(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < names_.size(); ++i)
    if (names_[i] == name) return &data_[i];
  return nullptr;
}

const std::vector<double>& CsvTable::col(std::string_view name) const {
  if (const auto* c = find(name)) return *c;
  throw std::out_of_range(path + ": column '" + std::string(name) + "' was not read");
}

InputError CsvTable::error(std::size_t row, std::string_view column, const std::string& message) const {
  return InputError(path, row < line.size() ? line[row] : 0, std::string(column), message,
                    column.empty() ? FieldKind::none : FieldKind::column);
}

namespace {
// A read-only, pre-faulted mapping of a regular file (no copy of large tables into a string);
// empty when the file cannot be mapped (then read_file() is used, with its messages).
class MappedFile {
 public:
  explicit MappedFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return;
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
      void* m = ::mmap(nullptr, static_cast<std::size_t>(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (m != MAP_FAILED) {
        data_ = static_cast<const char*>(m);
        size_ = static_cast<std::size_t>(st.st_size);
      }
    }
    ::close(fd);
  }
  ~MappedFile() {
    if (data_) ::munmap(const_cast<char*>(data_), size_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  bool ok() const { return data_ != nullptr; }
  std::string_view text() const { return {data_, size_}; }

 private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
};
}  // namespace

CsvTable read_csv(const std::string& path, const std::vector<std::string>& required,
                  const std::vector<std::string>& optional, const CsvOptions& options) {
  const MappedFile mapped(path);
  if (mapped.ok()) return parse_csv(mapped.text(), path, required, optional, options);
  const std::string text = read_file(path);
  return parse_csv(text, path, required, optional, options);
}

CsvTable parse_csv(std::string_view text, const std::string& path, const std::vector<std::string>& required,
                   const std::vector<std::string>& optional, const CsvOptions& options) {
  CsvTable t;
  t.path = path;
  const char* p = text.data();
  const char* const end = p + text.size();
  if (text.size() >= 3 && std::memcmp(p, "\xEF\xBB\xBF", 3) == 0) p += 3;

  // Requested columns: required first, then optional; a name may be requested once.
  std::vector<std::string> wanted(required);
  wanted.insert(wanted.end(), optional.begin(), optional.end());
  for (std::size_t i = 0; i < wanted.size(); ++i)
    for (std::size_t k = i + 1; k < wanted.size(); ++k)
      if (wanted[i] == wanted[k])
        throw std::invalid_argument("read_csv: column '" + wanted[i] + "' requested twice");

  // Header row.
  if (p == end) throw InputError(path, 0, "", "file is empty (a header row is required)", FieldKind::none);
  const Line hl = next_line(p, end);
  {
    const char* b = hl.begin;
    const char* e = hl.end;
    trim(b, e);
    if (b == e) throw InputError(path, 1, "", "line 1 is blank: a header row is required", FieldKind::none);
  }
  for (const char* c = hl.begin;;) {
    const void* comma = std::memchr(c, ',', static_cast<std::size_t>(hl.end - c));
    const char* ce = comma ? static_cast<const char*>(comma) : hl.end;
    const char* b = c;
    const char* e = ce;
    trim(b, e);
    if (e - b >= 2 && *b == '"' && e[-1] == '"') {
      ++b;
      --e;
      trim(b, e);
    }
    if (b == e)
      throw InputError(path, 1, "", "header column " + std::to_string(t.header.size() + 1) + " has no name",
                       FieldKind::none);
    t.header.emplace_back(b, e);
    if (ce == hl.end) break;
    c = ce + 1;
  }
  const std::size_t ncols = t.header.size();
  for (std::size_t i = 0; i < ncols; ++i)
    for (std::size_t k = i + 1; k < ncols; ++k)
      if (t.header[i] == t.header[k])
        throw InputError(path, 1, t.header[i],
                         "appears twice in the header (columns " + std::to_string(i + 1) + " and " +
                             std::to_string(k + 1) + ")");

  std::string missing;
  for (const auto& r : required)
    if (std::find(t.header.begin(), t.header.end(), r) == t.header.end())
      missing += (missing.empty() ? "'" : ", '") + r + "'";
  if (!missing.empty()) {
    std::string have;
    for (const auto& h : t.header) have += (have.empty() ? "" : ",") + h;
    // The field is the first missing column (what() names them all, so it is no prefix there).
    std::string first;
    for (const auto& r : required)
      if (first.empty() && std::find(t.header.begin(), t.header.end(), r) == t.header.end()) first = r;
    throw InputError(path, 1, first,
                     "missing required column" + std::string(missing.find(',') != std::string::npos ? "s " : " ") +
                         missing + " (the header has: " + have + ")",
                     FieldKind::none);
  }

  // slot[j]: index into names_/data_ of header column j, or -1 when the column is not read.
  std::vector<int> slot(ncols, -1);
  std::vector<char> slot_required;
  for (std::size_t w = 0; w < wanted.size(); ++w) {
    const auto it = std::find(t.header.begin(), t.header.end(), wanted[w]);
    if (it == t.header.end()) continue;
    slot[static_cast<std::size_t>(it - t.header.begin())] = static_cast<int>(t.names_.size());
    t.names_.push_back(wanted[w]);
    slot_required.push_back(w < required.size() ? 1 : 0);
  }
  for (std::size_t j = 0; j < ncols; ++j)
    if (slot[j] < 0) t.ignored_columns.push_back(t.header[j]);
  t.data_.resize(t.names_.size());

  // Reserve for the number of lines left.
  p = hl.next;
  const std::size_t estimate = static_cast<std::size_t>(std::count(p, end, '\n')) + 1;
  reserve_large(t.line, estimate);
  for (auto& d : t.data_) reserve_large(d, estimate);

  std::size_t lineno = 1;
  std::size_t pending_blank = 0, first_pending = 0;
  const bool required_values = options.required_must_have_values;
  while (p < end) {
    ++lineno;
    // Fast path: one pass over a well-formed row (numbers straight after the commas, no blanks,
    // no '+'); anything else is taken back and read by the general path below, which also
    // builds the error messages.
    if (pending_blank == 0) {
      const char* c = fast_row(p, end, ncols, slot, slot_required, required_values, t.data_);
      if (c) {
        t.line.push_back(lineno);
        p = c;
        continue;
      }
    }
    const Line ln = next_line(p, end);
    p = ln.next;
    {
      const char* b = ln.begin;
      const char* e = ln.end;
      trim(b, e);
      if (b == e) {
        if (pending_blank++ == 0) first_pending = lineno;
        continue;
      }
    }
    if (pending_blank > 0) {
      if (t.blank_lines_skipped == 0) t.first_blank_line = first_pending;
      t.blank_lines_skipped += pending_blank;
      pending_blank = 0;
    }
    const std::size_t cells = static_cast<std::size_t>(std::count(ln.begin, ln.end, ',')) + 1;
    if (cells != ncols)
      throw InputError(path, lineno, "",
                       "expected " + std::to_string(ncols) + " cells as in the header, found " + std::to_string(cells),
                       FieldKind::none);
    const char* c = ln.begin;
    for (std::size_t j = 0; j < ncols; ++j) {
      const void* comma = std::memchr(c, ',', static_cast<std::size_t>(ln.end - c));
      const char* ce = comma ? static_cast<const char*>(comma) : ln.end;
      const int s = slot[j];
      if (s >= 0) {
        const char* b = c;
        const char* e = ce;
        trim(b, e);
        double v;
        const CellStatus st = parse_number(b, e, v);
        if (st != CellStatus::ok) {
          if (st == CellStatus::empty) {
            if (slot_required[static_cast<std::size_t>(s)] && options.required_must_have_values)
              throw InputError(path, lineno, t.header[j], "empty cell (this column requires a value)");
          } else if (st == CellStatus::not_finite) {
            throw InputError(path, lineno, t.header[j],
                             "not a finite number: '" + shown(b, e) + "' (leave the cell empty for no value)");
          } else {
            throw InputError(path, lineno, t.header[j], "not a number: '" + shown(b, e) + "'");
          }
        }
        t.data_[static_cast<std::size_t>(s)].push_back(v);
      }
      c = ce + 1;
    }
    t.line.push_back(lineno);
  }
  return t;
}

}  // namespace imunav::io
