// The one clock osao times its stages with (steady: unaffected by changes of the wall clock).
#pragma once

#include <chrono>

namespace osao {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
inline double ms_since(Clock::time_point t) {
  return 1e3 * seconds_since(t);
}

}  // namespace osao
