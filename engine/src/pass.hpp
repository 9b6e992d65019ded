// One forward pass of the filter over a dataset (engine internal): the time-ordered merge of
// IMU, magnetometer and GNSS, predict / update / emit, and the counts of what was fused,
// gated or skipped. pass.cpp has the loop, updates.cpp the measurement and motion-aid
// updates, initial_alignment.cpp the in-motion heading alignment.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Geometry>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/engine/alignment.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/engine/platform.hpp"
#include "initial_alignment.hpp"
#include "output_epochs.hpp"
#include "setup.hpp"
#include "smoothing.hpp"

namespace imunav::engine {

// What a pass that only looks at the magnetometer records at each of its samples (the judge's
// reference pass, mag_check.hpp): the field in body axes and the state without the magnetometer.
struct MagProbe {
  double t = 0;
  Eigen::Vector3d m_b = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_nb = Eigen::Quaterniond::Identity();  // NED
  double sigma_yaw = NAN;  // rad
  double speed = 0;        // m/s
  bool heading_known = false;
};

// What a pass that scores its GNSS updates records for each (the latency estimation,
// gnss_latency.hpp): which fix and stream, and the update's likelihood terms.
struct GnssScore {
  std::size_t fix = 0;      // index in the dataset's gnss
  bool velocity = false;    // the velocity update of that fix (else its position)
  int dof = 3;
  double log_det_S = 0;
  double nis = 0;
  bool gated = false;
};

// What a pass that probes its GNSS position updates records for each (the correlation
// estimation, gnss_correlation.hpp): the fix in NED, the filter's velocity before the update and
// the 1-sigma per axis the update is given.
struct GnssProbe {
  double t = 0;
  Eigen::Vector3d z_ned = Eigen::Vector3d::Zero();      // m, the fix (antenna) in the NED frame
  Eigen::Vector3d v_ned = Eigen::Vector3d::Zero();      // m/s, the filter's prior velocity
  Eigen::Vector3d sigma_ned = Eigen::Vector3d::Zero();  // m, the position noise's 1-sigma per axis
};

// What a pass that probes its velocity records (the velocity-lag estimate, gnss_velocity_lag.hpp):
// at every IMU epoch the velocity the IMU alone integrates (the sum of the prediction steps'
// velocity changes, updates left out: gravity, Coriolis and the filter's biases included), and
// at every GNSS fix with a horizontal velocity once the heading is known (fused, gated, or not
// fused at all with gnss.use_velocity off) the fix's velocity and its 1-sigma. NED, m/s.
struct InertialVelocity {
  double t = 0;
  Eigen::Vector3d V = Eigen::Vector3d::Zero();
};
struct GnssVelocityFix {
  double t = 0;
  Eigen::Vector2d v_ne = Eigen::Vector2d::Zero();  // the fix's velocity, tangent-plane north and east
  double sigma = NAN;
};

// L: the filter's state layout (fusion/state.hpp): Marg22, or ScaleFactors with
// imu.scale_factor_states (the final pass only; the setup's passes run the 22 states).
template <class L>
class PassOf {
 public:
  using FilterT = fusion::ErrorStateFilter<double, L>;
  using StateVec = typename FilterT::StateVector;
  using Cov = typename FilterT::Covariance;
  using Node = SmootherNodeOf<L>;

  PassOf(const imunav::Dataset& data, const imunav::Config& config, const Setup& setup, FuseSummary& sum)
      : data_(data), config_(config), ic_(config.init), su_(setup), sum_(&sum), filter_(setup.params),
        epochs_(config.output, data.imu) {}

  // A copy that continues from this pass's state but counts into `scratch` and records into
  // no probe (smoother checkpoints and replays).
  PassOf(const PassOf& other, FuseSummary& scratch) : PassOf(other) {
    sum_ = &scratch;
    mag_probe_ = nullptr;
    track_probe_ = nullptr;
    gnss_scores_ = nullptr;
    gnss_probe_ = nullptr;
    inertial_probe_ = nullptr;
    velocity_probe_ = nullptr;
  }

  // Runs the pass; with stop_at_alignment it returns as soon as the in-motion alignment is done
  // (no rows, counts meaningless) and reports the initial heading it implies.
  AlignmentResult run(const InitialHeading& h, const RowSink* sink, const Progress& progress, bool stop_at_alignment);

