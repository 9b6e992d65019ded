// How honest a run is (tune.hpp: assess, validate): errors against truth of the chosen output,
// the ratio of the RMS horizontal error to the RMS horizontal 1-sigma at the truth epochs, and
// the mean NIS per degree of freedom of every measurement stream.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>

#include "imunav/engine/fuse.hpp"
#include "imunav/tuning/tune.hpp"
#include "likelihood.hpp"
#include "parallel.hpp"

namespace imunav::tuning {
namespace {

// The horizontal 1-sigma variance sigma_n^2 + sigma_e^2 of the rows at t (rows in time order),
// linearly interpolated; NaN outside the rows.
double sigma_h2_at(const std::vector<imunav::TrajectoryRow>& rows, double t) {
  const auto it = std::lower_bound(rows.begin(), rows.end(), t, [](const imunav::TrajectoryRow& r, double x) { return r.t < x; });
  if (it == rows.end() || (it == rows.begin() && it->t > t)) return NAN;
  const auto h2 = [](const imunav::TrajectoryRow& r) { return r.sigma_p.head<2>().squaredNorm(); };
  if (it == rows.begin() || it->t == t) return h2(*it);
  const imunav::TrajectoryRow& a = *(it - 1);
  const double u = (t - a.t) / (it->t - a.t);
  return h2(a) + u * (h2(*it) - h2(a));
}

bool in_band(double x, double lo, double hi) { return std::isfinite(x) && x >= lo && x <= hi; }

}  // namespace

const char* to_string(Objective o) { return o == Objective::smoothed ? "smoothed" : "forward"; }

Objective objective_from_string(const std::string& name) {
  if (name == "forward") return Objective::forward;
  if (name == "smoothed") return Objective::smoothed;
  throw std::invalid_argument("objective '" + name + "': expected forward or smoothed");
}

analysis::ErrorStats truth_errors(const imunav::Dataset& data, const imunav::Config& config,
                                  engine::FuseSummary* summary) {
  std::vector<imunav::TrajectoryRow> rows;
  imunav::Config c = config;
  c.output.rate_hz = 0;
  const engine::FuseSummary s = engine::fuse(data, c, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
  if (summary) *summary = s;
  return analysis::evaluate(rows, data.truth);
}

Consistency assess(const imunav::Dataset& data, const imunav::Config& config, Objective objective) {
  imunav::Config c = config;
  c.output.rate_hz = 0;  // every IMU sample: interpolated at the truth epochs
  c.smoother.enabled = objective == Objective::smoothed;
  c.second_thread = false;  // the runs are already spread over the threads
  std::vector<imunav::TrajectoryRow> rows;
  const engine::FuseSummary s = engine::fuse(data, c, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
  Consistency out;
  out.streams = detail::stream_consistency(s.innovations);
  if (data.truth.empty()) return out;
  std::vector<analysis::EpochError> per;
  out.errors = analysis::evaluate(rows, data.truth, &per);
  double e2 = 0, s2 = 0;
  for (const analysis::EpochError& e : per) {
    const double v = sigma_h2_at(rows, e.t);
    if (!std::isfinite(v) || !std::isfinite(e.horizontal_m)) continue;
    e2 += e.horizontal_m * e.horizontal_m;
    s2 += v;
  }
  if (s2 > 0) out.error_to_sigma = std::sqrt(e2 / s2);
  return out;
}

namespace detail {

void assess_datasets(const std::vector<imunav::Dataset>& data, const imunav::Config& start, const imunav::Config& tuned,
                     Objective objective, int threads, std::vector<DatasetCost>& out) {
  out.resize(data.size());
  parallel_for(2 * data.size(), threads, [&](std::size_t i) {
    DatasetCost& v = out[i / 2];
    (i % 2 == 0 ? v.before : v.after) = assess(data[i / 2], i % 2 == 0 ? start : tuned, objective);
  });
  for (std::size_t d = 0; d < data.size(); ++d) {
    out[d].name = data[d].info.name.empty() ? data[d].dir : data[d].info.name;
    out[d].has_truth = !data[d].truth.empty();
  }
}

}  // namespace detail

void validate(TuneResult& r, const std::vector<imunav::Dataset>& data, const imunav::Config& start, int threads) {
  const int nt = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  r.validation.clear();
  detail::assess_datasets(data, start, r.config, r.objective, nt, r.validation);
  std::vector<std::string> keys;
  for (const TunedParameter& p : r.params) keys.push_back(p.key);
  for (DatasetCost& v : r.validation) {
    char b[200];
    if (v.has_truth) {
      const double h0 = v.before.errors.horizontal_rms_m, h1 = v.after.errors.horizontal_rms_m;
      if (!(h1 <= h0)) {
        std::snprintf(b, sizeof b, "validation %s: the %s horizontal RMS error got worse with the tuned noises (%.3f -> %.3f m)",
                      v.name.c_str(), to_string(r.objective), h0, h1);
        r.warnings.push_back(b);
      }
    }
    for (const std::string& w : consistency_warnings(v.after, "validation " + v.name, keys)) r.warnings.push_back(w);
  }
}

std::vector<std::string> consistency_warnings(const Consistency& c, const std::string& what,
                                              const std::vector<std::string>& tuned_keys) {
  const detail::StreamMask judged = detail::judged_streams(tuned_keys);
  const auto is_judged = [&](const std::string& stream) {
    const std::size_t k = detail::stream_index(stream);
    return k == detail::kStreams || judged[k];
  };
  std::vector<std::string> w;
  char b[240];
  if (std::isfinite(c.error_to_sigma) && !in_band(c.error_to_sigma, 0.7, 1.5)) {
    std::snprintf(b, sizeof b, "%s: RMS horizontal error / RMS sigma = %.2f, outside [0.7, 1.5]: the sigmas are %s", what.c_str(),
                  c.error_to_sigma, c.error_to_sigma > 1 ? "over-confident" : "pessimistic");
    w.push_back(b);
  }
  for (const StreamConsistency& s : c.streams)
    if (is_judged(s.stream) && !in_band(s.nis_ratio(), 0.5, 2.0)) {
      std::snprintf(b, sizeof b, "%s: %s mean NIS %.3g for %.3g degrees of freedom (%zu updates), outside [0.5, 2] x dof",
                    what.c_str(), s.stream.c_str(), s.mean_nis, s.dof, s.updates);
      w.push_back(b);
    }
  return w;
}

}  // namespace imunav::tuning
