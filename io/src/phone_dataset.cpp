// A Sensor Logger CSV export as a contract dataset (phone_dataset.hpp): the files read by column
// name, the accelerometer interpolated to the gyroscope's times, the accuracies made 1-sigma.
#include <imunav/io/phone_dataset.hpp>

#include <imunav/base/error.hpp>
#include <imunav/base/files.hpp>
#include <imunav/base/rpy_and_dates.hpp>
#include <imunav/io/csv.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>

#include "stream_stats.hpp"

namespace imunav::io {
namespace {

namespace fs = std::filesystem;

constexpr double kNsMin = 9.0e17, kNsMax = 5.0e18;  // 1998 .. 2128: nanoseconds since the Unix epoch
constexpr double kMinGap_s = 0.1, kGapIntervals = 5;  // a gap of a stream that is not interpolated over
constexpr double kMaxValue = 1e9;                     // beyond: not a sensor value (m/s^2, rad/s, uT)
constexpr double kMaxAlt_m = 1e5, kMaxSpeed_m_s = 1e4;
const char* const kStreams[] = {"Gyroscope.csv", "TotalAcceleration.csv", "Accelerometer.csv", "Gravity.csv",
                                "Magnetometer.csv", "Location.csv", "Metadata.csv"};

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string join(const std::string& dir, const std::string& file) {
  return dir.empty() ? file : (fs::path(dir) / file).string();
}

// `name` among the files, matched without regard to case; "" if absent.
std::string find_file(const std::map<std::string, std::string>& files, const std::string& name) {
  if (files.count(name)) return name;
  for (const auto& [f, text] : files)
    if (lower(f) == lower(name)) return f;
  return "";
}

// A time in ns as the file writes it (an integer: the shortest digits that read back as the same
// double, then zeros), not as format_number's 1.7e+18.
std::string ns_text(double ns) {
  char b[64];
  const std::string s(b, std::to_chars(b, b + sizeof b, ns, std::chars_format::scientific).ptr);  // "1.74953600055e+18"
  const std::size_t e = s.find('e');
  std::string digits;
  for (std::size_t i = 0; i < e; ++i)
    if (std::isdigit(static_cast<unsigned char>(s[i]))) digits += s[i];
  const int exp = std::atoi(s.c_str() + e + 1);
  if (ns < 0 || exp < 0 || static_cast<int>(digits.size()) > exp + 1) {
    std::snprintf(b, sizeof b, "%.0f", ns);
    return b;
  }
  return digits + std::string(static_cast<std::size_t>(exp + 1) - digits.size(), '0');
}

void check_time(const CsvTable& t, const std::vector<double>& time) {
  for (std::size_t i = 0; i < time.size(); ++i)
    if (std::isfinite(time[i]) && !(time[i] >= kNsMin && time[i] <= kNsMax))
      throw t.error(i, "time", "expected nanoseconds since the Unix epoch (about 1.7e18 in 2024), got " +
                                   ns_text(time[i]));
}

CsvTable table(const std::string& text, const std::string& path, const std::vector<std::string>& required,
               const std::vector<std::string>& optional = {}) {
  CsvOptions lax;
  lax.required_must_have_values = false;  // an empty cell: the row is skipped and counted
  CsvTable t = parse_csv(text, path, required, optional, lax);
  check_time(t, t.col("time"));
  return t;
}

PhoneStream stream(const std::map<std::string, std::string>& files, const std::string& name, const std::string& dir) {
  PhoneStream s;
  const std::string f = find_file(files, name);
  if (f.empty()) return s;
  const CsvTable t = table(files.at(f), join(dir, f), {"time", "x", "y", "z"});
  s.file = f;
  s.time_ns = t.col("time");
  s.line = t.line;
  const auto &x = t.col("x"), &y = t.col("y"), &z = t.col("z");
  s.v.resize(t.rows());
  for (std::size_t i = 0; i < t.rows(); ++i) s.v[i] = {x[i], y[i], z[i]};
  return s;
}

// The cells of one CSV line; a cell may be quoted ("a, b" with "" for a quote).
std::vector<std::string> split_cells(const std::string& line) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') cells.back() += '"', ++i;
    else if (c == '"') quoted = !quoted;
    else if (c == ',' && !quoted) cells.emplace_back();
    else if (c != '\r') cells.back() += c;
  }
  return cells;
}

