/* The board layer of the STM32F446 example: clocks, the microsecond time base, the pins and
 * interrupts the navigation needs, and the GNSS UART's receive buffer. Raw register access
 * (RM0390, the STM32F446 reference manual); no vendor HAL.
 *
 * Pins (placeholders: the logger's schematic is not in this repository, change them to yours):
 *   PB0  ADIS16505-2 DR (data ready)          -> EXTI0, rising edge, 400 Hz
 *   PB1  LSM303AGR INT_MAG (magnetometer DRDY) -> EXTI1, rising edge, 100 Hz
 *   PB4  NEO-M8U TIMEPULSE (1 PPS)             -> EXTI4, rising edge = the top of a GPS second
 *   PA10 USART1 RX <- NEO-M8U TXD1 (UBX at 115200 baud)
 * SPI1 (ADIS16505) and I2C1 (LSM303AGR) are not set up here: their drivers are stubs (sensors.c).
 *
 * Interrupt priorities (lower number = more urgent; the F446 implements 4 priority bits):
 *   0  TIM2 (time base wrap), EXTI1 (magnetometer DRDY), EXTI4 (PPS): time stamps only, a few
 *      instructions each, so never held up
 *   1  USART1 RX: one byte per interrupt, must not be lost behind a long IMU push
 *   2  EXTI0 (IMU): runs imunav_online_push_imu(), which does the filter's work (the predict,
 *      and the updates that have come due). The bench's replay of a logger recording
 *      (bench/mcu/run.sh --replay) measured about 140000 instructions for the longest push,
 *      0.8 to 1.6 ms at 180 MHz: under the 2.5 ms between samples, not far under
 * The main loop calls the engine inside nav_lock(), which masks priority 2 and below, so that
 * every engine call happens in one context at a time (the C API is not re-entrant). */
#ifndef IMUNAV_FW_BOARD_H
#define IMUNAV_FW_BOARD_H

#include <stdbool.h>
#include <stdint.h>

#define BOARD_HSE_HZ 8000000u /* the crystal; ASSUMED 8 MHz: set the logger's */

#define IRQ_PRIO_TIME 0u
#define IRQ_PRIO_UART 1u
#define IRQ_PRIO_NAV 2u

/* Clocks: HSE crystal -> PLL -> 180 MHz (over-drive on, 5 flash wait states), AHB 180 MHz,
 * APB1 45 MHz (its timers 90 MHz), APB2 90 MHz. Call first. */
void board_init_clocks(void);

/* The time base, the GNSS UART and the sensor interrupt lines. Interrupts run from here on. */
void board_init_peripherals(void);

/* Microseconds since board_init_peripherals(): TIM2 counts at 1 MHz on 32 bits (a wrap every
 * 71.6 min) and the wraps are counted, so the value never wraps. Any context. */
int64_t time_us(void);

/* The next byte received from the GNSS; false when none is waiting. Main loop only. */
bool board_uart_getc(uint8_t* byte);
/* Bytes lost: the receive buffer was full or the UART overran (counted in the interrupt). */
uint32_t board_uart_lost_bytes(void);

/* The magnetometer's data-ready edge since the last call, with its time; main loop only. */
bool board_take_mag_ready(int64_t* t_us);

/* Sleeps until the next interrupt (WFI). */
void board_wait_for_interrupt(void);

/* ---- the navigation lock: BASEPRI masks the IMU interrupt (priority 2 and below) ---------- */
static inline uint32_t nav_lock(void) {
  uint32_t old;
  __asm volatile("mrs %0, basepri" : "=r"(old));
  /* basepri_max only ever raises the mask: harmless inside the IMU interrupt itself */
  __asm volatile("msr basepri_max, %0" : : "r"(IRQ_PRIO_NAV << 4) : "memory");
  return old;
}
static inline void nav_unlock(uint32_t old) { __asm volatile("msr basepri, %0" : : "r"(old) : "memory"); }

#endif
