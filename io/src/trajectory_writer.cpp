#include <imunav/io/trajectory_writer.hpp>

#include <imunav/io/csv.hpp>
#include <imunav/base/error.hpp>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace imunav::io {
namespace {

constexpr std::size_t kBufferSize = 1 << 20;
constexpr std::size_t kMaxRowChars = 16 * 1024;  // 38 cells of at most ~330 chars each

constexpr double kPow10[] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12};
constexpr std::uint64_t kPow10i[] = {1ull,          10ull,          100ull,          1000ull,         10000ull,
                                     100000ull,     1000000ull,     10000000ull,     100000000ull,    1000000000ull,
                                     10000000000ull, 100000000000ull, 1000000000000ull};

// Appends v with `prec` decimals (like "%.*f"), or nothing for a non-finite value.
// Values of moderate size are scaled to an integer and printed with integer arithmetic (the last
// digit can differ from printf only when v lies within an ulp of a rounding boundary).
inline char* put_fixed(char* p, double v, int prec, std::size_t& nonfinite) {
  if (!std::isfinite(v)) {
    ++nonfinite;
    return p;
  }
  const double a = std::fabs(v) * kPow10[prec];
  if (!(a < 9.0e18)) return std::to_chars(p, p + 400, v, std::chars_format::fixed, prec).ptr;
  const std::uint64_t n = static_cast<std::uint64_t>(a + 0.5);
  if (v < 0 && n != 0) *p++ = '-';
  const std::uint64_t ip = n / kPow10i[prec];
  std::uint64_t fp = n % kPow10i[prec];
  p = std::to_chars(p, p + 24, ip).ptr;
  if (prec > 0) {
    *p++ = '.';
    for (int k = prec - 1; k >= 0; --k) {
      p[k] = static_cast<char>('0' + fp % 10);
      fp /= 10;
    }
    p += prec;
  }
  return p;
}

inline char* put3(char* p, const Eigen::Vector3d& v, int prec, std::size_t& nf) {
  p = put_fixed(p, v[0], prec, nf);
  *p++ = ',';
  p = put_fixed(p, v[1], prec, nf);
  *p++ = ',';
  return put_fixed(p, v[2], prec, nf);
}

}  // namespace

const std::vector<std::string>& trajectory_columns() {
  static const std::vector<std::string> c = {
      "t",       "lat",     "lon",      "alt",       "n",        "e",        "d",
      "vn",      "ve",      "vd",       "qw",        "qx",       "qy",       "qz",
      "roll_deg", "pitch_deg", "yaw_deg", "sigma_n", "sigma_e", "sigma_d", "sigma_vn",
      "sigma_ve", "sigma_vd", "sigma_roll_deg", "sigma_pitch_deg", "sigma_yaw_deg"};
  return c;
}

const std::vector<std::string>& trajectory_extra_columns() {
  static const std::vector<std::string> c = {"bgx", "bgy", "bgz", "bax", "bay", "baz",
                                             "mn",  "me",  "md",  "bmx", "bmy", "bmz"};
  return c;
}

std::string trajectory_header(bool extra_columns) {
  std::string h;
  for (const auto& c : trajectory_columns()) h += (h.empty() ? "" : ",") + c;
  if (extra_columns)
    for (const auto& c : trajectory_extra_columns()) h += "," + c;
  return h;
}

TrajectoryWriter::TrajectoryWriter(const std::string& path, bool extra_columns)
    : path_(path), tmp_path_(path + ".tmp"), tmp_guard_(tmp_path_), extra_(extra_columns), buf_(kBufferSize) {
  file_ = std::fopen(tmp_path_.c_str(), "wb");
  if (!file_)
    throw OutputError(tmp_path_, std::string("cannot open for writing: ") + std::strerror(errno));
  const std::string h = trajectory_header(extra_) + "\n";
  std::memcpy(buf_.data(), h.data(), h.size());
  used_ = h.size();
}

TrajectoryWriter::~TrajectoryWriter() {
  if (file_) {
    std::fclose(file_);
    file_ = nullptr;
    std::error_code ec;
    std::filesystem::remove(tmp_path_, ec);
  }
}

void TrajectoryWriter::fail(const char* what) {
  const std::string msg = std::string(what) + ": " + std::strerror(errno);
  if (file_) std::fclose(file_);
  file_ = nullptr;
  closed_ = true;
  std::error_code ec;
  std::filesystem::remove(tmp_path_, ec);
  throw OutputError(tmp_path_, msg);
}

void TrajectoryWriter::flush() {
  if (used_ == 0) return;
  if (std::fwrite(buf_.data(), 1, used_, file_) != used_) fail("write failed");
  used_ = 0;
}

