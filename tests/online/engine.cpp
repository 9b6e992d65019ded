// The online engine (online/engine.hpp) run over simulated recordings as firmware would feed it
// (engine::run_online), and its C API.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/base/rpy_and_dates.hpp"
#include "imunav/engine/batch.hpp"
#include "imunav/engine/online_run.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/online/c_config.hpp"
#include "imunav/online/imunav_online.h"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"
#include "support/consumer_drive.hpp"

namespace {

using namespace imunav;

const std::string kScenarios = std::string(IMUNAV_SOURCE_DIR) + "/configs/scenarios/";

const Dataset& drive() {
  static const Dataset d = sim::simulate(sim::load_scenario(kScenarios + "car-drive-short.json"), 1);
  return d;
}
const Dataset& drive_with_mag() {
  static const Dataset d = sim::simulate(sim::load_scenario(kScenarios + "car-drive-mag.json"), 1);
  return d;
}

struct OnlineRun {
  std::vector<TrajectoryRow> rows;
  engine::OnlineRunSummary summary;
};
OnlineRun run(const Dataset& d, const engine::OnlineRunOptions& opt = {}, Config c = io::default_config()) {
  OnlineRun r;
  r.summary = engine::run_online(d, c, opt, [&](const TrajectoryRow& row) { r.rows.push_back(row); });
  return r;
}

// Mean of e_h^2 / (sigma_n^2 + sigma_e^2) over the truth epochs from t_from (1 when the
// horizontal sigmas are honest), with the row nearest in time.
double normalised_horizontal_error(const std::vector<TrajectoryRow>& rows, const std::vector<TruthSample>& truth,
                                   double t_from) {
  std::vector<analysis::EpochError> epochs;
  analysis::evaluate(rows, truth, &epochs, [&](double t) { return t >= t_from; });
  double s = 0;
  std::size_t n = 0, j = 0;
  for (const auto& e : epochs) {
    while (j + 1 < rows.size() && rows[j + 1].t <= e.t) ++j;
    const double var = rows[j].sigma_p.x() * rows[j].sigma_p.x() + rows[j].sigma_p.y() * rows[j].sigma_p.y();
    s += e.horizontal_m * e.horizontal_m / var;
    ++n;
  }
  return n ? s / n : NAN;
}

// The drive through the online engine: it aligns in motion, fuses every fix, and its error
// against the truth stays at the GNSS level with sigmas that follow it.
TEST(OnlineEngine, NavigatesASimulatedDriveWithHonestSigmas) {
  const OnlineRun r = run(drive());
  const online::Counts& c = r.summary.counts;
  ASSERT_TRUE(std::isfinite(r.summary.first_navigating_t));
  EXPECT_LT(r.summary.first_navigating_t - drive().imu.front().t, 25.0);  // the drive sets off at 10 s
  EXPECT_EQ(c.gnss_position.late + c.gnss_position.refused + c.imu.refused, 0u);
  EXPECT_GE(c.gnss_position.fused + c.alignment_only + c.gnss_position.dropped + 2, c.gnss_position.received);
  const double t_nav = r.summary.first_navigating_t + 10.0;
  const analysis::ErrorStats e =
      analysis::evaluate(r.rows, drive().truth, nullptr, [&](double t) { return t >= t_nav; });
  const double nees = normalised_horizontal_error(r.rows, drive().truth, t_nav);
  std::printf("online engine, car-drive-short: horizontal RMS %.3f m (max %.3f), mean e^2/sigma^2 %.2f\n",
              e.horizontal_rms_m, e.horizontal_max_m, nees);
  EXPECT_LT(e.horizontal_rms_m, 3.0);  // 1 Hz fixes of 1.5-2.5 m and a 25 s outage (host forward: 1.1 m)
  EXPECT_GT(nees, 0.2);
  EXPECT_LT(nees, 3.0);
}

// The observer (Engine::set_observer) is told every update the engine counts, with the NIS the
// host writes to innovations.csv, and every gap in the IMU samples at its start. On a simulated
// drive (white fixes of the reported accuracy, the simulator's noises those of the filter) the
// GNSS innovations are as large as the filter expects: mean NIS / dof near 1.
TEST(OnlineEngine, TheObserverIsToldEveryUpdateAndGap) {
  Dataset d = drive_with_mag();
  const double t_gap = d.imu.front().t + 40.0;
  const auto first = std::find_if(d.imu.begin(), d.imu.end(), [&](const ImuSample& s) { return s.t > t_gap; });
  const auto last = std::find_if(first, d.imu.end(), [&](const ImuSample& s) { return s.t > t_gap + 0.3; });
  const double t_before = (first - 1)->t, gap = last->t - t_before;
  d.imu.erase(first, last);
  const OnlineRun r = run(d);
  const online::Counts& c = r.summary.counts;
  const engine::OnlineNoteCounts& n = r.summary.notes;
  EXPECT_EQ(n.gnss_position.fused, c.gnss_position.fused);
  EXPECT_EQ(n.gnss_position.gated, c.gnss_position.gated);
  EXPECT_EQ(n.gnss_velocity.fused, c.gnss_velocity.fused);
  EXPECT_EQ(n.gnss_velocity.gated, c.gnss_velocity.gated);
  EXPECT_EQ(n.mag.fused, c.mag.fused);
  EXPECT_EQ(n.mag.gated, c.mag.gated);
  EXPECT_EQ(n.zupt.fused, c.zupt);
  EXPECT_EQ(n.zupt.gated, c.zupt_gated);
  EXPECT_EQ(n.zaru.fused, c.zaru);
  EXPECT_EQ(n.gnss_position.resets, c.position_resets);
  EXPECT_GT(n.mag.fused, 1000u);
  EXPECT_GT(n.zupt.fused, 10u);
  const std::size_t updates = n.gnss_position.fused + n.gnss_position.gated + n.gnss_velocity.fused +
                              n.gnss_velocity.gated + n.mag.fused + n.mag.gated + n.zupt.fused + n.zupt.gated +
                              n.zaru.fused + n.zaru.gated + n.vehicle.fused + n.vehicle.gated;
  EXPECT_EQ(r.summary.innovations.size(), updates);
  for (std::size_t i = 1; i < r.summary.innovations.size(); ++i)
    ASSERT_LE(r.summary.innovations[i - 1].t, r.summary.innovations[i].t) << i;  // the filter's time
  const double nis_dof = n.gnss_position.nis_sum / double(n.gnss_position.dof_sum);
  std::printf("car-drive-mag online: GNSS position mean NIS / dof %.2f over %zu updates, velocity %.2f\n", nis_dof,
              n.gnss_position.fused, n.gnss_velocity.nis_sum / double(n.gnss_velocity.dof_sum));
  EXPECT_GT(nis_dof, 0.5);
  EXPECT_LT(nis_dof, 2.0);
  // The gap: once, where it starts, as long as it is.
  EXPECT_EQ(c.imu_gaps, 1u);
  std::size_t gaps = 0;
  for (const io::FuseEvent& e : r.summary.events)
    if (e.kind == io::EventKind::ImuGap) {
      ++gaps;
      EXPECT_NEAR(e.t, t_before, 1e-6);
      EXPECT_NEAR(e.value, gap, 1e-6);
    }
  EXPECT_EQ(gaps, 1u);
}

// Fixes without velocity (NMEA GGA, a degraded receiver): the heading from the course of a
// chord of fixes against the free-yaw frame's mean yaw along it; the drive still navigates.
TEST(OnlineEngine, PositionOnlyFixesAlignOnAChord) {
  Dataset d = drive();
  for (auto& g : d.gnss) g.v_ned.setConstant(NAN);
  const OnlineRun r = run(d);
  ASSERT_TRUE(std::isfinite(r.summary.first_navigating_t));
  EXPECT_EQ(r.summary.counts.gnss_velocity.received, 0u);
  // With fixes (the 25 s outage from 60 s is bridged by the IMU alone, with no velocity fix
  // before it to hold the speed: scored apart).
  const double t0 = d.imu.front().t, t_nav = r.summary.first_navigating_t + 10.0;
  const analysis::ErrorStats e = analysis::evaluate(r.rows, d.truth, nullptr, [&](double t) {
    return t >= t_nav && (t < t0 + 60.0 || t > t0 + 95.0);
  });
  std::printf("position-only fixes: aligned %.1f s after the start, horizontal RMS %.3f m with fixes\n",
              r.summary.first_navigating_t - t0, e.horizontal_rms_m);
  EXPECT_LT(r.summary.first_navigating_t - t0, 30.0);  // it sets off at 10 s
  EXPECT_LT(e.horizontal_rms_m, 3.5);
}

// The vehicle aid's mounting (vehicle.mount_rpy_deg, C_vb body -> vehicle): the IMU turned in the
// car by 25 deg in yaw and 5 in pitch (the body axes are C_vb^T of the car's), fixes without
// velocity. The constraint holds in the vehicle's axes and the chord's course is the vehicle's
// forward axis's, so the configured mounting gives the error of an IMU mounted straight. (The
// fixes fused while the heading is unknown turn the free-yaw frame: the chord's yaws turn with
// it, else the alignment was 28 deg off here.)
TEST(OnlineEngine, TheVehicleAidAndTheChordTakeTheConfiguredMounting) {
  Dataset straight = drive();
  for (auto& g : straight.gnss) g.v_ned.setConstant(NAN);
  const Eigen::Matrix3d C_vb = rotation_from_rpy_deg(0.0, 5.0, 25.0);
  Dataset turned = straight;  // v_body' = C_vb^T v_body: the sensor's axes, read through a turned body
  turned.info.R_body_sensor = C_vb.transpose() * straight.info.R_body_sensor;
  turned.info.gnss_lever_arm_b = C_vb.transpose() * straight.info.gnss_lever_arm_b;
  Config c = io::default_config();
  c.vehicle.enabled = true;
  const auto score = [&](const Dataset& d, const Config& k) {
    const OnlineRun r = run(d, {}, k);
    EXPECT_TRUE(std::isfinite(r.summary.first_navigating_t));
    // With fixes: the 25 s outage from 60 s drifts with the accelerometer biases along the car's
    // axes, which the turned IMU learns in other combinations (3 against 10 m at its end).
    const double t0 = d.imu.front().t, t_nav = r.summary.first_navigating_t + 10.0;
    return analysis::evaluate(r.rows, d.truth, nullptr, [&](double t) {
             return t >= t_nav && (t < t0 + 60.0 || t > t0 + 95.0);
           }).horizontal_rms_m;
  };
  const double e_straight = score(straight, c);
  const double e_unconfigured = score(turned, c);
  Config m = c;
  m.vehicle.mount_rpy_deg = Eigen::Vector3d(0.0, 5.0, 25.0);
  const double e_configured = score(turned, m);
  std::printf("online --vehicle, fixes without velocity: IMU straight %.3f m, turned 25 deg in yaw with the mounting "
              "configured %.3f m, not configured %.3f m\n",
              e_straight, e_configured, e_unconfigured);
  EXPECT_LT(e_configured, 1.1 * e_straight + 0.05);
  EXPECT_GT(e_unconfigured, 2.0 * e_straight);  // the constraint along the wrong axis, the heading 25 deg off
}

// A fix is fused at its own time whenever it arrives inside the horizon: the trajectory is the
// same, to the bit, whether fixes arrive at once or 0.2 s late.
TEST(OnlineEngine, ArrivalInsideTheHorizonDoesNotChangeTheTrajectory) {
  engine::OnlineRunOptions now, late;
  now.gnss_arrival_delay_s = 0.0;
  late.gnss_arrival_delay_s = 0.2;
  const OnlineRun a = run(drive(), now), b = run(drive(), late);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  ASSERT_GT(a.rows.size(), 1000u);
  for (std::size_t i = 0; i < a.rows.size(); i += 97) {
    EXPECT_EQ(a.rows[i].t, b.rows[i].t);
    EXPECT_EQ(a.rows[i].p_ned, b.rows[i].p_ned) << "row " << i;
    EXPECT_EQ(a.rows[i].q_nb, b.rows[i].q_nb) << "row " << i;
  }
  EXPECT_EQ(a.summary.counts.gnss_position.fused, b.summary.counts.gnss_position.fused);
}

// A receiver latency from the configuration (gnss.time_offset_s) moves each fix to the time it
// describes; the horizon is raised to hold it, so no fix comes too late.
TEST(OnlineEngine, ConfiguredLatencyIsHeldByTheHorizon) {
  Config c = io::default_config();
  c.gnss.time_offset_s = 0.2;
  engine::OnlineRunOptions opt;  // fixes arrive 0.1 s after their stamp: 0.3 s after their time
  const OnlineRun r = run(drive(), opt, c);
  EXPECT_EQ(r.summary.counts.gnss_position.late, 0u);
  EXPECT_GT(r.summary.config.horizon_s, 0.3f);
  ASSERT_FALSE(r.summary.warnings.empty());
  EXPECT_NE(r.summary.warnings.back().find("horizon is raised"), std::string::npos);
}

// A warm start (Engine::seed): started from a known state the engine navigates from the first
// sample (no leveling, no heading search), and a seed comes before any push or not at all.
TEST(OnlineEngine, ASeedStartsNavigatingAtTheFirstSample) {
  const Dataset& d = drive();  // at rest for 10 s, then off: the alignment needs the motion
  const online::Config<double> cfg = online::config_from_c<double>(
      [&] { engine::OnlineRunSummary s; return engine::online_config(d, io::default_config(), {}, s); }());
  using Nav = online::Engine<double>;
  Nav nav(cfg);
  const TruthSample& t0 = d.truth.front();
  ASSERT_LT(std::abs(t0.t - d.imu.front().t), 0.02);  // at rest there: its state is the first sample's
  Nav::StateVec x = Nav::StateVec::Zero();
  fusion::seg<fusion::State::Orientation>(x) = t0.q_nb;
  fusion::seg<fusion::State::Velocity>(x) = t0.v_ned;
  Nav::Cov P = Nav::Cov::Identity() * 1e-6;
  fusion::cov<fusion::State::Orientation, fusion::State::Orientation>(P) = Eigen::Matrix3d::Identity() * 1e-4;
  fusion::cov<fusion::State::Position, fusion::State::Position>(P) = Eigen::Matrix3d::Identity() * 4.0;
  const auto lat = static_cast<std::int32_t>(std::lround(t0.lat_deg * 1e7)), lon = static_cast<std::int32_t>(std::lround(t0.lon_deg * 1e7));
  const auto t_us = [](double t) { return static_cast<std::int64_t>(std::llround(t * 1e6)); };
  const auto yaw_of = [](const Eigen::Quaterniond& q) { return fusion::euler_from_quat<double>(q).z(); };
  Nav::StateVec bad = x;
  bad(0) = NAN;
  EXPECT_FALSE(nav.seed(t_us(d.imu.front().t), lat, lon, t0.alt_m, bad, P, false));
  ASSERT_TRUE(nav.seed(t_us(d.imu.front().t), lat, lon, t0.alt_m, x, P, false));
  EXPECT_FALSE(nav.seed(t_us(d.imu.front().t), lat, lon, t0.alt_m, x, P, false));  // once
  // Pushed up to the first truth epoch 20 s in (10 s of driving).
  std::size_t k = 0;
  while (k < d.truth.size() && d.truth[k].t < t0.t + 20.0) ++k;
  ASSERT_LT(k, d.truth.size());
  std::size_t g = 0;
  for (std::size_t i = 0; i < d.imu.size() && d.imu[i].t <= d.truth[k].t + 1e-9; ++i) {
    for (; g < d.gnss.size() && d.gnss[g].t <= d.imu[i].t; ++g) {
      online::GnssIn<double> f;
      f.t_us = t_us(d.gnss[g].t);
      f.lat_1e7 = static_cast<std::int32_t>(std::lround(d.gnss[g].lat_deg * 1e7));
      f.lon_1e7 = static_cast<std::int32_t>(std::lround(d.gnss[g].lon_deg * 1e7));
      f.height_m = d.gnss[g].alt_m;
      f.h_acc_m = d.gnss[g].h_acc_m;
      f.v_acc_m = d.gnss[g].v_acc_m;
      nav.push_gnss(f);
    }
    online::ImuIn<double> s;
    s.t_us = t_us(d.imu[i].t);
    s.f_s = d.imu[i].f_s;
    s.w_s = d.imu[i].w_s;
    nav.push_imu(s);
    ASSERT_EQ(nav.phase(), online::Phase::Navigating) << "sample " << i;
    if (i == 0) {  // the seed itself
      EXPECT_TRUE(nav.output().datum_valid);
      EXPECT_LT(nav.output().p_n.norm(), 1e-9);
      EXPECT_NEAR(yaw_of(nav.output().q_nb), yaw_of(fusion::quat_from_vec<double>(t0.q_nb)), 1e-9);
    }
  }
  EXPECT_FALSE(nav.seed(t_us(d.imu.front().t), lat, lon, t0.alt_m, x, P, false));  // not after a push
  // Without a position (no fix, none expected: a logger indoors) the start is relative.
  Nav relative(cfg);
  ASSERT_TRUE(relative.seed(t_us(d.imu.front().t), x, P, false));
  online::ImuIn<double> first;
  first.t_us = t_us(d.imu.front().t);
  first.f_s = d.imu.front().f_s;
  first.w_s = d.imu.front().w_s;
  relative.push_imu(first);
  EXPECT_EQ(relative.phase(), online::Phase::Navigating);
  EXPECT_FALSE(relative.output().datum_valid);
  const online::Output<double>& o = nav.output();
  ASSERT_NEAR(o.t_us * 1e-6, d.truth[k].t, 1e-6);
  const double dyaw = yaw_of(o.q_nb) - yaw_of(fusion::quat_from_vec<double>(d.truth[k].q_nb));
  EXPECT_LT(std::abs(std::remainder(dyaw, 2 * M_PI)), 0.5 * M_PI / 180);
}

// The C API's engine and the float engine it wraps, configured alike for a recording: the
// same pushes go to both (push), and their outputs agree to the rounding (expect_same_output).
struct CApiAndEngine {
  explicit CApiAndEngine(const Dataset& data) : d(data) {
    engine::OnlineRunSummary sum;
    cfg = engine::online_config(data, io::default_config(), {}, sum);
    c = imunav_online_init(&storage, &cfg);
    e.configure(online::config_from_c<float>(cfg));
  }
  // The magnetometer samples and fixes up to IMU sample i, then the sample.
  void push(std::size_t i) {
    const ImuSample& s = d.imu[i];
    for (; m < d.mag.size() && d.mag[m].t <= s.t; ++m) {
      const Eigen::Vector3f v = d.mag[m].m_s.cast<float>();
      const auto t = static_cast<std::int64_t>(std::llround(d.mag[m].t * 1e6));
      imunav_online_push_mag(c, t, v.data());
      online::MagIn<float> in;
      in.t_us = t;
      in.m_s = v;
      e.push_mag(in);
    }
    for (; g < d.gnss.size() && d.gnss[g].t <= s.t; ++g) {
      imunav_online_gnss fix{};
      fix.t_us = std::llround(d.gnss[g].t * 1e6);
      fix.lat_1e7 = static_cast<std::int32_t>(std::lround(d.gnss[g].lat_deg * 1e7));
      fix.lon_1e7 = static_cast<std::int32_t>(std::lround(d.gnss[g].lon_deg * 1e7));
      fix.height_m = static_cast<float>(d.gnss[g].alt_m);
      fix.h_acc_m = static_cast<float>(d.gnss[g].h_acc_m);
      fix.v_acc_m = static_cast<float>(d.gnss[g].v_acc_m);
      for (int k = 0; k < 3; ++k) fix.v_n[k] = static_cast<float>(d.gnss[g].v_ned(k));
      fix.s_acc_m_s = static_cast<float>(d.gnss[g].s_acc_m_s);
      imunav_online_push_gnss(c, &fix);
      online::GnssIn<float> in;
      in.t_us = fix.t_us;
      in.lat_1e7 = fix.lat_1e7;
      in.lon_1e7 = fix.lon_1e7;
      in.height_m = fix.height_m;
      in.h_acc_m = fix.h_acc_m;
      in.v_acc_m = fix.v_acc_m;
      in.v_n = Eigen::Vector3f(fix.v_n[0], fix.v_n[1], fix.v_n[2]);
      in.s_acc_m_s = fix.s_acc_m_s;
      e.push_gnss(in);
    }
    const Eigen::Vector3f f = s.f_s.cast<float>(), w = s.w_s.cast<float>();
    const auto t = static_cast<std::int64_t>(std::llround(s.t * 1e6));
    imunav_online_push_imu(c, t, f.data(), w.data());
    online::ImuIn<float> in;
    in.t_us = t;
    in.f_s = f;
    in.w_s = w;
    e.push_imu(in);
  }
  // Not bit for bit: the two translation units compile the same templates with their own
  // inlining, and with GCC's default FMA contraction under -march=native a product-sum rounds
  // once or twice depending on it (built with -ffp-contract=off the two agreed bit for bit at
  // bbca132). Adding two counters to Counts made the velocities differ in their last bit; a wrong
  // conversion or a different engine would be off by far more than 1e-5 after thousands of samples.
  void expect_same_output() const {
    imunav_online_output out;
    imunav_online_get_output(c, &out);
    const online::Output<float>& o = e.output();
    EXPECT_EQ(out.phase, static_cast<int>(o.phase));
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(out.p_n[k], o.p_n(k), 1e-4f * (1.0f + std::abs(o.p_n(k))));
      EXPECT_NEAR(out.v_n[k], o.v_n(k), 1e-5f * (1.0f + std::abs(o.v_n(k))));
    }
    EXPECT_NEAR(out.q_nb[0], o.q_nb.w(), 1e-6f);
    EXPECT_NEAR(out.q_nb[3], o.q_nb.z(), 1e-6f);
  }