std::map<std::string, std::string> metadata(const std::string& text, const std::string& path) {
  std::vector<std::string> lines;
  std::size_t pos = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  while (pos < text.size() && lines.size() < 2) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    lines.push_back(text.substr(pos, nl - pos));
    pos = nl + 1;
  }
  if (lines.size() < 2) throw InputError(path, lines.size(), "", "expected a header row and a row of values", FieldKind::none);
  const std::vector<std::string> head = split_cells(lines[0]), row = split_cells(lines[1]);
  if (row.size() != head.size())
    throw InputError(path, 2, "", std::to_string(row.size()) + " cell(s), the header has " + std::to_string(head.size()),
                     FieldKind::none);
  std::map<std::string, std::string> m;
  for (std::size_t i = 0; i < head.size(); ++i) m[head[i]] = row[i];
  return m;
}

std::string iso_utc(double seconds) {
  const std::time_t s = static_cast<std::time_t>(seconds);
  std::tm tm{};
  if (!gmtime_r(&s, &tm)) return "";
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return is_iso8601(b) ? b : "";
}

double median_interval(const std::vector<double>& t) {
  if (t.size() < 2) return NAN;
  std::vector<double> dt(t.size() - 1);
  for (std::size_t i = 1; i < t.size(); ++i) dt[i - 1] = t[i] - t[i - 1];
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  return dt[dt.size() / 2];
}

// A stream's usable rows: values given, times strictly increasing; t in seconds from t0_ns.
struct Series {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> v;
  std::vector<std::size_t> line;
  double max_gap = 0;  // longer intervals are not interpolated over
};

std::string at(const std::string& dir, const std::string& file, std::size_t line) {
  return join(dir, file) + ":" + std::to_string(line) + ": ";
}

Series clean(const PhoneStream& s, double t0_ns, const std::string& dir, PhoneConversion::Stream& c, DecodeReport& rep) {
  Series out;
  double last_ns = 0;
  std::size_t last_line = 0;
  for (std::size_t i = 0; i < s.time_ns.size(); ++i) {
    ++c.rows;
    if (!std::isfinite(s.time_ns[i]) || !s.v[i].allFinite() || !(s.v[i].cwiseAbs().maxCoeff() <= kMaxValue)) {
      ++c.empty;
      int k = 0;
      while (k < 3 && std::abs(s.v[i][k]) <= kMaxValue) ++k;
      const bool time = !std::isfinite(s.time_ns[i]);
      const std::string col = time ? "time" : std::string(1, static_cast<char>('x' + k));
      rep.add(at(dir, s.file, s.line[i]) + "column '" + col + "': " +
              (time || std::isnan(s.v[i][k]) ? "an empty cell" : format_number(s.v[i][k]) + " is beyond 1e9") + ": row skipped");
      continue;
    }
    if (!out.t.empty() && !(s.time_ns[i] > last_ns)) {
      ++c.not_later;
      rep.add(at(dir, s.file, s.line[i]) + "column 'time': " + ns_text(s.time_ns[i]) +
              (s.time_ns[i] == last_ns ? " repeats" : " is before") + " line " + std::to_string(last_line) + "'s: row skipped");
      continue;
    }
    last_ns = s.time_ns[i];
    last_line = s.line[i];
    out.t.push_back((s.time_ns[i] - t0_ns) * 1e-9);
    out.v.push_back(s.v[i]);
    out.line.push_back(s.line[i]);
  }
  c.used = out.t.size();
  const double dt = median_interval(out.t);
  c.rate_hz = std::isfinite(dt) && dt > 0 ? 1 / dt : 0;
  out.max_gap = std::max(kMinGap_s, kGapIntervals * (std::isfinite(dt) ? dt : 0));
  return out;
}

// Linear interpolation of a series at increasing times.
struct Interpolator {
  const Series& s;
  std::size_t k = 0;
  enum Result { ok, outside, gap };
  Result operator()(double t, Eigen::Vector3d& v) {
    if (s.t.size() < 2 || t < s.t.front() || t > s.t.back()) return outside;
    while (k + 2 < s.t.size() && s.t[k + 1] <= t) ++k;
    const double t0 = s.t[k], t1 = s.t[k + 1];
    if (t == t0 || t == t1) {  // on a sample: no interval to bridge
      v = s.v[t == t0 ? k : k + 1];
      return ok;
    }
    if (t1 - t0 > s.max_gap) return gap;
    const double u = (t - t0) / (t1 - t0);
    v = s.v[k] + u * (s.v[k + 1] - s.v[k]);
    return ok;
  }
};

