// The filter core in float on a Cortex-M4F (run under qemu-system-arm -M mps2-an386 with
// -icount shift=0: one instruction per virtual nanosecond, so the board's 25 MHz FPGAIO
// counter advances exactly once every 40 instructions).
//
// Measures, through ErrorStateFilter<float> as firmware would call it (one call per sample
// through a non-inlined function; built with IMUNAV_MCU_SCALE_FACTORS=1 the filter carries the
// optional scale-factor states, ErrorStateFilter<float, ScaleFactors>):
//   predict      kPredictCalls consecutive predict() calls from a warmed-up filter
//   gnss update  fuse_gnss_position + fuse_gnss_velocity (lever arm), in batches
//   mag update   fuse_mag, in batches
// Each window is the counter difference around many calls; the same loop calling an empty
// function of the same signature is measured too and subtracted (loop and call overhead).
// Between batches of updates the filter is restored to its warmed-up state (the same copies
// run in the empty loop and cancel), so that every update is a real one and all are accepted
// (checked). The peak stack is measured by
// painting the free stack with a pattern before the runs and scanning it afterwards.
//
// Output: "key value" lines on the semihosting console, read by run.sh.
#include <cstdint>

#include "imunav/fusion/filter.hpp"
#include "mcu.h"

namespace {

namespace fu = imunav::fusion;
#if defined(IMUNAV_MCU_SCALE_FACTORS) && IMUNAV_MCU_SCALE_FACTORS
using Filter = fu::ErrorStateFilter<float, fu::ScaleFactors>;
#else
using Filter = fu::ErrorStateFilter<float>;
#endif
using V3 = fu::Vec3<float>;
using M3 = fu::Mat3<float>;

constexpr float kFs = 400.0f;
constexpr int kRing = 64;
constexpr int kPredictCalls = 2000;
constexpr int kBatches = 32;
constexpr int kUpdatesPerBatch = 8;
constexpr std::uint32_t kPaint = 0xC5A3C5A3u;

struct Imu {
  V3 f, w;
};

Imu g_imu[kRing];
V3 g_dp[kRing], g_dv[kRing], g_dm[kRing];
fu::FilterParams<float> g_params;
Filter g_filter;
Filter g_warm;
const V3 kLever(0.8f, 0.0f, -1.2f);
const V3 kField(21.0f, 1.5f, 43.0f);
M3 g_Rp, g_Rv, g_Rm;
volatile std::uint32_t g_sink;

extern "C" std::uint32_t _stack_limit, _estack;

// ---- the calls under test (not inlined: one call per sample, as in firmware) -------------
__attribute__((noinline)) bool call_predict(Filter& f, const Imu& in, float dt) { return f.predict(in.f, in.w, dt); }
__attribute__((noinline)) bool call_gnss(Filter& f, const V3& zp, const V3& zv) {
  const bool a = f.fuse_gnss_position(zp, g_Rp, kLever).accepted();
  const bool b = f.fuse_gnss_velocity(zv, g_Rv, kLever).accepted();
  return a && b;
}
__attribute__((noinline)) bool call_mag(Filter& f, const V3& z) { return f.fuse_mag(z, g_Rm).accepted(); }
// Empty calls of the same signatures (the measured overhead).
__attribute__((noinline)) bool empty_predict(Filter& f, const Imu& in, float dt) {
  __asm__ volatile("" : : "r"(&f), "r"(&in), "t"(dt) : "memory");
  return true;
}
__attribute__((noinline)) bool empty_gnss(Filter& f, const V3& zp, const V3& zv) {
  __asm__ volatile("" : : "r"(&f), "r"(&zp), "r"(&zv) : "memory");
  return true;
}
__attribute__((noinline)) bool empty_mag(Filter& f, const V3& z) {
  __asm__ volatile("" : : "r"(&f), "r"(&z) : "memory");
  return true;
}

void put(const char* key, std::uint32_t v) {
  mcu_puts(key);
  mcu_puts(" ");
  mcu_put_u32(v);
  mcu_puts("\n");
}

Imu synthetic_imu(int k) {
  const float t = static_cast<float>(k) / kFs;
  Imu in;
  in.f = V3(0.8f * std::sin(0.9f * t) + 0.05f * std::sin(37.0f * t), 0.6f * std::cos(0.7f * t) + 0.05f * std::cos(41.0f * t),
            -9.8086f + 0.1f * std::sin(23.0f * t));
  in.w = V3(0.02f * std::sin(8.2f * t), 0.02f * std::cos(8.2f * t), 0.1f + 0.05f * std::sin(0.5f * t));
  return in;
}

V3 perturbation(int k, float scale) {
  const float x = static_cast<float>(k);
  return V3(scale * std::sin(1.3f * x + 0.1f), scale * std::cos(2.1f * x + 0.2f), scale * std::sin(0.7f * x + 0.3f));
}

V3 mag_of(const Filter& f) { return f.orientation().toRotationMatrix().transpose() * kField; }
V3 antenna_of(const Filter& f) { return f.position() + f.orientation() * kLever; }

// The same warm-up as the host benchmarks (bench/filter_fixture.hpp): 10 s at 400 Hz with
// magnetometer updates at 100 Hz and GNSS at 1 Hz, from an engine-like initial covariance.
void warm_up() {
  g_params.imu_sample_rate_hz = kFs;
  g_params.gravity.g0_n = V3(0.0f, 0.0f, 9.8086f);
  g_params.gravity.gradient = V3(-1.54e-6f, -1.54e-6f, 3.086e-6f);
  // IMUNAV_MCU_JOSEPH=1 measures the default Joseph form; the firmware default here is the
  // optimal-gain form (fusion/update.hpp), the same covariance at a lower cost.
#if defined(IMUNAV_MCU_JOSEPH) && IMUNAV_MCU_JOSEPH
  g_params.covariance_update = fu::CovarianceUpdate::Joseph;
#else
  g_params.covariance_update = fu::CovarianceUpdate::OptimalGain;
#endif
  g_params.noise.gyroscope_noise.setConstant(8e-6f);
  g_params.noise.accelerometer_noise.setConstant(8e-4f);
  g_params.noise.gyroscope_bias_noise.setConstant(1e-12f);
  g_params.noise.accelerometer_bias_noise.setConstant(1e-9f);
  g_params.noise.geomagnetic_vector_noise.setConstant(1e-6f);
  g_params.noise.magnetometer_bias_noise.setConstant(1e-6f);
  g_filter.set_params(g_params);
  g_filter.reset();
  Filter::StateVector x = g_filter.state();
  fu::seg<fu::State::Orientation>(x) = fu::vec_from_quat<float>(fu::quat_from_euler<float>(0.02f, -0.03f, 0.3f));
  fu::seg<fu::State::GeomagneticField>(x) = kField;
  g_filter.set_state(x);
  const float deg = 3.14159265f / 180.0f;
  // The 22 states' sigmas, then (scale-factor layout) 1 % on each scale error.
  const float sd[9] = {2 * deg, 3.0f, 0.5f, 0.5f * deg / kFs, 0.2f / kFs, 5.0f, 20.0f, 0.01f, 0.01f};
  Filter::Covariance P0 = Filter::Covariance::Zero();
  for (int b = 0; b < Filter::kDx / 3; ++b) P0.block<3, 3>(3 * b, 3 * b) = M3::Identity() * (sd[b] * sd[b]);
  g_filter.set_error_covariance(P0);
  g_Rp = V3(0.64f, 0.64f, 2.25f).asDiagonal();
  g_Rv = M3::Identity() * 0.01f;
  g_Rm = M3::Identity() * 0.09f;
  for (int k = 0; k < 4000; ++k) {
    const Imu in = synthetic_imu(k);
    g_filter.predict(in.f, in.w, 1.0f / kFs);
    if (k % 4 == 3) g_filter.fuse_mag(mag_of(g_filter), g_Rm);
    if (k % 400 == 399) {
      g_filter.fuse_gnss_position(antenna_of(g_filter), g_Rp, kLever);
      g_filter.fuse_gnss_velocity(g_filter.velocity(), g_Rv, kLever);
    }
  }
  g_warm = g_filter;
  for (int k = 0; k < kRing; ++k) {
    g_imu[k] = synthetic_imu(4000 + k);
    g_dp[k] = perturbation(k, 0.8f);
    g_dv[k] = perturbation(k + 17, 0.1f);
    g_dm[k] = perturbation(k + 31, 0.3f);
  }
}

__attribute__((noinline)) std::uint32_t* stack_pointer() {
  std::uint32_t* sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  return sp;
}

__attribute__((noinline)) void paint_stack() {
  std::uint32_t* const end = stack_pointer() - 64;  // keep clear of this frame
  for (std::uint32_t* p = &_stack_limit; p < end; ++p) *p = kPaint;
}

std::uint32_t stack_used() {
  const std::uint32_t* p = &_stack_limit;
  while (p < &_estack && *p == kPaint) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(&_estack) - reinterpret_cast<std::uintptr_t>(p));
}