  const Dataset& d;
  imunav_online_config cfg{};
  imunav_online_storage storage;
  imunav_online* c = nullptr;
  online::Engine<float> e;
  std::size_t m = 0, g = 0;
};

// The C API's warm start is the float engine's seed_pose: the same pose and pushes give the
// same output; refused once the engine has started, for a NULL pose or a zero sigma.
TEST(OnlineEngine, TheCApiStartsFromAPose) {
  const Dataset& d = drive_with_mag();
  static CApiAndEngine both(d);  // static: the C API's storage is 24 KB
  ASSERT_NE(both.c, nullptr);
  const TruthSample& t0 = d.truth.front();
  imunav_online_pose pose{};
  pose.t_us = std::llround(d.imu.front().t * 1e6);
  pose.lat_1e7 = static_cast<std::int32_t>(std::lround(t0.lat_deg * 1e7));
  pose.lon_1e7 = static_cast<std::int32_t>(std::lround(t0.lon_deg * 1e7));
  pose.height_m = static_cast<float>(t0.alt_m);
  for (int i = 0; i < 4; ++i) pose.q_nb[i] = static_cast<float>(t0.q_nb(i));
  for (int i = 0; i < 3; ++i) pose.sigma_att_rad[i] = 0.01f;
  pose.sigma_v_m_s = 0.1f;
  pose.sigma_p_m = 2.0f;
  EXPECT_EQ(imunav_online_seed(both.c, nullptr), 0);
  imunav_online_pose flat = pose;
  flat.sigma_p_m = 0;
  EXPECT_EQ(imunav_online_seed(both.c, &flat), 0);
  ASSERT_EQ(imunav_online_seed(both.c, &pose), 1);
  online::Pose<float> p;
  p.t_us = pose.t_us;
  p.lat_1e7 = pose.lat_1e7;
  p.lon_1e7 = pose.lon_1e7;
  p.height_m = pose.height_m;
  p.q_nb = Eigen::Quaternionf(pose.q_nb[0], pose.q_nb[1], pose.q_nb[2], pose.q_nb[3]);
  p.sigma_att_n_rad.setConstant(0.01f);
  p.sigma_v_m_s = 0.1f;
  p.sigma_p_m = 2.0f;
  ASSERT_TRUE(both.e.seed_pose(p));
  for (std::size_t i = 0; d.imu[i].t < d.imu.front().t + 15.0; ++i) both.push(i);  // the drive holds for 20 s
  EXPECT_EQ(imunav_online_seed(both.c, &pose), 0);  // started
  EXPECT_EQ(both.e.phase(), online::Phase::Navigating);
  both.expect_same_output();
  // 15 s at rest from the true pose: the heading held (the truth still t0's).
  const double yaw = fusion::euler_from_quat<double>(both.e.output().q_nb.cast<double>()).z();
  EXPECT_LT(std::abs(std::remainder(yaw - fusion::euler_from_quat<double>(fusion::quat_from_vec<double>(t0.q_nb)).z(), 2 * M_PI)),
            0.5 * M_PI / 180);
}

