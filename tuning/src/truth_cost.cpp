#include "truth_cost.hpp"

#include <algorithm>
#include <cmath>

#include "imunav/engine/fuse.hpp"
#include "imunav/fusion/rotation.hpp"

namespace imunav::tuning::detail {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

}  // namespace

TruthLayout truth_layout(const imunav::Dataset& d) {
  TruthLayout L;
  if (d.truth.empty() || d.imu.size() < 2) return L;
  L.frame = std::make_unique<earth::LocalFrame>(
      earth::Geodetic{d.truth.front().lat_deg, d.truth.front().lon_deg, d.truth.front().alt_m});
  const double t0 = d.imu.front().t, t1 = d.imu.back().t;
  for (std::size_t i = 0; i < d.truth.size(); ++i) {
    const imunav::TruthSample& s = d.truth[i];
    if (s.t < t0 || s.t > t1) continue;
    L.epochs.push_back(i);
    L.p.push_back(L.frame->to_ned({s.lat_deg, s.lon_deg, s.alt_m}));
    L.velocity = L.velocity || s.v_ned.allFinite();
    L.attitude = L.attitude || s.q_nb.allFinite();
  }
  L.per_epoch = 3 + (L.velocity ? 3 : 0) + (L.attitude ? 3 : 0);
  for (std::size_t i : L.epochs) L.times.push_back(d.truth[i].t);
  std::sort(L.times.begin(), L.times.end());
  return L;
}

bool truth_residuals(const imunav::Dataset& d, const imunav::Config& cfg, const TruthLayout& L, const Weights& w, double* r) {
  std::vector<imunav::TrajectoryRow> rows;
  rows.reserve(2 * L.times.size() + 2);
  imunav::Config run = cfg;
  run.output.at_times_s = L.times;  // the rows bracketing the truth epochs, interpolated below
  const engine::FuseSummary sum = engine::fuse(d, run, [&](const imunav::TrajectoryRow& row) { rows.push_back(row); });
  double e2 = 0, s2 = 0;  // horizontal squared errors and variances over the epochs
  if (!std::is_sorted(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.t < b.t; }))
    std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.t < b.t; });
  const int k = L.per_epoch;
  std::size_t i = 0;
  for (std::size_t j = 0; j < L.epochs.size(); ++j) {
    const imunav::TruthSample& ref = d.truth[L.epochs[j]];
    double* o = r + j * static_cast<std::size_t>(k);
    while (i + 1 < rows.size() && rows[i + 1].t < ref.t) ++i;
    if (rows.empty()) return false;
    const imunav::TrajectoryRow& a = rows[i];
    const imunav::TrajectoryRow& b = rows[std::min(i + 1, rows.size() - 1)];
    const double u = b.t > a.t ? std::clamp((ref.t - a.t) / (b.t - a.t), 0.0, 1.0) : 0.0;
    const Eigen::Vector3d pa = L.frame->to_ned({a.lat, a.lon, a.alt});
    const Eigen::Vector3d pb = L.frame->to_ned({b.lat, b.lon, b.alt});
    const Eigen::Vector3d e = pa + u * (pb - pa) - L.p[j];
    for (int c = 0; c < 3; ++c) o[c] = w.p * e[c];
    const double va = a.sigma_p.head<2>().squaredNorm(), vb = b.sigma_p.head<2>().squaredNorm();
    e2 += e.head<2>().squaredNorm();
    s2 += va + u * (vb - va);
    int at = 3;
    if (L.velocity) {
      const Eigen::Vector3d ev =
          ref.v_ned.allFinite() ? Eigen::Vector3d(a.v_ned + u * (b.v_ned - a.v_ned) - ref.v_ned) : Eigen::Vector3d::Zero();
      for (int c = 0; c < 3; ++c) o[at + c] = w.v * ev[c];
      at += 3;
    }
    if (L.attitude) {
      Eigen::Vector3d ea = Eigen::Vector3d::Zero();
      if (ref.q_nb.allFinite()) {
        const Eigen::Quaterniond qa = fusion::quat_from_vec<double>(a.q_nb), qb = fusion::quat_from_vec<double>(b.q_nb);
        const Eigen::Quaterniond qr = fusion::quat_from_vec<double>(ref.q_nb).normalized();
        ea = fusion::boxminus<double>(qa.slerp(u, qb), qr) * kRadToDeg;
      }
      for (int c = 0; c < 3; ++c) o[at + c] = w.a * ea[c];
    }
  }
  double* c = r + L.errors();
  nis_excess(stream_consistency(sum.innovations), L.judged, c);
  c[kStreams] = s2 > 0 ? band_excess(0.5 * std::log(e2 / s2), kSigmaBand) : 0.0;
  for (std::size_t j = 0; j < L.residuals(); ++j)
    if (!std::isfinite(r[j])) return false;
  return true;
}

}  // namespace imunav::tuning::detail
