// Loops written for vector lanes: a function marked OSAO_LANES gets, on x86-64, an AVX2 clone
// that runs where the CPU has it (no FMA, so the same results as the default clone). It is never
// inlined, which keeps its restrict pointers, and so its loops vectorizable.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>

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
// ...or of any value, clamped to +-1e9 first (a NaN, from a cell too thin for a float, to -1e9:
// std::max passes a NaN through).
inline int floor_int(float u) {
  return floor_in_range(u > -1e9f ? std::min(u, 1e9f) : -1e9f);
}

// 2^x and log2(x) in arithmetic GCC runs in vector lanes (libm's calls it does not), to about
// 2e-7 relative: far below what an 8-bit picture shows. exp2_lanes of x below -126 gives
// 2^-126; log2_lanes wants a normal positive x.
inline float exp2_lanes(float x) {
  x = std::min(std::max(x, -126.0f), 126.0f);
  const int k = floor_in_range(x + 0.5f);
  const float y = (x - float(k)) * 0.69314718f;  // 2^f = e^y, |y| <= ln(2) / 2
  // Taylor to y^6: the next term is below 1.2e-7 there.
  const float e =
      1 + y * (1 + y * (0.5f + y * (1 / 6.0f + y * (1 / 24.0f + y * (1 / 120.0f + y / 720.0f)))));
  const int32_t bits = (k + 127) << 23;  // 2^k
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return e * scale;
}
// 1 / sqrt(x) for a normal positive x, to about 5e-6 relative, without a division or a square
// root (each a slow lane operation): a first guess from the float's bits, two Newton steps.
inline float inverse_sqrt(float x) {
  int32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  bits = 0x5f3759df - (bits >> 1);
  float y;
  std::memcpy(&y, &bits, sizeof y);
  y *= 1.5f - 0.5f * x * y * y;
  return y * (1.5f - 0.5f * x * y * y);
}
inline float log2_lanes(float x) {
  int32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  int e = (bits >> 23) - 127;
  const int32_t mantissa_bits = (bits & 0x7fffff) | 0x3f800000;  // x / 2^e, in [1, 2)
  float m;
  std::memcpy(&m, &mantissa_bits, sizeof m);
  const int high = m > 1.41421356f;  // m into [sqrt(1/2), sqrt(2)): the series' best range
  m *= 1 - 0.5f * float(high);
  e += high;
  // ln m = 2 atanh(s), s = (m - 1) / (m + 1), |s| <= 0.172: to s^9, the next term is below 1e-9.
  const float s = (m - 1) / (m + 1), s2 = s * s;
  const float ln = 2 * s * (1 + s2 * (1 / 3.0f + s2 * (1 / 5.0f + s2 * (1 / 7.0f + s2 / 9.0f))));
  return float(e) + ln * 1.44269504f;
}

}  // namespace osao
