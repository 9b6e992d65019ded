// Analytic kinematic trajectories (see trajectory.hpp for the model and its equations).
#include "imunav/sim/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "imunav/fusion/rotation.hpp"

namespace imunav::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kTimeTol = 1e-9;        // s, tolerance on times at the trajectory's ends
constexpr double kMaxGridStep = 0.05;    // s, position table spacing
constexpr double kMaxImuQuadratureStep = 0.01;  // s, longest Gauss-Legendre piece of an IMU interval
constexpr double kStandardGravity = 9.80665;

// 6-node Gauss-Legendre rule on [-1, 1] (exact for polynomials of degree 11).
constexpr double kGlNode[6] = {-0.9324695142031521, -0.6612093864662645, -0.2386191860831909,
                               0.2386191860831909,  0.6612093864662645,  0.9324695142031521};
constexpr double kGlWeight[6] = {0.1713244923791704, 0.3607615730481386, 0.4679139345726910,
                                 0.4679139345726910, 0.3607615730481386, 0.1713244923791704};

// Quintic smoothstep s(tau) on [0, 1], its derivatives and its integral from 0.
double smoothstep(double x) { return x * x * x * (10 + x * (-15 + 6 * x)); }
double smoothstep_d1(double x) { return 30 * x * x * (1 - x) * (1 - x); }
double smoothstep_d2(double x) { return 60 * x * (1 - x) * (1 - 2 * x); }
double smoothstep_integral(double x) { return x * x * x * x * (2.5 + x * (-3 + x)); }  // S(1) = 1/2

}  // namespace

// ---- Profile -------------------------------------------------------------------------------

namespace detail {

void Profile::add_blend(double t0, double t1, double target) {
  if (!(t1 > t0)) throw std::invalid_argument("trajectory: a blend needs a positive duration");
  if (!pieces_.empty() && t0 < pieces_.back().t1 - kTimeTol)
    throw std::invalid_argument("trajectory: overlapping blends");
  const Eval e = at(t0);
  pieces_.push_back({t0, t1, e.value, target, e.integral});
}

Profile::Eval Profile::at(double t) const {
  // Last piece starting at or before t.
  const auto it = std::upper_bound(pieces_.begin(), pieces_.end(), t,
                                   [](double tt, const Piece& p) { return tt < p.t0; });
  if (it == pieces_.begin()) return {y_start_, 0, 0, y_start_ * (t - t_start_)};
  const Piece& p = *(it - 1);
  const double L = p.t1 - p.t0, dy = p.y1 - p.y0;
  if (t < p.t1) {
    const double x = (t - p.t0) / L;
    return {p.y0 + dy * smoothstep(x), dy * smoothstep_d1(x) / L, dy * smoothstep_d2(x) / (L * L),
            p.integral0 + L * (p.y0 * x + dy * smoothstep_integral(x))};
  }
  return {p.y1, 0, 0, p.integral0 + L * (p.y0 + 0.5 * dy) + p.y1 * (t - p.t1)};
}

void Profile::append_breakpoints(std::vector<double>& out) const {
  for (const Piece& p : pieces_) {
    out.push_back(p.t0);
    out.push_back(p.t1);
  }
}

}  // namespace detail

// ---- Trajectory ----------------------------------------------------------------------------

