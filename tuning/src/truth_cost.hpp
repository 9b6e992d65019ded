// Private: the truth-mode cost of one filter run (tune.hpp): the weighted per-epoch errors of
// the output against truth.csv, in a layout fixed before tuning starts.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/earth/earth.hpp"
#include "likelihood.hpp"

namespace imunav::tuning::detail {


// The truth epochs inside the IMU time span and what they carry: a fixed residual layout. After
// the per-epoch errors come the consistency residuals (kStreams + 1): the band excess of each
// stream's mean NIS and of the RMS horizontal error / RMS sigma (likelihood.hpp), unweighted;
// the tuner weighs them with consistency (0: not part of the cost).
struct TruthLayout {
  std::vector<std::size_t> epochs;  // indices into data.truth
  std::vector<Eigen::Vector3d> p;   // truth positions, NED about the first truth sample
  bool velocity = false, attitude = false;
  int per_epoch = 3;
  std::unique_ptr<earth::LocalFrame> frame;
  double consistency = 0;  // weight of the consistency residuals: Ceres' 0.5 consistency sum h^2
  StreamMask judged = kAllStreams;  // the streams whose mean NIS is penalised (judged_streams)
  // The times of the epochs, ascending: the runs emit rows only at the IMU epochs bracketing
  // them (output.at_times_s), which interpolate to what rows at every IMU epoch would. A row
  // (its geodetic conversion) costs as much as a third of a filter step.
  std::vector<double> times;
  std::size_t errors() const { return epochs.size() * static_cast<std::size_t>(per_epoch); }
  std::size_t residuals() const { return errors() + kStreams + 1; }
};

// Truth epochs inside the IMU time span, positions in NED about the first truth sample (empty
// without truth or with fewer than two IMU samples).
TruthLayout truth_layout(const imunav::Dataset& d);

struct Weights {
  double p = 1, v = 1, a = 1;
};

// Runs the filter and writes the weighted per-epoch residuals and the consistency residuals
// (layout L) to r. False if the run produced non-finite values.
bool truth_residuals(const imunav::Dataset& d, const imunav::Config& cfg, const TruthLayout& L, const Weights& w, double* r);

}  // namespace imunav::tuning::detail
