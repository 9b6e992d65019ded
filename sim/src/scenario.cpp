// Scenario files -> trajectory specification and sensor models (see scenario.hpp).
#include "imunav/sim/scenario.hpp"

#include <cmath>
#include <filesystem>

#include <Eigen/LU>
#include <stdexcept>

#include "imunav/base/rpy_and_dates.hpp"
#include "imunav/earth/magnetic.hpp"
#include "imunav/base/strict_json.hpp"

namespace imunav::sim {

namespace {

namespace fs = std::filesystem;
using strict_json::Bounds;
using strict_json::ObjectReader;
using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kStill = 1e-9;         // m/s: "not moving"
constexpr double kSwayFadeS = 1.0;      // s, a walking sway fades out over this at a hold
// Peak acceleration of a quintic smoothstep speed change dV over T: 15/8 dV / T.
constexpr double kSmoothstepPeak = 1.875;

// Builds the trajectory segments from the scenario segments, tracking the state at the end.
class Builder {
 public:
  Builder(Scenario& sc) : sc_(sc) {}

  void start(ObjectReader& r) {
    InitialState& s0 = sc_.trajectory.initial;
    s0.t0 = 0;
    s0.p_n.setZero();
    speed_ = s0.speed_mps = r.number("speed_mps", 0.0, strict_json::closed(0, 1000));
    s0.course_rad = r.number("course_deg", 0.0, strict_json::closed(-360, 360)) * kDeg;
    roll_ = s0.roll_rad = r.number("roll_deg", 0.0, strict_json::closed(-90, 90)) * kDeg;
    pitch_ = s0.pitch_offset_rad = r.number("pitch_deg", 0.0, strict_json::closed(-90, 90)) * kDeg;
    yaw_offset_ = s0.yaw_offset_rad = r.number("yaw_offset_deg", 0.0, strict_json::closed(-180, 180)) * kDeg;
  }

  void segment(const json& j, const std::string& path) {
    if (!j.is_object() || j.size() != 1)
      strict_json::fail(sc_.source, path,
                   "expected an object with exactly one key, the segment kind (hold, accelerate, cruise, turn, "
                   "climb, stop, walk, attitude), got " + strict_json::describe(j));
    const std::string kind = j.begin().key();
    ObjectReader r(j.begin().value(), sc_.source, strict_json::join_path(path, kind));
    const double t0 = t_;
    if (kind == "hold") hold(r);
    else if (kind == "accelerate") accelerate(r);
    else if (kind == "cruise") cruise(r);
    else if (kind == "turn") turn(r);
    else if (kind == "climb") climb(r);
    else if (kind == "stop") stop(r);
    else if (kind == "walk") walk(r);
    else if (kind == "attitude") attitude(r);
    else
      strict_json::fail(sc_.source, strict_json::join_path(path, kind),
                   "unknown segment kind (expected hold, accelerate, cruise, turn, climb, stop, walk or attitude)");
    r.finish();
    sc_.segments.push_back({kind, t0, t_});
  }

 private:
  static double duration(ObjectReader& r) { return r.required_number("duration_s", strict_json::positive()); }

  Segment& push(double d) {
    Segment s;
    s.duration_s = d;
    sc_.trajectory.segments.push_back(s);
    t_ += d;
    return sc_.trajectory.segments.back();
  }

  // Fades a walking sway out over `blend` seconds at the start of `s`.
  void fade_sway(Segment& s, double blend) {
    if (!swaying_) return;
    s.bounce_m = Change{0, blend};
    s.lateral_sway_m = Change{0, blend};
    s.roll_sway_rad = Change{0, blend};
    s.pitch_sway_rad = Change{0, blend};
    swaying_ = false;
  }

  void hold(ObjectReader& r) {
    r.known_keys({"duration_s"});
    const double d = duration(r);
    if (speed_ > kStill)
      r.fail_key("duration_s", "a hold needs the speed 0 at its start, it is " + std::to_string(speed_) +
                                   " m/s (add a stop before it)");
    Segment& s = push(d);
    fade_sway(s, std::min(kSwayFadeS, d));
  }