// `a` resampled at the times of `base`; rows outside `a` or inside a gap of it are counted.
Series resample(const Series& base, const Series& a, const std::string& dir, const std::string& base_file,
                const std::string& what, std::size_t& outside, std::size_t& in_gap, DecodeReport& rep,
                std::vector<Eigen::Vector3d>* a_at_base) {
  Series out;
  out.max_gap = base.max_gap;
  Interpolator f{a};
  for (std::size_t i = 0; i < base.t.size(); ++i) {
    Eigen::Vector3d v;
    const Interpolator::Result r = f(base.t[i], v);
    if (r != Interpolator::ok) {
      ++(r == Interpolator::outside ? outside : in_gap);
      rep.add(at(dir, base_file, base.line[i]) + (r == Interpolator::outside ? "outside the time span of " : "inside a gap of ") +
              what + ": row skipped");
      continue;
    }
    out.t.push_back(base.t[i]);
    out.v.push_back(base.v[i]);
    out.line.push_back(base.line[i]);
    a_at_base->push_back(v);
  }
  return out;
}

bool truthy(const std::string& s) {
  const std::string v = lower(s);
  return v == "true" || v == "1" || v == "yes" || v == "on";
}

std::string plural(std::size_t n, const char* what) { return std::to_string(n) + " " + what + (n == 1 ? "" : "s"); }

void read_location(const PhoneExport& ex, double t0_ns, const PhoneOptions& o, Dataset& ds, PhoneConversion& c) {
  const PhoneLocation& L = ex.location;
  PhoneConversion::Stream& s = c.location;
  std::vector<double> radii;
  double last_ns = 0;
  std::size_t last_line = 0;
  for (std::size_t i = 0; i < L.time_ns.size(); ++i) {
    ++s.rows;
    const std::string where = at(ex.dir, L.file, L.line[i]);
    if (!std::isfinite(L.time_ns[i])) {
      ++s.empty;
      c.report.add(where + "column 'time': an empty cell: row skipped");
      continue;
    }
    if (!ds.gnss.empty() && !(L.time_ns[i] > last_ns)) {
      ++s.not_later;
      c.report.add(where + "column 'time': " + ns_text(L.time_ns[i]) + (L.time_ns[i] == last_ns ? " repeats" : " is before") +
                   " line " + std::to_string(last_line) + "'s: row skipped");
      continue;
    }
    GnssSample g;
    g.t = (L.time_ns[i] - t0_ns) * 1e-9;
    g.lat_deg = L.lat[i];
    g.lon_deg = L.lon[i];
    g.alt_m = L.alt[i];
    if (!(std::abs(g.alt_m) <= kMaxAlt_m) || !(std::abs(g.lat_deg) <= 90) || !(std::abs(g.lon_deg) <= 180) ||
        (g.lat_deg == 0 && g.lon_deg == 0) || L.h_acc[i] < 0) {
      ++c.gnss_invalid;
      c.report.add(where + "no valid position (latitude, longitude or altitude empty or out of range, 0,0, or a "
                           "negative horizontalAccuracy): row skipped");
      continue;
    }
    if (L.h_acc[i] > 0) {
      g.h_acc_m = sigma_of_radius68(L.h_acc[i]);
      radii.push_back(L.h_acc[i]);
    } else {
      ++c.gnss_no_h_acc;
    }
    if (L.v_acc[i] > 0) g.v_acc_m = L.v_acc[i];
    const double v = L.speed[i], b = L.bearing[i];
    if (v >= o.min_speed_for_bearing_m_s && v <= kMaxSpeed_m_s && b >= 0 && b <= 360) {
      const double br = b * M_PI / 180;
      g.v_ned = Eigen::Vector3d(v * std::cos(br), v * std::sin(br), NAN);
      if (L.s_acc[i] > 0 && L.s_acc[i] <= kMaxSpeed_m_s) {  // the bearing's uncertainty across the track, where given
        const double across = L.b_acc[i] > 0 && L.b_acc[i] <= 180 ? v * L.b_acc[i] * M_PI / 180 : 0.0;
        g.s_acc_m_s = std::hypot(L.s_acc[i], across);
      }
      ++c.gnss_velocities;
    } else {
      ++c.gnss_no_velocity;
    }
    last_ns = L.time_ns[i];
    last_line = L.line[i];
    ds.gnss.push_back(g);
  }
  s.used = ds.gnss.size();
  c.median_h_acc_radius_m = median_of(radii);
}