// A loop of a known instruction count (2 per iteration + 2), to check the 40-per-count scale.
__attribute__((noinline)) void known_loop(std::uint32_t n) {
  __asm__ volatile(
      "1: subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(n)
      :
      : "cc");
}

template <class F>
std::uint32_t counts(F&& body) {
  const std::uint32_t t0 = mcu_counter();
  body();
  return mcu_counter() - t0;
}

template <bool Empty>
std::uint32_t run_predict() {
  g_filter = g_warm;
  return counts([] {
    bool ok = true;
    for (int i = 0; i < kPredictCalls; ++i) {
      const Imu& in = g_imu[i % kRing];
      ok &= Empty ? empty_predict(g_filter, in, 1.0f / kFs) : call_predict(g_filter, in, 1.0f / kFs);
    }
    if (!ok) mcu_fail("predict refused a sample");
  });
}

// Batches of updates, each batch from the warm state, all in one counter window (two counter
// reads per figure: the restores are in the window of the empty run too, and cancel).
template <bool Empty, bool Gnss>
std::uint32_t run_updates(std::uint32_t& accepted) {
  accepted = 0;
  const V3 zp = antenna_of(g_warm), zv = g_warm.velocity(), zm = mag_of(g_warm);
  return counts([&] {
    for (int b = 0; b < kBatches; ++b) {
      g_filter = g_warm;
      for (int i = 0; i < kUpdatesPerBatch; ++i) {
        const int k = (b * kUpdatesPerBatch + i) % kRing;
        bool ok;
        if (Gnss) {
          const V3 p = zp + g_dp[k], v = zv + g_dv[k];
          ok = Empty ? empty_gnss(g_filter, p, v) : call_gnss(g_filter, p, v);
        } else {
          const V3 m = zm + g_dm[k];
          ok = Empty ? empty_mag(g_filter, m) : call_mag(g_filter, m);
        }
        accepted += ok ? 1u : 0u;
      }
    }
  });
}

}  // namespace

