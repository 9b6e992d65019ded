/* UBX NAV-PVT parsing and the GNSS time mapping (gnss.h). */
#include "gnss.h"

#include "board.h"

#define UBX_SYNC1 0xB5u
#define UBX_SYNC2 0x62u
#define UBX_CLASS_NAV 0x01u
#define UBX_ID_NAV_PVT 0x07u
#define UBX_NAV_PVT_LENGTH 92u

/* The receiver's typical delay from the epoch to the NAV-PVT being parsed here, used only when
 * there is no TIMEPULSE. ASSUMED 0: measure it on your receiver (the TIMEPULSE path does). */
#define GNSS_OUTPUT_LATENCY_US 0

enum { S_SYNC1, S_SYNC2, S_CLASS, S_ID, S_LEN1, S_LEN2, S_PAYLOAD, S_CK_A, S_CK_B };

void ubx_init(ubx_parser* p) {
  p->state = S_SYNC1;
  p->bad_checksums = 0;
}

static uint32_t u32le(const uint8_t* b) {
  return (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
}
static int32_t i32le(const uint8_t* b) { return (int32_t)u32le(b); }

/* Payload offsets: u-blox M8 receiver description (UBX-13003221), UBX-NAV-PVT. */
static void decode_nav_pvt(const uint8_t* b, ubx_nav_pvt* pvt) {
  pvt->itow_ms = u32le(b + 0);
  pvt->valid = b[11];
  pvt->fix_type = b[20];
  pvt->flags = b[21];
  pvt->num_sv = b[23];
  pvt->lon_1e7 = i32le(b + 24);
  pvt->lat_1e7 = i32le(b + 28);
  pvt->height_mm = i32le(b + 32);
  pvt->h_acc_mm = u32le(b + 40);
  pvt->v_acc_mm = u32le(b + 44);
  pvt->vel_n_mm_s = i32le(b + 48);
  pvt->vel_e_mm_s = i32le(b + 52);
  pvt->vel_d_mm_s = i32le(b + 56);
  pvt->s_acc_mm_s = u32le(b + 68);
}

static void checksum(ubx_parser* p, uint8_t byte) {
  p->ck_a = (uint8_t)(p->ck_a + byte);
  p->ck_b = (uint8_t)(p->ck_b + p->ck_a);
}

bool ubx_feed(ubx_parser* p, uint8_t byte, ubx_nav_pvt* pvt) {
  switch (p->state) {
    case S_SYNC1:
      if (byte == UBX_SYNC1) p->state = S_SYNC2;
      break;
    case S_SYNC2:
      p->state = byte == UBX_SYNC2 ? S_CLASS : byte == UBX_SYNC1 ? S_SYNC2 : S_SYNC1;
      break;
    case S_CLASS:
      p->ck_a = p->ck_b = 0;
      checksum(p, byte);
      p->state = byte == UBX_CLASS_NAV ? S_ID : S_SYNC1;
      break;
    case S_ID:
      checksum(p, byte);
      p->state = byte == UBX_ID_NAV_PVT ? S_LEN1 : S_SYNC1;
      break;
    case S_LEN1:
      checksum(p, byte);
      p->length = byte;
      p->state = S_LEN2;
      break;
    case S_LEN2:
      checksum(p, byte);
      p->length = (uint16_t)(p->length | (byte << 8));
      p->index = 0;
      p->state = p->length == UBX_NAV_PVT_LENGTH ? S_PAYLOAD : S_SYNC1;
      break;
    case S_PAYLOAD:
      checksum(p, byte);
      p->payload[p->index++] = byte;
      if (p->index == p->length) p->state = S_CK_A;
      break;
    case S_CK_A:
      p->state = byte == p->ck_a ? S_CK_B : S_SYNC1;
      if (p->state == S_SYNC1) ++p->bad_checksums;
      break;
    case S_CK_B:
      p->state = S_SYNC1;
      if (byte != p->ck_b) {
        ++p->bad_checksums;
        break;
      }
      decode_nav_pvt(p->payload, pvt);
      return true;
    default:
      p->state = S_SYNC1;
      break;
  }
  return false;
}

/* ---- time ---------------------------------------------------------------------------------- */
static volatile int64_t s_pulse_us;
static volatile bool s_have_pulse;
static uint32_t s_untimed;

void gnss_timepulse(int64_t t_us) {
  s_pulse_us = t_us;
  s_have_pulse = true;
}

int64_t gnss_fix_time_us(uint32_t itow_ms, int64_t parsed_us) {
  /* The pulse time is 64 bits, written by an interrupt above the main loop's: read it twice. */
  int64_t pulse;
  bool have;
  do {
    pulse = s_pulse_us;
    have = s_have_pulse;
  } while (pulse != s_pulse_us);

  if (!have || parsed_us - pulse > 2000000) {
    ++s_untimed;
    return parsed_us - GNSS_OUTPUT_LATENCY_US;
  }
  /* The epoch is `frac` into its GPS second, so that second began in
   * (parsed - frac - 1 s, parsed - frac]: exactly one pulse lies there, the newest pulse or one
   * whole second before it (for an epoch late in a second whose fix arrives after the next
   * pulse). The crystal's error over that one second is a few tens of microseconds at most. */
  const int64_t frac_us = (int64_t)(itow_ms % 1000u) * 1000;
  int64_t second_start = pulse;
  while (second_start > parsed_us - frac_us) second_start -= 1000000;
  return second_start + frac_us;
}

uint32_t gnss_untimed_fixes(void) { return s_untimed; }
