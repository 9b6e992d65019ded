#include "likelihood.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "imunav/tuning/tune.hpp"

namespace imunav::tuning {

namespace detail {

std::size_t stream_index(const std::string& name) {
  for (std::size_t k = 0; k < kStreams; ++k)
    if (name == engine::to_string(kMeasurementStreams[k])) return k;
  return kStreams;
}

StreamMask judged_streams(const std::vector<std::string>& tuned_keys) {
  const auto tuned = [&](const char* prefix) {
    return std::any_of(tuned_keys.begin(), tuned_keys.end(), [&](const std::string& k) { return k.rfind(prefix, 0) == 0; });
  };
  return {true,
          true,
          true,
          tuned("zupt.velocity_noise"),
          tuned("zupt.rate_noise"),
          tuned("vehicle."),
          tuned("walking.")};
}

double nll_of(const engine::FuseSummary& s, const StreamMask& judged, std::size_t* updates) {
  // In the order of kMeasurementStreams.
  const engine::StreamCounts* all[kStreams] = {&s.gnss_position, &s.gnss_velocity, &s.mag, &s.zupt,
                                               &s.zaru,          &s.nhc,           &s.steps};
  double nll = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < kStreams; ++k) {
    if (!judged[k]) continue;
    nll += all[k]->nll_sum;
    n += all[k]->fused;
  }
  if (updates) *updates = n;
  return nll;
}

std::vector<StreamConsistency> stream_consistency(const std::vector<engine::Innovation>& innovations) {
  std::map<int, StreamConsistency> by;
  for (const engine::Innovation& i : innovations) {
    if (i.gated || !std::isfinite(i.nis)) continue;
    StreamConsistency& s = by[static_cast<int>(i.stream)];
    s.stream = engine::to_string(i.stream);
    ++s.updates;
    s.dof += i.dof;
    s.mean_nis += i.nis;
  }
  std::vector<StreamConsistency> out;
  for (auto& [k, s] : by) {
    s.dof /= static_cast<double>(s.updates);
    s.mean_nis /= static_cast<double>(s.updates);
    out.push_back(s);
  }
  return out;
}

double band_excess(double log_ratio, double band) {
  if (!std::isfinite(log_ratio)) return 0;
  return log_ratio > band ? log_ratio - band : log_ratio < -band ? log_ratio + band : 0.0;
}

void nis_excess(const std::vector<StreamConsistency>& streams, const StreamMask& judged, double* excess) {
  std::fill(excess, excess + kStreams, 0.0);
  for (const StreamConsistency& s : streams) {
    const std::size_t k = stream_index(s.stream);
    if (k < kStreams && judged[k] && s.mean_nis > 0 && s.dof > 0) excess[k] = band_excess(std::log(s.nis_ratio()), kNisBand);
  }
}

double nis_penalty(const std::vector<StreamConsistency>& streams, const StreamMask& judged) {
  double excess[kStreams];
  nis_excess(streams, judged, excess);
  double p = 0;
  for (const StreamConsistency& s : streams) {
    const std::size_t k = stream_index(s.stream);
    if (k < kStreams) p += static_cast<double>(s.updates) * excess[k] * excess[k];
  }
  return p;
}

NllTerms nll_terms(const imunav::Dataset& data, const imunav::Config& config, const StreamMask& judged) {
  imunav::Config c = tuning_config(config);
  c.output.rate_hz = 1e-3;  // the rows are not needed
  c.smoother.enabled = false;  // the innovations are those of the forward filter
  const engine::FuseSummary s = engine::fuse(data, c, [](const imunav::TrajectoryRow&) {});
  NllTerms t;
  t.nll = nll_of(s, judged, &t.updates);
  t.nis_penalty = nis_penalty(stream_consistency(s.innovations), judged);
  return t;
}

}  // namespace detail

imunav::Config tuning_config(const imunav::Config& c) {
  imunav::Config t = c;
  t.gnss.gate_probability = 1.0;
  t.mag.gate_probability = 1.0;
  t.gnss.reset_after_gated = 0;
  // The motion aids keep their gates: in vehicle mode the ZUPT's gate is what rejects the still
  // detections that a smooth acceleration fakes. Without it the real drive's forward error at the
  // start values was 1.554 m in the tuner's runs against 1.041 m as configured, and the noises
  // were tuned for that broken filter. The platform is not detected again in every run: the
  // tuner holds the aid the start configuration's detection chose (tune.cpp, freeze_headings).
  t.platform.detect = false;
  t.gnss.estimate_time_offset = false;  // the latency is the tuner's own parameter (gnss.time_offset_s)
  return t;
}

double negative_log_likelihood(const imunav::Dataset& data, const imunav::Config& config, std::size_t* updates) {
  const detail::NllTerms t = detail::nll_terms(data, config, detail::kAllStreams);
  if (updates) *updates = t.updates;
  return t.nll;
}

}  // namespace imunav::tuning