  void accelerate(ObjectReader& r) {
    r.known_keys({"to_speed_mps", "duration_s", "max_accel_mps2"});
    const double v = r.required_number("to_speed_mps", strict_json::closed(0, 1000));
    const auto d = r.opt_number("duration_s", strict_json::positive());
    const auto a = r.opt_number("max_accel_mps2", strict_json::positive());
    if (d.has_value() == a.has_value()) r.fail_key("duration_s", "give either duration_s or max_accel_mps2");
    double T = d ? *d : kSmoothstepPeak * std::abs(v - speed_) / *a;
    if (!(T > 0)) r.fail_key("to_speed_mps", "the speed is already " + std::to_string(speed_) + " m/s (use cruise)");
    Segment& s = push(T);
    s.speed_mps = Change{v, 0};
    speed_ = v;
  }

  void cruise(ObjectReader& r) {
    r.known_keys({"duration_s"});
    push(duration(r));
  }

  void turn(ObjectReader& r) {
    r.known_keys({"rate_deg_s", "radius_m", "angle_deg", "duration_s", "blend_s", "roll_deg"});
    const auto rate_deg = r.opt_number("rate_deg_s", strict_json::closed(-360, 360));
    const auto radius = r.opt_number("radius_m");
    if (rate_deg.has_value() == radius.has_value()) r.fail_key("rate_deg_s", "give either rate_deg_s or radius_m");
    double rate;
    if (rate_deg) {
      if (*rate_deg == 0) r.fail_key("rate_deg_s", "must not be 0");
      rate = *rate_deg * kDeg;
    } else {
      if (*radius == 0) r.fail_key("radius_m", "must not be 0");
      if (!(speed_ > kStill)) r.fail_key("radius_m", "a turn on a radius needs a speed > 0 at its start");
      rate = speed_ / *radius;
    }
    const auto angle_deg = r.opt_number("angle_deg", strict_json::positive());
    const auto dur = r.opt_number("duration_s", strict_json::positive());
    if (angle_deg.has_value() == dur.has_value()) r.fail_key("angle_deg", "give either angle_deg or duration_s");
    const double blend = r.number("blend_s", 2.0, strict_json::positive());
    const double roll = r.number("roll_deg", roll_ / kDeg, strict_json::closed(-80, 80)) * kDeg;
    // Time at the rate, counting each blend half: the course changes by rate * T1.
    double T1, b;
    if (angle_deg) {
      T1 = *angle_deg * kDeg / std::abs(rate);
      b = std::min(blend, T1);
    } else {
      b = std::min(blend, *dur / 2);
      T1 = *dur - b;
    }
    Segment& in = push(T1);
    in.course_rate_rps = Change{rate, b};
    if (roll != roll_) in.roll_rad = Change{roll, b};
    Segment& out = push(b);
    out.course_rate_rps = Change{0, b};
    if (roll != roll_) out.roll_rad = Change{roll_, b};
  }

  void climb(ObjectReader& r) {
    r.known_keys({"angle_deg", "duration_s", "blend_s"});
    const double gam = r.required_number("angle_deg", Bounds{-60, 60, true, true}) * kDeg;
    const double d = duration(r);
    const double b = std::min(r.number("blend_s", 3.0, strict_json::positive()), d / 2);
    if (!(speed_ > kStill)) r.fail_key("angle_deg", "a climb needs a speed > 0 at its start");
    Segment& up = push(d - b);
    up.flight_path_rad = Change{gam, b};
    Segment& level = push(b);
    level.flight_path_rad = Change{0, b};
  }

  void stop(ObjectReader& r) {
    r.known_keys({"duration_s", "max_decel_mps2"});
    const auto d = r.opt_number("duration_s", strict_json::positive());
    const auto a = r.opt_number("max_decel_mps2", strict_json::positive());
    if (d.has_value() == a.has_value()) r.fail_key("duration_s", "give either duration_s or max_decel_mps2");
    double T = d ? *d : kSmoothstepPeak * speed_ / *a;
    if (!(T > 0)) r.fail_key("max_decel_mps2", "already stopped (use hold)");
    Segment& s = push(T);
    if (speed_ > 0) s.speed_mps = Change{0, 0};
    fade_sway(s, T);
    speed_ = 0;
  }