Trajectory::Trajectory(const TrajectorySpec& spec) : spec_(spec) {
  const InitialState& s0 = spec.initial;
  if (spec.segments.empty()) throw std::invalid_argument("trajectory: no segments");
  t_start_ = s0.t0;
  speed_ = detail::Profile(t_start_, s0.speed_mps);
  course_rate_ = detail::Profile(t_start_, s0.course_rate_rps);
  flight_path_ = detail::Profile(t_start_, s0.flight_path_rad);
  roll_ = detail::Profile(t_start_, s0.roll_rad);
  pitch_offset_ = detail::Profile(t_start_, s0.pitch_offset_rad);
  yaw_offset_ = detail::Profile(t_start_, s0.yaw_offset_rad);
  roll_sway_ = detail::Profile(t_start_, 0.0);
  pitch_sway_ = detail::Profile(t_start_, 0.0);
  if (!(spec.sway_frequency_hz >= 0)) throw std::invalid_argument("trajectory: negative sway frequency");
  sway_frequency_ = detail::Profile(t_start_, spec.sway_frequency_hz);
  bounce_ = detail::Profile(t_start_, 0.0);
  lateral_sway_ = detail::Profile(t_start_, 0.0);

  double t = t_start_;
  breakpoints_.push_back(t);
  for (size_t i = 0; i < spec.segments.size(); ++i) {
    const Segment& seg = spec.segments[i];
    const std::string where = "trajectory segment " + std::to_string(i) + ": ";
    if (!(seg.duration_s > 0)) throw std::invalid_argument(where + "duration must be positive");
    auto apply = [&](detail::Profile& profile, const std::optional<Change>& change, double target) {
      const double blend = change->blend_s > 0 ? change->blend_s : seg.duration_s;
      if (blend > seg.duration_s + kTimeTol) throw std::invalid_argument(where + "blend longer than the segment");
      profile.add_blend(t, t + blend, target);
    };
    if (seg.course_rate_rps && seg.turn_radius_m)
      throw std::invalid_argument(where + "give a course rate or a turn radius, not both");
    // The turn radius refers to the speed at the segment start (before this segment's change).
    if (seg.turn_radius_m) {
      if (seg.turn_radius_m->target == 0) throw std::invalid_argument(where + "zero turn radius");
      apply(course_rate_, seg.turn_radius_m, speed_.at(t).value / seg.turn_radius_m->target);
    }
    if (seg.course_rate_rps) apply(course_rate_, seg.course_rate_rps, seg.course_rate_rps->target);
    if (seg.speed_mps) apply(speed_, seg.speed_mps, seg.speed_mps->target);
    if (seg.flight_path_rad) apply(flight_path_, seg.flight_path_rad, seg.flight_path_rad->target);
    if (seg.roll_rad) apply(roll_, seg.roll_rad, seg.roll_rad->target);
    if (seg.pitch_offset_rad) apply(pitch_offset_, seg.pitch_offset_rad, seg.pitch_offset_rad->target);
    if (seg.yaw_offset_rad) apply(yaw_offset_, seg.yaw_offset_rad, seg.yaw_offset_rad->target);
    if (seg.roll_sway_rad) apply(roll_sway_, seg.roll_sway_rad, seg.roll_sway_rad->target);
    if (seg.pitch_sway_rad) apply(pitch_sway_, seg.pitch_sway_rad, seg.pitch_sway_rad->target);
    if (seg.sway_frequency_hz) {
      if (!(seg.sway_frequency_hz->target >= 0)) throw std::invalid_argument(where + "negative sway frequency");
      apply(sway_frequency_, seg.sway_frequency_hz, seg.sway_frequency_hz->target);
    }
    if (seg.bounce_m) {
      apply(bounce_, seg.bounce_m, seg.bounce_m->target);
      has_offset_ = has_offset_ || seg.bounce_m->target != 0;
    }
    if (seg.lateral_sway_m) {
      apply(lateral_sway_, seg.lateral_sway_m, seg.lateral_sway_m->target);
      has_offset_ = has_offset_ || seg.lateral_sway_m->target != 0;
    }
    t += seg.duration_s;
    breakpoints_.push_back(t);
  }
  t_end_ = t;

  for (const detail::Profile* p : {&speed_, &course_rate_, &flight_path_, &roll_, &pitch_offset_, &yaw_offset_,
                                   &roll_sway_, &pitch_sway_, &sway_frequency_, &bounce_, &lateral_sway_})
    p->append_breakpoints(breakpoints_);
  std::sort(breakpoints_.begin(), breakpoints_.end());
  std::vector<double> unique;
  for (double b : breakpoints_)
    if (unique.empty() || b > unique.back() + 1e-12) unique.push_back(b);
  breakpoints_ = std::move(unique);

  // Position table: p(t_i+1) = p(t_i) + integral of v_n over [t_i, t_i+1], on a grid that
  // contains every breakpoint (v_n is smooth between them) with steps <= kMaxGridStep.
  grid_t_.push_back(breakpoints_.front());
  grid_p_n_.push_back(s0.p_n);
  for (size_t i = 0; i + 1 < breakpoints_.size(); ++i) {
    const double a = breakpoints_[i], b = breakpoints_[i + 1];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a) / kMaxGridStep)));
    for (int k = 1; k <= n; ++k) {
      const double t0 = grid_t_.back();
      const double t1 = k == n ? b : a + (b - a) * k / n;
      const double h = 0.5 * (t1 - t0), m = 0.5 * (t0 + t1);
      Eigen::Vector3d dp = Eigen::Vector3d::Zero();
      for (int j = 0; j < 6; ++j) dp += kGlWeight[j] * velocity_n(m + h * kGlNode[j]);
      grid_p_n_.push_back(grid_p_n_.back() + h * dp);
      grid_t_.push_back(t1);
    }
  }
}

