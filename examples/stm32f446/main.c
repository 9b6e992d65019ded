/* IMUnav logger firmware example (STM32F446): the sensors feed the online navigation engine
 * through its C API (online/include/imunav/online/imunav_online.h) and the main loop reads
 * its output.
 *
 *   EXTI0 (ADIS16505 DR, 400 Hz)  -> time stamp, SPI read (stub), on_imu_sample() -> push_imu
 *   EXTI1 (LSM303AGR DRDY, 100 Hz) -> time stamp; main loop: I2C read (stub), on_mag_sample()
 *   USART1 (NEO-M8U UBX)          -> byte ring; main loop: NAV-PVT parse, on_gnss_fix()
 *   EXTI4 (NEO-M8U TIMEPULSE)      -> time stamp of the GPS second, maps iTOW to the clock
 *   main loop, 10 Hz              -> imunav_online_get_output() -> log (stub)
 *
 * One microsecond clock (TIM2, board.c) stamps every sensor; each sample carries the time it
 * was measured, not the time it was read or parsed. */
#include <string.h>

#include "board.h"
#include "gnss.h"
#include "imunav/online/imunav_online.h"
#include "sensors.h"

#define LOG_PERIOD_US 100000 /* 10 Hz */

/* The engine's whole state: no heap anywhere in the firmware (syscalls.c traps it). */
static imunav_online_storage storage;

/* The latest logged output and counters: a debugger's watch shows the navigation live. */
imunav_online_output g_nav_output;
imunav_online_counts g_nav_counts;

static void configure(imunav_online_config* cfg) {
  /* The engine's defaults (process noises: those of configs/default.json), then the logger's. */
  imunav_online_default_config(cfg);
  cfg->imu_rate_hz = 400.0f; /* the ADIS16505's output rate (DEC_RATE 4) */

  /* Sensor axes -> FRD body (row major). Identity: the ADIS16505's x, y, z are taken as the
   * body's forward, right, down. The LSM303AGR's axes are its own: if they are not those of the
   * ADIS on the board, put the rotation here (check: turn the board about each axis and see
   * which magnetometer axis changes like the gyroscope's). */
  static const float identity[9] = {1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f};
  memcpy(cfg->R_bs, identity, sizeof identity);
  memcpy(cfg->R_bs_mag, identity, sizeof identity);

  /* Heading: from the magnetometer when no fix comes while leveling, otherwise from the
   * in-motion GNSS alignment. */
  cfg->heading_source = IMUNAV_HEADING_AUTO;

  /* The geomagnetic field at the site, NED, uT. Zero: unknown (the engine estimates it, and
   * a magnetometer heading then has no declination). To fill it: the WMM at the site's latitude,
   * longitude, height and date, e.g. `imunav online RECORDING --out DIR` on a log recorded there
   * writes it as field_n_ut in DIR/summary.json (WMM2025 at the first fix), or GeographicLib's
   * MagneticField tool (north, east, down in nT: divide by 1000). */
  cfg->field_n_uT[0] = 0.0f;
  cfg->field_n_uT[1] = 0.0f;
  cfg->field_n_uT[2] = 0.0f;

  /* The walking aid (a forward speed per detected step, fused only in GNSS outages) stays off
   * as by default; cfg->walking = 1 for the logger carried on foot. In a car: cfg->vehicle = 1,
   * and C_vb (body -> vehicle, row major; identity by default) the board's mounting if its x
   * axis is not the car's forward axis (imunav fuse on a drive recorded with it estimates one:
   * platform.mount.rpy_deg in summary.json, C_vb = Rz(yaw) Ry(pitch) Rx(roll)). */

  /* The fix arrives after its epoch: horizon_s (default 0.25 s) must exceed that delay, or the
   * fix is counted late and not used (g_nav_counts.gnss_position.late). */
}

/* A NAV-PVT from the receiver: 3D fixes only (fixType 3, or 4 = GNSS with the receiver's own
 * dead reckoning) within the receiver's accuracy masks (gnssFixOK). */
static void handle_nav_pvt(const ubx_nav_pvt* p) {
  const int64_t parsed_us = time_us();
  if ((p->fix_type != 3u && p->fix_type != 4u) || !(p->flags & 0x01u)) return;
  on_gnss_fix(gnss_fix_time_us(p->itow_ms, parsed_us), p->lat_1e7, p->lon_1e7, p->height_mm, p->h_acc_mm, p->v_acc_mm,
              p->vel_n_mm_s, p->vel_e_mm_s, p->vel_d_mm_s, p->s_acc_mm_s);
}

/* STUB. Would append a record to the logger's storage (SD card) or send it over a telemetry
 * UART: t_us, phase (leveling, heading, navigating), and once datum_valid lat/lon (1e-7 deg) and
 * height (m); p_n, v_n (NED, m, m/s from the datum), q_nb (body to NED) and their 1-sigma. */
static void log_output(const imunav_online_output* out, const imunav_online_counts* counts) {
  g_nav_output = *out;
  g_nav_counts = *counts;
}

int main(void) {
  board_init_clocks();

  imunav_online_config cfg;
  configure(&cfg);
  imunav_online* nav = imunav_online_init(&storage, &cfg);
  sensors_init(nav);

  static ubx_parser ubx;
  ubx_init(&ubx);

  board_init_peripherals(); /* the sensor interrupts start here */

  int64_t next_log_us = 0;
  for (;;) {
    uint8_t byte;
    ubx_nav_pvt pvt;
    while (board_uart_getc(&byte))
      if (ubx_feed(&ubx, byte, &pvt)) handle_nav_pvt(&pvt);

    int64_t t_mag;
    if (board_take_mag_ready(&t_mag)) mag_read(t_mag);

    const int64_t now = time_us();
    if (now >= next_log_us) {
      next_log_us = now + LOG_PERIOD_US;
      imunav_online_output out;
      imunav_online_counts counts;
      sensors_get_output(&out, &counts);
      log_output(&out, &counts);
    }

    /* Sleep until the next interrupt: at the latest the next IMU sample, 2.5 ms away. */
    board_wait_for_interrupt();
  }
}