int main() {
  paint_stack();
  warm_up();

  constexpr std::uint32_t kKnownIterations = 100000;
  put("calibration_expected_instructions", 2 * kKnownIterations);
  put("calibration_counts", counts([] { known_loop(kKnownIterations); }));
  put("instructions_per_count", MCU_INSTRUCTIONS_PER_COUNT);

  put("predict_calls", kPredictCalls);
  put("predict_counts", run_predict<false>());
  put("predict_empty_counts", run_predict<true>());

  std::uint32_t acc = 0;
  put("update_calls", kBatches * kUpdatesPerBatch);
  put("gnss_counts", run_updates<false, true>(acc));
  put("gnss_accepted", acc);
  put("gnss_empty_counts", run_updates<true, true>(acc));
  put("mag_counts", run_updates<false, false>(acc));
  put("mag_accepted", acc);
  put("mag_empty_counts", run_updates<true, false>(acc));

  // The filter's state after the last runs (bits of the position), for a determinism check.
  const V3 p = g_filter.position();
  std::uint32_t bits;
  __builtin_memcpy(&bits, &p.x(), 4);
  g_sink = bits;
  put("state_bits", bits);
  put("filter_object_bytes", sizeof(Filter));
  put("stack_bytes", stack_used());
  put("heap_bytes", 0);  // malloc traps (syscalls.c): reaching this line means no heap was used
  mcu_puts("done\n");
  return 0;
}
