/* The u-blox side: UBX NAV-PVT frames out of the UART's byte stream, and the time of each fix
 * on the firmware's microsecond clock. The receiver (NEO-M8U) is assumed configured already
 * (u-center, saved to its flash): UART1 at 115200 baud, UBX NAV-PVT output on every navigation
 * epoch, TIMEPULSE at its default 1 Hz. */
#ifndef IMUNAV_FW_GNSS_H
#define IMUNAV_FW_GNSS_H

#include <stdbool.h>
#include <stdint.h>

/* The NAV-PVT fields the navigation uses, in the message's own units (u-blox M8 protocol). */
typedef struct {
  uint32_t itow_ms;      /* GPS time of week of the navigation epoch, ms */
  uint8_t valid;         /* validDate, validTime, fullyResolved, validMag bits */
  uint8_t fix_type;      /* 0 none, 1 dead reckoning only, 2 2D, 3 3D, 4 GNSS + dead reckoning, 5 time only */
  uint8_t flags;         /* bit 0 gnssFixOK: within the receiver's accuracy masks */
  uint8_t num_sv;
  int32_t lon_1e7, lat_1e7; /* deg x 1e7 */
  int32_t height_mm;     /* above the ellipsoid */
  uint32_t h_acc_mm, v_acc_mm;
  int32_t vel_n_mm_s, vel_e_mm_s, vel_d_mm_s;
  uint32_t s_acc_mm_s;
} ubx_nav_pvt;

/* UBX frame parser: sync 0xB5 0x62, class, id, little-endian length, payload, 8-bit Fletcher
 * checksum over class..payload. Only NAV-PVT (class 0x01, id 0x07, 92 bytes) is kept; any other
 * frame is skipped by hunting for the next sync. */
typedef struct {
  uint8_t state;
  uint8_t ck_a, ck_b;
  uint16_t length, index;
  uint8_t payload[92];
  uint32_t bad_checksums;
} ubx_parser;

void ubx_init(ubx_parser* p);
/* Feeds one byte; true when it completed a NAV-PVT whose checksum is right (then *pvt holds it). */
bool ubx_feed(ubx_parser* p, uint8_t byte, ubx_nav_pvt* pvt);

/* From the TIMEPULSE interrupt: the time of the pulse's rising edge on the microsecond clock. */
void gnss_timepulse(int64_t t_us);

/* The time a fix was measured, on the microsecond clock, from its iTOW and the time it was
 * parsed. With a recent TIMEPULSE the epoch is the pulse that began its GPS second plus the
 * fraction of the second in iTOW (the edge is within microseconds of GPS time; the fix can arrive
 * anything under a second late). Without one, the parse time minus GNSS_OUTPUT_LATENCY_US:
 * an estimate, off by however much the receiver's output latency varies. */
int64_t gnss_fix_time_us(uint32_t itow_ms, int64_t parsed_us);

/* Fixes whose time came from the fallback (no TIMEPULSE in the last two seconds). */
uint32_t gnss_untimed_fixes(void);

#endif
