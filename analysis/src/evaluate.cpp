#include "imunav/analysis/evaluate.hpp"

#include <algorithm>
#include <cmath>

#include "imunav/fusion/rotation.hpp"
#include "imunav/earth/earth.hpp"

namespace imunav::analysis {

ErrorStats evaluate(const std::vector<imunav::TrajectoryRow>& traj, const std::vector<imunav::TruthSample>& truth,
                    std::vector<EpochError>* per_epoch, const std::function<bool(double)>& in_window,
                    const Eigen::Vector3d& point_b) {
  ErrorStats st;
  if (traj.size() < 2 || truth.empty()) return st;
  const earth::LocalFrame frame({truth.front().lat_deg, truth.front().lon_deg, truth.front().alt_m});
  std::vector<double> eh;
  double sv = 0, sz = 0, sa = 0;
  std::size_t nv = 0, na = 0;
  std::size_t j = 0;
  for (const auto& ref : truth) {
    if (ref.t < traj.front().t || ref.t > traj.back().t) continue;
    if (in_window && !in_window(ref.t)) continue;
    while (j + 2 < traj.size() && traj[j + 1].t < ref.t) ++j;
    const imunav::TrajectoryRow& a = traj[j];
    const imunav::TrajectoryRow& b = traj[j + 1];
    const double u = b.t > a.t ? std::clamp((ref.t - a.t) / (b.t - a.t), 0.0, 1.0) : 0.0;
    const Eigen::Vector3d pa = frame.to_ned({a.lat, a.lon, a.alt});
    const Eigen::Vector3d pb = frame.to_ned({b.lat, b.lon, b.alt});
    if (!pa.allFinite() || !pb.allFinite()) continue;  // no geodetic position (empty lat/lon/alt): not scored
    Eigen::Vector3d p = pa + u * (pb - pa);
    if (!point_b.isZero()) {
      if (!a.q_nb.allFinite() || !b.q_nb.allFinite()) continue;  // no attitude: the point cannot be placed
      p += fusion::quat_from_vec<double>(a.q_nb).slerp(u, fusion::quat_from_vec<double>(b.q_nb)).normalized() * point_b;
    }
    const Eigen::Vector3d d = p - frame.to_ned({ref.lat_deg, ref.lon_deg, ref.alt_m});
    const double h = std::hypot(d.x(), d.y());
    eh.push_back(h);
    sz += d.z() * d.z();
    EpochError e{ref.t, h, d.z(), d, NAN};
    if (ref.v_ned.allFinite() && a.v_ned.allFinite() && b.v_ned.allFinite()) {
      sv += (a.v_ned + u * (b.v_ned - a.v_ned) - ref.v_ned).squaredNorm();
      ++nv;
    }
    if (ref.q_nb.allFinite() && a.q_nb.allFinite() && b.q_nb.allFinite()) {
      const Eigen::Quaterniond qa = fusion::quat_from_vec<double>(a.q_nb);
      const Eigen::Quaterniond qb = fusion::quat_from_vec<double>(b.q_nb);
      const Eigen::Quaterniond qr = fusion::quat_from_vec<double>(ref.q_nb).normalized();
      const Eigen::Quaterniond q = qa.slerp(u, qb);
      const double ang = fusion::boxminus<double>(q, qr).norm();
      sa += ang * ang;
      ++na;
      if (per_epoch) {
        const double dyaw = fusion::euler_from_quat<double>(q.normalized()).z() - fusion::euler_from_quat<double>(qr).z();
        e.yaw_deg = std::remainder(dyaw * 180.0 / M_PI, 360.0);
      }
    }
    if (per_epoch) per_epoch->push_back(e);
  }
  st.epochs = eh.size();
  if (eh.empty()) return st;
  double s2 = 0;
  for (double e : eh) s2 += e * e;
  const double N = static_cast<double>(eh.size());
  st.horizontal_rms_m = std::sqrt(s2 / N);
  st.horizontal_max_m = *std::max_element(eh.begin(), eh.end());
  std::vector<double> sorted = eh;
  std::sort(sorted.begin(), sorted.end());
  st.horizontal_p95_m = sorted[std::min(sorted.size() - 1, static_cast<std::size_t>(std::ceil(0.95 * N)) - 1)];
  st.vertical_rms_m = std::sqrt(sz / N);
  if (nv) st.velocity_rms_m_s = std::sqrt(sv / static_cast<double>(nv));
  if (na) st.attitude_rms_deg = std::sqrt(sa / static_cast<double>(na)) * 180.0 / M_PI;
  return st;
}

nlohmann::json error_stats_to_json(const ErrorStats& e) {
  nlohmann::json j = {{"epochs", e.epochs},
                      {"horizontal_rms_m", e.horizontal_rms_m},
                      {"horizontal_p95_m", e.horizontal_p95_m},
                      {"horizontal_max_m", e.horizontal_max_m},
                      {"vertical_rms_m", e.vertical_rms_m}};
  if (std::isfinite(e.velocity_rms_m_s)) j["velocity_rms_m_s"] = e.velocity_rms_m_s;
  if (std::isfinite(e.attitude_rms_deg)) j["attitude_rms_deg"] = e.attitude_rms_deg;
  return j;
}

}  // namespace imunav::analysis
