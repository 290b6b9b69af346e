// How many threads osao's own OpenMP loops use. Several MPI ranks on one node share its cores;
// the adaptor then sets a budget so that osao does not oversubscribe them.
#pragma once

#include <atomic>
#include <exception>
#include <mutex>
#include <string>

#include "osao_export.h"

namespace osao {

// 0: no budget (omp_get_max_threads()).
OSAO_EXPORT void set_thread_budget(int threads);
// The threads to ask for: the budget, or omp_get_max_threads(), whichever is smaller.
OSAO_EXPORT int thread_budget();
// GNU OpenMP ends the process (exit 1, "Thread creation failed") when it cannot start a thread
// of a team: a task limit (a cgroup's pids.max, ulimit -u) or stacks past an address-space limit.
// Called at set-up: starts the threads the budget asks for (with the stack GNU OpenMP gives its
// own), holds every later team to the number that started, and makes OpenMP's pool of that size
// now (it keeps its threads, so later teams start none). "" or the line saying why fewer.
OSAO_EXPORT std::string ready_thread_pool();

// An exception may not leave an OpenMP region: the process would end (std::terminate), and with
// it the simulation. A region's parts that may throw (std::bad_alloc as a buffer grows) run
// through run(), which keeps the first exception and skips every part after it, each thread still
// reaching the region's barriers; rethrow() after the region throws it on.
class RegionFailure {
 public:
  template <typename Part>
  void run(Part&& part) noexcept {
    if (failed_.load()) return;
    try {
      part();
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!first_) first_ = std::current_exception();
      failed_ = true;
    }
  }
  void rethrow() const {
    if (first_) std::rethrow_exception(first_);
  }

 private:
  std::atomic<bool> failed_{false};
  std::mutex mutex_;
  std::exception_ptr first_;
};

}  // namespace osao
