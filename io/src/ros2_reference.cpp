// The placement of an Odometry topic on the Earth (ros2_reference.hpp).
#include "ros2_reference.hpp"

#include <GeographicLib/LocalCartesian.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace imunav::io::detail {
namespace {

constexpr std::size_t kMinFixes = 10;
constexpr double kMaxPairGapS = 1.0;        // odometry samples bracketing a fix at most this far apart
constexpr double kMaxYawSigmaRad = M_PI / 180;  // psi to 1 deg (1 sigma, from the fit's residual)
constexpr double kAccuracyFactor = 3, kDefaultAccuracyM = 2.5;

double stamp_s(const RosStamp& s) {
  return s.header.zero() ? static_cast<double>(s.receive_ns) * 1e-9 : s.header.seconds();
}

// (No over-aligned Eigen member: std::stable_sort's buffer is not over-aligned.)
struct Pose {
  double t;
  Eigen::Vector3d p;
  std::array<double, 4> q;  // w, x, y, z: child (FLU) -> odometry frame; w = NaN when the message has none
  Eigen::Vector3d v;        // twist.linear, child frame
  Eigen::Matrix3d R() const { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix(); }
};

// A unit quaternion (to 1e-3), or none: publishers without an orientation leave it all zero.
bool unit(const std::array<double, 4>& q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return std::isfinite(n) && std::abs(n - 1) < 1e-3;
}

}  // namespace

