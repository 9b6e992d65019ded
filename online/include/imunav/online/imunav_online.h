/* imunav online engine: the C API for firmware (one header; the engine is online/engine.hpp in
 * float). No heap: the caller gives the storage, e.g.
 *
 *   static imunav_online_storage storage;
 *   imunav_online_config cfg;
 *   imunav_online_default_config(&cfg);
 *   cfg.imu_rate_hz = 400.0f;
 *   imunav_online* nav = imunav_online_init(&storage, &cfg);
 *   ... in the IMU interrupt or task:  imunav_online_push_imu(nav, t_us, f, w);
 *   ... magnetometer / GNSS:           imunav_online_push_mag(nav, t_us, m); push_gnss(nav, &fix);
 *   imunav_online_output out; imunav_online_get_output(nav, &out);
 *
 * Times are microseconds on one clock for every sensor; a GNSS fix carries the time it was
 * measured, not of its arrival, and may arrive up to horizon_s late. Vectors are in the sensor
 * axes given by R_bs (IMU) and R_bs_mag (magnetometer), rotated to the FRD body; navigation
 * frame NED; specific force m/s^2, rate rad/s, field uT; quaternions w, x, y, z, body to nav.
 * No function is re-entrant for the same engine: call them from one context (or lock). */
#ifndef IMUNAV_ONLINE_H
#define IMUNAV_ONLINE_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Storage for one engine (checked against the engine's size when the library is built). */
#define IMUNAV_ONLINE_STORAGE_BYTES 24576u
#if defined(__GNUC__) || defined(__clang__)
#define IMUNAV_ONLINE_ALIGNED __attribute__((aligned(32))) /* Eigen's widest packet on a host */
#else
#define IMUNAV_ONLINE_ALIGNED
#endif
typedef union IMUNAV_ONLINE_ALIGNED {
  uint8_t bytes[IMUNAV_ONLINE_STORAGE_BYTES];
  uint64_t align_;
  double align_double_;
} imunav_online_storage;
typedef struct imunav_online imunav_online;

enum { IMUNAV_HEADING_AUTO = 0, IMUNAV_HEADING_MAG = 1, IMUNAV_HEADING_GNSS = 2 };
enum { IMUNAV_PHASE_LEVELING = 0, IMUNAV_PHASE_HEADING = 1, IMUNAV_PHASE_NAVIGATING = 2 };
/* What became of a pushed sample. */
enum { IMUNAV_PUSH_QUEUED = 0, IMUNAV_PUSH_LATE = 1, IMUNAV_PUSH_REFUSED = 2, IMUNAV_PUSH_DROPPED = 3 };

typedef struct {
  float imu_rate_hz;        /* nominal IMU rate of the process noises */
  /* insfilterMARG process noises, per IMU sample at imu_rate_hz (configs/README.md), x y z */
  float gyroscope_noise[3], accelerometer_noise[3], gyroscope_bias_noise[3], accelerometer_bias_noise[3];
  float geomagnetic_vector_noise[3], magnetometer_bias_noise[3];
  float R_bs[9];            /* IMU sensor -> body, row major */
  float R_bs_mag[9];        /* magnetometer sensor -> body, row major */
  float lever_arm_b[3];     /* GNSS antenna in the body, m */
  float horizon_s;          /* delayed fusion horizon */
  float level_window_s;     /* leveling window at the start */
  int32_t heading_source;   /* IMUNAV_HEADING_* */
  float field_n_uT[3];      /* geomagnetic field at the site, NED (e.g. WMM); zeros: unknown */
  int32_t use_gnss_velocity, use_mag, zupt, vehicle, walking;  /* 0 / 1 */
  float default_h_acc_m, default_v_acc_m, default_s_acc_m_s;
  float position_noise_scale, velocity_noise_scale;
  float mag_noise_uT;
  float C_vb[9];            /* IMU body -> vehicle (forward, right, down), row major: the vehicle aid's mounting */
} imunav_online_config;

typedef struct {
  int64_t t_us;             /* when the fix was measured */
  int32_t lat_1e7, lon_1e7; /* WGS84, 1e-7 deg (UBX NAV-PVT lat, lon) */
  float height_m;           /* above the ellipsoid */
  float h_acc_m, v_acc_m;   /* 1-sigma; <= 0: the configured defaults */
  float v_n[3];             /* NED m/s; NaN north/east: no velocity; NaN down: horizontal only */
  float s_acc_m_s;          /* 1-sigma; <= 0: the configured default */
} imunav_online_gnss;

typedef struct {
  int64_t t_us;             /* the newest IMU sample */
  int32_t phase;            /* IMUNAV_PHASE_* */
  int32_t datum_valid;      /* a fix set the datum: lat/lon/height are meaningful */
  float p_n[3], v_n[3], q_nb[4];
  int32_t lat_1e7, lon_1e7;
  float height_m;
  float sigma_p_n[3], sigma_v_n[3], sigma_att_n[3];  /* 1-sigma; attitude about N, E, D, rad */
} imunav_online_output;

typedef struct {
  uint32_t received, fused, gated, late, dropped, refused;
} imunav_online_sensor_counts;
typedef struct {
  imunav_online_sensor_counts imu, mag, gnss_position, gnss_velocity;
  uint32_t imu_processed, alignment_only, while_leveling, zupt, zupt_gated, zaru, mag_suspended, vehicle, steps, steps_fused,
      position_resets, covariance_repairs;
  uint32_t pending_mag, pending_gnss; /* queued for times the filter has not reached yet */
  /* The attitude replaced by the fit of the first fixes' velocities (a start in motion): roll and
     pitch, and with them the yaw; 0 or 1 each. */
  uint32_t motion_leveled, motion_leveled_heading;
  uint32_t imu_gaps; /* IMU intervals longer than 1.5 nominal intervals */
} imunav_online_counts;

/* A warm start (online::Engine::seed_pose): the pose at the first IMU sample is known (stored at
   the last shutdown, given by another system), so leveling and the heading search are skipped.
   The gyro bias as given (0 when not known), the other sensor errors' priors as after leveling,
   the field the configured field_n_uT (else set by the first magnetometer sample). */
typedef struct {
  int64_t t_us;              /* the time of the first IMU sample that will be pushed */
  int32_t lat_1e7, lon_1e7;  /* the body's position, WGS84 */
  float height_m;            /* above the ellipsoid */
  float q_nb[4];             /* body -> NED, scalar first */
  float v_n[3];              /* NED, m/s */
  float gyro_bias_rad_s[3];  /* body axes */
  float sigma_att_rad[3];    /* 1-sigma about north, east, down */
  float sigma_v_m_s, sigma_p_m;
} imunav_online_pose;

void imunav_online_default_config(imunav_online_config* cfg);
/* NULL when storage or cfg is NULL. */
imunav_online* imunav_online_init(imunav_online_storage* storage, const imunav_online_config* cfg);
/* Before any push: 1 when the engine starts from the pose, 0 when refused (after a push, a
   non-finite value, NULL). */
int imunav_online_seed(imunav_online* nav, const imunav_online_pose* pose);
int imunav_online_push_imu(imunav_online* nav, int64_t t_us, const float f_s[3], const float w_s[3]);
int imunav_online_push_mag(imunav_online* nav, int64_t t_us, const float m_s[3]);
int imunav_online_push_gnss(imunav_online* nav, const imunav_online_gnss* fix);
void imunav_online_get_output(const imunav_online* nav, imunav_online_output* out);
void imunav_online_get_counts(const imunav_online* nav, imunav_online_counts* counts);

#ifdef __cplusplus
}
#endif
#endif