  // The same, step by step: begin() sets the initial state (epoch 0), step(k) processes IMU
  // sample k >= 1 and the measurements before it, finish() counts what is left.
  void begin(const InitialHeading& h, const RowSink* sink);
  bool step(std::size_t k);  // true: the in-motion alignment happened in this step
  void finish();
  AlignmentResult alignment_result() const;

  // With a recorder the propagation sub-steps are kept for the smoother (smoothing.hpp): with
  // `merge`, a sub-step after one that had no update, no row and no reset extends that node's
  // interval (fusion/rts.hpp) instead of adding a node; without, one node per sub-step.
  void record_into(std::vector<Node>* rec, bool merge = true) {
    rec_ = rec;
    merge_ = merge;
  }
  void close_record() {
    if (rec_ && !rec_->empty()) {
      rec_->back().x_post = filter_.state();
      rec_->back().P_post = filter_.error_covariance();
    }
  }
  const FilterT& filter() const { return filter_; }
  // With a probe the magnetometer samples are recorded instead of fused.
  void probe_mag_into(std::vector<MagProbe>* probe) { mag_probe_ = probe; }
  // With a track probe the state is recorded every kTrackProbeInterval_s (platform detection).
  void probe_track_into(std::vector<TrackSample>* probe) { track_probe_ = probe; }
  static constexpr double kTrackProbeInterval_s = 0.1;
  // With a score record every GNSS position / velocity update (fused or gated) is recorded in it.
  void score_gnss_into(std::vector<GnssScore>* scores) { gnss_scores_ = scores; }
  // With a GNSS probe every position update made with the heading known is recorded in it.
  void probe_gnss_into(std::vector<GnssProbe>* probe) { gnss_probe_ = probe; }
  // With velocity probes the inertial velocity and the GNSS velocities are recorded.
  void probe_velocity_into(std::vector<InertialVelocity>* inertial, std::vector<GnssVelocityFix>* fixes) {
    inertial_probe_ = inertial;
    velocity_probe_ = fixes;
  }

 private:
  void predict(std::size_t k, double dt);
  void mark_reset() {
    if (rec_ && !rec_->empty()) rec_->back().reset = true;
  }
  void emit(std::size_t k);  // the row of IMU epoch k, if output wants one there
  void initialise(const InitialHeading& h);
  void apply_gnss(const imunav::GnssSample& g);
  void apply_mag(const imunav::MagSample& m);
  void apply_aids(std::size_t k);
  void probe_track(double t);
  double sigma_yaw() const;  // rad  // ZUPT / ZARU, non-holonomic constraint, steps at IMU sample k
  // Counts an update's outcome, records a gated / failed one as an event, and repairs the
  // covariance if the update left it non-finite or not positive.
  template <int M>
  void note(StreamCounts& c, EventStream stream, const fusion::UpdateResult<double, M>& u);
  void event(EventStream stream, EventKind kind, double value = NAN);
  void check_covariance();
  void check_saturation(std::size_t k);
  bool try_align(const imunav::GnssSample& g);  // true: the fix was consumed by the alignment
  // rotate_velocity: the velocity state is the free-yaw frame's own (not pulled to fixes), turn it too.
  void align_heading(double yaw_n, double sigma_yaw, const imunav::GnssSample& g, bool rotate_velocity = false);
  void reset_to_fix(const imunav::GnssSample& g);
  Eigen::Matrix3d gnss_position_noise(const imunav::GnssSample& g) const;
  Eigen::Vector3d gnss_velocity_tangent(const imunav::GnssSample& g) const;  // local NED at the fix -> tangent plane
  // The filter's attitude, velocity in NED whatever its navigation frame.
  Eigen::Quaterniond q_nb_ned() const { return su_.nav.out(filter_.orientation()); }
  Eigen::Vector3d v_ned() const { return su_.nav.out(filter_.velocity()); }
  // The velocity's covariance in NED (m/s)^2.
  Eigen::Matrix3d P_vv_ned() const {
    return su_.nav.out(Eigen::Matrix3d(fusion::cov<fusion::State::Velocity, fusion::State::Velocity>(filter_.error_covariance())));
  }
  double gnss_velocity_sigma(const imunav::GnssSample& g) const {
    return s_acc_of(g, config_.gnss) * config_.gnss.velocity_noise_scale;
  }

