// Analytic kinematic trajectories and their exact (noise-free) IMU and truth samples.
//
// A trajectory is an initial state and a list of segments of given durations. Inside a
// segment each scalar profile below may change from its value at the segment start to a
// target, with a quintic "smoothstep" blend over the first blend_s seconds of the segment
//   y(t) = y0 + (y1 - y0) s(tau),  s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5,  tau = (t - ts)/blend_s
// (s' = s'' = 0 at both ends, so y is C2 and its third derivative is bounded), and is then held.
// Profiles:
//   speed V           m/s    along the path
//   course_rate       rad/s  rate of the path heading chi (positive: right turn, NED yaw)
//   flight_path gam   rad    climb angle of the path (positive: climbing)
//   roll phi          rad    body roll (bank)
//   pitch_offset      rad    body pitch relative to the path (angle of attack)
//   yaw_offset        rad    body yaw relative to the path (crab / sideslip)
//   roll_sway A_r     rad    amplitude of a body roll oscillation A_r sin(r_r Phi(t))
//   pitch_sway A_p    rad    amplitude of a body pitch oscillation A_p sin(Phi(t) + pitch phase)
//   sway_frequency f  Hz     frequency of the sway / step cadence; Phi(t) = 2 pi integral of f
//                            (starts at spec.sway_frequency_hz; the phase stays continuous when
//                            f changes, Phi' = 2 pi f, Phi'' = 2 pi f')
//   bounce B          m      amplitude of a vertical oscillation of the path, up B sin(Phi + bounce phase)
//   lateral_sway L    m      amplitude of a lateral oscillation, to the right of the course,
//                            L sin(r_l Phi + lateral phase)
// r_r, r_l (spec.roll_sway_ratio, spec.lateral_sway_ratio; default 1) set the roll and lateral
// sway frequencies relative to f: a walk sways sideways once per stride, r = 1/2.
// Kinematics (navigation frame NED, body FRD, conventions.hpp):
//   chi(t)   = chi0 + integral of course_rate
//   u_n      = (cos gam cos chi, cos gam sin chi, -sin gam)       unit path tangent
//   o_n      = Rz(chi) (0, y, z),  y = L sin(r_l Phi + ph_l),  z = -B sin(Phi + ph_b)
//              the walking offset in the heading frame (o_h), rotated with the course:
//              o_n'  = Rz(chi) (-chi' y, y', z')
//              o_n'' = Rz(chi) (-2 chi' y' - chi'' y, y'' - chi'^2 y, z'')
//              with s = A sin(psi): s' = A' sin + A psi' cos,
//              s'' = A'' sin + (2 A' psi' + A psi'') cos - A psi'^2 sin   (analytic)
//   v_n      = V u_n + o_n',  a_n = dV/dt u_n + V du_n/dt + o_n''     (analytic)
//   p_n(t)   = p0_n + integral of v_n   (6-node Gauss-Legendre on a grid of <= 50 ms
//              split at every profile breakpoint: error at round-off level, ~1e-11 m)
//   R_nb     = Rz(yaw) Ry(pitch) Rx(roll) (ZYX Euler, rotation.hpp) with
//              roll = phi + A_r sin(.), pitch = gam + pitch_offset + A_p sin(.),
//              yaw = chi + yaw_offset
//   w_b      = W^-1 (roll', pitch', yaw'):
//              w_b = (roll' - sin(pitch) yaw',
//                     cos(roll) pitch' + sin(roll) cos(pitch) yaw',
//                     -sin(roll) pitch' + cos(roll) cos(pitch) yaw')   (analytic)
// The segment structures are plain data so that a scenario file can fill them later.
#pragma once

#include <optional>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "imunav/fusion/process_noise.hpp"

