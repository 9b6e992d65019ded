/* The replay stream: a recording as the online engine's C API receives it, for running it on
 * a target and comparing with the host (bench/mcu/run.sh --replay; written by
 * engine::run_online, engine/online_run.hpp).
 *
 * Little-endian, no padding ambiguity (every field is naturally aligned on both the host and
 * the Cortex-M4 EABI):
 *   imunav_replay_header                 magic, version, record count, the engine's configuration
 *   imunav_replay_record x records       in arrival order: push IMU / magnetometer / GNSS, and
 *                                        EXPECT: the host's float output after the IMU push
 *                                        just before it (position NED, q_nb) */
#ifndef IMUNAV_REPLAY_STREAM_H
#define IMUNAV_REPLAY_STREAM_H

#include <stdint.h>

#include "imunav/online/imunav_online.h"

#ifdef __cplusplus
extern "C" {
#endif

#define IMUNAV_REPLAY_MAGIC 0x524e4d49u /* "IMNR" */
#define IMUNAV_REPLAY_VERSION 2u

enum { IMUNAV_REPLAY_IMU = 1, IMUNAV_REPLAY_MAG = 2, IMUNAV_REPLAY_GNSS = 3, IMUNAV_REPLAY_EXPECT = 4 };

typedef struct {
  uint32_t magic, version;
  uint32_t records;
  uint32_t imu_records;     /* of which IMU pushes */
  int64_t first_t_us, last_t_us;  /* span of the IMU samples */
  imunav_online_config config;
} imunav_replay_header;

typedef struct {
  uint32_t type;            /* IMUNAV_REPLAY_* */
  uint32_t reserved;
  int64_t t_us;             /* the sample's time (EXPECT: of the IMU sample) */
  union {
    struct { float f_s[3], w_s[3]; } imu;
    struct { float m_s[3]; } mag;
    imunav_online_gnss gnss;
    struct { float p_n[3], q_nb[4]; } expect;
  } u;
} imunav_replay_record;

#ifdef __cplusplus
}
#endif
#endif