void Trajectory::check_time(double t) const {
  if (!(t >= t_start_ - kTimeTol && t <= t_end_ + kTimeTol))
    throw std::out_of_range("trajectory: time " + std::to_string(t) + " outside [" + std::to_string(t_start_) +
                            ", " + std::to_string(t_end_) + "]");
}

Trajectory::Path Trajectory::path(double t) const {
  const detail::Profile::Eval V = speed_.at(t), r = course_rate_.at(t), g = flight_path_.at(t);
  return {V.value, V.rate, spec_.initial.course_rad + r.integral, r.value, r.rate, g.value, g.rate};
}

void Trajectory::sway_phase(double t, double& phi, double& dphi, double& d2phi) const {
  const detail::Profile::Eval f = sway_frequency_.at(t);
  phi = 2 * kPi * f.integral;
  dphi = 2 * kPi * f.value;
  d2phi = 2 * kPi * f.rate;
}

void Trajectory::offset_rates(double t, const Path& P, Eigen::Vector3d& v_n, Eigen::Vector3d* a_n) const {
  if (!has_offset_) {
    v_n.setZero();
    if (a_n) a_n->setZero();
    return;
  }
  double phi, dphi, d2phi;
  sway_phase(t, phi, dphi, d2phi);
  // s = A sin(psi), psi = phi + phase: value and two derivatives.
  auto osc = [&](const detail::Profile& amp, double ratio, double phase, double& s, double& ds, double& d2s) {
    const detail::Profile::Eval A = amp.at(t);
    const double psi = ratio * phi + phase, dpsi = ratio * dphi, d2psi = ratio * d2phi;
    const double sn = std::sin(psi), cs = std::cos(psi);
    s = A.value * sn;
    ds = A.rate * sn + A.value * dpsi * cs;
    d2s = A.accel * sn + (2 * A.rate * dpsi + A.value * d2psi) * cs - A.value * dpsi * dpsi * sn;
  };
  double y, dy, d2y, b, db, d2b;
  osc(lateral_sway_, spec_.lateral_sway_ratio, spec_.lateral_phase_rad, y, dy, d2y);
  osc(bounce_, 1.0, spec_.bounce_phase_rad, b, db, d2b);
  const double c = std::cos(P.chi), s = std::sin(P.chi);
  auto rz = [&](double x1, double x2, double x3) { return Eigen::Vector3d(c * x1 - s * x2, s * x1 + c * x2, x3); };
  v_n = rz(-P.dchi * y, dy, -db);  // z (down) = -bounce
  if (a_n) *a_n = rz(-2 * P.dchi * dy - P.d2chi * y, d2y - P.dchi * P.dchi * y, -d2b);
}

Eigen::Vector3d Trajectory::velocity_n(double t) const {
  const Path P = path(t);
  const double cg = std::cos(P.gam);
  Eigen::Vector3d v = P.V * Eigen::Vector3d(cg * std::cos(P.chi), cg * std::sin(P.chi), -std::sin(P.gam));
  if (has_offset_) {
    Eigen::Vector3d v_o;
    offset_rates(t, P, v_o, nullptr);
    v += v_o;
  }
  return v;
}