// With the host's setup (`imunav online --host-setup`: latency, correlation, platform, the
// alignment's initial state) and the delayed filter's rows (--filter-rows, every measurement up
// to the row's time applied, as the host writes them) the online engine's forward run is the
// host's within 5 %. On a phone-grade highway drive whose fixes are 0.15 s late, correlated
// over seconds and 14 km from the start by its end (1.48 m against the host's 0.85 m before the
// fix velocities went in as the grid's, local_projection.hpp), and on the real RTK walk.
void expect_the_hosts_forward_run(const Dataset& d, const char* name) {
  Config c = io::default_config();
  c.smoother.enabled = false;
  std::vector<TrajectoryRow> host;
  const engine::FuseSummary hs = engine::fuse(d, c, [&](const TrajectoryRow& r) { host.push_back(r); });
  engine::OnlineRunOptions opt;
  opt.host_setup = true;
  opt.filter_rows = true;
  const OnlineRun r = run(d, opt, c);
  const engine::OnlineHostSetup& h = r.summary.host_setup;
  EXPECT_TRUE(h.used);
  EXPECT_TRUE(h.seeded);
  EXPECT_EQ(h.platform, hs.platform.mode);
  EXPECT_EQ(h.time_offset_s, hs.gnss_time_offset_s);
  // The host's setup made once: each of its warnings once.
  std::vector<std::string> w = r.summary.warnings;
  std::sort(w.begin(), w.end());
  EXPECT_EQ(std::adjacent_find(w.begin(), w.end()), w.end()) << name;
  // Every IMU sample a row, the samples left in the horizon at the end drained.
  EXPECT_EQ(r.rows.size(), host.size());
  EXPECT_NEAR(r.rows.back().t, host.back().t, 1e-6);  // the engine's microsecond clock
  const double e_host = analysis::evaluate(host, d.truth).horizontal_rms_m;
  const double e_online = analysis::evaluate(r.rows, d.truth).horizontal_rms_m;
  std::printf("%s, forward: host %.3f m, online with the host's setup %.3f m\n", name, e_host, e_online);
  EXPECT_LT(e_online, 1.05 * e_host) << name;
  EXPECT_GT(e_online, 0.95 * e_host) << name;
  // What the delayed filter did (its observer) is what the host's pass did: the GNSS updates'
  // counts and mean NIS, the IMU's gaps at the same times.
  const engine::OnlineNoteCounts& n = r.summary.notes;
  auto mean_nis = [](const engine::StreamCounts& k) { return k.fused ? k.nis_sum / double(k.fused) : 0.0; };
  std::printf("%s: gnss position %zu fused, mean NIS %.3f (host %zu, %.3f); velocity %zu, %.3f (host %zu, %.3f)\n", name,
              n.gnss_position.fused, mean_nis(n.gnss_position), hs.gnss_position.fused, mean_nis(hs.gnss_position),
              n.gnss_velocity.fused, mean_nis(n.gnss_velocity), hs.gnss_velocity.fused, mean_nis(hs.gnss_velocity));
  EXPECT_NEAR(double(n.gnss_position.fused), double(hs.gnss_position.fused), 0.01 * hs.gnss_position.fused + 2) << name;
  EXPECT_NEAR(mean_nis(n.gnss_position), mean_nis(hs.gnss_position), 0.05 * mean_nis(hs.gnss_position)) << name;
  EXPECT_NEAR(double(n.gnss_velocity.fused), double(hs.gnss_velocity.fused), 0.01 * hs.gnss_velocity.fused + 2) << name;
  EXPECT_NEAR(mean_nis(n.gnss_velocity), mean_nis(hs.gnss_velocity), 0.05 * mean_nis(hs.gnss_velocity) + 1e-9) << name;
  auto gaps = [](const std::vector<io::FuseEvent>& ev) {
    std::vector<double> t;
    for (const io::FuseEvent& e : ev)
      if (e.kind == io::EventKind::ImuGap) t.push_back(e.t);
    return t;
  };
  const std::vector<double> g_online = gaps(r.summary.events), g_host = gaps(hs.events);
  ASSERT_EQ(g_online.size(), g_host.size()) << name;
  for (std::size_t i = 0; i < g_host.size(); ++i) EXPECT_NEAR(g_online[i], g_host[i], 1e-6) << name;

  // fuse with forward_engine "online" runs the same engine from its own setup: the same rows
  // (to millimetres: fuse estimates the GNSS correlation again on fixes the latency moved,
  // host_start does not), in the host's frame and terms.
  c.forward_engine = "online";
  std::vector<TrajectoryRow> fo;
  const engine::FuseSummary fs = engine::fuse(d, c, [&](const TrajectoryRow& row) { fo.push_back(row); });
  ASSERT_EQ(fo.size(), host.size()) << name;
  EXPECT_EQ(fo.front().t, host.front().t) << name;  // the recording's times
  EXPECT_EQ(fo.back().t, host.back().t) << name;
  EXPECT_LT((fo.back().p_ned - r.rows.back().p_ned).norm(), 0.02) << name;
  EXPECT_LT((fo.front().p_ned - host.front().p_ned).norm(), 0.02) << name;  // n, e, d from the host's reference
  EXPECT_EQ(fs.output_rows, fo.size());
  // Every update recorded once, every fix accounted for.
  std::size_t updates = 0;
  for (const engine::StreamCounts* k : {&fs.gnss_position, &fs.gnss_velocity, &fs.mag, &fs.zupt, &fs.zaru, &fs.nhc, &fs.steps})
    updates += k->fused + k->gated;
  EXPECT_EQ(fs.innovations.size(), updates) << name;
  const engine::StreamCounts& g = fs.gnss_position;
  EXPECT_EQ(g.fused + g.gated + g.failed + g.outside_imu + g.below_min_fix + g.disabled + g.before_alignment, g.input)
      << name;
  EXPECT_EQ(fs.gnss_position.fused, n.gnss_position.fused) << name;
  EXPECT_EQ(fs.imu.used, d.imu.size()) << name;
  EXPECT_EQ(fs.imu.gaps, hs.imu.gaps) << name;
  EXPECT_EQ(fs.verdict.status, hs.verdict.status) << name;
}

