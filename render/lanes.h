// Loops written for vector lanes: a function marked OSAO_LANES gets, on x86-64, an AVX2 clone
// that runs where the CPU has it (no FMA, so the same results as the default clone). It is never
// inlined, which keeps its restrict pointers, and so its loops vectorizable.
#pragma once

#include <algorithm>

#if defined(__x86_64__)
#define OSAO_LANES __attribute__((target_clones("avx2", "default")))
#else
#define OSAO_LANES __attribute__((noinline))
#endif

namespace osao {

// floor() as an int without the libm call, which GCC does not vectorize, of a value within int's
// range (converting a float beyond it is undefined)...
inline int floor_in_range(float u) {
  const int i = int(u);
  return i - (u < float(i));
}
// ...or of any value, clamped to +-1e9 first.
inline int floor_int(float u) {
  return floor_in_range(std::min(std::max(u, -1e9f), 1e9f));
}

}  // namespace osao