Eigen::Vector3d Trajectory::position_n(double t) const {
  auto it = std::upper_bound(grid_t_.begin(), grid_t_.end(), t);
  size_t i = it == grid_t_.begin() ? 0 : static_cast<size_t>(it - grid_t_.begin()) - 1;
  i = std::min(i, grid_t_.size() - 2);
  const double t0 = grid_t_[i];
  const double h = 0.5 * (t - t0), m = 0.5 * (t0 + t);
  Eigen::Vector3d dp = Eigen::Vector3d::Zero();
  for (int j = 0; j < 6; ++j) dp += kGlWeight[j] * velocity_n(m + h * kGlNode[j]);
  return grid_p_n_[i] + h * dp;
}

void Trajectory::euler(double t, Eigen::Vector3d& rpy, Eigen::Vector3d& rpy_rate) const {
  const Path P = path(t);
  const detail::Profile::Eval phi = roll_.at(t), dth = pitch_offset_.at(t), dpsi = yaw_offset_.at(t),
                              Ar = roll_sway_.at(t), Ap = pitch_sway_.at(t);
  double phase, W, d2phase;
  sway_phase(t, phase, W, d2phase);
  const double ph_r = spec_.roll_sway_ratio * phase, W_r = spec_.roll_sway_ratio * W;
  const double ph_p = phase + spec_.sway_pitch_phase_rad;
  rpy = {phi.value + Ar.value * std::sin(ph_r), P.gam + dth.value + Ap.value * std::sin(ph_p), P.chi + dpsi.value};
  rpy_rate = {phi.rate + Ar.rate * std::sin(ph_r) + Ar.value * W_r * std::cos(ph_r),
              P.dgam + dth.rate + Ap.rate * std::sin(ph_p) + Ap.value * W * std::cos(ph_p), P.dchi + dpsi.rate};
}

TrajectoryPoint Trajectory::at(double t) const {
  check_time(t);
  TrajectoryPoint out;
  out.t = t;
  const Path P = path(t);
  const double cg = std::cos(P.gam), sg = std::sin(P.gam), cc = std::cos(P.chi), sc = std::sin(P.chi);
  // u_n: unit path tangent; du_n/dt = dgam du/dgam + dchi du/dchi.
  const Eigen::Vector3d u_n(cg * cc, cg * sc, -sg);
  const Eigen::Vector3d du_n = P.dgam * Eigen::Vector3d(-sg * cc, -sg * sc, -cg) +
                               P.dchi * Eigen::Vector3d(-cg * sc, cg * cc, 0);
  out.v_n = P.V * u_n;
  out.a_n = P.dV * u_n + P.V * du_n;
  if (has_offset_) {
    Eigen::Vector3d v_o, a_o;
    offset_rates(t, P, v_o, &a_o);
    out.v_n += v_o;
    out.a_n += a_o;
  }
  out.p_n = position_n(t);

  Eigen::Vector3d rpy, rpy_dot;
  euler(t, rpy, rpy_dot);
  out.q_nb = fusion::quat_from_euler<double>(rpy.x(), rpy.y(), rpy.z());
  const double sr = std::sin(rpy.x()), cr = std::cos(rpy.x()), sp = std::sin(rpy.y()), cp = std::cos(rpy.y());
  // w_b = W^-1 (roll', pitch', yaw') for ZYX Euler angles.
  out.w_b = {rpy_dot.x() - sp * rpy_dot.z(), cr * rpy_dot.y() + sr * cp * rpy_dot.z(),
             -sr * rpy_dot.y() + cr * cp * rpy_dot.z()};
  return out;
}

// ---- Samplers ------------------------------------------------------------------------------

