#include "imunav/engine/online_run.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>

#include "imunav/base/error.hpp"
#include "imunav/base/files.hpp"
#include "imunav/base/rpy_and_dates.hpp"
#include "imunav/earth/earth.hpp"
#include "imunav/fusion/rotation.hpp"
#include "imunav/online/c_config.hpp"
#include "imunav/online/replay_stream.h"
#include "online_config.hpp"
#include "online_start.hpp"
#include "output_epochs.hpp"
#include "setup.hpp"

namespace imunav::engine {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::int64_t to_us(double t) { return std::llround(t * 1e6); }
std::int32_t to_1e7(double deg) { return static_cast<std::int32_t>(std::lround(deg * 1e7)); }

using online::c_config_detail::put;  // Eigen (double) -> the C API's float arrays

// The pushes in arrival order: IMU and magnetometer samples when they are taken, fixes
// `delay` after their time stamp.
struct Event {
  double arrival;
  int kind;  // 0 IMU, 1 magnetometer, 2 GNSS
  std::size_t index;
};

// The pushes in arrival order without a list of them all (the IMU samples of an hour at 400 Hz
// would be 35 MB of it): the IMU samples as read when they are in time order (else sorted
// indices), merged with the magnetometer samples and fixes (sorted); measurements before the IMU
// sample arriving at the same time (either order is valid), each stream in its own order.
class Arrivals {
 public:
  Arrivals(const imunav::Dataset& data, const std::vector<std::size_t>& fixes, bool mag, double delay) : data_(data) {
    other_.reserve((mag ? data.mag.size() : 0) + fixes.size());
    if (mag)
      for (std::size_t i = 0; i < data.mag.size(); ++i) other_.push_back({data.mag[i].t, 1, i});
    for (std::size_t i : fixes) other_.push_back({data.gnss[i].t + delay, 2, i});
    std::stable_sort(other_.begin(), other_.end(), before);
    const auto& imu = data.imu;
    if (!std::is_sorted(imu.begin(), imu.end(), [](const auto& a, const auto& b) { return a.t < b.t; })) {
      imu_order_.resize(imu.size());
      for (std::size_t i = 0; i < imu.size(); ++i) imu_order_[i] = i;
      std::stable_sort(imu_order_.begin(), imu_order_.end(), [&](std::size_t a, std::size_t b) { return imu[a].t < imu[b].t; });
    }
  }
  std::size_t size() const { return data_.imu.size() + other_.size(); }
  // The next push (false after the last).
  bool next(Event& e) {
    const bool imu_left = k_imu_ < data_.imu.size(), other_left = k_other_ < other_.size();
    if (!imu_left && !other_left) return false;
    Event imu{};
    if (imu_left) {
      const std::size_t i = imu_order_.empty() ? k_imu_ : imu_order_[k_imu_];
      imu = {data_.imu[i].t, 0, i};
    }
    if (other_left && (!imu_left || before(other_[k_other_], imu))) {
      e = other_[k_other_++];
    } else {
      e = imu;
      ++k_imu_;
    }
    return true;
  }

