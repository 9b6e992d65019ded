// A ROS 2 bag as a contract dataset (ros2_dataset.hpp): the topics chosen by message type (or
// named), FLU -> FRD, tesla -> microtesla, the NavSatFix covariance as 1-sigma accuracies, and a
// count of everything dropped.
#include <imunav/io/ros2_dataset.hpp>

#include <imunav/base/error.hpp>
#include <imunav/base/rpy_and_dates.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>

#include "ros2_reference.hpp"
#include "stream_stats.hpp"

namespace imunav::io {
namespace {

constexpr double kTeslaToMicrotesla = 1e6;
constexpr double kUnixYear2000 = 946684800.0, kUnixYear2100 = 4102444800.0;

const char* type_name(RosType k) {
  switch (k) {
    case RosType::imu: return "sensor_msgs/msg/Imu";
    case RosType::magnetic_field: return "sensor_msgs/msg/MagneticField";
    case RosType::nav_sat_fix: return "sensor_msgs/msg/NavSatFix";
    case RosType::odometry: return "nav_msgs/msg/Odometry";
    default: return "";
  }
}

std::size_t decoded(const RosTopic& t) { return t.imu.size() + t.mag.size() + t.fix.size() + t.odom.size(); }

std::string plural(std::size_t n, const char* what) { return std::to_string(n) + " " + what + (n == 1 ? "" : "s"); }

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// REP-103 FLU -> FRD, unless the frame says it is NED / FRD already (REP-145's "_ned" suffix).
// (+ 0.0: a zero stays 0, not -0, in the CSV files.)
Eigen::Vector3d to_frd(const Eigen::Vector3d& v, bool ned) {
  return ned ? v : Eigen::Vector3d(v.x(), -v.y() + 0.0, -v.z() + 0.0);
}

double sample_time(const RosStamp& s, RosConversion& c) {
  if (s.header.zero()) {
    ++c.receive_time_used;
    return static_cast<double>(s.receive_ns) * 1e-9;
  }
  return s.header.seconds();
}

// Sorted by t (stable); samples not later than the previous one dropped. Returns the number dropped.
template <class S>
std::size_t sort_stream(std::vector<S>& v, RosConversion& c) {
  for (std::size_t i = 1; i < v.size(); ++i)
    if (v[i].t < v[i - 1].t) ++c.out_of_order;
  std::stable_sort(v.begin(), v.end(), [](const S& a, const S& b) { return a.t < b.t; });
  std::vector<S> out;
  out.reserve(v.size());
  for (const S& s : v)
    if (out.empty() || s.t > out.back().t) out.push_back(s);
  const std::size_t dropped = v.size() - out.size();
  v = std::move(out);
  return dropped;
}

std::vector<const RosTopic*> of_kind(const RosBag& bag, RosType kind) {
  std::vector<const RosTopic*> out;
  for (const RosTopic& t : bag.topics)
    if (t.kind == kind) out.push_back(&t);
  return out;
}

std::string topic_list(const RosBag& bag) {
  std::string s;
  for (const RosTopic& t : bag.topics) s += (s.empty() ? "" : ", ") + t.name + " (" + t.type + ")";
  return s.empty() ? "none" : s;
}

// The topic named for `key` in the options (nullptr if none is named); InputError if it is
// missing or of another type.
const RosTopic* named(const RosBag& bag, const RosOptions& o, const char* key, RosType kind) {
  const auto it = o.topics.find(key);
  if (it == o.topics.end()) return nullptr;
  const RosTopic* t = bag.topic(it->second);
  if (!t)
    throw InputError(bag.path, 0, "", std::string("topic '") + it->second + "' (given for " + key +
                                          ") is not in the bag (topics: " + topic_list(bag) + ")", FieldKind::none);
  if (t->kind != kind)
    throw InputError(bag.path, 0, "", std::string("topic '") + it->second + "' (given for " + key + ") is a " + t->type +
                                          ", not a " + type_name(kind), FieldKind::none);
  return t;
}

// Of several topics of a type: the one with the most decoded messages (the first on a tie).
const RosTopic* most_messages(const std::vector<const RosTopic*>& ts) {
  const RosTopic* best = nullptr;
  for (const RosTopic* t : ts)
    if (!best || decoded(*t) > decoded(*best)) best = t;
  return best;
}

void read_imu(const RosTopic& tp, Dataset& ds, RosConversion& c) {
  c.imu_topic = tp.name;
  if (!tp.imu.empty()) {
    c.imu_frame = tp.imu.front().header.frame_id;
    c.imu_ned = ends_with(c.imu_frame, "_ned");
  }
  for (const RosImu& m : tp.imu) {
    if (m.angular_velocity_covariance[0] == -1 || m.linear_acceleration_covariance[0] == -1) {
      ++c.imu_no_data;
      ++c.imu_dropped;
      continue;
    }
    const bool ned = ends_with(m.header.frame_id, "_ned");
    ImuSample s{sample_time(m, c), to_frd(m.linear_acceleration, ned), to_frd(m.angular_velocity, ned)};
    if (!std::isfinite(s.t) || !s.f_s.allFinite() || !s.w_s.allFinite()) {
      ++c.imu_dropped;
      continue;
    }
    ds.imu.push_back(s);
  }
  c.imu_dropped += sort_stream(ds.imu, c);
}

struct MagCandidate {
  std::vector<MagSample> samples;
  std::size_t dropped = 0, no_data = 0;
  double median = NAN, spread = NAN, misfit = NAN;
};

MagCandidate read_mag_topic(const RosTopic& tp, RosConversion& c) {
  MagCandidate cd;
  RosConversion scratch;  // counts of a topic that may not be taken
  for (const RosMagneticField& m : tp.mag) {
    if (m.magnetic_field_covariance[0] == -1) {
      ++cd.no_data;
      ++cd.dropped;
      continue;
    }
    const MagSample s{sample_time(m, scratch), to_frd(m.magnetic_field, ends_with(m.header.frame_id, "_ned")) * kTeslaToMicrotesla};
    if (!std::isfinite(s.t) || !s.m_s.allFinite()) {
      ++cd.dropped;
      continue;
    }
    cd.samples.push_back(s);
  }
  cd.dropped += sort_stream(cd.samples, scratch);
  std::vector<double> norms;
  for (const MagSample& s : cd.samples) norms.push_back(s.m_s.norm());
  if (!norms.empty()) {
    const FieldFit f = field_fit(norms);
    cd.median = f.median;
    cd.spread = f.spread;
    cd.misfit = f.misfit;
  }
  (void)c;
  return cd;
}

void read_mag(const RosBag& bag, const RosOptions& o, Dataset& ds, RosConversion& c) {
  const std::vector<const RosTopic*> ts = of_kind(bag, RosType::magnetic_field);
  if (ts.empty()) return;
  const RosTopic* given = named(bag, o, "mag", RosType::magnetic_field);
  std::vector<MagCandidate> cands;
  for (const RosTopic* t : ts) cands.push_back(read_mag_topic(*t, c));
  int best = -1;
  for (std::size_t i = 0; i < ts.size(); ++i) {
    if (given) {
      if (ts[i] == given) best = static_cast<int>(i);
      continue;
    }
    const MagCandidate& cd = cands[i];
    if (cd.samples.size() < 2) continue;
    if (best < 0 || cd.misfit < cands[best].misfit || (cd.misfit == cands[best].misfit && cd.spread < cands[best].spread))
      best = static_cast<int>(i);
  }
  for (std::size_t i = 0; i < ts.size(); ++i) {
    char b[256];
    std::snprintf(b, sizeof b, "magnetometer %s: %zu samples, median |m| %.1f uT, spread %.1f %%%s", ts[i]->name.c_str(),
                  cands[i].samples.size(), cands[i].median, 100 * cands[i].spread, static_cast<int>(i) == best ? " (taken)" : "");
    c.candidates.push_back(b);
  }
  if (best < 0) return;
  MagCandidate& cd = cands[best];
  c.mag_topic = ts[best]->name;
  c.mag_dropped = cd.dropped;
  c.mag_no_data = cd.no_data;
  if (!ts[best]->mag.empty()) c.mag_frame = ts[best]->mag.front().header.frame_id;
  // The counts of the taken topic's times (zero stamps, order) into the conversion.
  for (const RosMagneticField& m : ts[best]->mag)
    if (m.header.zero() && m.magnetic_field_covariance[0] != -1) ++c.receive_time_used;
  ds.mag = std::move(cd.samples);
  if (cd.misfit > 0) {
    char b[256];
    std::snprintf(b, sizeof b, "%s: median field %.1f uT is outside the Earth's 22-67 uT: check the units (tesla) or the calibration",
                  c.mag_topic.c_str(), cd.median);
    ds.warnings.push_back(b);
  }
}

// status -1 not used; fix 3 (STATUS_FIX) or 4 (SBAS / GBAS augmented).
void read_gnss(const RosTopic& tp, Dataset& ds, RosConversion& c) {
  c.gnss_topic = tp.name;
  if (!tp.fix.empty()) c.gnss_frame = tp.fix.front().header.frame_id;
  for (const RosNavSatFix& m : tp.fix) {
    if (m.status < 0) {
      ++c.gnss_no_fix;
      continue;
    }
    GnssSample g;
    g.t = sample_time(m, c);
    g.lat_deg = m.latitude;
    g.lon_deg = m.longitude;
    g.alt_m = m.altitude;
    g.fix = m.status == 0 ? 3 : 4;
    if (m.position_covariance_type >= 1) {
      const auto& cv = m.position_covariance;  // ENU, row-major: [0] EE, [4] NN, [8] UU
      const double h = std::sqrt((cv[0] + cv[4]) / 2), v = std::sqrt(cv[8]);
      if (std::isfinite(h) && h > 0) g.h_acc_m = h;
      if (std::isfinite(v) && v > 0) g.v_acc_m = v;
    }
    if (!std::isfinite(g.t) || !std::isfinite(g.alt_m) || !(std::abs(g.lat_deg) <= 90) || !(std::abs(g.lon_deg) <= 180)) {
      ++c.gnss_dropped;
      continue;
    }
    ds.gnss.push_back(g);
  }
  c.gnss_dropped += sort_stream(ds.gnss, c);
}

// The Odometry topic as truth.csv: the named one, or of those that can be placed the one whose
// fit to the GNSS leaves the least. Each topic's outcome is a candidate line; `why` collects the
// reasons of the topics not placed, for the list of unused topics.
void read_reference(const RosBag& bag, const RosOptions& o, Dataset& ds, RosConversion& c,
                    std::map<std::string, std::string>& why) {
  const std::vector<const RosTopic*> ts = of_kind(bag, RosType::odometry);
  if (ts.empty()) return;
  const RosTopic* given = named(bag, o, "reference", RosType::odometry);
  std::vector<detail::OdometryPlacement> fits;
  int best = -1;
  for (std::size_t i = 0; i < ts.size(); ++i) {
    fits.push_back(given && ts[i] != given ? detail::OdometryPlacement{} : detail::place_odometry(*ts[i], ds.gnss));
    if (given && ts[i] != given) fits.back().why = "another topic is named as the reference";
    const detail::OdometryPlacement& f = fits.back();
    if (f.placed && (best < 0 || f.rms_horizontal_m < fits[best].rms_horizontal_m)) best = static_cast<int>(i);
  }
  for (std::size_t i = 0; i < ts.size(); ++i) {
    const detail::OdometryPlacement& f = fits[i];
    char b[512];
    if (f.placed)
      std::snprintf(b, sizeof b, "reference %s: %zu messages, frame '%s': placed by a fit to %zu GNSS fixes, rotated %.2f deg to "
                    "east-north-up, residual %.2f m RMS horizontal, %.2f m vertical%s",
                    ts[i]->name.c_str(), f.samples, f.frame.c_str(), f.fixes, f.psi_deg, f.rms_horizontal_m, f.rms_vertical_m,
                    static_cast<int>(i) == best ? " (taken)" : " (not taken: another fits better)");
    else
      std::snprintf(b, sizeof b, "reference %s: %zu messages, not placed: %s", ts[i]->name.c_str(), ts[i]->odom.size(), f.why.c_str());
    c.candidates.push_back(b);
    if (static_cast<int>(i) != best) why[ts[i]->name] = f.placed ? "another reference fits the GNSS better" : f.why;
  }
  if (best < 0) {
    for (std::size_t i = 0; i < ts.size(); ++i)
      if (ts[i] == given) ds.warnings.push_back(given->name + ": not used as the reference: " + fits[i].why);
    return;
  }
  detail::OdometryPlacement& f = fits[best];
  c.reference_topic = ts[best]->name;
  c.reference_frame = f.frame;
  c.reference_child_frame = f.child_frame;
  c.reference_samples = f.samples;
  c.reference_dropped = f.dropped;
  c.reference_fixes = f.fixes;
  c.reference_psi_deg = f.psi_deg;
  c.reference_rms_m = f.rms_horizontal_m;
  ds.truth = std::move(f.truth);
  char b[768];
  std::snprintf(b, sizeof b, "nav_msgs/msg/Odometry %s (pose of '%s' in frame '%s'%s%s), placed on the Earth by a fit to the GNSS "
                "fixes of %s (%zu fixes: rotated %.2f deg to east-north-up, residual %.2f m RMS horizontal): fitted to the same "
                "fixes, not independent",
                c.reference_topic.c_str(), f.child_frame.c_str(), f.frame.c_str(), f.attitude ? ", attitude" : ", no attitude",
                f.velocity ? " and velocity" : "", c.gnss_topic.c_str(), f.fixes, f.psi_deg, f.rms_horizontal_m);
  ds.info.truth_source = b;
  ds.info.truth_independent = false;
  if (f.attitude && f.child_frame != c.imu_frame)
    ds.warnings.push_back(c.reference_topic + ": the reference is the pose of '" + f.child_frame + "', the IMU's frame is '" +
                          c.imu_frame + "': both are taken as the same point and axes (no tf is read)");
  if (!f.attitude)
    ds.warnings.push_back(c.reference_topic + ": some messages have no unit orientation quaternion: truth.csv has no attitude");
}

std::string iso_utc(double unix_s) {
  const std::time_t s = static_cast<std::time_t>(std::floor(unix_s));
  std::tm tm{};
  if (!gmtime_r(&s, &tm)) return "";
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return is_iso8601(b) ? b : "";
}

std::string bag_name(const std::string& path) {
  const std::filesystem::path p = std::filesystem::path(path).lexically_normal();
  std::string n = (p.has_filename() ? p : p.parent_path()).filename().string();
  if (std::filesystem::is_regular_file(path)) n = std::filesystem::path(n).stem().string();
  return n;
}

}  // namespace

Dataset ros2_to_dataset(const RosBag& bag, const RosOptions& options, RosConversion* conv_out) {
  Dataset ds;
  RosConversion c;
  const std::string name = bag_name(bag.path);
  ds.dir = bag.path;
  ds.info.name = name;
  ds.info.R_body_sensor = options.R_body_sensor;

  const std::vector<const RosTopic*> imus = of_kind(bag, RosType::imu);
  const RosTopic* imu = named(bag, options, "imu", RosType::imu);
  if (!imu) imu = most_messages(imus);
  if (!imu)
    throw InputError(bag.path, 0, "", "no IMU topic: no topic of type sensor_msgs/msg/Imu (topics: " + topic_list(bag) + ")",
                     FieldKind::none);
  for (const RosTopic* t : imus)
    c.candidates.push_back("imu " + t->name + ": " + plural(decoded(*t), "message") + (t == imu ? " (taken)" : ""));
  read_imu(*imu, ds, c);
  if (ds.imu.size() < 2)
    throw InputError(bag.path, 0, "", imu->name + ": fewer than two usable IMU samples (" + std::to_string(ds.imu.size()) +
                                          " of " + plural(imu->messages, "message") + ")", FieldKind::none);
  count_imu_gaps(ds.imu, c);
  read_mag(bag, options, ds, c);
  const std::vector<const RosTopic*> fixes = of_kind(bag, RosType::nav_sat_fix);
  const RosTopic* gnss = named(bag, options, "gnss", RosType::nav_sat_fix);
  if (!gnss) {
    for (const RosTopic* t : fixes) {
      const auto n = std::count_if(t->fix.begin(), t->fix.end(), [](const RosNavSatFix& f) { return f.status >= 0; });
      const auto nb = gnss ? std::count_if(gnss->fix.begin(), gnss->fix.end(), [](const RosNavSatFix& f) { return f.status >= 0; }) : -1;
      if (n > nb) gnss = t;
    }
  }
  for (const RosTopic* t : fixes)
    c.candidates.push_back("gnss " + t->name + ": " + plural(decoded(*t), "message") + (t == gnss ? " (taken)" : ""));
  if (gnss) read_gnss(*gnss, ds, c);
  std::map<std::string, std::string> reference_why;
  read_reference(bag, options, ds, c, reference_why);

  c.imu_samples = ds.imu.size();
  c.mag_samples = ds.mag.size();
  c.gnss_fixes = ds.gnss.size();
  c.t_first = ds.imu.front().t;
  c.t_last = ds.imu.back().t;
  for (const RosTopic& t : bag.topics) {
    if (t.name == c.imu_topic || t.name == c.mag_topic || t.name == c.gnss_topic || t.name == c.reference_topic) continue;
    std::string u = t.name + " (" + t.type + ", " + plural(t.messages, "message") + ")";
    if (t.kind == RosType::odometry)
      u += ": not used as the reference: " + (reference_why.count(t.name) ? reference_why[t.name] : std::string("not decoded"));
    else if (t.kind != RosType::other)
      u += ": not chosen";
    c.unused_topics.push_back(u);
  }

  const bool unix_time = c.t_first > kUnixYear2000 && c.t_first < kUnixYear2100;
  if (unix_time) ds.info.start_utc = iso_utc(c.t_first);
  char b[512];
  std::snprintf(b, sizeof b, "ROS time: t = header.stamp (sec + nanosec / 1e9)%s; the first IMU sample is at t = %.9f s.",
                unix_time ? ", seconds since the UNIX epoch (UTC)" : ", not UNIX time (simulated time?)", c.t_first);
  ds.info.time_origin = b;
  if (c.receive_time_used) ds.info.time_origin += " Messages with a zero stamp: the bag's receive time.";
  ds.info.description = "ROS 2 bag " + name + (bag.ros_distro.empty() ? "" : " (" + bag.ros_distro + ")") +
                        " decoded by imunav: IMU = " + c.imu_topic +
                        (c.mag_topic.empty() ? "" : ", magnetometer = " + c.mag_topic + " (tesla x 1e6 = uT)") +
                        (c.gnss_topic.empty() ? "" : ", GNSS = " + c.gnss_topic + " (NavSatFix, status >= 0)") +
                        (c.reference_topic.empty() ? "" : ", truth = " + c.reference_topic + " (Odometry placed by a fit to the GNSS)") +
                        (c.imu_ned ? ". IMU frame '" + c.imu_frame + "' taken as FRD (its _ned suffix)."
                                   : ". REP-103 FLU axes taken to FRD as (x, -y, -z).");

  if (!c.mag_topic.empty() && c.mag_frame != c.imu_frame)
    ds.warnings.push_back(name + ": the magnetometer's frame '" + c.mag_frame + "' is not the IMU's '" + c.imu_frame +
                          "': both are taken as the same sensor axes (no tf is read)");
  if (c.imu_gaps) {
    std::snprintf(b, sizeof b, "%s: %s in the IMU stream (longer than 3 x the median interval); the largest %.4f s after t = %.4f s",
                  name.c_str(), plural(c.imu_gaps, "gap").c_str(), c.largest_imu_gap_s, c.largest_imu_gap_t);
    ds.warnings.push_back(b);
  }
  const std::pair<std::size_t, std::string> dropped[] = {
      {c.receive_time_used, plural(c.receive_time_used, "message") + " with a zero header stamp: the receive time used instead"},
      {c.out_of_order, plural(c.out_of_order, "sample") + " earlier than the one before in the bag: sorted by stamp"},
      {c.imu_no_data, c.imu_topic + ": " + plural(c.imu_no_data, "message") + " without angular velocity or acceleration (covariance[0] = -1): dropped"},
      {c.imu_dropped - c.imu_no_data, c.imu_topic + ": " + plural(c.imu_dropped - c.imu_no_data, "sample") + " non-finite or not later than the previous one: dropped"},
      {c.mag_no_data, c.mag_topic + ": " + plural(c.mag_no_data, "message") + " without a field (covariance[0] = -1): dropped"},
      {c.mag_dropped - c.mag_no_data, c.mag_topic + ": " + plural(c.mag_dropped - c.mag_no_data, "sample") + " non-finite or not later than the previous one: dropped"},
      {c.gnss_no_fix, c.gnss_topic + ": " + plural(c.gnss_no_fix, "message") + " without a fix (status -1): not used"},
      {c.gnss_dropped, c.gnss_topic + ": " + plural(c.gnss_dropped, "fix") + " with an invalid position or altitude, or not later than the previous one: dropped"},
      {c.reference_dropped, c.reference_topic + ": " + plural(c.reference_dropped, "message") + " with a non-finite position or not later than the previous one: dropped from truth.csv"}};
  for (const auto& [n, text] : dropped)
    if (n) ds.warnings.push_back(name + ": " + text);
  if (conv_out) *conv_out = c;
  return ds;
}

}  // namespace imunav::io
