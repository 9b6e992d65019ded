// Compiler hints for the hand-written small-matrix kernels (rotation.hpp, propagation.hpp and
// the covariance kernels, update.hpp). They change no result.
// IMUNAV_UNROLL before a loop with a small constant trip count (3, M) asks for complete
// unrolling, which GCC at -O2 does not do by itself; on a Cortex-M4F it cuts the
// instruction count of those kernels (docs/performance.md).
// IMUNAV_INLINE on the small SO(3) helpers of the strapdown step: GCC otherwise keeps some of
// them as calls whose 3x3 results go through the stack and are read back with wider loads than
// they were written with (a store-forwarding stall that slowed the host nominal step).
#pragma once

#if defined(__clang__)
#define IMUNAV_UNROLL _Pragma("unroll")
#elif defined(__GNUC__)
#define IMUNAV_UNROLL _Pragma("GCC unroll 8")
#else
#define IMUNAV_UNROLL
#endif

#if defined(__GNUC__) || defined(__clang__)
#define IMUNAV_INLINE inline __attribute__((always_inline))
#else
#define IMUNAV_INLINE inline
#endif