TEST(OnlineEngine, WithTheHostsSetupTheForwardRunIsTheHosts) {
  const Dataset d = sim::simulate(sim::load_scenario(kScenarios + "phone-highway.json"), 1);
  expect_the_hosts_forward_run(d, "phone-highway seed 1");
}

// A walk with 151 s indoors on the walking aid: the online ZUPT took still windows only while
// the specific force stayed at the still period's start (the anchor the host applies with the
// vehicle aid and while GNSS aids, not walking: a hand-held device sways at rest), and was 12 %
// worse than the host (160 ZUPTs against the host's 360).
TEST(OnlineEngine, WithTheHostsSetupTheWalkIndoorsIsTheHosts) {
  const Dataset d = sim::simulate(sim::load_scenario(kScenarios + "walk-indoors.json"), 1);
  expect_the_hosts_forward_run(d, "walk-indoors seed 1");
}

TEST(OnlineEngine, WithTheHostsSetupTheRealWalkIsTheHosts) {
  Dataset d = io::read_dataset(std::string(IMUNAV_SOURCE_DIR) + "/examples/rtk-walk");
  d.info.start_utc.clear();  // a setup warning (the field's date guessed), which must come once
  expect_the_hosts_forward_run(d, "rtk-walk");
}

// What the Cortex-M4 runs (float) stays within the replay target of the host's double run.
TEST(OnlineEngine, FloatFollowsDouble) {
  engine::OnlineRunOptions f;
  f.single_precision = true;
  const OnlineRun d = run(drive()), s = run(drive(), f);
  ASSERT_EQ(d.rows.size(), s.rows.size());
  double max_h = 0, max_yaw = 0;
  for (std::size_t i = 0; i < d.rows.size(); ++i) {
    max_h = std::max(max_h, (d.rows[i].p_ned - s.rows[i].p_ned).head<2>().norm());
    double dy = std::abs(d.rows[i].rpy_deg.z() - s.rows[i].rpy_deg.z());
    max_yaw = std::max(max_yaw, std::min(dy, 360 - dy));
  }
  std::printf("float vs double: max horizontal %.4f m, max yaw %.4f deg\n", max_h, max_yaw);
  EXPECT_LT(max_h, 0.05);
  EXPECT_LT(max_yaw, 0.1);
}

