/* Sensor callbacks (sensors.h) and the stubs that stand in for the sensor drivers.
 *
 * Every engine call is made under nav_lock() (board.h): the IMU callback runs in the IMU
 * interrupt, the others in the main loop, and the C API must not be entered twice at once. */
#include "sensors.h"

#include <stdbool.h>

#include "board.h"

/* ADIS16505-2 scale factors (data sheet): accelerometer 0.25 mg per LSB of the 16-bit OUT
 * register (+-8 g), gyroscope 1/40 deg/s per LSB (+-500 deg/s); the 32-bit burst value is
 * OUT << 16 | LOW, i.e. 65536 counts per 16-bit LSB. Check them against your data sheet's
 * revision and model (-1, -2, -3 differ in the gyroscope). */
#define ADIS_ACCEL_M_S2_PER_COUNT (0.25e-3f * 9.80665f / 65536.0f)
#define ADIS_GYRO_RAD_S_PER_COUNT ((1.0f / 40.0f) * (3.14159265f / 180.0f) / 65536.0f)
/* LSM303AGR magnetometer: 1.5 mgauss per LSB = 0.15 uT (data sheet). */
#define LSM303AGR_UT_PER_COUNT 0.15f

static imunav_online* s_nav;

void sensors_init(imunav_online* nav) { s_nav = nav; }

/* ---- driver stubs ------------------------------------------------------------------------ */
/* STUB. Would read one ADIS16505-2 sample over SPI1 (CS low, the burst-read command 0x6800, then
 * DIAG_STAT, the six 32-bit values, the temperature, the data counter and the checksum; CS high)
 * and return false on a DIAG_STAT error or a wrong checksum. Set up once before (not shown):
 * DEC_RATE = 4 (2000 SPS internal / 5 = 400 Hz), MSC_CTRL for 32-bit burst output and the DR
 * polarity (active high here), SPI1 mode 3 within the burst read's SCLK limit.
 * Here: a level device at rest, z down (FRD), so that the firmware runs without the sensor. */
static bool adis16505_read_burst(int32_t accel[3], int32_t gyro[3]) {
  accel[0] = 0;
  accel[1] = 0;
  accel[2] = -4000 * 65536; /* -1 g: 4000 counts of 0.25 mg */
  gyro[0] = gyro[1] = gyro[2] = 0;
  return true;
}

/* STUB. Would read OUTX_L_REG_M..OUTZ_H_REG_M (0x68-0x6D) from the LSM303AGR magnetometer
 * (I2C address 0x1E) over I2C1, which also releases its DRDY line for the next sample. Set up
 * once before (not shown): CFG_REG_A_M continuous mode at 100 Hz with temperature
 * compensation, CFG_REG_C_M data-ready on INT_MAG and block data update.
 * Here: a constant field of about 20 uT north and 44 uT down. */
static bool lsm303agr_read_mag(int16_t mag[3]) {
  mag[0] = 133;
  mag[1] = 0;
  mag[2] = 293;
  return true;
}

/* ---- callbacks ---------------------------------------------------------------------------- */
void imu_data_ready(int64_t t_us) {
  int32_t accel[3], gyro[3];
  if (adis16505_read_burst(accel, gyro)) on_imu_sample(t_us, accel, gyro);
}

void on_imu_sample(int64_t t_us, const int32_t accel[3], const int32_t gyro[3]) {
  float f_s[3], w_s[3];
  for (int i = 0; i < 3; ++i) {
    f_s[i] = (float)accel[i] * ADIS_ACCEL_M_S2_PER_COUNT;
    w_s[i] = (float)gyro[i] * ADIS_GYRO_RAD_S_PER_COUNT;
  }
  /* Here the sample's interval is integrated and, once it leaves the delayed horizon, every
   * measurement due in it is fused: the heavy part of the navigation, in this interrupt. */
  const uint32_t lock = nav_lock();
  (void)imunav_online_push_imu(s_nav, t_us, f_s, w_s); /* Refused: not finite, or time not increasing */
  nav_unlock(lock);
}

void mag_read(int64_t t_us) {
  int16_t mag[3];
  if (lsm303agr_read_mag(mag)) on_mag_sample(t_us, mag);
}

void on_mag_sample(int64_t t_us, const int16_t mag[3]) {
  const float m_s[3] = {(float)mag[0] * LSM303AGR_UT_PER_COUNT, (float)mag[1] * LSM303AGR_UT_PER_COUNT,
                        (float)mag[2] * LSM303AGR_UT_PER_COUNT};
  const uint32_t lock = nav_lock();
  (void)imunav_online_push_mag(s_nav, t_us, m_s); /* Late if older than the horizon */
  nav_unlock(lock);
}

void on_gnss_fix(int64_t t_us, int32_t lat_1e7, int32_t lon_1e7, int32_t height_mm, uint32_t h_acc_mm,
                 uint32_t v_acc_mm, int32_t vel_n_mm_s, int32_t vel_e_mm_s, int32_t vel_d_mm_s, uint32_t s_acc_mm_s) {
  imunav_online_gnss fix;
  fix.t_us = t_us;
  fix.lat_1e7 = lat_1e7;
  fix.lon_1e7 = lon_1e7;
  fix.height_m = (float)height_mm * 1e-3f;
  fix.h_acc_m = (float)h_acc_mm * 1e-3f;
  fix.v_acc_m = (float)v_acc_mm * 1e-3f;
  fix.v_n[0] = (float)vel_n_mm_s * 1e-3f;
  fix.v_n[1] = (float)vel_e_mm_s * 1e-3f;
  fix.v_n[2] = (float)vel_d_mm_s * 1e-3f;
  fix.s_acc_m_s = (float)s_acc_mm_s * 1e-3f;
  const uint32_t lock = nav_lock();
  (void)imunav_online_push_gnss(s_nav, &fix); /* Late if measured before the horizon */
  nav_unlock(lock);
}

void sensors_get_output(imunav_online_output* out, imunav_online_counts* counts) {
  const uint32_t lock = nav_lock();
  imunav_online_get_output(s_nav, out);
  if (counts) imunav_online_get_counts(s_nav, counts);
  nav_unlock(lock);
}