void check_magnitude(const std::vector<Eigen::Vector3d>& v, double lo, double hi, const std::string& what, Dataset& ds) {
  std::vector<double> n;
  for (const auto& x : v) n.push_back(x.norm());
  const double m = median_of(n);
  if (!(m >= lo && m <= hi)) {
    char b[300];
    std::snprintf(b, sizeof b, "%s: median magnitude %.3g, outside the expected %.3g .. %.3g: check the units", what.c_str(), m, lo, hi);
    ds.warnings.push_back(b);
  }
}

}  // namespace

double sigma_of_radius68(double radius) { return radius / std::sqrt(-2 * std::log(1 - 0.68)); }

Eigen::Matrix3d phone_axes_to_frd() {
  Eigen::Matrix3d R;
  R << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  return R;
}

bool is_phone_export(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec) || fs::exists(fs::path(dir) / "imu.csv", ec)) return false;
  std::map<std::string, std::string> names;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file(ec)) names[e.path().filename().string()] = "";
  const auto has = [&](const char* n) { return !find_file(names, n).empty(); };
  return has("Gyroscope.csv") && (has("TotalAcceleration.csv") || (has("Accelerometer.csv") && has("Gravity.csv")));
}

PhoneExport read_phone_export(const std::string& dir) {
  std::map<std::string, std::string> files;
  std::vector<std::string> others;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir, 0, "", "no such folder", FieldKind::none);
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(dir, ec)) entries.push_back(e.path());
  std::sort(entries.begin(), entries.end());
  for (const fs::path& p : entries) {
    const std::string name = p.filename().string();
    bool used = false;
    for (const char* s : kStreams) used = used || lower(name) == lower(s);
    if (used && fs::is_regular_file(p, ec)) files[name] = read_file(p.string());
    else others.push_back(name + (fs::is_directory(p, ec) ? "/" : ""));
  }
  PhoneExport ex = parse_phone_export(files, dir);
  ex.unused_files.insert(ex.unused_files.end(), others.begin(), others.end());
  return ex;
}

PhoneExport parse_phone_export(const std::map<std::string, std::string>& files, const std::string& dir) {
  PhoneExport ex;
  ex.dir = dir;
  ex.gyro = stream(files, "Gyroscope.csv", dir);
  ex.total_accel = stream(files, "TotalAcceleration.csv", dir);
  if (!ex.total_accel.present()) {
    ex.user_accel = stream(files, "Accelerometer.csv", dir);
    ex.gravity = stream(files, "Gravity.csv", dir);
  }
  if (!ex.gyro.present() || !(ex.total_accel.present() || (ex.user_accel.present() && ex.gravity.present())))
    throw InputError(dir, 0, "", "not a Sensor Logger export: it needs Gyroscope.csv and TotalAcceleration.csv (or "
                                 "Accelerometer.csv and Gravity.csv)", FieldKind::none);
  ex.mag = stream(files, "Magnetometer.csv", dir);
  if (const std::string f = find_file(files, "Location.csv"); !f.empty()) {
    const CsvTable t = table(files.at(f), join(dir, f), {"time", "latitude", "longitude"},
                             {"altitude", "horizontalAccuracy", "verticalAccuracy", "speed", "bearing", "speedAccuracy",
                              "bearingAccuracy"});
    PhoneLocation& L = ex.location;
    L.file = f;
    L.line = t.line;
    const auto col = [&](const char* name) {
      const std::vector<double>* c = t.find(name);
      return c ? *c : std::vector<double>(t.rows(), NAN);
    };
    L.time_ns = col("time"), L.lat = col("latitude"), L.lon = col("longitude"), L.alt = col("altitude");
    L.h_acc = col("horizontalAccuracy"), L.v_acc = col("verticalAccuracy"), L.speed = col("speed");
    L.bearing = col("bearing"), L.s_acc = col("speedAccuracy"), L.b_acc = col("bearingAccuracy");
  }
  if (const std::string f = find_file(files, "Metadata.csv"); !f.empty()) ex.metadata = metadata(files.at(f), join(dir, f));
  for (const auto& [name, text] : files) {
    bool known = false;
    for (const char* s : kStreams) known = known || lower(name) == lower(s);
    const bool unused = !known || (ex.total_accel.present() && (lower(name) == "accelerometer.csv" || lower(name) == "gravity.csv"));
    if (unused) ex.unused_files.push_back(name);
  }
  return ex;
}