  const imunav::Dataset& data_;
  const imunav::Config& config_;
  const imunav::InitConfig& ic_;
  const Setup& su_;
  FuseSummary* sum_;
  FilterT filter_;
  // Loop state.
  std::size_t im_ = 0, ig_ = 0;
  double t0_ = 0, t_cur_ = 0;
  OutputEpochs epochs_;
  const RowSink* sink_ = nullptr;
  std::vector<Node>* rec_ = nullptr;
  bool merge_ = true;
  std::vector<MagProbe>* mag_probe_ = nullptr;
  std::size_t mag_span_ = 0;  // the first of su_.mag_excluded not yet behind the samples
  std::vector<TrackSample>* track_probe_ = nullptr;
  double next_track_t_ = -INFINITY;
  std::vector<GnssScore>* gnss_scores_ = nullptr;
  std::vector<GnssProbe>* gnss_probe_ = nullptr;
  std::vector<InertialVelocity>* inertial_probe_ = nullptr;
  std::vector<GnssVelocityFix>* velocity_probe_ = nullptr;
  Eigen::Vector3d V_inertial_ = Eigen::Vector3d::Zero();
  InitialHeading start_heading_;
  bool heading_known_ = false;
  bool aligned_now_ = false;  // set by align_heading() in this step
  double align_rotation_ = 0;  // yaw rotation (rad) from the free-yaw frame to n found by the alignment
  YawFromVelocityIncrements aligner_;
  imunav::GnssSample prev_fix_;
  imunav::GnssSample course_anchor_;  // start of the chord for the course alignment without velocity
  bool have_prev_fix_ = false;
  bool moved_ = false;  // the GNSS speed has exceeded init.course_min_speed_m_s
  // Without GNSS velocity, after a still start: the free-yaw frame's position at course_anchor_
  // (the last fix at rest), whose displacement since is compared with the fixes' (try_align).
  Eigen::Vector3d ins_anchor_ned_ = Eigen::Vector3d::Zero();
  bool ins_chord_failed_ = false;  // it did not align in time: the body-x course from here
  Eigen::Vector3d prev_v_ins_ = Eigen::Vector3d::Zero();
  std::size_t consecutive_gated_ = 0;
  double next_zupt_t_ = -INFINITY, next_nhc_t_ = -INFINITY;
  double last_gnss_fused_t_ = -INFINITY;  // time of the last accepted GNSS position update
  std::size_t next_step_ = 0;
  bool was_still_ = false;
  bool rest_anchor_set_ = false;  // rest_f_b_ holds the mean f_b at the start of this still period
  Eigen::Vector3d rest_f_b_ = Eigen::Vector3d::Zero();
  double rest_anchor_t_ = 0;  // when the still period (its anchor rest_f_b_ first taken) began
};

using Pass = PassOf<fusion::Marg22>;

// Counts the update's outcome; accepted ones add to the innovation statistics (the NIS sum and
// the negative log-likelihood sum of ln det S + r^T S^-1 r that truth-free tuning minimises).
template <int M>
void count(StreamCounts& c, const fusion::UpdateResult<double, M>& u) {
  switch (u.status) {
    case fusion::UpdateStatus::Accepted:
      ++c.fused;
      c.nis_sum += u.nis;
      c.nll_sum += std::log(u.S.determinant()) + u.nis;
      break;
    case fusion::UpdateStatus::Gated: ++c.gated; break;
    case fusion::UpdateStatus::NumericalFailure: ++c.failed; break;
  }
}

template <class L>
template <int M>
void PassOf<L>::note(StreamCounts& c, EventStream stream, const fusion::UpdateResult<double, M>& u) {
  count(c, u);
  if (gnss_scores_ && u.status != fusion::UpdateStatus::NumericalFailure &&
      (stream == EventStream::GnssPosition || stream == EventStream::GnssVelocity))
    gnss_scores_->push_back({ig_ - 1, stream == EventStream::GnssVelocity, M, std::log(u.S.determinant()), u.nis,
                             u.status == fusion::UpdateStatus::Gated});
  if (u.status != fusion::UpdateStatus::NumericalFailure)
    sum_->innovations.push_back({t_cur_, stream, u.nis, static_cast<int>(u.residual.size()), u.status == fusion::UpdateStatus::Gated});
  if (u.status == fusion::UpdateStatus::Gated) event(stream, EventKind::Gated, u.nis);
  if (u.status == fusion::UpdateStatus::NumericalFailure) event(stream, EventKind::NumericalFailure, u.nis);
  check_covariance();
}

}  // namespace imunav::engine