 private:
  static bool before(const Event& a, const Event& b) {
    return a.arrival < b.arrival || (a.arrival == b.arrival && a.kind > b.kind);
  }
  const imunav::Dataset& data_;
  std::vector<Event> other_;
  std::vector<std::size_t> imu_order_;  // empty: in the order read
  std::size_t k_imu_ = 0, k_other_ = 0;
};

// A fix stamped t describes t - time_offset (gnss.time_offset_s, the receiver's latency).
template <typename T>
online::GnssIn<T> gnss_in(const imunav::GnssSample& g, bool use_velocity, double time_offset_s) {
  online::GnssIn<T> f;
  f.t_us = to_us(g.t - time_offset_s);
  f.lat_1e7 = to_1e7(g.lat_deg);
  f.lon_1e7 = to_1e7(g.lon_deg);
  f.height_m = T(g.alt_m);
  f.h_acc_m = std::isfinite(g.h_acc_m) ? T(g.h_acc_m) : T(0);
  f.v_acc_m = std::isfinite(g.v_acc_m) ? T(g.v_acc_m) : T(0);
  if (use_velocity) f.v_n = g.v_ned.cast<T>();
  f.s_acc_m_s = std::isfinite(g.s_acc_m_s) ? T(g.s_acc_m_s) : T(0);
  return f;
}

// One trajectory row from the engine's output (position, velocity, attitude predicted to the
// newest sample) and its delayed filter (sigmas, biases, field); with from_filter, all of it the
// delayed filter's at its own time (every measurement up to it applied, as in the host's pass).
template <typename T, class Nav>
imunav::TrajectoryRow row_of(const Nav& nav, const online::LocalProjection<double>& proj, const earth::LocalFrame* frame,
                             double fs, bool from_filter) {
  namespace State = fusion::State;
  online::Output<T> o = nav.output();
  if (from_filter) {
    const auto& xf = nav.filter().state();
    o.t_us = nav.filter_time_us();
    o.p_n = fusion::seg<State::Position>(xf);
    o.v_n = fusion::seg<State::Velocity>(xf);
    if (nav.projection().valid()) o.v_n = nav.projection().local_velocity(o.p_n, o.v_n);  // the state's is the grid's
    o.q_nb = fusion::quat_from_vec<T>(fusion::seg<State::Orientation>(xf));
    const auto& Pf = nav.filter().error_covariance();
    o.sigma_p_n = fusion::cov<State::Position, State::Position>(Pf).diagonal().cwiseSqrt();
    o.sigma_v_n = fusion::cov<State::Velocity, State::Velocity>(Pf).diagonal().cwiseSqrt();
    o.phase = nav.phase();
    o.datum_valid = nav.projection().valid();
  }
  imunav::TrajectoryRow r;
  r.t = static_cast<double>(o.t_us) * 1e-6;
  const Eigen::Vector3d p = o.p_n.template cast<double>();
  if (o.datum_valid && frame) {
    double dphi = 0, dlam = 0, h = 0;
    proj.offsets_from_ned(p, dphi, dlam, h);
    r.lat = proj.lat0_1e7() * 1e-7 + dphi / kDeg;
    r.lon = proj.lon0_1e7() * 1e-7 + dlam / kDeg;
    r.alt = h;
    r.p_ned = frame->to_ned({r.lat, r.lon, r.alt});
  } else {
    r.p_ned = p;
  }
  r.v_ned = o.v_n.template cast<double>();
  const Eigen::Quaterniond q = o.q_nb.template cast<double>();
  r.q_nb = fusion::vec_from_quat<double>(q);
  const Eigen::Vector3d rpy = fusion::euler_from_quat<double>(q);
  r.rpy_deg = rpy / kDeg;
  r.sigma_p = o.sigma_p_n.template cast<double>();
  r.sigma_v = o.sigma_v_n.template cast<double>();
  const fusion::ErrorCovariance<double> P =
      nav.filter().error_covariance().template topLeftCorner<fusion::kErrorDim, fusion::kErrorDim>().template cast<double>();
  const Eigen::Matrix3d W = fusion::euler_error_jacobian<double>(rpy.x(), rpy.y());
  const Eigen::Matrix3d P_rpy = W * fusion::cov<State::Orientation, State::Orientation>(P) * W.transpose();
  r.sigma_rpy_deg = P_rpy.diagonal().cwiseMax(0.0).cwiseSqrt() / kDeg;
  if (o.phase == online::Phase::Heading) r.sigma_rpy_deg.z() = 180.0;  // the heading is not known yet
  const fusion::NominalVector<double> x = nav.filter().state().template head<fusion::kNominalDim>().template cast<double>();
  r.b_g = fusion::seg<State::DeltaAngleBias>(x) * fs;
  r.b_a = fusion::seg<State::DeltaVelocityBias>(x) * fs;
  r.m_n = fusion::seg<State::GeomagneticField>(x);
  r.b_m = fusion::seg<State::MagnetometerBias>(x);
  return r;
}

// The observer (online::Engine::set_observer): the notes into the summary's innovation records,
// events and per-stream counts, in the host pass's vocabulary (io/run_csv.hpp).
template <typename T>
void take_note(void* context, const online::Note<T>& n) {
  OnlineRunSummary& sum = *static_cast<OnlineRunSummary*>(context);
  const double t = static_cast<double>(n.t_us) * 1e-6;
  auto event = [&](EventStream stream, EventKind kind, double value) {
    if (sum.events.size() < kMaxEvents) sum.events.push_back({t, stream, kind, value});
    else ++sum.events_dropped;
  };
  if (n.kind == online::NoteKind::ImuGap) {
    event(EventStream::Imu, EventKind::ImuGap, static_cast<double>(n.value));
    return;
  }
  if (n.kind == online::NoteKind::CovarianceRepair) {
    ++sum.notes.covariance_repairs;
    event(EventStream::Filter, EventKind::CovarianceRepair, NAN);
    return;
  }
  struct Target {
    EventStream stream;
    OnlineStreamNotes* counts;
  };
  OnlineNoteCounts& c = sum.notes;
  Target to{EventStream::Filter, nullptr};
  switch (n.stream) {
    case online::NoteStream::GnssPosition: to = {EventStream::GnssPosition, &c.gnss_position}; break;
    case online::NoteStream::GnssVelocity: to = {EventStream::GnssVelocity, &c.gnss_velocity}; break;
    case online::NoteStream::Mag: to = {EventStream::Mag, &c.mag}; break;
    case online::NoteStream::Zupt: to = {EventStream::Zupt, &c.zupt}; break;
    case online::NoteStream::Zaru: to = {EventStream::Zaru, &c.zaru}; break;
    case online::NoteStream::Vehicle: to = {EventStream::Nhc, &c.vehicle}; break;
    case online::NoteStream::Step: to = {EventStream::Step, &c.steps}; break;
    case online::NoteStream::Filter:
    case online::NoteStream::Imu: return;  // no update comes from them
  }
  OnlineStreamNotes& k = *to.counts;
  if (n.kind == online::NoteKind::PositionReset) {
    ++k.resets;
    event(to.stream, EventKind::Reset, NAN);
    return;
  }
  const double nis = static_cast<double>(n.nis);
  switch (n.status) {
    case fusion::UpdateStatus::Accepted:
      ++k.fused;
      k.nis_sum += nis;
      k.nll_sum += static_cast<double>(n.log_det_S) + nis;
      k.dof_sum += n.dof;
      break;
    case fusion::UpdateStatus::Gated:
      ++k.gated;
      event(to.stream, EventKind::Gated, nis);
      break;
    case fusion::UpdateStatus::NumericalFailure:
      ++k.failed;
      event(to.stream, EventKind::NumericalFailure, nis);
      return;  // no innovation to record
  }
  sum.innovations.push_back({t, to.stream, nis, n.dof, n.status == fusion::UpdateStatus::Gated});
}

template <class V>
void append(std::string& out, const V& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(V));
}