  void walk(ObjectReader& r) {
    r.known_keys({"speed_mps", "duration_s", "cadence_hz", "bounce_m", "lateral_sway_m", "roll_sway_deg",
                  "pitch_sway_deg", "blend_s"});
    const double v = r.number("speed_mps", 1.4, strict_json::closed(0, 5));
    const double d = duration(r);
    const double f = r.number("cadence_hz", 1.8, Bounds{0, 5, true, false});
    const double bounce = r.number("bounce_m", 0.03, strict_json::closed(0, 0.5));
    const double lateral = r.number("lateral_sway_m", 0.02, strict_json::closed(0, 0.5));
    const double roll = r.number("roll_sway_deg", 2.0, strict_json::closed(0, 30)) * kDeg;
    const double pitch = r.number("pitch_sway_deg", 1.5, strict_json::closed(0, 30)) * kDeg;
    const double b = std::min(r.number("blend_s", 2.0, strict_json::positive()), d);
    TrajectorySpec& spec = sc_.trajectory;
    if (!walked_) {  // the first walk: start the cadence there (the phase starts at 0 at t = 0)
      spec.sway_frequency_hz = f;
      // Bounce and pitch sway once per step, lateral and roll sway once per stride (two steps);
      // pitch a quarter period after the bounce.
      spec.roll_sway_ratio = 0.5;
      spec.lateral_sway_ratio = 0.5;
      spec.bounce_phase_rad = 0;
      spec.sway_pitch_phase_rad = kPi / 2;
      walked_ = true;
    }
    Segment& s = push(d);
    if (v != speed_) s.speed_mps = Change{v, b};
    s.sway_frequency_hz = Change{f, b};
    s.bounce_m = Change{bounce, b};
    s.lateral_sway_m = Change{lateral, b};
    s.roll_sway_rad = Change{roll, b};
    s.pitch_sway_rad = Change{pitch, b};
    swaying_ = bounce > 0 || lateral > 0 || roll > 0 || pitch > 0;
    speed_ = v;
  }

  void attitude(ObjectReader& r) {
    r.known_keys({"duration_s", "roll_deg", "pitch_deg", "yaw_offset_deg", "blend_s"});
    const double d = duration(r);
    const double b = std::min(r.number("blend_s", d, strict_json::positive()), d);
    Segment& s = push(d);
    if (auto v = r.opt_number("roll_deg", strict_json::closed(-90, 90))) {
      roll_ = *v * kDeg;
      s.roll_rad = Change{roll_, b};
    }
    if (auto v = r.opt_number("pitch_deg", strict_json::closed(-90, 90))) {
      pitch_ = *v * kDeg;
      s.pitch_offset_rad = Change{pitch_, b};
    }
    if (auto v = r.opt_number("yaw_offset_deg", strict_json::closed(-180, 180))) {
      yaw_offset_ = *v * kDeg;
      s.yaw_offset_rad = Change{yaw_offset_, b};
    }
  }