// With the magnetometer and the field of the WMM at the site the heading is there right after
// leveling, before the car moves.
TEST(OnlineEngine, MagnetometerHeadingRightAfterLeveling) {
  Config c = io::default_config();
  c.init.heading_source = "mag";
  const OnlineRun r = run(drive_with_mag(), {}, c);
  ASSERT_TRUE(std::isfinite(r.summary.first_navigating_t));
  EXPECT_LT(r.summary.first_navigating_t - drive_with_mag().imu.front().t, 1.5);
  EXPECT_GT(r.summary.counts.mag.fused, r.summary.counts.mag.received * 9 / 10);
  // The heading when the car is still parked (truth at 15 s; it sets off at 20 s).
  const TruthSample* truth = nullptr;
  for (const auto& t : drive_with_mag().truth)
    if (t.t >= drive_with_mag().imu.front().t + 15.0) {
      truth = &t;
      break;
    }
  ASSERT_NE(truth, nullptr);
  const TrajectoryRow* row = nullptr;
  for (const auto& x : r.rows)
    if (x.t >= truth->t) {
      row = &x;
      break;
    }
  ASSERT_NE(row, nullptr);
  const Eigen::Quaterniond qt(truth->q_nb(0), truth->q_nb(1), truth->q_nb(2), truth->q_nb(3));
  const Eigen::Quaterniond qe(row->q_nb(0), row->q_nb(1), row->q_nb(2), row->q_nb(3));
  const double err_deg = qt.angularDistance(qe) * 180 / M_PI;
  EXPECT_LT(err_deg, 3.0);
  EXPECT_LT(err_deg, 3 * row->sigma_rpy_deg.z() + 0.5);
}

