// A recording replayed through the online engine's C API in float on a Cortex-M4F (qemu
// mps2-an386, -icount shift=0: one instruction per virtual nanosecond, 40 per counter tick).
//
// The stream (online/include/imunav/online/replay_stream.h, written on the host by
// `imunav online DATASET --stream FILE`) is read from the host file named on the semihosting
// command line, a block at a time: the samples are pushed in their arrival order exactly as
// firmware would push them from its sensor callbacks, and at every EXPECT record the engine's
// output is compared with the host's float run of the same engine.
//
// Output: "key value" lines on the semihosting console, read by run.sh:
//   replay_records, replay_rows (outputs compared), replay_imu
//   replay_max_horiz_diff_um, replay_max_yaw_diff_udeg   largest differences from the host
//   replay_counts        counter ticks inside the C API calls (x 40 = instructions)
//   replay_max_push_counts   the longest single IMU push (with its updates and output)
//   replay_duration_ms   span of the recording's IMU time stamps
//   replay_gnss_fused, replay_mag_fused, replay_navigating   what the engine did
//   stack_bytes, storage_bytes
#include <cmath>
#include <cstdint>

#include "imunav/online/imunav_online.h"
#include "imunav/online/replay_stream.h"
#include "mcu.h"

namespace {

constexpr std::uint32_t kPaint = 0xC5A3C5A3u;
constexpr int kBlock = 64;

imunav_online_storage g_storage;
imunav_replay_record g_block[kBlock];

extern "C" std::uint32_t _stack_limit, _estack;

__attribute__((noinline)) std::uint32_t* stack_pointer() {
  std::uint32_t* sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  return sp;
}
__attribute__((noinline)) void paint_stack() {
  std::uint32_t* const end = stack_pointer() - 64;
  for (std::uint32_t* p = &_stack_limit; p < end; ++p) *p = kPaint;
}
std::uint32_t stack_used() {
  const std::uint32_t* p = &_stack_limit;
  while (p < &_estack && *p == kPaint) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(&_estack) - reinterpret_cast<std::uintptr_t>(p));
}

void put(const char* key, std::uint32_t v) {
  mcu_puts(key);
  mcu_puts(" ");
  mcu_put_u32(v);
  mcu_puts("\n");
}

float yaw_of(const float* q) {
  return std::atan2(2.0f * (q[0] * q[3] + q[1] * q[2]), 1.0f - 2.0f * (q[2] * q[2] + q[3] * q[3]));
}

// The stream's path: the second word of the semihosting command line ("replay PATH").
const char* stream_path(char* buf, std::uint32_t n) {
  if (mcu_command_line(buf, n) != 0) mcu_fail("no semihosting command line");
  char* p = buf;
  while (*p && *p != ' ') ++p;
  while (*p == ' ') ++p;
  if (!*p) mcu_fail("usage: replay STREAM_FILE");
  return p;
}

}  // namespace

int main() {
  paint_stack();
  char cmdline[256];
  const int fd = mcu_open_read(stream_path(cmdline, sizeof cmdline));
  if (fd < 0) mcu_fail("cannot open the replay stream");
  imunav_replay_header h;
  if (mcu_read(fd, &h, sizeof h) != sizeof h) mcu_fail("short replay header");
  if (h.magic != IMUNAV_REPLAY_MAGIC || h.version != IMUNAV_REPLAY_VERSION) mcu_fail("not a replay stream (version 2)");

  imunav_online* nav = imunav_online_init(&g_storage, &h.config);
  if (!nav) mcu_fail("imunav_online_init");

  std::uint32_t done = 0, rows = 0, imu = 0, navigating = 0;
  std::uint32_t counts = 0, max_push = 0;
  float max_dh = 0.0f, max_dyaw = 0.0f;
  imunav_online_output out;
  while (done < h.records) {
    const std::uint32_t want = h.records - done < kBlock ? h.records - done : kBlock;
    if (mcu_read(fd, g_block, want * sizeof(imunav_replay_record)) != want * sizeof(imunav_replay_record))
      mcu_fail("short replay stream");
    for (std::uint32_t i = 0; i < want; ++i) {
      const imunav_replay_record& r = g_block[i];
      const std::uint32_t c0 = mcu_counter();
      switch (r.type) {
        case IMUNAV_REPLAY_IMU:
          imunav_online_push_imu(nav, r.t_us, r.u.imu.f_s, r.u.imu.w_s);
          imunav_online_get_output(nav, &out);
          ++imu;
          break;
        case IMUNAV_REPLAY_MAG:
          imunav_online_push_mag(nav, r.t_us, r.u.mag.m_s);
          break;
        case IMUNAV_REPLAY_GNSS:
          imunav_online_push_gnss(nav, &r.u.gnss);
          break;
        case IMUNAV_REPLAY_EXPECT:
          break;
        default:
          mcu_fail("unknown replay record");
      }
      const std::uint32_t c = mcu_counter() - c0;
      counts += c;
      if (r.type == IMUNAV_REPLAY_IMU && c > max_push) max_push = c;
      if (r.type == IMUNAV_REPLAY_EXPECT) {
        if (out.t_us != r.t_us) mcu_fail("EXPECT record out of step with the IMU pushes");
        const float dh = std::hypot(out.p_n[0] - r.u.expect.p_n[0], out.p_n[1] - r.u.expect.p_n[1]);
        float dy = std::fabs(yaw_of(out.q_nb) - yaw_of(r.u.expect.q_nb));
        if (dy > 3.14159265f) dy = 2.0f * 3.14159265f - dy;
        if (!(dh <= max_dh)) max_dh = dh;  // a NaN sticks
        if (!(dy <= max_dyaw)) max_dyaw = dy;
        ++rows;
        if (out.phase == IMUNAV_PHASE_NAVIGATING) ++navigating;
      }
    }
    done += want;
  }
  mcu_close(fd);

  imunav_online_counts k;
  imunav_online_get_counts(nav, &k);
  put("replay_records", done);
  put("replay_imu", imu);
  put("replay_rows", rows);
  put("replay_navigating", navigating);
  put("replay_max_horiz_diff_um", std::isfinite(max_dh) ? static_cast<std::uint32_t>(max_dh * 1e6f) : 0xFFFFFFFFu);
  put("replay_max_yaw_diff_udeg",
      std::isfinite(max_dyaw) ? static_cast<std::uint32_t>(max_dyaw * (180.0f / 3.14159265f) * 1e6f) : 0xFFFFFFFFu);
  put("replay_counts", counts);
  put("replay_max_push_counts", max_push);
  put("replay_duration_ms", static_cast<std::uint32_t>((h.last_t_us - h.first_t_us) / 1000));
  put("replay_gnss_fused", k.gnss_position.fused);
  put("replay_mag_fused", k.mag.fused);
  put("instructions_per_count", MCU_INSTRUCTIONS_PER_COUNT);
  put("storage_bytes", sizeof(imunav_online_storage));
  put("stack_bytes", stack_used());
  put("heap_bytes", 0);  // malloc traps (syscalls.c)
  mcu_puts("done\n");
  return 0;
}