  Scenario& sc_;
  double t_ = 0;
  double speed_ = 0, roll_ = 0, pitch_ = 0, yaw_offset_ = 0;
  bool swaying_ = false, walked_ = false;
};

Eigen::Matrix3d read_mounting(ObjectReader& top, const std::string& key) {
  const json* v = top.get(key);
  if (!v) return Eigen::Matrix3d::Identity();
  ObjectReader r(*v, top.source(), top.key_path(key));
  const auto rpy = r.opt_vector3("rpy_deg", strict_json::closed(-360, 360));
  const auto m = r.opt_matrix3("matrix");
  if (rpy.has_value() == m.has_value()) r.fail_key("rpy_deg", "give either rpy_deg [r, p, y] or matrix [[...]]");
  r.finish();
  if (rpy) return imunav::rotation_from_rpy_deg(rpy->x(), rpy->y(), rpy->z());
  if (!((*m * m->transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
        std::abs(m->determinant() - 1) < 1e-6))
    r.fail_key("matrix", "not a rotation (orthonormal with determinant +1 within 1e-6)");
  return *m;
}

}  // namespace

PresetDirs scenario_preset_dirs(const std::string& scenario_path, const PresetDirs& extra) {
  PresetDirs d = extra;
  const fs::path dir = fs::path(scenario_path).parent_path();
  d.dirs.push_back(dir.empty() ? std::string(".") : dir.string());
  d.dirs.push_back((dir.empty() ? fs::path("..") / "sensors" : dir / ".." / "sensors").lexically_normal().string());
  d.dirs.push_back(default_sensor_dir());
  return d;
}

Scenario load_scenario(const std::string& path, const PresetDirs& extra) {
  return scenario_from_json(strict_json::parse_json_file(path), path, scenario_preset_dirs(path, extra));
}

Scenario scenario_from_json(const json& j, const std::string& source, const PresetDirs& dirs) {
  Scenario sc;
  sc.source = source;
  ObjectReader top(j, source, "");
  top.known_keys({"name", "description", "seed", "start", "segments", "imu", "mag", "gnss", "truth_rate_hz",
                  "sensor_to_body", "gnss_lever_arm_m"});
  sc.name = top.opt_string("name").value_or(fs::path(source).stem().string());
  sc.description = top.opt_text("description").value_or("");
  if (auto seed = top.opt_integer("seed", strict_json::closed(0, 9.007199254740992e15))) sc.seed = static_cast<std::uint64_t>(*seed);

  Builder b(sc);
  {
    const json* st = top.get("start");
    if (!st) top.fail_key("start", "missing (an object with lat_deg, lon_deg, alt_m, utc, ...)");
    ObjectReader r(*st, source, "start");
    r.known_keys({"lat_deg", "lon_deg", "alt_m", "utc", "speed_mps", "course_deg", "roll_deg", "pitch_deg",
                  "yaw_offset_deg"});
    sc.start.lat_deg = r.required_number("lat_deg", strict_json::closed(-90, 90));
    sc.start.lon_deg = r.required_number("lon_deg", strict_json::half_open(-180, 360));
    sc.start.alt_m = r.number("alt_m", 0.0, strict_json::closed(-1000, 1e5));
    const auto utc = r.opt_string("utc");
    if (!utc) r.fail_key("utc", "missing (the start time, ISO 8601 UTC, e.g. \"2025-06-01T09:30:00Z\")");
    if (!imunav::is_iso8601(*utc)) r.fail_key("utc", "not an ISO 8601 date/time: \"" + *utc + "\"");
    try {
      sc.decimal_year = earth::decimal_year_from_iso8601(*utc);
    } catch (const std::invalid_argument& e) {
      r.fail_key("utc", e.what());
    }
    sc.start_utc = *utc;
    b.start(r);
    r.finish();
  }
  {
    const json* segs = top.get("segments");
    if (!segs) top.fail_key("segments", "missing (a non-empty array of segments)");
    if (!segs->is_array() || segs->empty())
      top.fail_key("segments", "expected a non-empty array of segments, got " + strict_json::describe(*segs));
    for (std::size_t i = 0; i < segs->size(); ++i) b.segment((*segs)[i], strict_json::index_path("segments", i));
  }
  {
    const json* imu = top.get("imu");
    if (!imu) top.fail_key("imu", "missing (a preset name such as \"adis16505-2\" or an object)");
    sc.imu = imu_from_json(*imu, source, "imu", dirs);
  }
  if (const json* mag = top.get("mag")) sc.mag = mag_from_json(*mag, source, "mag", dirs);
  if (const json* gnss = top.get("gnss")) sc.gnss = gnss_from_json(*gnss, source, "gnss", dirs);
  sc.truth_rate_hz = top.number("truth_rate_hz", std::min(sc.imu.rate_hz, 100.0), strict_json::positive());
  sc.R_body_sensor = read_mounting(top, "sensor_to_body");
  if (auto l = top.opt_vector3("gnss_lever_arm_m", strict_json::closed(-100, 100))) sc.gnss_lever_arm_b = *l;
  top.finish();

  if (sc.mag) {
    const earth::MagneticField wmm;
    if (sc.decimal_year < wmm.min_year() || sc.decimal_year > wmm.max_year())
      strict_json::fail(source, "start.utc",
                   "the date " + std::to_string(sc.decimal_year) + " is outside the geomagnetic model's validity (" +
                       std::to_string(wmm.min_year()) + " .. " + std::to_string(wmm.max_year()) + ")");
  }
  // The generator's own checks (should not fail after the ones above).
  try {
    (void)Trajectory(sc.trajectory);
  } catch (const std::invalid_argument& e) {
    strict_json::fail(source, "segments", e.what());
  }
  return sc;
}

}  // namespace imunav::sim
