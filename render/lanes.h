// Loops written for vector lanes: a function marked OSAO_LANES gets, on x86-64, an AVX2 clone
// that runs where the CPU has it (no FMA, so the same results as the default clone). It is never
// inlined, which keeps its restrict pointers, and so its loops vectorizable.
#pragma once

#if defined(__x86_64__)
#define OSAO_LANES __attribute__((target_clones("avx2", "default")))
#else
#define OSAO_LANES __attribute__((noinline))
#endif