// hs: the host's setup (OnlineRunOptions::host_setup), or none.
template <typename T, class Layout>
void run(const imunav::Dataset& data, const imunav::Config& config, const OnlineRunOptions& opt,
         const std::vector<std::size_t>& fixes, bool mag_on, const HostSetup* hs, OnlineRunSummary& sum,
         const std::function<void(const imunav::TrajectoryRow&)>& row, const Progress& progress) {
  online::Config<T> cfg = online::config_from_c<T>(sum.config);
  if (opt.stream_path.empty()) refine(cfg, data, config, hs ? &hs->su : nullptr);
  // Rows from the delayed filter and no replay stream (which records the output): no output.
  cfg.keep_output = !opt.filter_rows || !opt.stream_path.empty();
  // The scale-factor states' prior and random walks (the C API has no scale-factor states).
  cfg.sigma_gyro_scale = static_cast<T>(config.imu.scale_sigma_gyro);
  cfg.sigma_accel_scale = static_cast<T>(config.imu.scale_sigma_accel);
  cfg.scale_noise.gyroscope_scale_noise.setConstant(static_cast<T>(config.imu.scale_noise_gyro));
  cfg.scale_noise.accelerometer_scale_noise.setConstant(static_cast<T>(config.imu.scale_noise_accel));
  online::Engine<T, 128, 32, 8, 256, 512, Layout> nav(cfg);
  nav.set_observer(&take_note<T>, &sum);
  if (hs) {
    const OnlineSeed<Layout> seed = online_seed<Layout>(*hs);
    const std::int64_t t0 = to_us(data.imu.front().t);
    const auto x = seed.x.template cast<T>().eval();
    const auto P = seed.P.template cast<T>().eval();
    sum.host_setup.seeded = seed.valid && (seed.datum ? nav.seed(t0, seed.lat_1e7, seed.lon_1e7, T(seed.height_m), x, P,
                                                                  seed.field_known)
                                                       : nav.seed(t0, x, P, seed.field_known));
    if (!seed.valid)
      sum.warnings.push_back("the host's alignment found no heading: the online engine aligns by itself");
  }
  const double fs = sum.config.imu_rate_hz;
  Arrivals arrivals(data, fixes, mag_on, opt.gnss_arrival_delay_s);
  const std::size_t n_events = arrivals.size();
  const bool stream = !opt.stream_path.empty();
  std::string bytes;
  imunav_replay_header header{};
  if (stream) {
    header.magic = IMUNAV_REPLAY_MAGIC;
    header.version = IMUNAV_REPLAY_VERSION;
    header.first_t_us = to_us(data.imu.front().t);
    header.last_t_us = to_us(data.imu.back().t);
    header.config = sum.config;
    bytes.reserve(sizeof(header) + (n_events + data.imu.size() / std::max(1, opt.expect_every) + 1) *
                                       sizeof(imunav_replay_record));
    append(bytes, header);
  }
  auto record = [&](std::uint32_t type, std::int64_t t_us) {
    imunav_replay_record rec;
    std::memset(&rec, 0, sizeof(rec));
    rec.type = type;
    rec.t_us = t_us;
    return rec;
  };

  // n, e, d: from the host's reference with its setup (as fuse writes them), else from the
  // engine's datum.
  std::unique_ptr<earth::LocalFrame> own_frame;
  const earth::LocalFrame* frame = nullptr;
  online::LocalProjection<double> proj;
  OutputEpochs epochs(config.output, data.imu);
  std::size_t imu_pushes = 0, k_filter = 0;
  sum.first_navigating_t = NAN;
  // The row of IMU epoch k (the newest sample's, or with filter_rows the delayed filter's).
  auto emit = [&](std::size_t k) {
    const double t = data.imu[k].t;
    const online::Phase phase = opt.filter_rows ? nav.phase() : nav.output().phase;
    if (phase == online::Phase::Leveling) return;
    if (phase == online::Phase::Navigating && std::isnan(sum.first_navigating_t)) sum.first_navigating_t = t;
    if (nav.projection().valid() && !frame) {
      proj.set_datum(nav.projection().lat0_1e7(), nav.projection().lon0_1e7(), double(nav.projection().h0()));
      if (hs && has_geodetic_reference(hs->sum)) {
        frame = &hs->su.frame;
      } else {
        own_frame = std::make_unique<earth::LocalFrame>(
            earth::Geodetic{proj.lat0_1e7() * 1e-7, proj.lon0_1e7() * 1e-7, proj.h0()});
        frame = own_frame.get();
      }
    }
    if (!epochs.wanted(k)) return;
    imunav::TrajectoryRow r = row_of<T>(nav, proj, frame, fs, opt.filter_rows);
    r.t = t;  // the recording's time, not the engine's microseconds
    row(r);
    ++sum.rows;
  };
  // The delayed filter's sample: the next IMU epoch at its time (a refused sample has none).
  auto filter_epoch = [&] {
    const std::int64_t t = nav.filter_time_us();
    while (k_filter + 1 < data.imu.size() && to_us(data.imu[k_filter].t) < t) ++k_filter;
    return k_filter++;
  };
  const std::size_t progress_step = std::max<std::size_t>(1, n_events / 100);
  std::size_t n_event = 0;
  for (Event e; arrivals.next(e);) {
    if (progress && ++n_event % progress_step == 0) progress(static_cast<double>(n_event) / static_cast<double>(n_events));
    if (e.kind == 0) {
      const imunav::ImuSample& s = data.imu[e.index];
      online::ImuIn<T> in;
      in.t_us = to_us(s.t);
      in.f_s = s.f_s.cast<T>();
      in.w_s = s.w_s.cast<T>();
      if (opt.filter_rows) nav.push_imu(in, [&] { emit(filter_epoch()); });
      else nav.push_imu(in);
      ++imu_pushes;
      if (stream) {
        imunav_replay_record rec = record(IMUNAV_REPLAY_IMU, in.t_us);
        for (int i = 0; i < 3; ++i) {
          rec.u.imu.f_s[i] = static_cast<float>(in.f_s(i));
          rec.u.imu.w_s[i] = static_cast<float>(in.w_s(i));
        }
        append(bytes, rec);
        ++header.imu_records;
        if (opt.expect_every > 0 && imu_pushes % static_cast<std::size_t>(opt.expect_every) == 0) {
          imunav_replay_record x = record(IMUNAV_REPLAY_EXPECT, in.t_us);
          const online::Output<T>& o = nav.output();
          for (int i = 0; i < 3; ++i) x.u.expect.p_n[i] = static_cast<float>(o.p_n(i));
          x.u.expect.q_nb[0] = static_cast<float>(o.q_nb.w());
          x.u.expect.q_nb[1] = static_cast<float>(o.q_nb.x());
          x.u.expect.q_nb[2] = static_cast<float>(o.q_nb.y());
          x.u.expect.q_nb[3] = static_cast<float>(o.q_nb.z());
          append(bytes, x);
        }
      }
      if (!opt.filter_rows) emit(e.index);
    } else if (e.kind == 1) {
      const imunav::MagSample& m = data.mag[e.index];
      if (hs && in_mag_excluded(hs->su, m.t)) {
        ++sum.host_setup.mag_excluded;
        continue;
      }
      online::MagIn<T> in;
      in.t_us = to_us(m.t);
      in.m_s = m.m_s.cast<T>();
      nav.push_mag(in);
      if (stream) {
        imunav_replay_record rec = record(IMUNAV_REPLAY_MAG, in.t_us);
        for (int i = 0; i < 3; ++i) rec.u.mag.m_s[i] = static_cast<float>(in.m_s(i));
        append(bytes, rec);
      }
    } else {
      const online::GnssIn<T> g = gnss_in<T>(data.gnss[e.index], config.gnss.use_velocity, config.gnss.time_offset_s);
      nav.push_gnss(g);
      if (stream) {
        imunav_replay_record rec = record(IMUNAV_REPLAY_GNSS, g.t_us);
        rec.u.gnss.t_us = g.t_us;
        rec.u.gnss.lat_1e7 = g.lat_1e7;
        rec.u.gnss.lon_1e7 = g.lon_1e7;
        rec.u.gnss.height_m = static_cast<float>(g.height_m);
        rec.u.gnss.h_acc_m = static_cast<float>(g.h_acc_m);
        rec.u.gnss.v_acc_m = static_cast<float>(g.v_acc_m);
        for (int i = 0; i < 3; ++i) rec.u.gnss.v_n[i] = static_cast<float>(g.v_n(i));
        rec.u.gnss.s_acc_m_s = static_cast<float>(g.s_acc_m_s);
        append(bytes, rec);
      }
    }
  }
  // The samples still in the horizon: the filter's rows go on to the last one.
  if (opt.filter_rows)
    while (nav.drain_one()) emit(filter_epoch());
  sum.counts = nav.counts();
  if (sum.counts.motion_leveled)
    sum.warnings.push_back(std::string("a start in motion: ") +
                           (sum.counts.motion_leveled_heading ? "roll, pitch and heading" : "roll and pitch") +
                           " from the fit of the first fixes' velocities against the IMU (online/motion_leveling.hpp)");
  if constexpr (Layout::scale_factors) sum.scale_factors = scale_factor_estimate(nav.filter());
  sum.gnss_pending = static_cast<std::size_t>(nav.pending_gnss());
  sum.mag_pending = static_cast<std::size_t>(nav.pending_mag());
  if (stream) {
    header.records = static_cast<std::uint32_t>((bytes.size() - sizeof(header)) / sizeof(imunav_replay_record));
    std::memcpy(bytes.data(), &header, sizeof(header));
    write_file_atomic(opt.stream_path, bytes);
  }
}

}  // namespace