// A walk into a building (151 s without GNSS): with the walking aid the step updates carry the
// track through the outage; without it the IMU alone drifts away.
TEST(OnlineEngine, WalkingAidBridgesALongOutageIndoors) {
  const Dataset d = sim::simulate(sim::load_scenario(kScenarios + "walk-indoors.json"), 1);
  Config c = io::default_config();
  const OnlineRun plain = run(d, {}, c);
  c.walking.enabled = true;
  const OnlineRun walk = run(d, {}, c);
  const analysis::ErrorStats e_plain = analysis::evaluate(plain.rows, d.truth);
  const analysis::ErrorStats e_walk = analysis::evaluate(walk.rows, d.truth);
  std::printf("walk-indoors: horizontal RMS %.2f m with the walking aid (%u of %u steps fused), %.1f m without\n",
              e_walk.horizontal_rms_m, walk.summary.counts.steps_fused, walk.summary.counts.steps, e_plain.horizontal_rms_m);
  EXPECT_GT(walk.summary.counts.steps_fused, 100u);
  EXPECT_LT(walk.summary.counts.steps_fused, walk.summary.counts.steps);  // not while fixes come
  EXPECT_LT(e_walk.horizontal_rms_m, 6.0);  // host forward with the detected aid: 2.4 m
  EXPECT_GT(e_plain.horizontal_rms_m, 5 * e_walk.horizontal_rms_m);
}