namespace imunav::sim {

// A change of one profile inside a segment: to `target`, blended over the first `blend_s`
// seconds of the segment (blend_s <= 0: over the whole segment), then held.
struct Change {
  double target = 0;
  double blend_s = 0;
};

struct Segment {
  double duration_s = 0;
  std::optional<Change> speed_mps;
  std::optional<Change> course_rate_rps;  // rad/s, positive = right turn
  // Alternative to course_rate_rps: a turn of this signed radius (positive = right) at the
  // speed at the segment start, i.e. course rate target = V(segment start) / radius.
  std::optional<Change> turn_radius_m;
  std::optional<Change> flight_path_rad;
  std::optional<Change> roll_rad;
  std::optional<Change> pitch_offset_rad;
  std::optional<Change> yaw_offset_rad;
  std::optional<Change> roll_sway_rad;
  std::optional<Change> pitch_sway_rad;
  std::optional<Change> sway_frequency_hz;  // >= 0; the sway phase is its integral
  std::optional<Change> bounce_m;           // vertical oscillation amplitude (up)
  std::optional<Change> lateral_sway_m;     // lateral oscillation amplitude (right of the course)
};

// Values of the profiles at the start time.
struct InitialState {
  double t0 = 0;                                    // s
  Eigen::Vector3d p_n = Eigen::Vector3d::Zero();   // m, NED tangent plane
  double speed_mps = 0;
  double course_rad = 0;        // path heading chi, from north towards east
  double course_rate_rps = 0;
  double flight_path_rad = 0;
  double roll_rad = 0;
  double pitch_offset_rad = 0;
  double yaw_offset_rad = 0;
};

struct TrajectorySpec {
  InitialState initial;
  std::vector<Segment> segments;
  double sway_frequency_hz = 0.5;     // initial sway frequency f (Hz); segments may change it
  double sway_pitch_phase_rad = 1.5707963267948966;  // pitch lags roll: coning motion
  double bounce_phase_rad = 0;        // phase of the vertical bounce (added to Phi)
  double lateral_phase_rad = 0;       // phase of the lateral sway (added to r_l Phi)
  double roll_sway_ratio = 1;         // roll sway frequency / f
  double lateral_sway_ratio = 1;      // lateral sway frequency / f
};

struct TrajectoryPoint {
  double t;
  Eigen::Vector3d p_n, v_n, a_n;  // m, m/s, m/s^2 (kinematic acceleration, not specific force)
  Eigen::Quaterniond q_nb;
  Eigen::Vector3d w_b;            // rad/s, angular rate of b with respect to n, in b
};

namespace detail {
// One scalar profile: piecewise quintic-smoothstep blends between held values.
class Profile {
 public:
  struct Eval {
    double value, rate, accel;  // y, dy/dt, d2y/dt2
    double integral;            // integral of y from the profile's start time to t
  };
  Profile() = default;
  Profile(double t_start, double y_start) : t_start_(t_start), y_start_(y_start) {}
  // A blend to `target` over [t0, t1]; t0 must not precede the end of the previous blend.
  void add_blend(double t0, double t1, double target);
  Eval at(double t) const;
  double final_value() const { return pieces_.empty() ? y_start_ : pieces_.back().y1; }
  void append_breakpoints(std::vector<double>& out) const;

 private:
  struct Piece {
    double t0, t1, y0, y1;
    double integral0;  // integral up to t0
  };
  double t_start_ = 0;
  double y_start_ = 0;
  std::vector<Piece> pieces_;
};
}  // namespace detail

class Trajectory {
 public:
  // Throws std::invalid_argument for non-positive durations, a blend longer than its segment,
  // both a course rate and a turn radius in one segment, a zero radius or no segments.
  explicit Trajectory(const TrajectorySpec& spec);

  double start_time() const { return t_start_; }
  double end_time() const { return t_end_; }
  double duration() const { return t_end_ - t_start_; }
  const TrajectorySpec& spec() const { return spec_; }

