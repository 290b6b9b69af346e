// The memory a run's pictures take, weighed at set-up against what the machine and its limits
// leave the process, so that a deck too large is refused naming the keywords to change, never
// ended by a std::bad_alloc at some frame. One place for the library's set-up (run_setup.cpp)
// and osao-render.
#pragma once

#include <cstddef>
#include <string>

#include "config/settings.h"

namespace osao {

// Bytes this process may still take: the least of MemAvailable, its address-space and data
// limits and its cgroup's memory.max (batch systems set the last two); 0 if none is known.
double memory_available();

// The pictures a frame holds in flight (`queue` + 1 frames of `views` views, with their EXR
// channels) and the renderer's per-pixel buffers against memory_available(): "" if they fit
// (within 80 %), else what they take and the keywords to lower. `queue` < 0: one picture at a
// time, written before the next is drawn (osao-render).
std::string memory_problem(const Settings& s, size_t views, int queue);

}  // namespace osao
