/* The sensors' side of the navigation: each callback converts one sample to the C API's units
 * (imunav_online.h: m/s^2, rad/s, uT, metres) and pushes it with its time on the firmware's
 * one microsecond clock (board.h, time_us()). The sensor drivers are stubs (sensors.c). */
#ifndef IMUNAV_FW_SENSORS_H
#define IMUNAV_FW_SENSORS_H

#include <stdint.h>

#include "imunav/online/imunav_online.h"

/* Gives the callbacks their engine (before the interrupts are enabled). */
void sensors_init(imunav_online* nav);

/* The IMU's data-ready interrupt (EXTI0, 400 Hz): reads the sample and calls on_imu_sample(). */
void imu_data_ready(int64_t t_us);

/* ADIS16505-2 sample as its 32-bit burst gives it (counts; each the 16-bit OUT register << 16 |
 * its LOW register), taken at t_us. Called in the IMU interrupt. */
void on_imu_sample(int64_t t_us, const int32_t accel[3], const int32_t gyro[3]);

/* LSM303AGR sample (OUTX..OUTZ_M counts) taken at t_us (its DRDY edge). Main loop. */
void on_mag_sample(int64_t t_us, const int16_t mag[3]);

/* A fix as UBX NAV-PVT gives it. t_us: when it was measured, on the microsecond clock
 * (gnss_fix_time_us()); lat/lon 1e-7 deg; height above the ellipsoid, mm; hAcc, vAcc mm;
 * velN/E/D mm/s; sAcc mm/s. Main loop. */
void on_gnss_fix(int64_t t_us, int32_t lat_1e7, int32_t lon_1e7, int32_t height_mm, uint32_t h_acc_mm,
                 uint32_t v_acc_mm, int32_t vel_n_mm_s, int32_t vel_e_mm_s, int32_t vel_d_mm_s, uint32_t s_acc_mm_s);

/* The magnetometer's main-loop part: the I2C read after its data-ready edge. */
void mag_read(int64_t t_us);

/* The engine's output and counters, read under the navigation lock. Main loop. */
void sensors_get_output(imunav_online_output* out, imunav_online_counts* counts);

#endif