// The magnetometer is judged against the model's field once its bias state has learnt the hard
// iron: a 30 uT hard iron is learnt and the drive comes out as with a calibrated one; the
// logger's indoor walk, whose field is 18 % above the model's and varies by 16 %, is mostly
// suspended.
TEST(OnlineEngine, JudgesTheMagnetometerBeforeTrustingIt) {
  const OnlineRun good = run(drive_with_mag());
  Dataset iron = drive_with_mag();
  for (auto& m : iron.mag) m.m_s += Eigen::Vector3d(30, -10, 20);
  const OnlineRun r = run(iron);
  EXPECT_EQ(good.summary.counts.mag_suspended, 0u);
  EXPECT_GT(good.summary.counts.mag.fused, good.summary.counts.mag.received * 9 / 10);
  EXPECT_LT(r.summary.counts.mag_suspended, r.summary.counts.mag.received / 20);
  const double e_good = analysis::evaluate(good.rows, iron.truth).horizontal_rms_m;
  const double e_iron = analysis::evaluate(r.rows, iron.truth).horizontal_rms_m;
  EXPECT_LT(e_iron, 1.05 * e_good);
  const Dataset indoor =
      engine::read_recording(std::string(IMUNAV_SOURCE_DIR) + "/examples/logger/IMUDATA-chuzePoByte.BIN");
  const OnlineRun in = run(indoor);
  std::printf("30 uT hard iron: %u of %u samples suspended, %.3f m (calibrated %.3f m); logger indoor walk: %u of %u "
              "suspended\n",
              r.summary.counts.mag_suspended, r.summary.counts.mag.received, e_iron, e_good,
              in.summary.counts.mag_suspended, in.summary.counts.mag.received);
  EXPECT_GT(in.summary.counts.mag_suspended, in.summary.counts.mag.received / 2);
}

// Samples the engine cannot use are refused or counted as late, never silently taken.
TEST(OnlineEngine, RefusesBadSamplesAndCountsLateOnes) {
  online::Config<double> cfg;
  cfg.imu_rate_hz = 100;
  cfg.horizon_s = 0.05;
  online::Engine<double> nav(cfg);
  online::ImuIn<double> s;
  s.f_s = Eigen::Vector3d(0, 0, -9.81);
  for (int k = 0; k < 300; ++k) {
    s.t_us = 10000 * k;
    ASSERT_EQ(nav.push_imu(s), online::PushStatus::Queued);
  }
  EXPECT_EQ(nav.push_imu(s), online::PushStatus::Refused);  // the same time again
  s.t_us += 10000;
  s.w_s.x() = NAN;
  EXPECT_EQ(nav.push_imu(s), online::PushStatus::Refused);
  online::GnssIn<double> g;
  g.t_us = 1000000;  // long before the filter's time (about 2.95 s)
  EXPECT_EQ(nav.push_gnss(g), online::PushStatus::Late);
  online::MagIn<double> m;
  m.t_us = nav.filter_time_us() + 20000;
  m.m_s = Eigen::Vector3d(20, 0, 40);
  EXPECT_EQ(nav.push_mag(m), online::PushStatus::Queued);
  const online::Counts& c = nav.counts();
  EXPECT_EQ(c.imu.refused, 2u);
  EXPECT_EQ(c.gnss_position.late, 1u);
  EXPECT_EQ(c.imu_processed, 295u);  // all but the horizon's 5 samples
  EXPECT_EQ(nav.phase(), online::Phase::Heading);  // leveled, waiting for the magnetometer sample's time
}

