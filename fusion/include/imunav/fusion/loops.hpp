// Loop hints for the hand-written small-matrix kernels (propagation.hpp, update.hpp).
// IMUNAV_UNROLL before a loop with a small constant trip count (3, M) asks for complete
// unrolling, which GCC at -O2 does not do by itself; on a Cortex-M4F it halves the
// instruction count of those kernels. It changes no result.
#pragma once

#if defined(__clang__)
#define IMUNAV_UNROLL _Pragma("unroll")
#elif defined(__GNUC__)
#define IMUNAV_UNROLL _Pragma("GCC unroll 8")
#else
#define IMUNAV_UNROLL
#endif
