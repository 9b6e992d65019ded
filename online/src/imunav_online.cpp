// The C API (imunav_online.h) over online::Engine<float>: conversions only.
#include "imunav/online/imunav_online.h"

#include <new>

#include "imunav/online/c_config.hpp"

namespace {

using Engine = imunav::online::Engine<float>;
using Vec3 = imunav::fusion::Vec3<float>;

static_assert(sizeof(Engine) <= IMUNAV_ONLINE_STORAGE_BYTES, "IMUNAV_ONLINE_STORAGE_BYTES is too small for the engine");
static_assert(alignof(Engine) <= alignof(imunav_online_storage), "imunav_online_storage is not aligned enough");

using imunav::online::c_config_detail::put;
Vec3 vec(const float* v) { return imunav::online::c_config_detail::vec<float>(v); }

Engine* engine(imunav_online* nav) { return reinterpret_cast<Engine*>(nav); }
const Engine* engine(const imunav_online* nav) { return reinterpret_cast<const Engine*>(nav); }

void put(const imunav::online::SensorCounts& s, imunav_online_sensor_counts& c) {
  c.received = s.received;
  c.fused = s.fused;
  c.gated = s.gated;
  c.late = s.late;
  c.dropped = s.dropped;
  c.refused = s.refused;
}

}  // namespace

extern "C" {

void imunav_online_default_config(imunav_online_config* c) {
  if (c) *c = imunav::online::default_c_config();
}

imunav_online* imunav_online_init(imunav_online_storage* storage, const imunav_online_config* cfg) {
  if (!storage || !cfg) return nullptr;
  return reinterpret_cast<imunav_online*>(new (storage->bytes) Engine(imunav::online::config_from_c<float>(*cfg)));
}

int imunav_online_seed(imunav_online* nav, const imunav_online_pose* p) {
  if (!nav || !p) return 0;
  imunav::online::Pose<float> s;
  s.t_us = p->t_us;
  s.lat_1e7 = p->lat_1e7;
  s.lon_1e7 = p->lon_1e7;
  s.height_m = p->height_m;
  s.q_nb = imunav::fusion::Quat<float>(p->q_nb[0], p->q_nb[1], p->q_nb[2], p->q_nb[3]);
  s.v_n = vec(p->v_n);
  s.gyro_bias_rad_s = vec(p->gyro_bias_rad_s);
  s.sigma_att_n_rad = vec(p->sigma_att_rad);
  s.sigma_v_m_s = p->sigma_v_m_s;
  s.sigma_p_m = p->sigma_p_m;
  if (!s.q_nb.coeffs().allFinite() || !(s.q_nb.norm() > 0.5f)) return 0;
  return engine(nav)->seed_pose(s) ? 1 : 0;
}

int imunav_online_push_imu(imunav_online* nav, int64_t t_us, const float f_s[3], const float w_s[3]) {
  imunav::online::ImuIn<float> s;
  s.t_us = t_us;
  s.f_s = vec(f_s);
  s.w_s = vec(w_s);
  return static_cast<int>(engine(nav)->push_imu(s));
}

int imunav_online_push_mag(imunav_online* nav, int64_t t_us, const float m_s[3]) {
  imunav::online::MagIn<float> s;
  s.t_us = t_us;
  s.m_s = vec(m_s);
  return static_cast<int>(engine(nav)->push_mag(s));
}

int imunav_online_push_gnss(imunav_online* nav, const imunav_online_gnss* fix) {
  imunav::online::GnssIn<float> g;
  g.t_us = fix->t_us;
  g.lat_1e7 = fix->lat_1e7;
  g.lon_1e7 = fix->lon_1e7;
  g.height_m = fix->height_m;
  g.h_acc_m = fix->h_acc_m;
  g.v_acc_m = fix->v_acc_m;
  g.v_n = vec(fix->v_n);
  g.s_acc_m_s = fix->s_acc_m_s;
  return static_cast<int>(engine(nav)->push_gnss(g));
}

void imunav_online_get_output(const imunav_online* nav, imunav_online_output* out) {
  const imunav::online::Output<float>& o = engine(nav)->output();
  out->t_us = o.t_us;
  out->phase = static_cast<int32_t>(o.phase);
  out->datum_valid = o.datum_valid;
  put(o.p_n, out->p_n);
  put(o.v_n, out->v_n);
  out->q_nb[0] = o.q_nb.w();
  out->q_nb[1] = o.q_nb.x();
  out->q_nb[2] = o.q_nb.y();
  out->q_nb[3] = o.q_nb.z();
  out->lat_1e7 = o.lat_1e7;
  out->lon_1e7 = o.lon_1e7;
  out->height_m = o.height_m;
  put(o.sigma_p_n, out->sigma_p_n);
  put(o.sigma_v_n, out->sigma_v_n);
  put(o.sigma_att_n, out->sigma_att_n);
}

void imunav_online_get_counts(const imunav_online* nav, imunav_online_counts* c) {
  const imunav::online::Counts& k = engine(nav)->counts();
  put(k.imu, c->imu);
  put(k.mag, c->mag);
  put(k.gnss_position, c->gnss_position);
  put(k.gnss_velocity, c->gnss_velocity);
  c->imu_processed = k.imu_processed;
  c->imu_gaps = k.imu_gaps;
  c->alignment_only = k.alignment_only;
  c->while_leveling = k.while_leveling;
  c->pending_mag = static_cast<uint32_t>(engine(nav)->pending_mag());
  c->pending_gnss = static_cast<uint32_t>(engine(nav)->pending_gnss());
  c->zupt = k.zupt;
  c->zupt_gated = k.zupt_gated;
  c->zaru = k.zaru;
  c->mag_suspended = k.mag_suspended;
  c->vehicle = k.vehicle;
  c->steps = k.steps;
  c->steps_fused = k.steps_fused;
  c->position_resets = k.position_resets;
  c->covariance_repairs = k.covariance_repairs;
  c->motion_leveled = k.motion_leveled;
  c->motion_leveled_heading = k.motion_leveled_heading;
}

}  // extern "C"
