// Private: the truth-free cost of one filter run (tune.hpp): the negative log-likelihood of the
// fused updates' innovations, from the fuse summary, and the NIS-consistency penalty.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "imunav/engine/fuse.hpp"
#include "imunav/tuning/tune.hpp"

namespace imunav::tuning::detail {


// The consistency penalties (TuneOptions::consistency_weight) are quadratic in how far a log
// ratio is outside a band about 0 (0 inside): smooth (C1) in the noises, so they join the NLL and
// the least squares. The bands are narrower than the bands the tuner warns outside (mean NIS
// [0.5, 2] x dof, error / sigma [0.7, 1.5]), so that a penalised result lands inside those.
constexpr double kNisBand = 0.47;    // ln 1.6: mean NIS in [0.625, 1.6] x dof
constexpr double kSigmaBand = 0.14;  // ln 1.15: RMS error / RMS sigma in [0.87, 1.15]
double band_excess(double log_ratio, double band);

// The streams an innovation can come from, in a fixed order (the truth mode's residual layout).
constexpr engine::EventStream kMeasurementStreams[] = {
    engine::EventStream::GnssPosition, engine::EventStream::GnssVelocity, engine::EventStream::Mag,
    engine::EventStream::Zupt,         engine::EventStream::Zaru,         engine::EventStream::Nhc,
    engine::EventStream::Step};
constexpr std::size_t kStreams = sizeof(kMeasurementStreams) / sizeof(kMeasurementStreams[0]);

// The streams that are judged: their NLL and NIS enter the costs. The sensors always; a motion
// aid only when one of its noises is tuned. An aid's pseudo-measurement noise is a deliberately
// conservative bound (a car's lateral speed is not 0.1 m/s noisy), so its mean NIS sits far below
// its degrees of freedom whatever the filter: penalising that with noises it cannot change drove
// the process noises 2-4 decades stiffer on a real drive, and worse as run (tests/tuning).
// The index of a stream's name (engine::to_string) in kMeasurementStreams; kStreams if none.
std::size_t stream_index(const std::string& name);
using StreamMask = std::array<bool, kStreams>;
StreamMask judged_streams(const std::vector<std::string>& tuned_keys);
constexpr StreamMask kAllStreams = {true, true, true, true, true, true, true};

// Sum of ln det S + r^T S^-1 r over the fused updates of the judged streams of s; their number
// in *updates when given.
double nll_of(const engine::FuseSummary& s, const StreamMask& judged, std::size_t* updates);

// band_excess(ln(mean NIS / dof), kNisBand) of each of kMeasurementStreams (0 without updates).
void nis_excess(const std::vector<StreamConsistency>& streams, const StreamMask& judged, double* excess);

// The truth-free NIS penalty (before the weight): sum over the streams of updates * excess^2.
double nis_penalty(const std::vector<StreamConsistency>& streams, const StreamMask& judged);
// The fused updates of each stream: their number, mean degrees of freedom and mean NIS.
std::vector<StreamConsistency> stream_consistency(const std::vector<engine::Innovation>& innovations);

// One forward run with the tuning configuration: the NLL, its updates and the NIS penalty.
struct NllTerms {
  double nll = 0, nis_penalty = 0;
  std::size_t updates = 0;
};
NllTerms nll_terms(const imunav::Dataset& data, const imunav::Config& config, const StreamMask& judged);

// assess() of every dataset with the start and the tuned configuration (2 x datasets runs in
// parallel) into out (resized; name, has_truth, before, after).
void assess_datasets(const std::vector<imunav::Dataset>& data, const imunav::Config& start, const imunav::Config& tuned,
                     Objective objective, int threads, std::vector<DatasetCost>& out);

}  // namespace imunav::tuning::detail
