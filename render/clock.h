// The one clock osao times its stages with (steady: unaffected by changes of the wall clock).
#pragma once

#include <chrono>
#ifdef OSAO_THREAD_CPU_CLOCK
#include <ctime>
#endif

namespace osao {

#ifdef OSAO_THREAD_CPU_CLOCK
// For benchmarks on a shared machine only (-DOSAO_THREAD_CPU_CLOCK): the calling thread's CPU
// time, which other processes' load does not inflate. With LP_NUM_THREADS=0 llvmpipe draws in
// the calling thread, so a stage's CPU time is the work it did; the OpenMP pack's other
// threads are not counted.
struct Clock {
  using duration = std::chrono::nanoseconds;
  using rep = duration::rep;
  using period = duration::period;
  using time_point = std::chrono::time_point<Clock>;
  static constexpr bool is_steady = true;
  static time_point now() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return time_point(duration(rep(ts.tv_sec) * 1000000000 + ts.tv_nsec));
  }
};
#else
using Clock = std::chrono::steady_clock;
#endif

inline double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
inline double ms_since(Clock::time_point t) {
  return 1e3 * seconds_since(t);
}

}  // namespace osao
