// The checkpointed Rauch-Tung-Striebel smoother over a forward pass (engine internal); the
// step itself is fusion/rts.hpp.
#pragma once

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/fusion/rts.hpp"
#include "initial_alignment.hpp"
#include "setup.hpp"

namespace imunav::engine {

// One propagation sub-step as a pass records it for the smoother.
template <class L>
struct SmootherNodeOf : fusion::RtsNode<double, L> {
  bool output = false;  // an output epoch
  double t = 0;
};
using SmootherNode = SmootherNodeOf<fusion::Marg22>;

// Forward pass with checkpoints, then segment by segment backwards: replay the segment from
// its checkpoint to regenerate its nodes, smooth them (fusion/rts.hpp), keep the output rows;
// every smoothed row goes to `sink` in time order, the counts of the forward pass to `sum`.
// Memory: one Pass copy per checkpoint (~4 kB) + one segment of nodes (~8 kB each; two with
// second_thread, whose second thread replays the next segment meanwhile) + the rows; with
// imu.scale_factor_states (27 error states) ~7 kB and ~12 kB.
void smooth(const imunav::Dataset& data, const imunav::Config& config, const Setup& su, FuseSummary& sum,
            const InitialHeading& heading, const RowSink& sink, const Progress& progress);

}  // namespace imunav::engine
