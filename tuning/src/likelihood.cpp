#include "likelihood.hpp"

#include "imunav/tuning/tune.hpp"

namespace imunav::tuning {

namespace detail {

double nll_of(const engine::FuseSummary& s, std::size_t* updates) {
  if (updates) *updates = s.gnss_position.fused + s.gnss_velocity.fused + s.mag.fused;
  return s.gnss_position.nll_sum + s.gnss_velocity.nll_sum + s.mag.nll_sum;
}

}  // namespace detail

imunav::Config tuning_config(const imunav::Config& c) {
  imunav::Config t = c;
  t.gnss.gate_probability = 1.0;
  t.mag.gate_probability = 1.0;
  t.gnss.reset_after_gated = 0;
  return t;
}

double negative_log_likelihood(const imunav::Dataset& data, const imunav::Config& config, std::size_t* updates) {
  imunav::Config c = tuning_config(config);
  c.output.rate_hz = 1e-3;  // the rows are not needed
  c.smoother.enabled = false;  // the innovations are those of the forward filter
  const engine::FuseSummary s = engine::fuse(data, c, [](const imunav::TrajectoryRow&) {});
  return detail::nll_of(s, updates);
}

}  // namespace imunav::tuning
