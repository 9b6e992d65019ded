// A forward pass that keeps what the smoother needs to go back over it (engine internal):
// checkpoints every smoother.checkpoint_samples IMU samples, then the checkpointed
// Rauch-Tung-Striebel smoother over the samples stepped so far (smoothing.cpp). smooth() runs it
// over a whole recording; the reference pass (reference_pass.hpp) steps it itself, with its
// probes attached, and smooths the prefix it needs.
#pragma once

#include <cstddef>
#include <vector>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/engine/fuse.hpp"
#include "initial_alignment.hpp"
#include "pass.hpp"
#include "setup.hpp"

namespace imunav::engine {

template <class L>
class CheckpointedPassOf {
 public:
  using PassL = PassOf<L>;

  // data, config and su must outlive it; the forward pass counts into sum.
  CheckpointedPassOf(const imunav::Dataset& data, const imunav::Config& config, const Setup& su, FuseSummary& sum)
      : data_(data), config_(config), su_(su), sum_(sum), fwd_(data, config, su, sum) {}
  CheckpointedPassOf(const CheckpointedPassOf&) = delete;  // the checkpoints count into scratch_
  CheckpointedPassOf& operator=(const CheckpointedPassOf&) = delete;

  // The forward pass, to attach probes to before begin() (the checkpoints take none).
  PassL& pass() { return fwd_; }
  void begin(const InitialHeading& h);
  void step(std::size_t k);  // samples 1, 2, ... in turn
  // Smooths IMU samples 0 .. the last stepped: every row the configuration's output asks for
  // there, in time order, to `sink`. The forward pass is left as it is. Progress from 0.5 to 1.
  void smooth_back(const RowSink& sink, const Progress& progress);

 private:
  const imunav::Dataset& data_;
  const imunav::Config& config_;
  const Setup& su_;
  FuseSummary& sum_;
  FuseSummary scratch_;  // what the checkpoints would count into (they are copied, never stepped)
  PassL fwd_;
  std::vector<PassL> checkpoints_;
  std::vector<std::size_t> first_sample_;  // checkpoint i is the state before sample first_sample_[i]
  std::size_t last_ = 0;                   // the last sample stepped
};

using CheckpointedPass = CheckpointedPassOf<fusion::Marg22>;

}  // namespace imunav::engine
