#pragma once
// Flush subnormal numbers to zero (FTZ/DAZ) on the calling thread.
//
// Why: after a contact ends, the Gear corrector drives the higher derivatives of a free
// particle geometrically toward zero; they pass through the subnormal range, where x86
// arithmetic is up to 100x slower (measured: 90 % of a run spent in predict/correct).
// Values below 2.2e-308 have no physical meaning here. Every thread of every OpenMP
// region that integrates calls this, so all thread counts compute identically.
#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

namespace slmsim {

inline void flush_subnormals_to_zero() {
#if defined(__SSE2__)
  _mm_setcsr(_mm_getcsr() | 0x8040);  // FTZ (bit 15) | DAZ (bit 6)
#endif
}

}  // namespace slmsim