// The run after the options are checked; hs: the host's setup (data and config are then its).
void run_online_checked(const imunav::Dataset& data, const imunav::Config& config, const OnlineRunOptions& opt,
                 const HostSetup* hs, OnlineRunSummary& sum,
                 const std::function<void(const imunav::TrajectoryRow&)>& row, const Progress& progress) {
  // With the host's setup its make_setup stands (made once; its warnings come with the rest).
  sum.config = hs ? c_config_of(data, config, opt, hs->su, hs->sum, hs->heading.known) : online_config(data, config, opt, sum);
  if (hs) {
    // The host's decisions in place of the configuration's (c_config_of read those).
    const Setup& su = hs->su;
    OnlineHostSetup& h = sum.host_setup;
    h.used = true;
    h.heading_source = hs->heading.known ? hs->heading.source : "";
    h.platform = hs->sum.platform.mode;
    sum.config.zupt = su.zupt_on;
    sum.config.vehicle = su.nhc_on;
    sum.config.walking = su.walk_on;
    put(su.C_vb, sum.config.C_vb);
    if (su.nhc_on) h.mount_rpy_deg = hs->sum.platform.mount_rpy_deg;
    h.time_offset_s = hs->sum.gnss_time_offset_s;
    h.velocity_lag_s = hs->sum.gnss_time_offset_estimate.velocity_lag_s;
    h.correlation_noise_scale = config.gnss.correlation_noise_scale;
    sum.config.use_mag = su.mag_on && su.mag_fuse;
    sum.config.mag_noise_uT = static_cast<float>(config.mag.noise_ut * su.mag_noise_scale);
    h.mag = su.mag_on ? hs->sum.mag_judge.status : "off";
  }
  // A fix arrives gnss_arrival_delay_s after its stamp and describes the stamp minus the
  // receiver's latency: the horizon must hold both, or every fix would come too late.
  const double behind = opt.gnss_arrival_delay_s + std::max(0.0, config.gnss.time_offset_s);
  if (behind >= opt.horizon_s) {
    sum.config.horizon_s = static_cast<float>(behind + 0.05);
    sum.warnings.push_back("fixes arrive " + std::to_string(behind) + " s after their time (arrival delay + " +
                           "gnss.time_offset_s): the horizon is raised from " + std::to_string(opt.horizon_s) + " to " +
                           std::to_string(sum.config.horizon_s) + " s");
  }
  std::vector<std::size_t> fixes;
  if (config.gnss.enabled)
    for (std::size_t i = 0; i < data.gnss.size(); ++i) {
      if (gnss_usable(data.gnss[i], config.gnss)) fixes.push_back(i);
      else ++sum.gnss_not_pushed;
    }
  else
    sum.gnss_not_pushed = data.gnss.size();
  const bool mag_on = sum.config.use_mag != 0;
  if (opt.scale_factor_states) {
    if (opt.single_precision) run<float, fusion::ScaleFactors>(data, config, opt, fixes, mag_on, hs, sum, row, progress);
    else run<double, fusion::ScaleFactors>(data, config, opt, fixes, mag_on, hs, sum, row, progress);
  } else {
    if (opt.single_precision) run<float, fusion::Marg22>(data, config, opt, fixes, mag_on, hs, sum, row, progress);
    else run<double, fusion::Marg22>(data, config, opt, fixes, mag_on, hs, sum, row, progress);
  }
  if (config.gnss.velocity_lag_s != 0)
    sum.warnings.push_back("gnss.velocity_lag_s is not applied by the online engine (gnss.time_offset_s is)");
}