void TrajectoryWriter::write(const TrajectoryRow& r) {
  if (closed_ || !file_) throw std::logic_error("TrajectoryWriter::write after close() (" + path_ + ")");
  if (buf_.size() - used_ < kMaxRowChars) flush();
  char* p = buf_.data() + used_;
  std::size_t& nf = nonfinite_;
  p = put_fixed(p, r.t, 6, nf);
  *p++ = ',';
  p = put_fixed(p, r.lat, 9, nf);
  *p++ = ',';
  p = put_fixed(p, r.lon, 9, nf);
  *p++ = ',';
  p = put_fixed(p, r.alt, 4, nf);
  *p++ = ',';
  p = put3(p, r.p_ned, 4, nf);
  *p++ = ',';
  p = put3(p, r.v_ned, 4, nf);
  for (int i = 0; i < 4; ++i) {
    *p++ = ',';
    p = put_fixed(p, r.q_nb[i], 9, nf);
  }
  *p++ = ',';
  p = put3(p, r.rpy_deg, 5, nf);
  *p++ = ',';
  p = put3(p, r.sigma_p, 5, nf);
  *p++ = ',';
  p = put3(p, r.sigma_v, 5, nf);
  *p++ = ',';
  p = put3(p, r.sigma_rpy_deg, 5, nf);
  if (extra_) {
    *p++ = ',';
    p = put3(p, r.b_g, 9, nf);
    *p++ = ',';
    p = put3(p, r.b_a, 6, nf);
    *p++ = ',';
    p = put3(p, r.m_n, 4, nf);
    *p++ = ',';
    p = put3(p, r.b_m, 4, nf);
  }
  *p++ = '\n';
  used_ = static_cast<std::size_t>(p - buf_.data());
  ++rows_;
}

void TrajectoryWriter::close() {
  if (closed_) return;
  flush();
  closed_ = true;
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fflush(f) != 0 || std::ferror(f)) {
    file_ = f;
    fail("write failed");
  }
  if (std::fclose(f) != 0) {
    const std::string msg = std::string("close failed: ") + std::strerror(errno);
    std::error_code ec;
    std::filesystem::remove(tmp_path_, ec);
    throw OutputError(tmp_path_, msg);
  }
  std::error_code ec;
  std::filesystem::rename(tmp_path_, path_, ec);
  if (ec) {
    std::error_code ec2;
    std::filesystem::remove(tmp_path_, ec2);
    throw OutputError(tmp_path_, "cannot rename to " + path_ + ": " + ec.message());
  }
}

std::vector<TrajectoryRow> read_trajectory(const std::string& path) {
  CsvOptions opt;
  opt.required_must_have_values = false;
  const CsvTable t = read_csv(path, trajectory_columns(), trajectory_extra_columns(), opt);
  const auto& tt = t.col("t");
  for (std::size_t i = 0; i < t.rows(); ++i) {
    if (std::isnan(tt[i])) throw t.error(i, "t", "empty cell (this column requires a value)");
    if (i > 0 && !(tt[i] > tt[i - 1]))
      throw t.error(i, "t",
                    std::string(tt[i] == tt[i - 1] ? "time repeats: " : "time goes backwards: ") +
                        format_number(tt[i]) + " after " + format_number(tt[i - 1]) + " (line " +
                        std::to_string(t.line[i - 1]) + "); t must be strictly increasing");
  }
  // Column pointers, looked up once (nullptr for an absent extra column).
  struct Cols3 {
    const std::vector<double>* c[3];
  };
  auto cols3 = [&](const char* a, const char* b, const char* c) { return Cols3{{t.find(a), t.find(b), t.find(c)}}; };
  auto at = [](const Cols3& c, std::size_t i) {
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) v[k] = c.c[k] ? (*c.c[k])[i] : TrajectoryRow::kNaN;
    return v;
  };
  const Cols3 ned = cols3("n", "e", "d"), vel = cols3("vn", "ve", "vd");
  const Cols3 rpy = cols3("roll_deg", "pitch_deg", "yaw_deg");
  const Cols3 sp = cols3("sigma_n", "sigma_e", "sigma_d"), sv = cols3("sigma_vn", "sigma_ve", "sigma_vd");
  const Cols3 sa = cols3("sigma_roll_deg", "sigma_pitch_deg", "sigma_yaw_deg");
  const Cols3 bg = cols3("bgx", "bgy", "bgz"), ba = cols3("bax", "bay", "baz");
  const Cols3 mn = cols3("mn", "me", "md"), bm = cols3("bmx", "bmy", "bmz");
  const auto &lat = t.col("lat"), &lon = t.col("lon"), &alt = t.col("alt");
  const auto &qw = t.col("qw"), &qx = t.col("qx"), &qy = t.col("qy"), &qz = t.col("qz");
  std::vector<TrajectoryRow> rows(t.rows());
  for (std::size_t i = 0; i < t.rows(); ++i) {
    TrajectoryRow& r = rows[i];
    r.t = tt[i];
    r.lat = lat[i];
    r.lon = lon[i];
    r.alt = alt[i];
    r.p_ned = at(ned, i);
    r.v_ned = at(vel, i);
    r.q_nb = Eigen::Vector4d(qw[i], qx[i], qy[i], qz[i]);
    r.rpy_deg = at(rpy, i);
    r.sigma_p = at(sp, i);
    r.sigma_v = at(sv, i);
    r.sigma_rpy_deg = at(sa, i);
    r.b_g = at(bg, i);
    r.b_a = at(ba, i);
    r.m_n = at(mn, i);
    r.b_m = at(bm, i);
  }
  return rows;
}

}  // namespace imunav::io