std::vector<ImuTruthSample> exact_imu(const Trajectory& traj, const std::vector<double>& stamps,
                                      const fusion::Gravity<double>& g) {
  std::vector<ImuTruthSample> out;
  out.reserve(stamps.size());
  const std::vector<double>& bp = traj.breakpoints();
  double a = traj.start_time();
  // Adds the integral over [lo, hi] (no breakpoint inside) of w_b and f_b, in pieces of at
  // most kMaxImuQuadratureStep (long intervals: the sway and turns are not polynomials).
  auto integrate = [&](double lo, double hi, Eigen::Vector3d& int_w_b, Eigen::Vector3d& int_f_b) {
    const int n = std::max(1, static_cast<int>(std::ceil((hi - lo) / kMaxImuQuadratureStep)));
    for (int i = 0; i < n; ++i) {
      const double a_i = lo + (hi - lo) * i / n, b_i = i + 1 == n ? hi : lo + (hi - lo) * (i + 1) / n;
      const double h = 0.5 * (b_i - a_i), m = 0.5 * (a_i + b_i);
      for (int j = 0; j < 6; ++j) {
        const TrajectoryPoint pt = traj.at(m + h * kGlNode[j]);
        const Eigen::Matrix3d R_nb = pt.q_nb.toRotationMatrix();
        int_w_b += (h * kGlWeight[j]) * pt.w_b;
        int_f_b += (h * kGlWeight[j]) * (R_nb.transpose() * (pt.a_n - g.at(pt.p_n)));  // f_b = R_nb^T (a_n - g_n)
      }
    }
  };
  for (double b : stamps) {
    if (!(b > a)) throw std::invalid_argument("exact_imu: stamps must be strictly increasing and after the start");
    if (b > traj.end_time() + kTimeTol) throw std::out_of_range("exact_imu: stamp after the trajectory's end");
    Eigen::Vector3d int_w_b = Eigen::Vector3d::Zero(), int_f_b = Eigen::Vector3d::Zero();
    double lo = a;
    for (auto it = std::upper_bound(bp.begin(), bp.end(), a + 1e-12); it != bp.end() && *it < b - 1e-12; ++it) {
      integrate(lo, *it, int_w_b, int_f_b);
      lo = *it;
    }
    integrate(lo, b, int_w_b, int_f_b);
    out.push_back({b, int_f_b / (b - a), int_w_b / (b - a)});
    a = b;
  }
  return out;
}

namespace {
std::vector<double> uniform_stamps(const Trajectory& traj, double rate_hz, int first) {
  if (!(rate_hz > 0)) throw std::invalid_argument("trajectory sampler: rate must be positive");
  const long n = static_cast<long>(std::floor(traj.duration() * rate_hz + 1e-6));
  std::vector<double> t;
  for (long k = first; k <= n; ++k) t.push_back(traj.start_time() + static_cast<double>(k) / rate_hz);
  return t;
}
}  // namespace

std::vector<ImuTruthSample> exact_imu(const Trajectory& traj, double rate_hz, const fusion::Gravity<double>& g) {
  return exact_imu(traj, uniform_stamps(traj, rate_hz, 1), g);
}

std::vector<TruthSample> truth_samples(const Trajectory& traj, double rate_hz) {
  std::vector<TruthSample> out;
  for (double t : uniform_stamps(traj, rate_hz, 0)) {
    const TrajectoryPoint pt = traj.at(t);
    out.push_back({t, pt.p_n, pt.v_n, pt.q_nb});
  }
  return out;
}

// ---- Presets -------------------------------------------------------------------------------

Trajectory straight_line(const Eigen::Vector3d& p0_n, double speed_mps, double course_rad, double duration_s,
                         double flight_path_rad) {
  TrajectorySpec spec;
  spec.initial.p_n = p0_n;
  spec.initial.speed_mps = speed_mps;
  spec.initial.course_rad = course_rad;
  spec.initial.flight_path_rad = flight_path_rad;
  Segment s;
  s.duration_s = duration_s;
  spec.segments.push_back(s);
  return Trajectory(spec);
}

namespace {
Segment segment(double duration_s) {
  Segment s;
  s.duration_s = duration_s;
  return s;
}
// Bank angle of a coordinated turn: tan(phi) = V dchi/dt / g.
double coordinated_bank(double speed_mps, double course_rate_rps) {
  return std::atan(speed_mps * course_rate_rps / kStandardGravity);
}
}  // namespace

