#include "online_start.hpp"

#include <cmath>

#include "gnss_correlation.hpp"
#include "gnss_latency.hpp"
#include "pass.hpp"
#include "run_start.hpp"

namespace imunav::engine {

void host_start(const imunav::Dataset& data, const imunav::Config& config, HostStart& out) {
  imunav::Config c = config;
  c.frame = "NED";  // the online engine's frame
  // As fuse(): the correlation first (its noise factor is used by the latency's passes), then the
  // latency, each when asked for and not given.
  if (c.gnss.estimate_correlation && c.gnss.correlation_noise_scale == 1.0) {
    const GnssCorrelationEstimate e = estimate_gnss_correlation(data, c);
    if (e.status == "applied") c.gnss.correlation_noise_scale = e.noise_scale;
    out.sum.gnss_correlation_estimate = e;
  }
  c.gnss.estimate_correlation = false;
  GnssLatencyEstimate lat;
  const bool estimate_latency = c.gnss.estimate_time_offset && c.gnss.time_offset_s == 0 && c.gnss.velocity_lag_s == 0;
  if (estimate_latency) {
    lat = estimate_gnss_latency(data, c);
    if (lat.status == "applied") c.gnss.time_offset_s = lat.value_s;
    c.gnss.velocity_lag_s = lat.velocity_lag_s;
  }
  c.gnss.estimate_time_offset = false;
  out.data = data;
  const double offset = c.gnss.time_offset_s, vlag = c.gnss.velocity_lag_s;
  const std::size_t dropped = offset != 0 || vlag != 0 ? apply_gnss_delays(out.data.gnss, offset, vlag) : 0;
  c.gnss.time_offset_s = 0;  // applied to the fixes
  c.gnss.velocity_lag_s = 0;
  out.config = c;
  const GnssCorrelationEstimate corr = out.sum.gnss_correlation_estimate;
  out.sum = count_inputs(out.data);
  out.sum.gnss_correlation_estimate = corr;
  out.su = start_run(out.data, out.config, out.sum, out.heading);
  if (estimate_latency) out.sum.gnss_time_offset_estimate = lat;
  out.sum.gnss_time_offset_s = offset;
  out.sum.gnss_time_offset_estimate.velocity_dropped = dropped;
}

template <class L>
OnlineSeed<L> online_seed(const HostSetup& hs) {
  OnlineSeed<L> s;
  if (!hs.heading.known) return s;
  FuseSummary scratch = hs.sum;
  PassOf<L> pass(hs.data, hs.config, hs.su, scratch);
  pass.begin(hs.heading, nullptr);
  s.x = pass.filter().state();
  s.P = pass.filter().error_covariance();
  // In NED (the online engine's frame) from the pass's (frame "ENU": v_filter = C v_ned). The
  // attitude error is the body's, the same in either; position, velocity and field turn.
  const NavFrame& nav = hs.su.nav;
  if (!nav.C.isIdentity()) {
    namespace State = fusion::State;
    auto& x = s.x;
    fusion::seg<State::Orientation>(x) =
        fusion::vec_from_quat<double>(nav.out(fusion::quat_from_vec<double>(fusion::seg<State::Orientation>(x))));
    using Cov = typename fusion::ErrorStateFilter<double, L>::Covariance;
    Cov T = Cov::Identity();
    auto turn = [&](auto block) {
      using B = decltype(block);
      fusion::seg<B>(x) = nav.out(Eigen::Vector3d(fusion::seg<B>(x)));
      T.template block<3, 3>(B::err_idx, B::err_idx) = nav.C.transpose();
    };
    turn(State::Position{});
    turn(State::Velocity{});
    turn(State::GeomagneticField{});
    s.P = T * s.P * T.transpose();
  }
  s.field_known = hs.su.mag_on && hs.sum.reference_source != "none";
  s.valid = true;
  if (!has_geodetic_reference(hs.sum)) return s;
  // The datum at the start position: the engine's frame (arc lengths from its datum) and the
  // host's tangent plane agree there.
  const Eigen::Vector3d p0 = fusion::seg<fusion::State::Position>(s.x);
  const earth::Geodetic g = hs.su.frame.to_geodetic(p0);
  s.lat_1e7 = static_cast<std::int32_t>(std::lround(g.lat_deg * 1e7));
  s.lon_1e7 = static_cast<std::int32_t>(std::lround(g.lon_deg * 1e7));
  s.height_m = g.alt_m;
  fusion::seg<fusion::State::Position>(s.x).setZero();
  s.datum = true;
  return s;
}

template OnlineSeed<fusion::Marg22> online_seed<fusion::Marg22>(const HostSetup&);
template OnlineSeed<fusion::ScaleFactors> online_seed<fusion::ScaleFactors>(const HostSetup&);

bool in_mag_excluded(const Setup& su, double t) {
  for (const auto& span : su.mag_excluded)
    if (t >= span[0] && t < span[1]) return true;
  return false;
}

}  // namespace imunav::engine
