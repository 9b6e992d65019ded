// A PX4 ULog as a contract dataset (ulog_dataset.hpp): the topics that carry the IMU,
// magnetometer, GNSS and reference streams, their units, and a count of everything dropped.
#include <imunav/io/ulog_dataset.hpp>

#include <imunav/base/error.hpp>
#include <imunav/base/rpy_and_dates.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <set>

#include "stream_stats.hpp"

namespace imunav::io {
namespace {

constexpr double kGaussToMicrotesla = 100.0;
constexpr double kAttitudeMatch_s = 0.020;
constexpr std::uint32_t kRelativeTimestampInvalid = 0x7FFFFFFF;

const UlogSubscription* first_of(const UlogLog& log, const std::string& topic) {
  const auto subs = log.topic(topic);
  return subs.empty() ? nullptr : subs.front();
}

// A topic's fields by name, read per sample.
struct Topic {
  const UlogLog& log;
  const UlogSubscription& sub;
  UlogFieldRef sample_time;
  Topic(const UlogLog& l, const UlogSubscription& s) : log(l), sub(s), sample_time(l.field(s.format, "timestamp_sample")) {}
  UlogFieldRef f(const char* name) const { return log.field(sub.format, name); }
  double v(const UlogSample& x, const UlogFieldRef& r, std::size_t i = 0) const { return log.value(x, r, i); }
  // timestamp_sample where logged and set, else timestamp; seconds.
  double t(const UlogSample& x) const {
    const double ts = sample_time.found() ? log.value(x, sample_time) : NAN;
    return (ts > 0 ? ts : static_cast<double>(x.timestamp_us)) / 1e6;
  }
  Eigen::Vector3d vec(const UlogSample& x, const UlogFieldRef& r) const { return {v(x, r, 0), v(x, r, 1), v(x, r, 2)}; }
  Eigen::Vector3d xyz(const UlogSample& x, const UlogFieldRef& fx, const UlogFieldRef& fy, const UlogFieldRef& fz) const {
    return {v(x, fx), v(x, fy), v(x, fz)};
  }
  std::string name() const { return sub.topic + " " + std::to_string(sub.multi_id); }
};

bool later(double t, double prev, bool have) { return std::isfinite(t) && (!have || t > prev); }

void read_imu_combined(const Topic& tp, Dataset& ds, UlogConversion& c) {
  const UlogFieldRef gyro = tp.f("gyro_rad"), accel = tp.f("accelerometer_m_s2"),
                     rel = tp.f("accelerometer_timestamp_relative");
  for (const UlogSample& x : tp.sub.samples) {
    if (rel.found() && static_cast<std::int64_t>(tp.v(x, rel)) == kRelativeTimestampInvalid) {
      ++c.accel_invalid;
      continue;
    }
    ImuSample s{static_cast<double>(x.timestamp_us) / 1e6, tp.vec(x, accel), tp.vec(x, gyro)};
    if (!s.f_s.allFinite() || !s.w_s.allFinite() || !later(s.t, ds.imu.empty() ? 0 : ds.imu.back().t, !ds.imu.empty())) {
      ++c.imu_dropped;
      continue;
    }
    ds.imu.push_back(s);
  }
}

// sensor_gyro with sensor_accel interpolated to the gyro's sample times.
void read_imu_raw(const Topic& g, const Topic& a, Dataset& ds, UlogConversion& c) {
  std::vector<std::pair<double, Eigen::Vector3d>> acc;
  const UlogFieldRef ax = a.f("x"), ay = a.f("y"), az = a.f("z"), gx = g.f("x"), gy = g.f("y"), gz = g.f("z");
  for (const UlogSample& x : a.sub.samples) {
    const double t = a.t(x);
    const Eigen::Vector3d f = a.xyz(x, ax, ay, az);
    if (f.allFinite() && later(t, acc.empty() ? 0 : acc.back().first, !acc.empty())) acc.emplace_back(t, f);
    else ++c.imu_dropped;
  }
  std::size_t k = 0;
  for (const UlogSample& x : g.sub.samples) {
    const double t = g.t(x);
    const Eigen::Vector3d w = g.xyz(x, gx, gy, gz);
    while (k + 1 < acc.size() && acc[k + 1].first < t) ++k;
    if (acc.size() < 2 || !w.allFinite() || t < acc.front().first || t > acc.back().first ||
        !later(t, ds.imu.empty() ? 0 : ds.imu.back().t, !ds.imu.empty())) {
      ++c.imu_dropped;
      continue;
    }
    const auto& [t0, f0] = acc[k];
    const auto& [t1, f1] = acc[std::min(k + 1, acc.size() - 1)];
    const double u = t1 > t0 ? (t - t0) / (t1 - t0) : 0.0;
    ds.imu.push_back({t, f0 + u * (f1 - f0), w});
  }
}

// Every instance of the magnetometer topic; the one that looks most like the Earth's field.
// vehicle_magnetometer first: PX4's sensors module publishes it calibrated (offsets, scales) and
// rotated into the FRD body frame, as sensor_combined is, and EKF2 fuses it. sensor_mag is the
// driver's output, in the sensor board's frame and uncalibrated: taken only without the former.
void read_mag(const UlogLog& log, Dataset& ds, UlogConversion& c) {
  std::string topic = "vehicle_magnetometer";
  std::vector<const UlogSubscription*> subs = log.topic(topic);
  if (subs.empty()) subs = log.topic(topic = "sensor_mag");
  if (subs.empty()) return;
  struct Candidate {
    std::vector<MagSample> samples;
    std::size_t dropped = 0;
    double median = NAN, spread = NAN, misfit = NAN;
    int multi_id = 0;
  };
  std::vector<Candidate> cands;
  for (const UlogSubscription* s : subs) {
    const Topic tp(log, *s);
    const UlogFieldRef ga = tp.f("magnetometer_ga"), x = tp.f("x"), y = tp.f("y"), z = tp.f("z");
    Candidate cd;
    cd.multi_id = s->multi_id;
    std::vector<double> norms;
    for (const UlogSample& m : s->samples) {
      const Eigen::Vector3d v = (ga.found() ? tp.vec(m, ga) : tp.xyz(m, x, y, z)) * kGaussToMicrotesla;
      const double t = tp.t(m);
      if (!v.allFinite() || !later(t, cd.samples.empty() ? 0 : cd.samples.back().t, !cd.samples.empty())) {
        ++cd.dropped;
        continue;
      }
      cd.samples.push_back({t, v});
      norms.push_back(v.norm());
    }
    if (!norms.empty()) {
      const FieldFit f = field_fit(norms);
      cd.median = f.median;
      cd.spread = f.spread;
      cd.misfit = f.misfit;
    }
    cands.push_back(std::move(cd));
  }
  int best = -1;
  for (std::size_t i = 0; i < cands.size(); ++i) {
    const Candidate& cd = cands[i];
    if (cd.samples.size() < 2) continue;
    if (best < 0 || cd.misfit < cands[best].misfit ||
        (cd.misfit == cands[best].misfit && cd.spread < cands[best].spread))
      best = static_cast<int>(i);
  }
  for (std::size_t i = 0; i < cands.size(); ++i) {
    char b[200];
    std::snprintf(b, sizeof b, "%s %d: %zu samples, median |m| %.1f uT, spread %.1f %%%s", topic.c_str(),
                  cands[i].multi_id, cands[i].samples.size(), cands[i].median, 100 * cands[i].spread,
                  static_cast<int>(i) == best ? " (taken)" : "");
    c.mag_candidates.push_back(b);
  }
  if (best < 0) return;
  c.mag_topic = topic;
  c.mag_instance = cands[best].multi_id;
  c.mag_dropped = cands[best].dropped;
  ds.mag = std::move(cands[best].samples);
  if (topic == "sensor_mag")
    ds.warnings.push_back(std::string(log.path) + ": no vehicle_magnetometer: the magnetometer is sensor_mag " +
                          std::to_string(c.mag_instance) +
                          ", uncalibrated and in the sensor board's frame (the filter's magnetometer bias states "
                          "and the magnetometer check must take up the difference)");
  if (cands[best].misfit > 0) {
    char b[200];
    std::snprintf(b, sizeof b, "%s %d: median field %.1f uT is outside the Earth's 22-67 uT (no instance is inside): "
                  "check the units or the calibration", topic.c_str(), c.mag_instance, cands[best].median);
    ds.warnings.push_back(b);
  }
}

std::string iso_utc(std::uint64_t utc_us) {
  const std::time_t s = static_cast<std::time_t>(utc_us / 1000000);
  std::tm tm{};
  if (!gmtime_r(&s, &tm)) return "";
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return is_iso8601(b) ? b : "";
}

// The GNSS fixes; the median geoid separation (ellipsoid minus MSL) where both are logged.
double read_gnss(const UlogLog& log, Dataset& ds, UlogConversion& c) {
  std::string topic = "vehicle_gps_position";
  const UlogSubscription* s = first_of(log, topic);
  if (!s) s = first_of(log, topic = "sensor_gps");
  if (!s) return NAN;
  const Topic tp(log, *s);
  c.gnss_topic = topic;
  c.gnss_instance = s->multi_id;
  UlogFieldRef lat = tp.f("lat"), lon = tp.f("lon");
  if (!lat.found()) lat = tp.f("latitude_deg"), lon = tp.f("longitude_deg");
  const bool lat_int = lat.basic != UlogBasic::float32 && lat.basic != UlogBasic::float64;
  UlogFieldRef h_ell = tp.f("alt_ellipsoid"), h_msl = tp.f("alt");
  const bool mm = h_ell.found() || h_msl.found();
  if (!mm) h_ell = tp.f("altitude_ellipsoid_m"), h_msl = tp.f("altitude_msl_m");
  const UlogFieldRef eph = tp.f("eph"), epv = tp.f("epv"), sacc = tp.f("s_variance_m_s"), fix = tp.f("fix_type"),
                     vn = tp.f("vel_n_m_s"), ve = tp.f("vel_e_m_s"), vd = tp.f("vel_d_m_s"),
                     vvalid = tp.f("vel_ned_valid"), utc = tp.f("time_utc_usec");
  std::vector<double> separation;
  const double scale = mm ? 1e-3 : 1.0;
  for (const UlogSample& x : s->samples) {
    const double ft = tp.v(x, fix);
    if (!(ft >= 3 && ft <= 6)) {
      ++c.gnss_no_fix;
      continue;
    }
    GnssSample g;
    g.t = tp.t(x);
    g.lat_deg = tp.v(x, lat) * (lat_int ? 1e-7 : 1.0);
    g.lon_deg = tp.v(x, lon) * (lat_int ? 1e-7 : 1.0);
    const double e = tp.v(x, h_ell) * scale, m = tp.v(x, h_msl) * scale;
    const bool have_ell = std::isfinite(e) && !(e == 0 && std::isfinite(m) && m != 0);
    g.alt_m = have_ell ? e : m;
    if (!have_ell) ++c.gnss_alt_msl;
    if (have_ell && std::isfinite(m)) separation.push_back(e - m);
    const auto sigma = [](double v) { return std::isfinite(v) && v > 0 ? v : NAN; };
    g.h_acc_m = sigma(tp.v(x, eph));
    g.v_acc_m = sigma(tp.v(x, epv));
    g.s_acc_m_s = sigma(tp.v(x, sacc));
    const Eigen::Vector3d v(tp.v(x, vn), tp.v(x, ve), tp.v(x, vd));
    if (v.allFinite() && (!vvalid.found() || tp.v(x, vvalid) != 0)) g.v_ned = v;
    g.fix = static_cast<int>(ft);
    if (!std::isfinite(g.alt_m) || !(std::abs(g.lat_deg) <= 90) || !(std::abs(g.lon_deg) <= 180) ||
        !later(g.t, ds.gnss.empty() ? 0 : ds.gnss.back().t, !ds.gnss.empty())) {
      ++c.gnss_dropped;
      continue;
    }
    if (ds.gnss.empty()) {
      const double u = tp.v(x, utc);
      if (u > 0 && u < 1e17) c.start_utc = iso_utc(static_cast<std::uint64_t>(u));
    }
    ds.gnss.push_back(g);
  }
  return median_of(separation);
}

// vehicle_global_position with the nearest vehicle_attitude as the (not independent) reference.
void read_truth(const UlogLog& log, double geoid_separation, Dataset& ds, UlogConversion& c) {
  const UlogSubscription* s = first_of(log, "vehicle_global_position");
  if (!s) return;
  const Topic tp(log, *s);
  c.truth_topic = "vehicle_global_position";
  const UlogFieldRef lat = tp.f("lat"), lon = tp.f("lon"), h_ell = tp.f("alt_ellipsoid"), h_msl = tp.f("alt"),
                     vn = tp.f("vel_n"), ve = tp.f("vel_e"), vd = tp.f("vel_d");
  std::vector<std::pair<double, Eigen::Vector4d>> att;
  if (const UlogSubscription* a = first_of(log, "vehicle_attitude")) {
    const Topic ta(log, *a);
    const UlogFieldRef q = ta.f("q");
    c.truth_topic += " + vehicle_attitude";
    for (const UlogSample& x : a->samples) {
      const Eigen::Vector4d v(ta.v(x, q, 0), ta.v(x, q, 1), ta.v(x, q, 2), ta.v(x, q, 3));
      const double t = ta.t(x);
      if (v.allFinite() && std::abs(v.norm() - 1) < 1e-3 && later(t, att.empty() ? 0 : att.back().first, !att.empty()))
        att.emplace_back(t, v);
    }
  }
  std::size_t k = 0;
  for (const UlogSample& x : s->samples) {
    TruthSample r;
    r.t = tp.t(x);
    r.lat_deg = tp.v(x, lat);
    r.lon_deg = tp.v(x, lon);
    const double e = tp.v(x, h_ell);
    r.alt_m = std::isfinite(e) ? e : tp.v(x, h_msl) + (std::isfinite(geoid_separation) ? geoid_separation : 0.0);
    const Eigen::Vector3d v(tp.v(x, vn), tp.v(x, ve), tp.v(x, vd));
    if (v.allFinite()) r.v_ned = v;
    while (k + 1 < att.size() && att[k + 1].first <= r.t) ++k;
    double best = kAttitudeMatch_s;
    for (std::size_t j = k; j < std::min(k + 2, att.size()); ++j)
      if (std::abs(att[j].first - r.t) <= best) {
        best = std::abs(att[j].first - r.t);
        r.q_nb = att[j].second;
      }
    if (!std::isfinite(r.alt_m) || !(std::abs(r.lat_deg) <= 90) || !(std::abs(r.lon_deg) <= 180) ||
        !later(r.t, ds.truth.empty() ? 0 : ds.truth.back().t, !ds.truth.empty())) {
      ++c.truth_dropped;
      continue;
    }
    ds.truth.push_back(r);
  }
  if (!h_ell.found() && !ds.truth.empty())
    ds.warnings.push_back(std::string(log.path) + ": vehicle_global_position has no alt_ellipsoid: truth alt = alt (MSL)" +
                          (std::isfinite(geoid_separation) ? " + the GNSS receiver's geoid separation" : ", no geoid separation known"));
}

std::string plural(std::size_t n, const char* what) { return std::to_string(n) + " " + what + (n == 1 ? "" : "s"); }

}  // namespace

Dataset ulog_to_dataset(const UlogLog& log, const UlogOptions& options, UlogConversion* conv_out) {
  Dataset ds;
  UlogConversion c;
  const std::string name = std::filesystem::path(log.path).filename().string();
  ds.dir = log.path;
  ds.info.name = std::filesystem::path(log.path).stem().string();
  ds.info.R_body_sensor = options.R_body_sensor;

  if (const UlogSubscription* sc = first_of(log, "sensor_combined")) {
    c.imu_topic = "sensor_combined";
    read_imu_combined(Topic(log, *sc), ds, c);
  } else {
    const UlogSubscription* g = first_of(log, "sensor_gyro");
    const UlogSubscription* a = first_of(log, "sensor_accel");
    if (!g || !a) {
      std::string topics;
      std::set<std::string> seen;
      for (const auto& s : log.subscriptions)
        if (seen.insert(s.topic).second) topics += (topics.empty() ? "" : ", ") + s.topic;
      throw InputError(log.path, 0, "", "no IMU topic: neither sensor_combined nor sensor_gyro with sensor_accel is logged (topics: " +
                                            (topics.empty() ? std::string("none") : topics) + ")",
                       FieldKind::none);
    }
    c.imu_topic = "sensor_gyro + sensor_accel";
    read_imu_raw(Topic(log, *g), Topic(log, *a), ds, c);
    ds.warnings.push_back(name + ": no sensor_combined: IMU from the raw sensor_gyro / sensor_accel (instance 0), in the "
                                 "board frame and without PX4's calibration");
  }
  if (ds.imu.size() < 2)
    throw InputError(log.path, 0, "", c.imu_topic + ": fewer than two usable IMU samples (" +
                                          std::to_string(ds.imu.size()) + ")", FieldKind::none);
  count_imu_gaps(ds.imu, c);
  read_mag(log, ds, c);
  const double separation = read_gnss(log, ds, c);
  if (options.truth) read_truth(log, separation, ds, c);

  c.imu_samples = ds.imu.size();
  c.mag_samples = ds.mag.size();
  c.gnss_fixes = ds.gnss.size();
  c.truth_samples = ds.truth.size();
  c.t_first = ds.imu.front().t;
  c.t_last = ds.imu.back().t;
  std::set<std::string> used = {c.imu_topic == "sensor_combined" ? "sensor_combined" : "sensor_gyro",
                                c.imu_topic == "sensor_combined" ? "" : "sensor_accel", c.mag_topic, c.gnss_topic,
                                c.truth_topic.empty() ? "" : "vehicle_global_position",
                                c.truth_topic.find("attitude") != std::string::npos ? "vehicle_attitude" : ""};
  for (const auto& s : log.subscriptions) {
    const bool taken = used.count(s.topic) &&
                       (s.topic == c.mag_topic ? s.multi_id == c.mag_instance
                                               : s.topic == c.gnss_topic ? s.multi_id == c.gnss_instance : s.multi_id == 0);
    if (!taken) c.unused_topics.push_back(s.topic + " " + std::to_string(s.multi_id) + " (" + plural(s.samples.size(), "message") + ")");
  }

  ds.info.start_utc = c.start_utc;
  char b[512];
  std::snprintf(b, sizeof b, "PX4 timestamps: t = timestamp (timestamp_sample where logged) / 1e6, seconds since the autopilot "
                "booted; the first IMU sample is at t = %.6f s. Not UTC.", c.t_first);
  ds.info.time_origin = b;
  if (!c.start_utc.empty()) ds.info.time_origin += " The first GNSS fix (UTC " + c.start_utc + ") is at t = " + std::to_string(ds.gnss.front().t) + " s.";
  const std::string sys = log.info_text("sys_name"), hw = log.info_text("ver_hw"), sw = log.info_text("ver_sw");
  ds.info.description = "PX4 ULog " + name + (sys.empty() && hw.empty() ? "" : " (" + sys + (hw.empty() ? "" : " " + hw) + (sw.empty() ? "" : ", " + sw) + ")") +
                        " decoded by imunav: IMU = " + c.imu_topic +
                        (c.mag_topic.empty() ? "" : ", magnetometer = " + c.mag_topic + " " + std::to_string(c.mag_instance) + " (gauss x 100 = uT)") +
                        (c.gnss_topic.empty() ? "" : ", GNSS = " + c.gnss_topic + " (fix_type 3..6)") + ". Body frame FRD as PX4 logs it.";
  if (!ds.truth.empty()) {
    ds.info.truth_source = c.truth_topic + ": PX4's own EKF2 estimate from the same sensors";
    ds.info.truth_independent = false;
  }

  if (log.report.dropouts) {
    std::snprintf(b, sizeof b, "%s: %s of logged messages, %llu ms lost in total (the logger could not keep up): missing samples are not filled in",
                  name.c_str(), plural(log.report.dropouts, "dropout").c_str(), static_cast<unsigned long long>(log.report.dropout_ms));
    ds.warnings.push_back(b);
  }
  if (c.imu_gaps) {
    std::snprintf(b, sizeof b, "%s: %s in the IMU stream (longer than 3 x the median interval); the largest %.4f s after t = %.4f s",
                  name.c_str(), plural(c.imu_gaps, "gap").c_str(), c.largest_imu_gap_s, c.largest_imu_gap_t);
    ds.warnings.push_back(b);
  }
  const std::pair<std::size_t, std::string> dropped[] = {
      {c.imu_dropped, c.imu_topic + ": " + plural(c.imu_dropped, "sample") + " non-finite or not later than the previous one: dropped"},
      {c.accel_invalid, "sensor_combined: " + plural(c.accel_invalid, "sample") + " with an invalid accelerometer timestamp: dropped"},
      {c.mag_dropped, c.mag_topic + ": " + plural(c.mag_dropped, "sample") + " non-finite or not later than the previous one: dropped"},
      {c.gnss_no_fix, c.gnss_topic + ": " + plural(c.gnss_no_fix, "message") + " without a 3D fix (fix_type not 3..6): not used"},
      {c.gnss_dropped, c.gnss_topic + ": " + plural(c.gnss_dropped, "fix") + " with an invalid position or not later than the previous one: dropped"},
      {c.gnss_alt_msl, c.gnss_topic + ": " + plural(c.gnss_alt_msl, "fix") + " without an ellipsoidal height: alt is the MSL height there"},
      {c.truth_dropped, "vehicle_global_position: " + plural(c.truth_dropped, "sample") + " invalid or not later than the previous one: dropped"}};
  for (const auto& [n, text] : dropped)
    if (n) ds.warnings.push_back(name + ": " + text);
  if (conv_out) *conv_out = c;
  return ds;
}

}  // namespace imunav::io