OdometryPlacement place_odometry(const RosTopic& topic, const std::vector<GnssSample>& gnss) {
  OdometryPlacement out;
  if (!topic.odom.empty()) {
    out.frame = topic.odom.front().header.frame_id;
    out.child_frame = topic.odom.front().child_frame_id;
  }
  std::vector<Pose> poses;
  for (const RosOdometry& m : topic.odom) {
    const auto& o = m.orientation;
    Pose s{stamp_s(m), m.position, {unit(o) ? o[3] : NAN, o[0], o[1], o[2]}, m.linear};
    if (!std::isfinite(s.t) || !s.p.allFinite()) {
      ++out.dropped;
      continue;
    }
    poses.push_back(s);
  }
  std::stable_sort(poses.begin(), poses.end(), [](const Pose& a, const Pose& b) { return a.t < b.t; });
  std::vector<Pose> kept;
  for (const Pose& s : poses)
    if (kept.empty() || s.t > kept.back().t) kept.push_back(s);
  out.dropped += poses.size() - kept.size();
  out.samples = kept.size();
  if (kept.size() < 2) {
    out.why = "fewer than two usable messages";
    return out;
  }
  if (gnss.empty()) {
    out.why = "no GNSS fixes to place its frame on the Earth";
    return out;
  }

  // The odometry position at each fix's time (linear between samples at most 1 s apart).
  std::vector<Eigen::Vector3d> p_o, e_enu;
  std::vector<double> h_acc;
  const GnssSample* origin = nullptr;
  GeographicLib::LocalCartesian enu;
  for (const GnssSample& g : gnss) {
    const auto hi = std::lower_bound(kept.begin(), kept.end(), g.t, [](const Pose& s, double t) { return s.t < t; });
    if (hi == kept.end() || (hi == kept.begin() && hi->t != g.t)) continue;
    const auto lo = hi->t == g.t ? hi : hi - 1;
    if (hi->t - lo->t > kMaxPairGapS) continue;
    const double a = hi == lo ? 0 : (g.t - lo->t) / (hi->t - lo->t);
    if (!origin) {
      origin = &g;
      enu.Reset(g.lat_deg, g.lon_deg, g.alt_m);
    }
    Eigen::Vector3d e;
    enu.Forward(g.lat_deg, g.lon_deg, g.alt_m, e.x(), e.y(), e.z());
    p_o.push_back(lo->p + a * (hi->p - lo->p));
    e_enu.push_back(e);
    if (std::isfinite(g.h_acc_m) && g.h_acc_m > 0) h_acc.push_back(g.h_acc_m);
  }
  out.fixes = p_o.size();
  char b[256];
  if (out.fixes < kMinFixes) {
    std::snprintf(b, sizeof b, "only %zu GNSS fix(es) within its time span (%zu needed to place its frame)", out.fixes, kMinFixes);
    out.why = b;
    return out;
  }

  // 2-D Kabsch without scale about the centroids, then the mean height difference.
  const double n = static_cast<double>(out.fixes);
  Eigen::Vector3d pc = Eigen::Vector3d::Zero(), ec = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < out.fixes; ++i) {
    pc += p_o[i] / n;
    ec += e_enu[i] / n;
  }
  double dot = 0, cross = 0, spread2 = 0;
  for (std::size_t i = 0; i < out.fixes; ++i) {
    const Eigen::Vector3d p = p_o[i] - pc, e = e_enu[i] - ec;
    dot += e.x() * p.x() + e.y() * p.y();
    cross += e.y() * p.x() - e.x() * p.y();
    spread2 += p.head<2>().squaredNorm() / n;
  }
  const double psi = std::atan2(cross, dot);
  const Eigen::Matrix3d R_enu_o = Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d t_enu = ec - R_enu_o * pc;
  double sh = 0, sv = 0;
  for (std::size_t i = 0; i < out.fixes; ++i) {
    const Eigen::Vector3d r = R_enu_o * p_o[i] + t_enu - e_enu[i];
    sh += r.head<2>().squaredNorm() / n;
    sv += r.z() * r.z() / n;
  }
  out.psi_deg = psi * 180 / M_PI;
  out.spread_m = std::sqrt(spread2);
  out.rms_horizontal_m = std::sqrt(sh);
  out.rms_vertical_m = std::sqrt(sv);
  std::nth_element(h_acc.begin(), h_acc.begin() + h_acc.size() / 2, h_acc.end());
  out.limit_m = kAccuracyFactor * (h_acc.empty() ? kDefaultAccuracyM : h_acc[h_acc.size() / 2]);
  // psi's sigma from the residual: each fix's cross-track residual over its lever about the
  // centroid, sigma_psi ~ rms / (spread sqrt(n)) (residuals per axis: rms / sqrt 2).
  const double sigma_psi = out.rms_horizontal_m / std::sqrt(2.0) / (std::max(out.spread_m, 1e-9) * std::sqrt(n));
  if (!(out.rms_horizontal_m <= out.limit_m)) {  // NaN too
    std::snprintf(b, sizeof b, "the best fit to %zu GNSS fixes leaves %.2f m RMS horizontally, more than %.2f m (3 x their accuracy)",
                  out.fixes, out.rms_horizontal_m, out.limit_m);
    out.why = b;
    return out;
  }
  if (!(sigma_psi <= kMaxYawSigmaRad)) {
    std::snprintf(b, sizeof b, "its track spans %.1f m RMS about its middle: too short to give its heading to 1 deg against %zu GNSS fixes",
                  out.spread_m, out.fixes);
    out.why = b;
    return out;
  }

  // ENU -> NED (x, y swapped, z negated); FRD -> FLU (y, z negated).
  Eigen::Matrix3d A_ned_enu;
  A_ned_enu << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  const Eigen::Matrix3d B_flu_frd = Eigen::Vector3d(1, -1, -1).asDiagonal();
  out.attitude = std::all_of(kept.begin(), kept.end(), [](const Pose& s) { return std::isfinite(s.q[0]); });
  out.velocity = std::any_of(kept.begin(), kept.end(), [](const Pose& s) { return s.v != Eigen::Vector3d::Zero(); }) &&
                 std::all_of(kept.begin(), kept.end(), [&](const Pose& s) { return s.v.allFinite() && std::isfinite(s.q[0]); });
  out.truth.reserve(kept.size());
  for (const Pose& s : kept) {
    TruthSample r;
    r.t = s.t;
    const Eigen::Vector3d e = R_enu_o * s.p + t_enu;
    enu.Reverse(e.x(), e.y(), e.z(), r.lat_deg, r.lon_deg, r.alt_m);
    if (!std::isfinite(r.lat_deg) || !std::isfinite(r.lon_deg) || !std::isfinite(r.alt_m)) {
      ++out.dropped;  // a position far outside the fit (1e300 m, say)
      continue;
    }
    if (out.attitude) {
      const Eigen::Matrix3d R_enu_child = R_enu_o * s.R();
      Eigen::Quaterniond q_nb(A_ned_enu * R_enu_child * B_flu_frd);
      if (q_nb.w() < 0) q_nb.coeffs() = -q_nb.coeffs();
      r.q_nb = Eigen::Vector4d(q_nb.w(), q_nb.x(), q_nb.y(), q_nb.z());
      if (out.velocity) r.v_ned = A_ned_enu * R_enu_child * s.v;
    }
    out.truth.push_back(r);
  }
  out.placed = true;
  return out;
}

}  // namespace imunav::io::detail
