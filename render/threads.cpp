#include "threads.h"

#include <omp.h>
#include <pthread.h>

#include <algorithm>
#include <atomic>

namespace osao {

namespace {
std::atomic<int> budget{0};

// GNU OpenMP's thread pool does not survive fork(): in a child of a process that had run a team,
// a team of more than one thread waits for ever (Python's multiprocessing forks by default). A
// child runs osao's loops on its own thread; one thread needs no pool.
// Only where this process ran a team (a child of a parent that merely imported osao keeps its
// threads).
std::atomic<bool> forked{false}, ran_team{false};
const bool watching_fork = pthread_atfork(nullptr, nullptr, [] { forked = ran_team.load(); }) == 0;
}  // namespace

void set_thread_budget(int threads) {
  budget = std::max(0, threads);
}

int thread_budget() {
  if (forked.load()) return 1;
  int most = omp_get_max_threads();
  int b = budget.load();
  const int threads = std::max(1, b > 0 ? std::min(b, most) : most);
  if (threads > 1) ran_team = true;  // asked for: the pool is made at the region that follows
  return threads;
}

}  // namespace osao
