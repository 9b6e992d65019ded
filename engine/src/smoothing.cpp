#include "smoothing.hpp"

#include <algorithm>
#include <array>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "checkpointed_pass.hpp"
#include "pass.hpp"

namespace imunav::engine {

namespace {

// The two node buffers between the replaying thread and the smoothing one: ready[b] says buffer
// b holds a replayed segment not smoothed yet; the first exception on either side stops both.
struct Handoff {
  std::mutex m;
  std::condition_variable cv;
  std::array<bool, 2> ready{false, false};
  bool stop = false;
  std::exception_ptr failure;

  // Waits until ready[b] == want; false if the other side failed.
  bool wait_for(std::size_t b, bool want) {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return ready[b] == want || stop; });
    return !stop;
  }
  void put(std::size_t b, bool value) {
    const std::lock_guard<std::mutex> lock(m);
    ready[b] = value;
    cv.notify_all();
  }
  // Runs f; an exception is kept for the caller and stops both sides.
  template <class F>
  bool guarded(F&& f) {
    try {
      f();
      return true;
    } catch (...) {
      const std::lock_guard<std::mutex> lock(m);
      if (!failure) failure = std::current_exception();
      stop = true;
      cv.notify_all();
      return false;
    }
  }
};

}  // namespace

template <class L>
void CheckpointedPassOf<L>::begin(const InitialHeading& h) {
  static const RowSink none;
  fwd_.begin(h, &none);
  checkpoints_.clear();
  checkpoints_.emplace_back(fwd_, scratch_);
  first_sample_.assign(1, 1);  // segment i processes samples first_sample_[i] ..
  last_ = 0;
}

template <class L>
void CheckpointedPassOf<L>::step(std::size_t k) {
  fwd_.step(k);
  last_ = k;
  const std::size_t every = static_cast<std::size_t>(std::max(1, config_.smoother.checkpoint_samples));
  if (k % every == 0 && k + 1 < data_.imu.size()) {
    checkpoints_.emplace_back(fwd_, scratch_);
    first_sample_.push_back(k + 1);
  }
}

template <class L>
void CheckpointedPassOf<L>::smooth_back(const RowSink& sink, const Progress& progress) {
  using Node = SmootherNodeOf<L>;
  // A checkpoint after the last sample stepped starts an empty segment.
  std::vector<std::size_t> first_sample = first_sample_;
  std::size_t segments = checkpoints_.size();
  while (segments > 1 && first_sample[segments - 1] > last_) --segments;
  first_sample.resize(segments);
  first_sample.push_back(last_ + 1);

  FuseSummary& sum = sum_;
  std::vector<imunav::TrajectoryRow> rows;  // in reverse time order
  rows.reserve(sum.output_rows);
  typename PassL::StateVec xs = fwd_.filter().state();
  typename PassL::Cov Ps = fwd_.filter().error_covariance();
  std::vector<FuseEvent> events = std::move(sum.events);  // the replays' copies need none
  sum.events.clear();
  std::vector<Innovation> innovations = std::move(sum.innovations);
  sum.innovations.clear();

  // Segment i's nodes, from the replay of its checkpoint; nodes.back() is the state at the next
  // checkpoint, whose smoothed value is known when segment i is smoothed.
  const auto replay = [&](std::size_t i, std::vector<Node>& nodes) {
    FuseSummary replay_sum = sum;
    PassL rp(checkpoints_[i], replay_sum);
    nodes.clear();
    Node start;
    start.x_post = start.x_pred = rp.filter().state();
    start.P_post = start.P_pred = rp.filter().error_covariance();
    start.output = i == 0;  // the first epoch; later checkpoints end the segment before them
    start.t = data_.imu.front().t;
    nodes.push_back(start);
    rp.record_into(&nodes, config_.smoother.merge_intervals);
    for (std::size_t k = first_sample[i]; k < first_sample[i + 1]; ++k) rp.step(k);
    rp.close_record();
  };
  const auto smooth_segment = [&](const std::vector<Node>& nodes) {
    for (std::size_t j = nodes.size(); j-- > 0;) {
      if (j + 1 < nodes.size()) fusion::rts_step<double, L>(nodes[j], nodes[j + 1], xs, Ps);
      if (nodes[j].output) rows.push_back(make_row(nodes[j].t, fusion::marg_state<double>(xs), fusion::marg_covariance<double>(Ps), su_.fs, su_.nav, su_.frame));
    }
  };
  const auto report = [&](std::size_t i) {
    if (progress) progress(0.5 + 0.5 * static_cast<double>(segments - i) / static_cast<double>(segments));
  };
  const auto one_thread = [&] {
    std::vector<Node> nodes;
    for (std::size_t i = segments; i-- > 0;) {
      replay(i, nodes);
      smooth_segment(nodes);
      report(i);
    }
  };
  // The replays are independent forward runs from their checkpoints: a second thread replays
  // segment i - 1 while this one smooths segment i (two node buffers in turn). The results are
  // those of the one-thread loop, bit for bit.
  std::array<std::vector<Node>, 2> buffer;
  Handoff h;
  std::thread replayer;
  if (config_.second_thread && segments >= 2) {
    try {
      replayer = std::thread([&] {
        for (std::size_t i = segments; i-- > 0;) {
          const std::size_t b = i % 2;
          if (!h.wait_for(b, false) || !h.guarded([&] { replay(i, buffer[b]); })) return;
          h.put(b, true);
        }
      });
    } catch (const std::system_error&) {
      // no thread to be had: one thread does it all
    }
  }
  if (!replayer.joinable()) {
    one_thread();
  } else {
    for (std::size_t i = segments; i-- > 0;) {
      const std::size_t b = i % 2;
      if (!h.wait_for(b, true) || !h.guarded([&] {
            smooth_segment(buffer[b]);
            report(i);
          }))
        break;
      h.put(b, false);
    }
    replayer.join();
    if (h.failure) std::rethrow_exception(h.failure);
  }
  sum.events = std::move(events);
  sum.innovations = std::move(innovations);
  for (auto it = rows.rbegin(); it != rows.rend(); ++it) sink(*it);
}

template class CheckpointedPassOf<fusion::Marg22>;
template class CheckpointedPassOf<fusion::ScaleFactors>;

namespace {

template <class L>
void smooth_layout(const imunav::Dataset& data, const imunav::Config& config, const Setup& su, FuseSummary& sum,
                   const InitialHeading& heading, const RowSink& sink, const Progress& progress) {
  const std::size_t n = data.imu.size();
  CheckpointedPassOf<L> cp(data, config, su, sum);
  cp.begin(heading);
  const std::size_t progress_step = std::max<std::size_t>(1, n / 100);
  for (std::size_t k = 1; k < n; ++k) {
    cp.step(k);
    if (progress && k % progress_step == 0) progress(0.5 * static_cast<double>(k) / static_cast<double>(n));
  }
  cp.pass().finish();
  if constexpr (L::scale_factors) sum.scale_factors = scale_factor_estimate(cp.pass().filter());
  cp.smooth_back(sink, progress);
}

}  // namespace

void smooth(const imunav::Dataset& data, const imunav::Config& config, const Setup& su, FuseSummary& sum,
            const InitialHeading& heading, const RowSink& sink, const Progress& progress) {
  if (config.imu.scale_factor_states)
    smooth_layout<fusion::ScaleFactors>(data, config, su, sum, heading, sink, progress);
  else
    smooth_layout<fusion::Marg22>(data, config, su, sum, heading, sink, progress);
}

}  // namespace imunav::engine