TrajectorySpec test_route_spec(TestRoute route) {
  TrajectorySpec spec;
  InitialState& s0 = spec.initial;
  std::vector<Segment>& segs = spec.segments;
  switch (route) {
    case TestRoute::StraightAccelerating: {
      s0.p_n = {100, -50, -10};
      s0.speed_mps = 5;
      s0.course_rad = 30 * kDeg;
      segs.push_back(segment(8));
      segs.push_back(segment(20));
      segs.back().speed_mps = Change{20, 0};  // peak 1.4 m/s^2
      segs.push_back(segment(10));
      segs.push_back(segment(12));
      segs.back().speed_mps = Change{10, 0};
      segs.push_back(segment(10));
      break;
    }
    case TestRoute::LevelTurnRight: {
      s0.p_n = {-20, 30, -2};
      s0.speed_mps = 15;
      s0.course_rad = -20 * kDeg;
      segs.push_back(segment(5));
      segs.push_back(segment(45));
      segs.back().course_rate_rps = Change{6 * kDeg, 3};
      segs.push_back(segment(10));
      segs.back().course_rate_rps = Change{0, 3};
      break;
    }
    case TestRoute::LevelTurnLeft: {
      s0.p_n = {0, 0, 0};
      s0.speed_mps = 12;
      s0.course_rad = 100 * kDeg;
      segs.push_back(segment(5));
      segs.push_back(segment(40));
      segs.back().turn_radius_m = Change{-80, 4};  // -0.15 rad/s
      segs.push_back(segment(15));
      segs.back().course_rate_rps = Change{0, 4};
      break;
    }
    case TestRoute::Climb: {
      s0.p_n = {10, 10, -100};
      s0.speed_mps = 20;
      s0.course_rad = 45 * kDeg;
      s0.pitch_offset_rad = 3 * kDeg;
      segs.push_back(segment(10));
      segs.push_back(segment(10));
      segs.back().flight_path_rad = Change{10 * kDeg, 0};
      segs.push_back(segment(20));
      segs.push_back(segment(10));
      segs.back().flight_path_rad = Change{0, 0};
      segs.push_back(segment(10));
      break;
    }
    case TestRoute::Combined: {
      s0.p_n = {0, 0, -50};
      s0.speed_mps = 25;
      s0.course_rad = 0;
      spec.sway_frequency_hz = 0.5;
      segs.push_back(segment(5));  // sway fades in
      segs.back().roll_sway_rad = Change{3 * kDeg, 0};
      segs.back().pitch_sway_rad = Change{2 * kDeg, 0};
      {
        Segment s = segment(15);  // climbing coordinated right turn, 8 deg/s
        const double rate = 8 * kDeg;
        s.course_rate_rps = Change{rate, 4};
        s.roll_rad = Change{coordinated_bank(25, rate), 4};
        s.flight_path_rad = Change{5 * kDeg, 6};
        s.pitch_offset_rad = Change{2 * kDeg, 4};
        segs.push_back(s);
      }
      {
        Segment s = segment(10);  // roll out, level off, accelerate
        s.course_rate_rps = Change{0, 4};
        s.roll_rad = Change{0, 4};
        s.flight_path_rad = Change{0, 6};
        s.speed_mps = Change{30, 0};
        segs.push_back(s);
      }
      {
        Segment s = segment(15);  // descending coordinated left turn, radius 120 m at 30 m/s
        s.turn_radius_m = Change{-120, 5};
        s.roll_rad = Change{coordinated_bank(30, -30.0 / 120.0), 5};
        s.flight_path_rad = Change{-4 * kDeg, 5};
        s.pitch_offset_rad = Change{4 * kDeg, 5};
        segs.push_back(s);
      }
      {
        Segment s = segment(15);  // roll out, decelerate, crab, smaller sway
        s.course_rate_rps = Change{0, 5};
        s.roll_rad = Change{0, 5};
        s.flight_path_rad = Change{0, 5};
        s.speed_mps = Change{22, 0};
        s.pitch_offset_rad = Change{1 * kDeg, 5};
        s.yaw_offset_rad = Change{2 * kDeg, 5};
        s.roll_sway_rad = Change{1.5 * kDeg, 5};
        s.pitch_sway_rad = Change{1 * kDeg, 5};
        segs.push_back(s);
      }
      break;
    }
  }
  return spec;
}

const char* to_string(TestRoute route) {
  switch (route) {
    case TestRoute::StraightAccelerating: return "StraightAccelerating";
    case TestRoute::LevelTurnRight: return "LevelTurnRight";
    case TestRoute::LevelTurnLeft: return "LevelTurnLeft";
    case TestRoute::Climb: return "Climb";
    case TestRoute::Combined: return "Combined";
  }
  return "?";
}

}  // namespace imunav::sim