// Gravity: Config::gravity_m_s2 until a fix sets the datum, then normal gravity there (at 48 deg
// N, 500 m: 9.80737 m/s^2, Somigliana with the free-air gradient); restart() forgets the datum
// and with it that gravity.
TEST(OnlineEngine, GravityIsTheConfiguredOneUntilAFixGivesTheDatum) {
  online::Config<double> cfg;
  cfg.imu_rate_hz = 100;
  cfg.horizon_s = 0.05;
  cfg.gravity_m_s2 = 9.79;
  online::Engine<double> nav(cfg);
  auto g_down = [&] { return nav.filter().params().gravity.g0_n.z(); };
  EXPECT_DOUBLE_EQ(g_down(), 9.79);
  online::ImuIn<double> s;
  s.f_s = Eigen::Vector3d(0, 0, -9.80737);
  online::GnssIn<double> fix;
  fix.lat_1e7 = 480000000;
  fix.lon_1e7 = 110000000;
  fix.height_m = 500;
  fix.h_acc_m = 2;
  fix.v_acc_m = 3;
  for (int k = 0; k < 300; ++k) {
    s.t_us = 10000 * k;
    if (k % 100 == 50) {
      fix.t_us = s.t_us;
      nav.push_gnss(fix);
    }
    ASSERT_EQ(nav.push_imu(s), online::PushStatus::Queued);
  }
  ASSERT_TRUE(nav.projection().valid());
  EXPECT_NEAR(g_down(), 9.80737, 1e-5);
  nav.restart();
  EXPECT_FALSE(nav.projection().valid());
  EXPECT_DOUBLE_EQ(g_down(), 9.79);
}

// The C API is the float engine: the same pushes give the same output (to the rounding of FMA
// contraction) and counts.
TEST(OnlineEngine, CApiIsTheFloatEngine) {
  static CApiAndEngine both(drive_with_mag());
  ASSERT_NE(both.c, nullptr);
  for (std::size_t i = 0; i < 6000; ++i) both.push(i);
  EXPECT_EQ(both.e.phase(), online::Phase::Navigating);
  both.expect_same_output();
  const online::Counts& e = both.e.counts();
  imunav_online_counts k;
  std::memset(&k, 0xFF, sizeof k);  // a field the C API leaves unwritten differs from the engine's
  imunav_online_get_counts(both.c, &k);
  EXPECT_EQ(k.mag.fused, e.mag.fused);
  EXPECT_GT(k.mag.fused, 0u);
  EXPECT_EQ(k.gnss_position.fused, e.gnss_position.fused);
  EXPECT_EQ(k.motion_leveled, e.motion_leveled);
  EXPECT_EQ(k.motion_leveled_heading, e.motion_leveled_heading);
}

}  // namespace

// The scale-factor states (fusion::ScaleFactors) in the online engine: the 10-minute drive with
// four outages (15-60 s) on a consumer IMU whose gyro and accelerometer scales are off by up to
// 1 % (the MPU-6050 preset: gyro 0.8 / -0.6 / 1.0 %, accelerometer 0.5 / -0.4 / 0.7 %), with the
// vehicle aid. Measured: horizontal RMS 6.02 m with the 22 states, 2.20 m with the 27; the
// motorway's 60 s outage 2.8 -> 1.0 % of its distance (docs/validation.md).
TEST(OnlineEngine, ScaleFactorStatesLearnAConsumerImusScaleErrors) {
  const Dataset d = sim::simulate(imunav::test::consumer_drive({{"preset", "mpu6050"}, {"rate_hz", 200}}), 1);
  Config c = io::default_config();
  c.vehicle.enabled = true;
  engine::OnlineRunOptions opt;
  const OnlineRun plain = run(d, opt, c);
  opt.scale_factor_states = true;
  const OnlineRun scaled = run(d, opt, c);
  const analysis::ErrorStats e22 = analysis::evaluate(plain.rows, d.truth);
  const analysis::ErrorStats e27 = analysis::evaluate(scaled.rows, d.truth);
  const Eigen::Vector3d k = scaled.summary.scale_factors.gyro, s = scaled.summary.scale_factors.gyro_sigma;
  std::printf("online engine, MPU-6050 drive, vehicle: horizontal RMS %.3f m (22 states) vs %.3f m (27); gyro scale "
              "%.2f %.2f %.2f %% +- %.2f %.2f %.2f\n",
              e22.horizontal_rms_m, e27.horizontal_rms_m, 100 * k.x(), 100 * k.y(), 100 * k.z(), 100 * s.x(),
              100 * s.y(), 100 * s.z());
  EXPECT_LT(e27.horizontal_rms_m, 0.6 * e22.horizontal_rms_m);
  // The yaw axis turns most: its scale is the one the drive tells (truth 1 %); the estimates
  // stay within 3 sigma of the truth on every axis, and their sigmas are the model's (<= prior).
  const Eigen::Vector3d truth(0.008, -0.006, 0.010);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(k(i) - truth(i)), 3 * s(i)) << "axis " << i;
    EXPECT_LE(s(i), 0.0100001);
  }
  EXPECT_LT(s.z(), 0.9 * 0.01);  // learnt something about the yaw axis
}