  // The full state at t in [start_time(), end_time()] (std::out_of_range otherwise, with a
  // tolerance of 1e-9 s).
  TrajectoryPoint at(double t) const;
  // Velocity only (cheap; used for the position integral).
  Eigen::Vector3d velocity_n(double t) const;
  // ZYX Euler angles (roll, pitch, yaw) of R_nb and their time derivatives.
  void euler(double t, Eigen::Vector3d& rpy, Eigen::Vector3d& rpy_rate) const;
  // Sorted times where some profile's third derivative may jump (segment and blend limits).
  // Quadratures of trajectory quantities split there to stay exact.
  const std::vector<double>& breakpoints() const { return breakpoints_; }

 private:
  struct Path {
    double V, dV, chi, dchi, d2chi, gam, dgam;
  };
  Path path(double t) const;
  // Sway phase Phi(t) and its first two derivatives.
  void sway_phase(double t, double& phi, double& dphi, double& d2phi) const;
  // The walking offset's velocity and acceleration in n (zero without bounce / lateral sway).
  void offset_rates(double t, const Path& P, Eigen::Vector3d& v_n, Eigen::Vector3d* a_n) const;
  Eigen::Vector3d position_n(double t) const;
  void check_time(double t) const;

  TrajectorySpec spec_;
  double t_start_ = 0, t_end_ = 0;
  detail::Profile speed_, course_rate_, flight_path_, roll_, pitch_offset_, yaw_offset_, roll_sway_,
      pitch_sway_, sway_frequency_, bounce_, lateral_sway_;
  bool has_offset_ = false;  // some segment sets a bounce or lateral sway
  std::vector<double> breakpoints_;
  std::vector<double> grid_t_;            // position table: times ...
  std::vector<Eigen::Vector3d> grid_p_n_;  // ... and positions
};

// One IMU sample: the exact averages over its interval (t_prev, t] of the body angular rate
// and of the specific force f_b = R_nb^T (a_n - g_n(p_n)).
struct ImuTruthSample {
  double t;
  Eigen::Vector3d f_b, w_b;
};

// Samples at t_k = start + k / rate_hz, k = 1 .. floor(duration * rate_hz); sample k is the
// average over (t_k-1, t_k] (6-node Gauss-Legendre on pieces of <= 10 ms, split at breakpoints).
std::vector<ImuTruthSample> exact_imu(const Trajectory& traj, double rate_hz, const fusion::Gravity<double>& g);
// Samples at arbitrary, strictly increasing stamps in (start, end]; sample k averages over
// (stamps[k-1], stamps[k]], the first over (start_time(), stamps[0]].
std::vector<ImuTruthSample> exact_imu(const Trajectory& traj, const std::vector<double>& stamps,
                                      const fusion::Gravity<double>& g);

struct TruthSample {
  double t;
  Eigen::Vector3d p_n, v_n;
  Eigen::Quaterniond q_nb;
};
// Truth at t_k = start + k / rate_hz, k = 0 .. floor(duration * rate_hz).
std::vector<TruthSample> truth_samples(const Trajectory& traj, double rate_hz);

// ---- Presets -----------------------------------------------------------------------------

// Constant velocity along a course/flight path, body aligned with the path.
Trajectory straight_line(const Eigen::Vector3d& p0_n, double speed_mps, double course_rad, double duration_s,
                         double flight_path_rad = 0);

// The routes of the strapdown and consistency tests (60 s unless stated):
//   StraightAccelerating  straight, 5 -> 20 -> 10 m/s with smooth accelerations
//   LevelTurnRight        15 m/s, a 6 deg/s flat (unbanked) turn to the right for 45 s
//   LevelTurnLeft         12 m/s, a left turn of radius 80 m, then straight
//   Climb                 20 m/s, climb at 10 deg flight path with 3 deg angle of attack
//   Combined              25 m/s, coordinated banked turns both ways, climb/descent while
//                         turning, speed changes, pitch offsets and a coning roll/pitch sway
enum class TestRoute { StraightAccelerating, LevelTurnRight, LevelTurnLeft, Climb, Combined };
TrajectorySpec test_route_spec(TestRoute route);
inline Trajectory test_route(TestRoute route) { return Trajectory(test_route_spec(route)); }
const char* to_string(TestRoute route);

}  // namespace imunav::sim