OnlineRunSummary run_online(const imunav::Dataset& data, const imunav::Config& config, const OnlineRunOptions& opt,
                            const std::function<void(const imunav::TrajectoryRow&)>& row) {
  if (!opt.stream_path.empty() && !opt.single_precision)
    throw std::invalid_argument("the replay stream holds the float engine's output: it needs single_precision");
  if (!opt.stream_path.empty() && opt.scale_factor_states)
    throw std::invalid_argument("the replay stream is for the C API, which runs the 22-state filter: it cannot have "
                                "the scale-factor states");
  if (!(opt.gnss_arrival_delay_s >= 0) || !(opt.gnss_arrival_delay_s < opt.horizon_s))
    throw std::invalid_argument("the GNSS arrival delay must be >= 0 and below the horizon (" +
                                std::to_string(opt.horizon_s) + " s)");
  if (opt.host_setup && !opt.stream_path.empty())
    throw std::invalid_argument("the replay stream is for the C API, which starts by itself: it cannot have the host's setup");
  OnlineRunSummary sum;
  if (opt.host_setup) {
    auto hs = std::make_unique<HostStart>();
    host_start(data, config, *hs);
    const HostSetup view = hs->view();
    run_online_checked(hs->data, hs->config, opt, &view, sum, row, nullptr);
    sum.warnings.insert(sum.warnings.begin(), hs->sum.warnings.begin(), hs->sum.warnings.end());  // the setup's first
  } else {
    run_online_checked(data, config, opt, nullptr, sum, row, nullptr);
  }
  return sum;
}

}  // namespace imunav::engine
