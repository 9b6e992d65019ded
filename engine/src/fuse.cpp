#include "imunav/engine/fuse.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "imunav/fusion/filter.hpp"
#include "imunav/engine/alignment.hpp"
#include "imunav/engine/motion_aids.hpp"
#include "smoother.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/io/dataset_writer.hpp"
#include "imunav/io/geojson_writer.hpp"
#include "imunav/io/kml_writer.hpp"
#include "imunav/earth/magnetic.hpp"

namespace imunav::engine {
namespace {

using fusion::cov;
using fusion::ErrorStateFilter;
using fusion::seg;
namespace State = fusion::State;
using Filter = ErrorStateFilter<double>;
constexpr double kDeg = M_PI / 180.0;

double median_interval(const std::vector<imunav::ImuSample>& imu) {
  std::vector<double> dt(imu.size() - 1);
  for (std::size_t i = 1; i < imu.size(); ++i) dt[i - 1] = imu[i].t - imu[i - 1].t;
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  return dt[dt.size() / 2];
}

bool gnss_usable(const imunav::GnssSample& g, const imunav::GnssConfig& c) { return g.fix < 0 || g.fix >= c.min_fix; }
bool has_velocity(const imunav::GnssSample& g) { return g.v_ned.allFinite(); }

// Mean specific force and rate over the leveling window, and whether it looked stationary.
struct StillWindow {
  Eigen::Vector3d f_b = Eigen::Vector3d::Zero(), w_b = Eigen::Vector3d::Zero();
  bool still = false;
  double t_end = 0;
};

StillWindow leveling_window(const std::vector<imunav::ImuSample>& imu, const Eigen::Matrix3d& R_bs, double window_s) {
  StillWindow out;
  std::size_t n = 0;
  while (n < imu.size() && (imu[n].t <= imu[0].t + window_s || n < 2)) ++n;
  Eigen::Vector3d sf = Eigen::Vector3d::Zero(), sw = Eigen::Vector3d::Zero();
  Eigen::Vector3d qf = Eigen::Vector3d::Zero(), qw = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d f_b = R_bs * imu[i].f_s, w_b = R_bs * imu[i].w_s;
    sf += f_b;
    sw += w_b;
    qf += f_b.cwiseAbs2();
    qw += w_b.cwiseAbs2();
  }
  const double N = static_cast<double>(n);
  out.f_b = sf / N;
  out.w_b = sw / N;
  const Eigen::Vector3d sd_f = (qf / N - out.f_b.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
  const Eigen::Vector3d sd_w = (qw / N - out.w_b.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
  // Stationary: small accelerometer and gyro scatter, a plausible gravity magnitude.
  out.still = sd_f.maxCoeff() < 0.3 && sd_w.maxCoeff() < 0.03 && out.w_b.norm() < 0.1 &&
              std::abs(out.f_b.norm() - 9.8) < 1.0;
  out.t_end = imu[n - 1].t;
  return out;
}

// Attitude covariance (body-frame error) from 1-sigma roll/pitch/yaw-like errors about the nav axes.
Eigen::Matrix3d attitude_covariance(const Eigen::Quaterniond& q_nb, double s_rp, double s_yaw) {
  const Eigen::Matrix3d R = q_nb.toRotationMatrix();
  const Eigen::Vector3d var_n(s_rp * s_rp, s_rp * s_rp, s_yaw * s_yaw);
  return R.transpose() * var_n.asDiagonal() * R;
}

// The filter's navigation frame: NED, or ENU (config "frame"). Everything outside the filter
// (GNSS, the field model, the outputs) is NED; this maps vectors and attitudes in and out.
// C = R_enu_ned swaps x/y and flips z: a proper rotation (180 deg about (1,1,0)/sqrt 2).
struct NavFrame {
  Eigen::Matrix3d C = Eigen::Matrix3d::Identity();  // v_filter = C v_ned
  Eigen::Quaterniond q_C = Eigen::Quaterniond::Identity();

  static NavFrame make(const std::string& name) {
    NavFrame f;
    if (name == "ENU") {
      f.C << 0, 1, 0, 1, 0, 0, 0, 0, -1;
      f.q_C = Eigen::Quaterniond(f.C);
    }
    return f;
  }
  Eigen::Vector3d in(const Eigen::Vector3d& v_ned) const { return C * v_ned; }
  Eigen::Vector3d out(const Eigen::Vector3d& v_f) const { return C.transpose() * v_f; }
  Eigen::Matrix3d in(const Eigen::Matrix3d& P_ned) const { return C * P_ned * C.transpose(); }
  Eigen::Matrix3d out(const Eigen::Matrix3d& P_f) const { return C.transpose() * P_f * C; }
  Eigen::Quaterniond in(const Eigen::Quaterniond& q_ned_b) const { return q_C * q_ned_b; }
  Eigen::Quaterniond out(const Eigen::Quaterniond& q_f_b) const { return q_C.conjugate() * q_f_b; }
};

imunav::TrajectoryRow make_row(double t, const fusion::NominalVector<double>& x, const fusion::ErrorCovariance<double>& P,
                           double fs, const NavFrame& nav, const earth::LocalFrame& frame) {
  imunav::TrajectoryRow r;
  r.t = t;
  const Eigen::Vector3d p = nav.out(Eigen::Vector3d(seg<State::Position>(x)));
  const earth::Geodetic g = frame.to_geodetic(p);
  r.lat = g.lat_deg;
  r.lon = g.lon_deg;
  r.alt = g.alt_m;
  r.p_ned = p;
  r.v_ned = nav.out(Eigen::Vector3d(seg<State::Velocity>(x)));
  const Eigen::Quaterniond q = nav.out(fusion::quat_from_vec<double>(seg<State::Orientation>(x)));
  r.q_nb = fusion::vec_from_quat<double>(q);
  const Eigen::Vector3d rpy = fusion::euler_from_quat<double>(q);
  r.rpy_deg = rpy / kDeg;
  r.sigma_p = nav.out(Eigen::Matrix3d(cov<State::Position, State::Position>(P))).diagonal().cwiseMax(0.0).cwiseSqrt();
  r.sigma_v = nav.out(Eigen::Matrix3d(cov<State::Velocity, State::Velocity>(P))).diagonal().cwiseMax(0.0).cwiseSqrt();
  // The attitude error is in the body frame: the same in either navigation frame.
  const Eigen::Matrix3d W = fusion::euler_error_jacobian<double>(rpy.x(), rpy.y());
  const Eigen::Matrix3d P_rpy = W * cov<State::Orientation, State::Orientation>(P) * W.transpose();
  r.sigma_rpy_deg = P_rpy.diagonal().cwiseMax(0.0).cwiseSqrt() / kDeg;
  r.b_g = seg<State::DeltaAngleBias>(x) * fs;
  r.b_a = seg<State::DeltaVelocityBias>(x) * fs;
  r.m_n = nav.out(Eigen::Vector3d(seg<State::GeomagneticField>(x)));
  r.b_m = seg<State::MagnetometerBias>(x);
  return r;
}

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

nlohmann::json counts_json(const StreamCounts& c) {
  return {{"input", c.input},           {"fused", c.fused},
          {"gated", c.gated},           {"failed", c.failed},
          {"below_min_fix", c.below_min_fix}, {"outside_imu_time", c.outside_imu},
          {"before_alignment", c.before_alignment}, {"disabled", c.disabled}, {"resets", c.resets},
          {"mean_nis", c.fused ? c.nis_sum / static_cast<double>(c.fused) : 0.0}};
}

}  // namespace

const char* to_string(EventStream s) {
  switch (s) {
    case EventStream::Imu: return "imu";
    case EventStream::Mag: return "mag";
    case EventStream::GnssPosition: return "gnss_position";
    case EventStream::GnssVelocity: return "gnss_velocity";
    case EventStream::Filter: return "filter";
    case EventStream::Zupt: return "zupt";
    case EventStream::Zaru: return "zaru";
    case EventStream::Nhc: return "nhc";
    case EventStream::Step: return "step";
  }
  return "?";
}

const char* to_string(EventKind k) {
  switch (k) {
    case EventKind::Gated: return "gated";
    case EventKind::Reset: return "reset";
    case EventKind::NumericalFailure: return "numerical_failure";
    case EventKind::CovarianceRepair: return "covariance_repair";
    case EventKind::ImuGap: return "imu_gap";
    case EventKind::Saturated: return "saturated";
  }
  return "?";
}

void write_events_csv(const std::vector<FuseEvent>& events, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream os(tmp);
    os << "t,sensor,event,nis\n";
    char buf[64];
    for (const FuseEvent& e : events) {
      std::snprintf(buf, sizeof buf, "%.6f", e.t);
      os << buf << ',' << to_string(e.stream) << ',' << to_string(e.kind) << ',';
      if (std::isfinite(e.value)) {
        std::snprintf(buf, sizeof buf, "%.6g", e.value);
        os << buf;
      }
      os << '\n';
    }
    os.flush();
    if (!os) {
      os.close();
      std::filesystem::remove(tmp);
      throw std::runtime_error(path + ": cannot write");
    }
  }
  std::filesystem::rename(tmp, path);
}

void write_innovations_csv(const std::vector<Innovation>& innovations, const std::string& path) {
  std::string text = "t,sensor,nis,dof,gated\n";
  text.reserve(text.size() + 40 * innovations.size());
  // std::to_chars with a precision writes exactly what printf's %.6f / %.6g would, much faster
  // (one row per magnetometer update: 360k rows for an hour at 100 Hz).
  char buf[400];
  for (const Innovation& v : innovations) {
    char* p = std::to_chars(buf, buf + sizeof buf, v.t, std::chars_format::fixed, 6).ptr;
    *p++ = ',';
    for (const char* c = to_string(v.stream); *c;) *p++ = *c++;
    *p++ = ',';
    p = std::to_chars(p, buf + sizeof buf, v.nis, std::chars_format::general, 6).ptr;
    *p++ = ',';
    p = std::to_chars(p, buf + sizeof buf, v.dof).ptr;
    *p++ = ',';
    *p++ = v.gated ? '1' : '0';
    *p++ = '\n';
    text.append(buf, p);
  }
  imunav::write_file_atomic(path, text);
}

bool repair_covariance(Eigen::Matrix<double, 21, 21>& P, double floor) {
  // Cheap necessary conditions: finite positive diagonal, every 2x2 principal minor >= 0
  // (P_ij^2 <= P_ii P_jj, which also makes P_ij finite; a NaN fails every comparison). Counted
  // without early exits so that the column loops vectorise: this runs after every update.
  double d[21];
  int bad = 0;
  for (int i = 0; i < 21; ++i) {
    d[i] = P(i, i);
    bad += !(d[i] > 0 && d[i] < INFINITY);
  }
  for (int j = 0; j < 21; ++j) {
    const double lim = d[j] * (1 + 1e-9);
    const double* c = &P(0, j);
    for (int i = 0; i < 21; ++i) bad += !(c[i] * c[i] <= d[i] * lim);
  }
  if (bad == 0) return false;
  // Non-finite entries carry no information: no correlation, the floor variance on the diagonal.
  for (int i = 0; i < P.rows(); ++i)
    for (int j = 0; j < P.cols(); ++j)
      if (!std::isfinite(P(i, j))) P(i, j) = i == j ? floor : 0.0;
  const Eigen::Matrix<double, 21, 21> S = 0.5 * (P + P.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 21, 21>> es(S);
  if (es.info() != Eigen::Success) {
    P = S.diagonal().cwiseMax(floor).asDiagonal();
    return true;
  }
  const Eigen::Matrix<double, 21, 1> lambda = es.eigenvalues().cwiseMax(floor);
  P = es.eigenvectors() * lambda.asDiagonal() * es.eigenvectors().transpose();
  P = 0.5 * (P + P.transpose());
  for (int i = 0; i < P.rows(); ++i) P(i, i) = std::max(P(i, i), floor);
  return true;
}

nlohmann::json summary_to_json(const FuseSummary& s) {
  nlohmann::json j;
  j["reference"] = {{"lat_deg", s.reference.lat_deg}, {"lon_deg", s.reference.lon_deg},
                    {"alt_m", s.reference.alt_m},     {"source", s.reference_source}};
  j["start_utc"] = s.start_utc;
  j["decimal_year"] = s.decimal_year;
  j["gnss_time_offset_s"] = s.gnss_time_offset_s;
  j["imu_sample_rate_hz"] = s.imu_sample_rate_hz;
  j["gravity_m_s2"] = s.gravity_m_s2;
  j["geomagnetic_field_ned_ut"] = {s.field_ned_ut.x(), s.field_ned_ut.y(), s.field_ned_ut.z()};
  j["declination_deg"] = s.declination_deg;
  const Alignment& a = s.alignment;
  j["alignment"] = {{"t", a.t},
                    {"still", a.still},
                    {"roll_deg", a.roll_deg},
                    {"pitch_deg", a.pitch_deg},
                    {"yaw_deg", a.yaw_deg},
                    {"heading_source", a.heading_source},
                    {"heading_known", a.heading_known},
                    {"heading_t", a.heading_t},
                    {"heading_sigma_deg", a.heading_sigma_deg}};
  j["counts"] = {{"imu",
                  {{"input", s.imu.input},
                   {"used", s.imu.used},
                   {"gaps", s.imu.gaps},
                   {"max_gap_s", s.imu.max_gap_s},
                   {"max_gap_at_t", s.imu.max_gap_at_t},
                   {"saturated", s.imu.saturated}}},
                 {"mag", counts_json(s.mag)},
                 {"gnss_position", counts_json(s.gnss_position)},
                 {"gnss_velocity", counts_json(s.gnss_velocity)},
                 {"zupt", counts_json(s.zupt)},
                 {"zaru", counts_json(s.zaru)},
                 {"nhc", counts_json(s.nhc)},
                 {"steps", counts_json(s.steps)},
                 {"still_periods", s.still_periods},
                 {"filter", {{"covariance_repairs", s.filter.covariance_repairs}}},
                 {"events", {{"recorded", s.events.size()}, {"dropped", s.events_dropped}}}};
  j["output_rows"] = s.output_rows;
  j["run_time_s"] = s.run_time_s;
  j["warnings"] = s.warnings;
  return j;
}

namespace {

// Everything a pass needs that does not change between passes.
struct Setup {
  // IMU sample k in the body frame, rotated when used (a body-frame copy of an hour at 400 Hz
  // would be 69 MB written once and read once).
  const std::vector<imunav::ImuSample>* imu = nullptr;
  Eigen::Matrix3d R_bs = Eigen::Matrix3d::Identity();  // sensor axes -> FRD body
  Eigen::Vector3d f_b(std::size_t k) const { return R_bs * (*imu)[k].f_s; }
  Eigen::Vector3d w_b(std::size_t k) const { return R_bs * (*imu)[k].w_s; }
  double fs = 0, nominal_dt = 0;
  earth::LocalFrame frame{earth::Geodetic{}};
  NavFrame nav;
  fusion::FilterParams<double> params;
  StillWindow still;
  double roll = 0, pitch = 0;
  bool mag_on = false, gnss_on = false;
  Eigen::Vector3d sigma_p0 = Eigen::Vector3d::Constant(1e-3);
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
  double gate_gnss = 0, gate_mag = 0;
  // Motion aids (motion_aids.hpp): which are on, the still flags and steps, the gates.
  bool zupt_on = false, nhc_on = false, walk_on = false;
  StillDetection still_det;
  std::vector<Step> steps;
  Eigen::Matrix3d C_vb = Eigen::Matrix3d::Identity();  // IMU body -> vehicle frame
  double gate_zupt = 0, gate_nhc = 0, gate_step = 0;
};

struct InitialHeading {
  std::string source;  // mag | course | fixed
  double yaw = 0;      // rad
  double sigma = 0;    // rad
  bool known = false;  // false: in-motion GNSS alignment during the pass
};

// Where a pass that stopped at its in-motion alignment puts the initial heading it found.
struct AlignmentResult {
  bool aligned = false;
  double t = 0;
  double yaw0 = 0, sigma_yaw0 = 0;  // heading at the first IMU sample, rad
};

// One forward pass of the filter over the dataset.
class Pass {
 public:
  Pass(const imunav::Dataset& data, const imunav::Config& config, const Setup& setup, FuseSummary& sum)
      : data_(data), config_(config), ic_(config.init), su_(setup), sum_(&sum), filter_(setup.params) {}

  // A copy that continues from this pass's state but counts into `scratch` (smoother replays).
  Pass(const Pass& other, FuseSummary& scratch) : Pass(other) { sum_ = &scratch; }

  // Runs the pass; with stop_at_alignment it returns as soon as the in-motion alignment is done
  // (no rows, counts meaningless) and reports the initial heading it implies.
  AlignmentResult run(const InitialHeading& h, const RowSink* sink, const Progress& progress, bool stop_at_alignment);

  // The same, step by step: begin() sets the initial state (epoch 0), step(k) processes IMU
  // sample k >= 1 and the measurements before it, finish() counts what is left.
  void begin(const InitialHeading& h, const RowSink* sink);
  bool step(std::size_t k);  // true: the in-motion alignment happened in this step
  void finish();
  AlignmentResult alignment_result() const;

  // With a recorder every propagation sub-step is kept for the smoother (smoother.hpp).
  void record_into(std::vector<SmootherNode>* rec) { rec_ = rec; }
  void close_record() {
    if (rec_ && !rec_->empty()) {
      rec_->back().x_post = filter_.state();
      rec_->back().P_post = filter_.error_covariance();
    }
  }
  const Filter& filter() const { return filter_; }

 private:
  void predict(std::size_t k, double dt);
  void mark_reset() {
    if (rec_ && !rec_->empty()) rec_->back().reset = true;
  }
  void emit(double t);
  void initialise(const InitialHeading& h);
  void apply_gnss(const imunav::GnssSample& g);
  void apply_mag(const imunav::MagSample& m);
  void apply_aids(std::size_t k);  // ZUPT / ZARU, non-holonomic constraint, steps at IMU sample k
  // Counts an update's outcome, records a gated / failed one as an event, and repairs the
  // covariance if the update left it non-finite or not positive.
  template <int M>
  void note(StreamCounts& c, EventStream stream, const fusion::UpdateResult<double, M>& u);
  void event(EventStream stream, EventKind kind, double value = NAN);
  void check_covariance();
  void check_saturation(std::size_t k);
  bool try_align(const imunav::GnssSample& g);  // true: the fix was consumed by the alignment
  void align_heading(double yaw_n, double sigma_yaw, const imunav::GnssSample& g);
  void reset_to_fix(const imunav::GnssSample& g);
  Eigen::Matrix3d gnss_position_noise(const imunav::GnssSample& g) const;
  // The filter's attitude, velocity in NED whatever its navigation frame.
  Eigen::Quaterniond q_nb_ned() const { return su_.nav.out(filter_.orientation()); }
  Eigen::Vector3d v_ned() const { return su_.nav.out(filter_.velocity()); }
  double gnss_velocity_sigma(const imunav::GnssSample& g) const {
    return (std::isfinite(g.s_acc_m_s) ? g.s_acc_m_s : config_.gnss.default_s_acc_m_s) * config_.gnss.velocity_noise_scale;
  }

  const imunav::Dataset& data_;
  const imunav::Config& config_;
  const imunav::InitConfig& ic_;
  const Setup& su_;
  FuseSummary* sum_;
  Filter filter_;
  // Loop state.
  std::size_t im_ = 0, ig_ = 0;
  double t0_ = 0, t_cur_ = 0, next_out_ = 0;
  const RowSink* sink_ = nullptr;
  std::vector<SmootherNode>* rec_ = nullptr;
  InitialHeading start_heading_;
  bool heading_known_ = false;
  bool aligned_now_ = false;  // set by align_heading() in this step
  double align_rotation_ = 0;  // yaw rotation (rad) from the free-yaw frame to n found by the alignment
  YawFromVelocityIncrements aligner_;
  imunav::GnssSample prev_fix_;
  imunav::GnssSample course_anchor_;  // start of the chord for the course alignment without velocity
  bool have_prev_fix_ = false;
  bool moved_ = false;  // the GNSS speed has exceeded init.course_min_speed_m_s
  Eigen::Vector3d prev_v_ins_ = Eigen::Vector3d::Zero();
  std::size_t consecutive_gated_ = 0;
  double next_zupt_t_ = -INFINITY, next_nhc_t_ = -INFINITY;
  std::size_t next_step_ = 0;
  bool was_still_ = false;
};

void Pass::event(EventStream stream, EventKind kind, double value) {
  if (sum_->events.size() >= kMaxEvents) {
    ++sum_->events_dropped;
    return;
  }
  sum_->events.push_back({t_cur_, stream, kind, value});
}

// A sample at the sensor's range (raw sensor axes) is counted and reported; it is still used.
void Pass::check_saturation(std::size_t k) {
  const imunav::ImuConfig& c = config_.imu;
  const imunav::ImuSample& s = data_.imu[k];
  const double ra = c.saturation_accel_m_s2 > 0 ? s.f_s.cwiseAbs().maxCoeff() / c.saturation_accel_m_s2 : 0.0;
  const double rg = c.saturation_gyro_rad_s > 0 ? s.w_s.cwiseAbs().maxCoeff() / c.saturation_gyro_rad_s : 0.0;
  const double r = std::max(ra, rg);
  if (!(r >= 1.0)) return;
  ++sum_->imu.saturated;
  event(EventStream::Imu, EventKind::Saturated, r);
}

void Pass::check_covariance() {
  fusion::ErrorCovariance<double> P = filter_.error_covariance();
  if (!repair_covariance(P)) return;
  ++sum_->filter.covariance_repairs;
  event(EventStream::Filter, EventKind::CovarianceRepair);
  filter_.set_error_covariance(P);
}

template <int M>
void Pass::note(StreamCounts& c, EventStream stream, const fusion::UpdateResult<double, M>& u) {
  count(c, u);
  if (u.status != fusion::UpdateStatus::NumericalFailure)
    sum_->innovations.push_back({t_cur_, stream, u.nis, static_cast<int>(u.residual.size()), u.status == fusion::UpdateStatus::Gated});
  if (u.status == fusion::UpdateStatus::Gated) event(stream, EventKind::Gated, u.nis);
  if (u.status == fusion::UpdateStatus::NumericalFailure) event(stream, EventKind::NumericalFailure, u.nis);
  check_covariance();
}

void Pass::initialise(const InitialHeading& h) {
  heading_known_ = h.known;
  const Eigen::Quaterniond q0 = fusion::quat_from_euler(su_.roll, su_.pitch, h.yaw);
  fusion::NominalVector<double> x0 = filter_.state();
  seg<State::Orientation>(x0) = fusion::vec_from_quat<double>(q0);
  seg<State::Position>(x0) = su_.p0;
  seg<State::Velocity>(x0).setZero();
  seg<State::DeltaAngleBias>(x0) = su_.still.still ? Eigen::Vector3d(su_.still.w_b / su_.fs) : Eigen::Vector3d::Zero();
  seg<State::GeomagneticField>(x0) = sum_->field_ned_ut;
  fusion::ErrorCovariance<double> P0 = fusion::ErrorCovariance<double>::Zero();
  cov<State::Orientation, State::Orientation>(P0) = attitude_covariance(q0, ic_.sigma_roll_pitch_deg * kDeg, h.sigma);
  cov<State::Position, State::Position>(P0) = su_.sigma_p0.cwiseAbs2().asDiagonal();
  cov<State::Velocity, State::Velocity>(P0) = Eigen::Matrix3d::Identity() * std::pow(ic_.sigma_velocity_m_s, 2);
  cov<State::DeltaAngleBias, State::DeltaAngleBias>(P0) =
      Eigen::Matrix3d::Identity() * std::pow(ic_.sigma_gyro_bias_deg_s * kDeg / su_.fs, 2);
  cov<State::DeltaVelocityBias, State::DeltaVelocityBias>(P0) =
      Eigen::Matrix3d::Identity() * std::pow(ic_.sigma_accel_bias_m_s2 / su_.fs, 2);
  cov<State::GeomagneticField, State::GeomagneticField>(P0) =
      Eigen::Matrix3d::Identity() * std::pow(ic_.sigma_mag_field_ut, 2);
  cov<State::MagnetometerBias, State::MagnetometerBias>(P0) =
      Eigen::Matrix3d::Identity() * std::pow(ic_.sigma_mag_bias_ut, 2);
  // Built in NED above; into the filter's navigation frame.
  const NavFrame& nav = su_.nav;
  seg<State::Orientation>(x0) = fusion::vec_from_quat<double>(nav.in(q0));
  seg<State::Position>(x0) = nav.in(Eigen::Vector3d(seg<State::Position>(x0)));
  seg<State::GeomagneticField>(x0) = nav.in(Eigen::Vector3d(seg<State::GeomagneticField>(x0)));
  cov<State::Position, State::Position>(P0) = nav.in(Eigen::Matrix3d(cov<State::Position, State::Position>(P0)));
  filter_.set_state(x0);
  filter_.set_error_covariance(P0);
}

Eigen::Matrix3d Pass::gnss_position_noise(const imunav::GnssSample& g) const {
  const double k = config_.gnss.position_noise_scale;
  const double h = (std::isfinite(g.h_acc_m) ? g.h_acc_m : config_.gnss.default_h_acc_m) * k;
  const double v = (std::isfinite(g.v_acc_m) ? g.v_acc_m : config_.gnss.default_v_acc_m) * k;
  return Eigen::Vector3d(h * h, h * h, v * v).asDiagonal();
}

// Divergence reset: position (antenna minus lever arm) and, where the fix has it, velocity
// restart from the fix; their correlations with the other states are dropped.
void Pass::reset_to_fix(const imunav::GnssSample& g) {
  const Eigen::Vector3d& lever_b = data_.info.gnss_lever_arm_b;
  fusion::NominalVector<double> x = filter_.state();
  seg<State::Position>(x) = su_.nav.in(Eigen::Vector3d(su_.frame.to_ned({g.lat_deg, g.lon_deg, g.alt_m}) - q_nb_ned() * lever_b));
  if (has_velocity(g)) seg<State::Velocity>(x) = su_.nav.in(g.v_ned);
  filter_.set_state(x);
  fusion::ErrorCovariance<double> P = filter_.error_covariance();
  const Eigen::Matrix3d P_vv = cov<State::Velocity, State::Velocity>(P);
  for (int idx : {State::Position::err_idx, State::Velocity::err_idx}) {
    P.middleRows<3>(idx).setZero();
    P.middleCols<3>(idx).setZero();
  }
  cov<State::Position, State::Position>(P) = su_.nav.in(gnss_position_noise(g));
  const double s_v = gnss_velocity_sigma(g);
  cov<State::Velocity, State::Velocity>(P) = has_velocity(g) ? Eigen::Matrix3d(Eigen::Matrix3d::Identity() * (s_v * s_v))
                                                             : Eigen::Matrix3d(P_vv + Eigen::Matrix3d::Identity());
  filter_.set_error_covariance(P);
  mark_reset();  // the smoother does not carry information across a restart
}

// Heading alignment: rotate the free-yaw attitude by yaw_n about the navigation z axis and
// restart the states that were integrated in the wrong frame (velocity, position, accel bias).
void Pass::align_heading(double yaw_n, double sigma_yaw, const imunav::GnssSample& g) {
  const Eigen::Quaterniond q =
      (Eigen::Quaterniond(Eigen::AngleAxisd(yaw_n, Eigen::Vector3d::UnitZ())) * q_nb_ned()).normalized();
  fusion::NominalVector<double> x = filter_.state();
  seg<State::Orientation>(x) = fusion::vec_from_quat<double>(su_.nav.in(q));
  seg<State::DeltaVelocityBias>(x).setZero();
  filter_.set_state(x);
  fusion::ErrorCovariance<double> P = filter_.error_covariance();
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const Eigen::Matrix3d P_th_n = R * cov<State::Orientation, State::Orientation>(P) * R.transpose();
  const double s_rp = std::sqrt(0.5 * (P_th_n(0, 0) + P_th_n(1, 1)));
  for (int idx : {State::Orientation::err_idx, State::DeltaVelocityBias::err_idx}) {
    P.middleRows<3>(idx).setZero();
    P.middleCols<3>(idx).setZero();
  }
  cov<State::Orientation, State::Orientation>(P) = attitude_covariance(q, s_rp, sigma_yaw);
  cov<State::DeltaVelocityBias, State::DeltaVelocityBias>(P) =
      Eigen::Matrix3d::Identity() * std::pow(ic_.sigma_accel_bias_m_s2 / su_.fs, 2);
  filter_.set_error_covariance(P);
  reset_to_fix(g);
  heading_known_ = true;
  aligned_now_ = true;
  align_rotation_ = yaw_n;
  Alignment& al = sum_->alignment;
  al.heading_known = true;
  al.heading_t = g.t;
  al.yaw_deg = fusion::euler_from_quat<double>(q).z() / kDeg;
  al.heading_sigma_deg = sigma_yaw / kDeg;
}

// In-motion alignment (alignment.hpp). While still, fixes are fused (yaw does not matter at
// rest); once moving they only feed the yaw fit until it is good enough.
bool Pass::try_align(const imunav::GnssSample& g) {
  const bool vel = has_velocity(g);
  double yaw_fix = NAN, sigma_fix = NAN;
  if (vel) {
    const double speed = std::hypot(g.v_ned.x(), g.v_ned.y());
    if (speed >= ic_.course_min_speed_m_s) moved_ = true;
    // Increments over at least ~1 s, whatever the GNSS rate, so that each pair carries signal.
    if (have_prev_fix_ && moved_ && g.t - prev_fix_.t < 0.9) return true;
    if (have_prev_fix_) aligner_.add((v_ned() - prev_v_ins_).head<2>(), (g.v_ned - prev_fix_.v_ned).head<2>());
    if (aligner_.pairs() >= 5 && aligner_.excitation() >= ic_.alignment_min_dv_m_s &&
        aligner_.sigma_yaw() <= ic_.alignment_max_sigma_yaw_deg * kDeg) {
      yaw_fix = aligner_.yaw();
      sigma_fix = std::max(aligner_.sigma_yaw(), 1.0 * kDeg);
    }
  } else if (have_prev_fix_) {
    // No velocity in the file: course over ground along the chord from an anchor fix (body x
    // forward, straight travel), once the chord stands well above the noise of its two fixes.
    if (g.t - course_anchor_.t > 30.0) course_anchor_ = prev_fix_;
    const Eigen::Vector3d d = su_.frame.to_ned({g.lat_deg, g.lon_deg, g.alt_m}) -
                              su_.frame.to_ned({course_anchor_.lat_deg, course_anchor_.lon_deg, course_anchor_.alt_m});
    const double dt = g.t - course_anchor_.t;
    const double noise = std::sqrt(gnss_position_noise(g)(0, 0) + gnss_position_noise(course_anchor_)(0, 0));
    if (dt > 0 && d.head<2>().norm() / dt >= ic_.course_min_speed_m_s && d.head<2>().norm() > 5.0 * noise) {
      yaw_fix = std::atan2(d.y(), d.x()) - fusion::euler_from_quat<double>(q_nb_ned()).z();
      sigma_fix = ic_.sigma_yaw_deg * kDeg;
    }
  } else {
    course_anchor_ = g;
  }
  prev_fix_ = g;
  have_prev_fix_ = true;
  if (std::isfinite(yaw_fix)) {
    align_heading(yaw_fix, sigma_fix, g);
    return false;  // fuse this fix normally
  }
  // Once moving, an update with an unknown heading would corrupt the biases and rotate the
  // free-yaw frame under the collected increments: the fix only feeds the alignment.
  prev_v_ins_ = v_ned();
  return vel && moved_;
}

void Pass::apply_gnss(const imunav::GnssSample& g) {
  const bool vel = has_velocity(g);
  if (!config_.gnss.enabled) {
    ++sum_->gnss_position.disabled;
    if (vel) ++sum_->gnss_velocity.disabled;
    return;
  }
  if (!gnss_usable(g, config_.gnss)) {
    ++sum_->gnss_position.below_min_fix;
    if (vel) ++sum_->gnss_velocity.below_min_fix;
    return;
  }
  if (!heading_known_ && try_align(g)) {
    ++sum_->gnss_position.before_alignment;
    if (vel) ++sum_->gnss_velocity.before_alignment;
    return;
  }
  const Eigen::Vector3d& lever_b = data_.info.gnss_lever_arm_b;
  // Without a heading (still phase) the gate is meaningless: fuse ungated, and keep the updates
  // from turning the free-yaw frame: the yaw component of the attitude error (body axis
  // u = R_nb^T z_n) gets no variance and no correlations during the update, its prior back after.
  const double gate = heading_known_ ? su_.gate_gnss : INFINITY;
  const bool freeze_yaw = !heading_known_;
  Eigen::Vector3d u_yaw = Eigen::Vector3d::Zero();
  double var_yaw = 0;
  if (freeze_yaw) {
    u_yaw = filter_.orientation().conjugate() * su_.nav.in(Eigen::Vector3d(Eigen::Vector3d::UnitZ()));
    fusion::ErrorCovariance<double> P = filter_.error_covariance();
    var_yaw = u_yaw.dot(cov<State::Orientation, State::Orientation>(P) * u_yaw);
    fusion::ErrorCovariance<double> T = fusion::ErrorCovariance<double>::Identity();
    cov<State::Orientation, State::Orientation>(T) -= u_yaw * u_yaw.transpose();
    filter_.set_error_covariance(T * P * T.transpose());
  }
  const Eigen::Vector3d z = su_.nav.in(su_.frame.to_ned({g.lat_deg, g.lon_deg, g.alt_m}));
  const auto upd = filter_.fuse_gnss_position(z, su_.nav.in(gnss_position_noise(g)), lever_b, gate);
  note(sum_->gnss_position, EventStream::GnssPosition, upd);
  const fusion::UpdateStatus st = upd.status;
  consecutive_gated_ = st == fusion::UpdateStatus::Gated ? consecutive_gated_ + 1 : 0;
  if (config_.gnss.reset_after_gated > 0 && consecutive_gated_ >= static_cast<std::size_t>(config_.gnss.reset_after_gated)) {
    reset_to_fix(g);
    ++sum_->gnss_position.resets;
    event(EventStream::GnssPosition, EventKind::Reset);
    consecutive_gated_ = 0;
  }
  if (vel) {
    if (!config_.gnss.use_velocity) {
      ++sum_->gnss_velocity.disabled;
    } else {
      const double s = gnss_velocity_sigma(g);
      note(sum_->gnss_velocity, EventStream::GnssVelocity,
           filter_.fuse_gnss_velocity(su_.nav.in(g.v_ned), Eigen::Matrix3d::Identity() * (s * s), lever_b, gate));
    }
  }
  if (freeze_yaw) {
    fusion::ErrorCovariance<double> P = filter_.error_covariance();
    cov<State::Orientation, State::Orientation>(P) += var_yaw * u_yaw * u_yaw.transpose();
    filter_.set_error_covariance(P);
  }
  prev_v_ins_ = v_ned();
}

void Pass::apply_mag(const imunav::MagSample& m) {
  if (!config_.mag.enabled) {
    ++sum_->mag.disabled;
    return;
  }
  if (!heading_known_) {
    ++sum_->mag.before_alignment;
    return;
  }
  const double r = config_.mag.noise_ut * config_.mag.noise_ut;
  note(sum_->mag, EventStream::Mag, filter_.fuse_mag(data_.info.R_body_sensor * m.m_s, Eigen::Matrix3d::Identity() * r, su_.gate_mag));
}

// Motion aids at IMU sample k (after the propagation to it). Before the heading is known (GNSS
// in-motion alignment still to come) only ZUPT / ZARU run, with the yaw frozen as for GNSS.
void Pass::apply_aids(std::size_t k) {
  const double t = data_.imu[k].t;
  const double speed = filter_.velocity().norm();
  const bool moving = su_.nhc_on && speed > config_.vehicle.min_speed_m_s;  // vehicle: still needs a stop
  bool still = su_.zupt_on && su_.still_det.still[k] && !moving && speed < config_.zupt.max_speed_m_s;
  if (still) {
    // Still only if the window-mean specific force (bias-corrected) is the gravity the attitude
    // predicts, f_b = -R_nb^T g_n: a smooth acceleration passes the detector but tilts f.
    const Eigen::Vector3d f_pred = -(filter_.orientation().conjugate() * su_.params.gravity.at(filter_.position()));
    still = (su_.still_det.mean_f_b[k] - filter_.accel_bias() - f_pred).norm() < config_.zupt.accel_gravity_tol_m_s2;
  }
  if (still && !was_still_) ++sum_->still_periods;
  was_still_ = still;
  if (still && t + 1e-9 >= next_zupt_t_) {
    next_zupt_t_ = t + 1.0 / config_.zupt.update_rate_hz;
    Eigen::Vector3d u_yaw = Eigen::Vector3d::Zero();
    double var_yaw = 0;
    const bool freeze_yaw = !heading_known_;
    if (freeze_yaw) {  // as in apply_gnss(): no variance, no correlations of the yaw during the update
      u_yaw = filter_.orientation().conjugate() * su_.nav.in(Eigen::Vector3d(Eigen::Vector3d::UnitZ()));
      const fusion::ErrorCovariance<double> P = filter_.error_covariance();
      var_yaw = u_yaw.dot(cov<State::Orientation, State::Orientation>(P) * u_yaw);
      fusion::ErrorCovariance<double> T = fusion::ErrorCovariance<double>::Identity();
      cov<State::Orientation, State::Orientation>(T) -= u_yaw * u_yaw.transpose();
      filter_.set_error_covariance(T * P * T.transpose());
    }
    const double sv = config_.zupt.velocity_noise_m_s;
    ++sum_->zupt.input;
    const auto u = filter_.fuse_zero_velocity(Eigen::Matrix3d::Identity() * (sv * sv), su_.gate_zupt);
    note(sum_->zupt, EventStream::Zupt, u);
    if (u.accepted() && config_.zupt.zaru) {
      const double sr = config_.zupt.rate_noise_rad_s / su_.fs;
      ++sum_->zaru.input;
      note(sum_->zaru, EventStream::Zaru,
           filter_.fuse_zero_angular_rate(su_.still_det.mean_w_b[k] / su_.fs, Eigen::Matrix3d::Identity() * (sr * sr),
                                          su_.gate_zupt));
    }
    if (freeze_yaw) {
      fusion::ErrorCovariance<double> P = filter_.error_covariance();
      cov<State::Orientation, State::Orientation>(P) += var_yaw * u_yaw * u_yaw.transpose();
      filter_.set_error_covariance(P);
    }
  }
  if (moving && heading_known_ && t + 1e-9 >= next_nhc_t_) {
    next_nhc_t_ = t + 1.0 / config_.vehicle.update_rate_hz;
    const Eigen::Vector2d s(config_.vehicle.lateral_noise_m_s, config_.vehicle.vertical_noise_m_s);
    ++sum_->nhc.input;
    note(sum_->nhc, EventStream::Nhc,
         filter_.fuse_nonholonomic(su_.C_vb, Eigen::Matrix2d(s.cwiseAbs2().asDiagonal()), su_.gate_nhc));
  }
  for (; next_step_ < su_.steps.size() && su_.steps[next_step_].k <= k; ++next_step_) {
    const Step& st = su_.steps[next_step_];
    ++sum_->steps.input;
    // A forward axis within ~17 deg of the vertical has no usable heading: counted, not fused.
    const Eigen::Vector3d c = filter_.orientation() * Eigen::Vector3d::UnitX();
    if (!heading_known_ || c.head<2>().norm() < 0.3) {
      ++sum_->steps.disabled;
      continue;
    }
    const imunav::WalkingConfig& w = config_.walking;
    const Eigen::Vector3d s(w.speed_noise_m_s, w.lateral_noise_m_s, w.vertical_noise_m_s);
    note(sum_->steps, EventStream::Step,
         filter_.fuse_pedestrian_velocity(Eigen::Vector3d(st.speed(), 0, 0), Eigen::Matrix3d(s.cwiseAbs2().asDiagonal()),
                                          su_.gate_step));
  }
}

void Pass::predict(std::size_t k, double dt) {
  close_record();
  filter_.predict(su_.f_b(k), su_.w_b(k), dt);
  if (rec_) {
    SmootherNode n;
    n.F = filter_.last_transition();
    n.x_pred = n.x_post = filter_.state();
    n.P_pred = n.P_post = filter_.error_covariance();
    rec_->push_back(n);
  }
}

void Pass::emit(double t) {
  const double out_dt = config_.output.rate_hz > 0 ? 1.0 / config_.output.rate_hz : 0.0;
  if (out_dt > 0) {
    if (t + 1e-9 < next_out_) return;
    next_out_ = t0_ + (std::floor((t - t0_) / out_dt + 1e-9) + 1) * out_dt;
  }
  if (rec_ && !rec_->empty()) {
    rec_->back().output = true;
    rec_->back().t = t;
  }
  if (sink_ && *sink_) (*sink_)(make_row(t, filter_.state(), filter_.error_covariance(), su_.fs, su_.nav, su_.frame));
  ++sum_->output_rows;
}

void Pass::begin(const InitialHeading& h, const RowSink* sink) {
  start_heading_ = h;
  sink_ = sink;
  initialise(h);
  t0_ = t_cur_ = next_out_ = data_.imu.front().t;
  // Measurements before the first IMU sample are counted, not used.
  for (; im_ < data_.mag.size() && data_.mag[im_].t < t0_; ++im_) ++sum_->mag.outside_imu;
  for (; ig_ < data_.gnss.size() && data_.gnss[ig_].t < t0_; ++ig_) {
    ++sum_->gnss_position.outside_imu;
    if (has_velocity(data_.gnss[ig_])) ++sum_->gnss_velocity.outside_imu;
  }
  check_saturation(0);
  emit(t0_);
  sum_->imu.used = 1;
}

bool Pass::step(std::size_t k) {
  const std::vector<imunav::ImuSample>& imu = data_.imu;
  const double tk = imu[k].t;
  const double gap = tk - imu[k - 1].t;
  if (gap > 1.5 * su_.nominal_dt) {
    ++sum_->imu.gaps;
    event(EventStream::Imu, EventKind::ImuGap, gap);  // at t_k-1, where the gap starts
    if (gap > sum_->imu.max_gap_s) {
      sum_->imu.max_gap_s = gap;
      sum_->imu.max_gap_at_t = imu[k - 1].t;
    }
  }
  bool aligned = false;
  // Measurements inside (t_k-1, t_k]: propagate to each, update, continue with the same sample.
  // Stamps within kSameInstant after t_k count as at t_k (a stamp computed as t + a - a can
  // land one rounding step either side of the IMU stamp it equals): the row emitted at t_k
  // then includes the update whichever way the rounding went.
  constexpr double kSameInstant = 1e-9;  // s
  while (true) {
    const double t_mag = im_ < data_.mag.size() ? data_.mag[im_].t : INFINITY;
    const double t_gnss = ig_ < data_.gnss.size() ? data_.gnss[ig_].t : INFINITY;
    const double t_meas = std::min(t_mag, t_gnss);
    if (t_meas > tk + kSameInstant) break;
    if (t_meas > t_cur_) {
      predict(k, t_meas - t_cur_);
      t_cur_ = t_meas;
    }
    if (t_gnss <= t_mag) {
      aligned_now_ = false;
      apply_gnss(data_.gnss[ig_++]);
      aligned = aligned || aligned_now_;
    } else {
      apply_mag(data_.mag[im_++]);
    }
  }
  if (tk > t_cur_) {
    predict(k, tk - t_cur_);
    t_cur_ = tk;
  }
  apply_aids(k);
  check_saturation(k);
  ++sum_->imu.used;
  emit(tk);
  return aligned;
}

void Pass::finish() {
  close_record();
  sum_->mag.outside_imu += data_.mag.size() - im_;
  for (; ig_ < data_.gnss.size(); ++ig_) {
    ++sum_->gnss_position.outside_imu;
    if (has_velocity(data_.gnss[ig_])) ++sum_->gnss_velocity.outside_imu;
  }
  if (!heading_known_)
    sum_->warnings.push_back("the heading never became known (not enough motion for the GNSS alignment)");
}

// Heading at t0 = the free-yaw start heading rotated like the free frame; its uncertainty
// grows with the z gyro bias uncertainty over the time to the alignment.
AlignmentResult Pass::alignment_result() const {
  AlignmentResult r;
  r.aligned = true;
  r.t = t_cur_;
  r.yaw0 = start_heading_.yaw + align_rotation_;  // Rz(psi) Rz(yaw) Ry Rx = Rz(yaw + psi) Ry Rx
  const double s_bg =
      std::sqrt(filter_.error_covariance()(State::DeltaAngleBias::err_idx + 2, State::DeltaAngleBias::err_idx + 2)) * su_.fs;
  r.sigma_yaw0 = std::hypot(sum_->alignment.heading_sigma_deg * kDeg, s_bg * (t_cur_ - t0_));
  return r;
}

AlignmentResult Pass::run(const InitialHeading& h, const RowSink* sink, const Progress& progress, bool stop_at_alignment) {
  begin(h, sink);
  const std::size_t n = data_.imu.size();
  const std::size_t progress_step = std::max<std::size_t>(1, n / 100);
  for (std::size_t k = 1; k < n; ++k) {
    if (step(k) && stop_at_alignment) return alignment_result();
    if (progress && k % progress_step == 0) progress(static_cast<double>(k) / static_cast<double>(n));
  }
  finish();
  return {};
}

// Forward pass with checkpoints, then segment by segment backwards: replay the segment from
// its checkpoint to regenerate its nodes, smooth them (smoother.hpp), keep the output rows.
// Memory: one Pass copy per checkpoint (~4 kB) + one segment of nodes (~8 kB each) + the rows.
void smooth(const imunav::Dataset& data, const imunav::Config& config, const Setup& su, FuseSummary& sum,
            const InitialHeading& heading, const RowSink& sink, const Progress& progress) {
  const std::size_t n = data.imu.size();
  const std::size_t every = static_cast<std::size_t>(std::max(1, config.smoother.checkpoint_samples));
  FuseSummary scratch = sum;
  Pass fwd(data, config, su, sum);
  const RowSink none;
  fwd.begin(heading, &none);
  std::vector<Pass> checkpoints{Pass(fwd, scratch)};
  std::vector<std::size_t> first_sample{1};  // segment i processes samples first_sample[i] ..
  const std::size_t progress_step = std::max<std::size_t>(1, n / 100);
  for (std::size_t k = 1; k < n; ++k) {
    fwd.step(k);
    if (k % every == 0 && k + 1 < n) {
      checkpoints.emplace_back(fwd, scratch);
      first_sample.push_back(k + 1);
    }
    if (progress && k % progress_step == 0) progress(0.5 * static_cast<double>(k) / static_cast<double>(n));
  }
  fwd.finish();
  first_sample.push_back(n);

  std::vector<imunav::TrajectoryRow> rows;  // in reverse time order
  rows.reserve(sum.output_rows);
  fusion::NominalVector<double> xs = fwd.filter().state();
  fusion::ErrorCovariance<double> Ps = fwd.filter().error_covariance();
  std::vector<SmootherNode> nodes;
  std::vector<FuseEvent> events = std::move(sum.events);  // the replays' copies need none
  sum.events.clear();
  std::vector<Innovation> innovations = std::move(sum.innovations);
  sum.innovations.clear();
  for (std::size_t i = checkpoints.size(); i-- > 0;) {
    FuseSummary replay_sum = sum;
    Pass rp(checkpoints[i], replay_sum);
    nodes.clear();
    SmootherNode start;
    start.x_post = start.x_pred = rp.filter().state();
    start.P_post = start.P_pred = rp.filter().error_covariance();
    start.output = i == 0;  // the first epoch; later checkpoints end the segment before them
    start.t = data.imu.front().t;
    nodes.push_back(start);
    rp.record_into(&nodes);
    for (std::size_t k = first_sample[i]; k < first_sample[i + 1]; ++k) rp.step(k);
    rp.close_record();
    // nodes.back() is the state at the next checkpoint, whose smoothed value (xs, Ps) is known.
    for (std::size_t j = nodes.size(); j-- > 0;) {
      if (j + 1 < nodes.size()) rts_step(nodes[j], nodes[j + 1], xs, Ps);
      if (nodes[j].output) rows.push_back(make_row(nodes[j].t, xs, Ps, su.fs, su.nav, su.frame));
    }
    if (progress) progress(0.5 + 0.5 * static_cast<double>(checkpoints.size() - i) / static_cast<double>(checkpoints.size()));
  }
  sum.events = std::move(events);
  sum.innovations = std::move(innovations);
  for (auto it = rows.rbegin(); it != rows.rend(); ++it) sink(*it);
}

}  // namespace

FuseSummary fuse(const imunav::Dataset& data, const imunav::Config& config, const RowSink& sink, const Progress& progress) {
  if (config.gnss.time_offset_s != 0) {
    // Receiver latency: every fix is the state at its stamp minus the offset. The updates are
    // applied at their own times between IMU samples, so moving the stamps applies it exactly.
    imunav::Dataset shifted = data;
    for (auto& g : shifted.gnss) g.t -= config.gnss.time_offset_s;
    imunav::Config c = config;
    c.gnss.time_offset_s = 0;
    FuseSummary s = fuse(shifted, c, sink, progress);
    s.gnss_time_offset_s = config.gnss.time_offset_s;
    return s;
  }
  const auto wall_start = std::chrono::steady_clock::now();
  FuseSummary sum;
  const std::vector<imunav::ImuSample>& imu = data.imu;
  if (imu.size() < 2) throw std::runtime_error(data.dir + ": imu.csv needs at least two samples");
  sum.imu.input = imu.size();
  sum.mag.input = data.mag.size();
  sum.gnss_position.input = data.gnss.size();
  for (const auto& g : data.gnss) sum.gnss_velocity.input += has_velocity(g) ? 1 : 0;
  sum.warnings = data.warnings;
  sum.innovations.reserve(data.mag.size() + 2 * data.gnss.size());  // one per update (aids add more)

  Setup su;
  // Sensor axes -> FRD body.
  su.imu = &imu;
  su.R_bs = data.info.R_body_sensor;
  su.nominal_dt = config.imu_sample_rate_hz > 0 ? 1.0 / config.imu_sample_rate_hz : median_interval(imu);
  if (!(su.nominal_dt > 0)) throw std::runtime_error(data.dir + ": cannot determine the IMU sample interval");
  su.fs = 1.0 / su.nominal_dt;
  sum.imu_sample_rate_hz = su.fs;

  // Reference location: configured, else the first usable GNSS fix.
  const imunav::GnssSample* first_fix = nullptr;
  if (config.gnss.enabled)
    for (const auto& g : data.gnss)
      if (gnss_usable(g, config.gnss)) {
        first_fix = &g;
        break;
      }
  if (config.reference.set) {
    sum.reference = {config.reference.lat_deg, config.reference.lon_deg, config.reference.alt_m};
    sum.reference_source = "config";
  } else if (first_fix) {
    sum.reference = {first_fix->lat_deg, first_fix->lon_deg, first_fix->alt_m};
    sum.reference_source = "first_fix";
  } else {
    sum.reference_source = "none";
    sum.warnings.push_back(
        "no GNSS fix and no configured reference: positions are relative to the start, lat/lon/alt "
        "are about 0 N 0 E 0 m and the geomagnetic field is taken there");
  }
  su.frame = earth::LocalFrame(sum.reference);

  // Earth models at the reference.
  const earth::TangentGravity tg = earth::tangent_gravity(sum.reference);
  sum.gravity_m_s2 = tg.g0;
  sum.start_utc = !config.start_utc.empty() ? config.start_utc : data.info.start_utc;
  const earth::MagneticField wmm;
  if (sum.start_utc.empty()) {
    sum.decimal_year = wmm.min_year();
    sum.warnings.push_back("no start_utc in dataset.json or config: geomagnetic field taken at " +
                           std::to_string(sum.decimal_year));
  } else {
    sum.decimal_year = earth::decimal_year_from_iso8601(sum.start_utc);
  }
  // The field changes by ~0.1 %/year: outside the model's validity the nearest valid epoch is a
  // far better guess than no field at all (say so).
  if (sum.decimal_year < wmm.min_year() || sum.decimal_year > wmm.max_year()) {
    const double clamped = std::clamp(sum.decimal_year, wmm.min_year(), wmm.max_year());
    sum.warnings.push_back("recording date " + std::to_string(sum.decimal_year) + " is outside WMM2025 (" +
                           std::to_string(wmm.min_year()) + "-" + std::to_string(wmm.max_year()) +
                           "): geomagnetic field taken at " + std::to_string(clamped));
    sum.decimal_year = clamped;
  }
  sum.field_ned_ut = wmm.field_ned_ut(sum.reference, sum.decimal_year);
  sum.declination_deg = wmm.declination_deg(sum.reference, sum.decimal_year);

  su.params.imu_sample_rate_hz = su.fs;
  // Gravity g_n(p) = g0_n + diag(gradient) p in the filter's frame: in ENU the vertical flips
  // sign (g_up = -g0 + G_d up) and the horizontal gradients swap places.
  su.nav = NavFrame::make(config.frame);
  su.params.gravity.g0_n = su.nav.in(Eigen::Vector3d(0, 0, tg.g0));
  su.params.gravity.gradient = su.nav.C.cwiseAbs() * tg.gradient;
  const imunav::ProcessNoiseConfig& pn = config.process_noise;
  su.params.noise = {pn.gyroscope_noise,          pn.accelerometer_noise,     pn.gyroscope_bias_noise,
                     pn.accelerometer_bias_noise, pn.geomagnetic_vector_noise, pn.magnetometer_bias_noise};
  su.gate_gnss = fusion::chi_square_quantile<double>(3, config.gnss.gate_probability);
  su.gate_mag = fusion::chi_square_quantile<double>(3, config.mag.gate_probability);
  // Motion aids: vehicle and walking modes bring the ZUPT with them.
  su.nhc_on = config.vehicle.enabled;
  su.walk_on = config.walking.enabled;
  su.zupt_on = config.zupt.enabled || su.nhc_on || su.walk_on;
  if (su.zupt_on || su.walk_on) {
    std::vector<Eigen::Vector3d> f_b(imu.size()), w_b(imu.size());
    for (std::size_t i = 0; i < imu.size(); ++i) {
      f_b[i] = su.f_b(i);
      w_b[i] = su.w_b(i);
    }
    if (su.zupt_on) su.still_det = detect_still(f_b, w_b, su.fs, tg.g0, config.zupt);
    if (su.walk_on) {
      std::vector<double> t(imu.size());
      for (std::size_t i = 0; i < imu.size(); ++i) t[i] = imu[i].t;
      su.steps = detect_steps(f_b, t, su.fs, tg.g0, config.walking);
    }
  }
  const Eigen::Vector3d& mount = config.vehicle.mount_rpy_deg;
  su.C_vb = fusion::quat_from_euler(mount.x() * kDeg, mount.y() * kDeg, mount.z() * kDeg).toRotationMatrix();
  // A smooth constant acceleration looks still to the detector (|f| ~ g, no rotation): in vehicle
  // mode the ZUPT is gated at least as strictly as the non-holonomic constraint.
  su.gate_zupt = fusion::chi_square_quantile<double>(
      3, su.nhc_on ? std::min(config.zupt.gate_probability, config.vehicle.gate_probability) : config.zupt.gate_probability);
  su.gate_nhc = fusion::chi_square_quantile<double>(2, config.vehicle.gate_probability);
  su.gate_step = fusion::chi_square_quantile<double>(3, config.walking.gate_probability);

  // ---- Initial alignment: leveling, then heading -------------------------------------
  const imunav::InitConfig& ic = config.init;
  const double t0 = imu.front().t;
  su.still = leveling_window(imu, su.R_bs, ic.still_window_s);
  if (!su.still.still)
    sum.warnings.push_back("the first " + std::to_string(ic.still_window_s) +
                           " s do not look stationary: leveling from the mean specific force anyway");
  su.roll = std::atan2(-su.still.f_b.y(), -su.still.f_b.z());
  su.pitch = std::atan2(su.still.f_b.x(), std::hypot(su.still.f_b.y(), su.still.f_b.z()));
  su.mag_on = config.mag.enabled && !data.mag.empty();
  su.gnss_on = config.gnss.enabled && first_fix != nullptr;

  // Heading. auto: GNSS in-motion alignment when there is GNSS (it needs no magnetometer
  // calibration), else the magnetometer, else init.heading_deg; a GNSS alignment that never
  // happens falls back the same way.
  InitialHeading heading;
  heading.source = ic.heading_source;
  if (heading.source == "auto") heading.source = su.gnss_on ? "course" : su.mag_on ? "mag" : "fixed";
  if (heading.source == "mag" && !su.mag_on)
    throw std::runtime_error("init.heading_source is 'mag' but there is no magnetometer data (or mag.enabled is false)");
  if (heading.source == "course" && !su.gnss_on)
    throw std::runtime_error("init.heading_source is 'course' but there is no usable GNSS data");
  if (ic.heading_source == "auto" && heading.source == "fixed")
    sum.warnings.push_back("no magnetometer and no GNSS: the initial heading is init.heading_deg and cannot be corrected");
  // Tilt-compensated magnetometer heading from the mean field over the leveling window.
  auto mag_heading = [&](InitialHeading& h) {
    Eigen::Vector3d m_sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (const auto& m : data.mag) {
      if (m.t < t0) continue;
      if (m.t > su.still.t_end && n >= 5) break;
      m_sum += su.R_bs * m.m_s;
      ++n;
    }
    if (n == 0) throw std::runtime_error("no magnetometer sample after the first IMU sample for the initial heading");
    const Eigen::Vector3d m_b = m_sum / n;
    const double ratio = m_b.norm() / sum.field_ned_ut.norm();
    if (ratio < 0.75 || ratio > 1.33)
      sum.warnings.push_back("magnetometer magnitude " + std::to_string(m_b.norm()) + " uT against " +
                             std::to_string(sum.field_ned_ut.norm()) +
                             " uT of the field model: uncalibrated? (imunav calibrate mag); the initial heading may be wrong");
    const Eigen::Vector3d m_level = fusion::quat_from_euler(su.roll, su.pitch, 0.0) * m_b;
    h.source = "mag";
    h.known = true;
    h.sigma = ic.sigma_yaw_deg * kDeg;
    h.yaw = std::atan2(sum.field_ned_ut.y(), sum.field_ned_ut.x()) - std::atan2(m_level.y(), m_level.x());
  };
  heading.known = heading.source != "course";
  heading.yaw = heading.source == "fixed" ? ic.heading_deg * kDeg : 0.0;
  heading.sigma = heading.known ? ic.sigma_yaw_deg * kDeg : M_PI;
  if (heading.source == "mag") mag_heading(heading);

  // Initial position: the fix closest in time to t0, its uncertainty grown by 2 m/s of motion.
  if (su.gnss_on) {
    const imunav::GnssSample* best = nullptr;
    for (const auto& g : data.gnss)
      if (gnss_usable(g, config.gnss) && (!best || std::abs(g.t - t0) < std::abs(best->t - t0))) best = &g;
    su.p0 = su.frame.to_ned({best->lat_deg, best->lon_deg, best->alt_m});
    const double grow = 2.0 * std::abs(best->t - t0);
    const double h = std::isfinite(best->h_acc_m) ? best->h_acc_m : config.gnss.default_h_acc_m;
    const double v = std::isfinite(best->v_acc_m) ? best->v_acc_m : config.gnss.default_v_acc_m;
    su.sigma_p0 = Eigen::Vector3d(h + grow, h + grow, v + grow);
  }

  Alignment& al = sum.alignment;
  al.t = t0;
  al.still = su.still.still;
  al.roll_deg = su.roll / kDeg;
  al.pitch_deg = su.pitch / kDeg;
  al.heading_source = heading.source;

  // GNSS in-motion alignment, post-processed: a first pass runs to the alignment, the heading
  // it finds is carried back to t0 (the free-yaw frame does not change while moving before
  // the alignment), and the trajectory comes from a second pass that knows it from the start.
  if (!heading.known) {
    FuseSummary scratch = sum;
    const AlignmentResult a = Pass(data, config, su, scratch).run(heading, nullptr, nullptr, true);
    if (a.aligned) {
      heading.yaw = a.yaw0;
      heading.sigma = a.sigma_yaw0;
      heading.known = true;
      al.heading_t = a.t;
    } else if (ic.heading_source == "auto" && su.mag_on) {
      sum.warnings.push_back("not enough motion for the GNSS heading alignment: heading from the magnetometer");
      mag_heading(heading);
    }
  }
  al.heading_source = heading.source;
  al.yaw_deg = heading.yaw / kDeg;
  al.heading_known = heading.known;
  if (heading.known && heading.source != "course") al.heading_t = t0;
  al.heading_sigma_deg = heading.sigma / kDeg;
  const double heading_t = al.heading_t;
  if (config.smoother.enabled) {
    smooth(data, config, su, sum, heading, sink, progress);
  } else {
    Pass(data, config, su, sum).run(heading, &sink, progress, false);
  }
  // The second pass knows the heading from t0; keep what the alignment pass found.
  al.heading_known = heading.known;
  al.heading_t = heading_t;
  al.yaw_deg = heading.yaw / kDeg;
  al.heading_sigma_deg = heading.sigma / kDeg;

  if (sum.imu.max_gap_s > 0.1)
    sum.warnings.push_back("IMU gap of " + std::to_string(sum.imu.max_gap_s) + " s after t = " +
                           std::to_string(sum.imu.max_gap_at_t) + " (bridged by propagation)");
  if (sum.imu.saturated > 0)
    sum.warnings.push_back(std::to_string(sum.imu.saturated) +
                           " IMU samples at the sensor range (imu.saturation_*): the motion there is underestimated");
  if (progress) progress(1.0);
  sum.run_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return sum;
}

FuseSummary fuse_to_directory(const std::string& dataset_dir, const imunav::Config& config, const std::string& out_dir,
                              const Progress& progress) {
  return fuse_dataset_to_directory(io::read_dataset(dataset_dir), dataset_dir, config, out_dir, progress);
}

FuseSummary fuse_dataset_to_directory(const imunav::Dataset& data, const std::string& source, const imunav::Config& config,
                                      const std::string& out_dir, const Progress& progress) {
  const std::string& dataset_dir = source;
  std::filesystem::create_directories(out_dir);
  const std::string traj_path = (std::filesystem::path(out_dir) / "trajectory.csv").string();
  io::TrajectoryWriter writer(traj_path, config.output.extra_columns);
  std::vector<io::GeoPoint> track;  // for the map files
  FuseSummary s = fuse(
      data, config,
      [&](const imunav::TrajectoryRow& r) {
        writer.write(r);
        track.push_back({r.t, r.lat, r.lon, r.alt});
      },
      progress);
  writer.close();
  nlohmann::json j = summary_to_json(s);
  j["dataset"] = dataset_dir;
  j["trajectory"] = traj_path;
  j["events"] = (std::filesystem::path(out_dir) / "events.csv").string();
  j["innovations"] = (std::filesystem::path(out_dir) / "innovations.csv").string();
  const std::string sum_path = (std::filesystem::path(out_dir) / "summary.json").string();
  {
    std::ofstream os(sum_path + ".tmp");
    os << j.dump(2) << "\n";
    if (!os) throw std::runtime_error(sum_path + ": cannot write");
  }
  std::filesystem::rename(sum_path + ".tmp", sum_path);
  write_events_csv(s.events, (std::filesystem::path(out_dir) / "events.csv").string());
  write_innovations_csv(s.innovations, (std::filesystem::path(out_dir) / "innovations.csv").string());
  const io::MapTracks map = io::map_tracks(data.info.name.empty() ? dataset_dir : data.info.name, track, data.gnss, data.truth);
  io::write_geojson(map, (std::filesystem::path(out_dir) / "trajectory.geojson").string());
  io::write_kml(map, (std::filesystem::path(out_dir) / "trajectory.kml").string());
  return s;
}

}  // namespace imunav::engine