Dataset phone_to_dataset(const PhoneExport& ex, const PhoneOptions& options, PhoneConversion* conv_out) {
  Dataset ds;
  PhoneConversion c;
  const std::string name = fs::path(ex.dir).lexically_normal().filename().string();
  ds.dir = ex.dir;
  ds.info.name = name.empty() || name == "." ? "phone" : name;
  ds.info.R_body_sensor = options.R_body_sensor;
  const auto meta = [&](const char* key) {
    const auto it = ex.metadata.find(key);
    return it == ex.metadata.end() ? std::string() : it->second;
  };
  c.platform = lower(meta("platform"));
  c.device = meta("device name");
  c.app_version = meta("appVersion");
  const bool total = ex.total_accel.present();
  c.accel_source = total ? ex.total_accel.file : ex.user_accel.file + " + " + ex.gravity.file;
  if (!total && ex.metadata.empty())
    throw InputError(ex.dir, 0, "", "Accelerometer.csv + Gravity.csv without Metadata.csv: the platform, and so the sign of "
                                    "the acceleration (iOS and Android differ), cannot be told", FieldKind::none);
  if (!c.platform.empty() && c.platform != "android" && c.platform != "ios")
    throw InputError(join(ex.dir, "Metadata.csv"), 2, "platform", "expected android or ios, got '" + meta("platform") + "'");
  c.accel_negated = c.platform == "ios" && !truthy(meta("standardisation"));

  // The time origin: the whole UTC second at or before the first sample of any stream.
  double first_ns = INFINITY;
  for (const PhoneStream* s : {&ex.gyro, &ex.total_accel, &ex.user_accel, &ex.gravity, &ex.mag})
    for (double t : s->time_ns)
      if (std::isfinite(t)) {
        first_ns = std::min(first_ns, t);
        break;
      }
  for (double t : ex.location.time_ns)
    if (std::isfinite(t)) {
      first_ns = std::min(first_ns, t);
      break;
    }
  if (!std::isfinite(first_ns))
    throw InputError(join(ex.dir, ex.gyro.file), 0, "", "no row with a time", FieldKind::none);
  const double t0_s = std::floor(first_ns * 1e-9);
  const double t0_ns = t0_s * 1e9;
  c.start_utc = iso_utc(t0_s);

  DecodeReport& rep = c.report;
  const Series gyro = clean(ex.gyro, t0_ns, ex.dir, c.gyro, rep);
  Series accel;
  if (total) {
    accel = clean(ex.total_accel, t0_ns, ex.dir, c.accel, rep);
  } else {
    const Series user = clean(ex.user_accel, t0_ns, ex.dir, c.accel, rep);
    const Series grav = clean(ex.gravity, t0_ns, ex.dir, c.gravity, rep);
    std::vector<Eigen::Vector3d> g_at;
    accel = resample(user, grav, ex.dir, ex.user_accel.file, ex.gravity.file, c.accel_outside_gravity,
                     c.accel_in_gravity_gap, rep, &g_at);
    for (std::size_t i = 0; i < accel.v.size(); ++i) accel.v[i] += g_at[i];
    accel.max_gap = user.max_gap;
  }
  if (c.accel_negated)
    for (Eigen::Vector3d& v : accel.v) v = -v;
  std::vector<Eigen::Vector3d> f_at;
  const Series imu = resample(gyro, accel, ex.dir, ex.gyro.file, c.accel_source, c.imu_outside_accel, c.imu_in_accel_gap,
                              rep, &f_at);
  for (std::size_t i = 0; i < imu.t.size(); ++i) ds.imu.push_back({imu.t[i], f_at[i], imu.v[i]});
  if (ds.imu.size() < 2)
    throw InputError(ex.dir, 0, "", "fewer than two IMU samples where " + ex.gyro.file + " and " + c.accel_source +
                                        " overlap (" + std::to_string(ds.imu.size()) + ")", FieldKind::none);
  count_imu_gaps(ds.imu, c);
  if (ex.mag.present()) {
    const Series m = clean(ex.mag, t0_ns, ex.dir, c.mag, rep);
    for (std::size_t i = 0; i < m.t.size(); ++i) ds.mag.push_back({m.t[i], m.v[i]});
  }
  if (!ex.location.file.empty()) read_location(ex, t0_ns, options, ds, c);

  c.imu_samples = ds.imu.size();
  c.mag_samples = ds.mag.size();
  c.gnss_fixes = ds.gnss.size();
  c.t_first = ds.imu.front().t;
  c.t_last = ds.imu.back().t;
  ds.info.start_utc = c.start_utc;
  ds.info.time_origin = "seconds since " + c.start_utc + " (UTC), from the 'time' column (nanoseconds since the Unix epoch)";
  const std::string who = c.platform.empty() ? "" : " (" + c.platform + (c.device.empty() ? "" : ", " + c.device) +
                                                       (c.app_version.empty() ? "" : ", app " + c.app_version) + ")";
  ds.info.description = "Sensor Logger export " + ds.info.name + who + " decoded by imunav: IMU = " + ex.gyro.file +
                        " with " + c.accel_source + (c.accel_negated ? " (negated: iOS frames)" : "") +
                        " interpolated to its times" + (ds.mag.empty() ? "" : ", magnetometer = " + ex.mag.file) +
                        (ex.location.file.empty() ? "" : ", GNSS = " + ex.location.file +
                                                             " (h_acc = horizontalAccuracy / 1.510)") +
                        ". Phone axes (x right, y top, z out of the screen); sensor_to_body takes them to FRD.";

  const std::string where = ds.info.name + ": ";
  if (c.accel_negated)
    ds.warnings.push_back(where + "iOS without standardised frames (Metadata.csv standardisation '" + meta("standardisation") +
                          "'): the acceleration is negated to Android's convention (+9.81 on z lying face up)");
  char b[300];
  if (c.imu_gaps) {
    std::snprintf(b, sizeof b, "%s in the IMU stream (longer than 3 x the median interval); the largest %.4f s after t = %.4f s",
                  plural(c.imu_gaps, "gap").c_str(), c.largest_imu_gap_s, c.largest_imu_gap_t);
    ds.warnings.push_back(where + b);
  }
  const std::pair<const PhoneConversion::Stream*, std::string> streams[] = {
      {&c.gyro, ex.gyro.file}, {&c.accel, total ? ex.total_accel.file : ex.user_accel.file}, {&c.gravity, ex.gravity.file},
      {&c.mag, ex.mag.file}, {&c.location, ex.location.file}};
  for (const auto& [s, file] : streams) {
    if (s->empty) ds.warnings.push_back(where + file + ": " + plural(s->empty, "row") + " with an empty cell: skipped");
    if (s->not_later)
      ds.warnings.push_back(where + file + ": " + plural(s->not_later, "row") + " not later than the previous one: skipped");
  }
  const std::pair<std::size_t, std::string> skipped[] = {
      {c.imu_outside_accel, ex.gyro.file + ": " + plural(c.imu_outside_accel, "row") + " outside the time span of " + c.accel_source + ": skipped"},
      {c.imu_in_accel_gap, ex.gyro.file + ": " + plural(c.imu_in_accel_gap, "row") + " inside a gap of " + c.accel_source + ": skipped"},
      {c.accel_outside_gravity, ex.user_accel.file + ": " + plural(c.accel_outside_gravity, "row") + " outside the time span of " + ex.gravity.file + ": skipped"},
      {c.accel_in_gravity_gap, ex.user_accel.file + ": " + plural(c.accel_in_gravity_gap, "row") + " inside a gap of " + ex.gravity.file + ": skipped"},
      {c.gnss_invalid, ex.location.file + ": " + plural(c.gnss_invalid, "row") + " without a valid position: skipped"},
      {c.gnss_no_h_acc, ex.location.file + ": " + plural(c.gnss_no_h_acc, "fix") + " without horizontalAccuracy: h_acc empty (the configured default applies)"}};
  for (const auto& [n, text] : skipped)
    if (n) ds.warnings.push_back(where + text);
  check_magnitude(f_at, 7.0, 13.0, where + c.accel_source + " (m/s^2 expected)", ds);
  std::vector<Eigen::Vector3d> m;
  for (const MagSample& s : ds.mag) m.push_back(s.m_s);
  if (!m.empty()) check_magnitude(m, 15.0, 100.0, where + ex.mag.file + " (uT expected)", ds);
  if (conv_out) *conv_out = c;
  return ds;
}

}  // namespace imunav::io
