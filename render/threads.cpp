#include "threads.h"

#include <omp.h>
#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace osao {

namespace {
std::atomic<int> budget{0};
std::atomic<int> startable{0};  // 0: not probed; else the threads a team can have here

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
  if (const int can = startable.load(); can > 0) most = std::min(most, can);
  int b = budget.load();
  const int threads = std::max(1, b > 0 ? std::min(b, most) : most);
  if (threads > 1) ran_team = true;  // asked for: the pool is made at the region that follows
  return threads;
}

namespace {

// GNU OpenMP's stack for its threads: OMP_STACKSIZE (or GOMP_STACKSIZE), a number with B, K, M
// or G (K without); 0 when unset, where it takes the system's default (RLIMIT_STACK's).
size_t openmp_stack_size() {
  for (const char* name : {"OMP_STACKSIZE", "GOMP_STACKSIZE"}) {
    const char* v = std::getenv(name);
    if (!v || !*v) continue;
    char* end = nullptr;
    const unsigned long long n = std::strtoull(v, &end, 10);
    while (*end == ' ') ++end;
    const char unit = char(std::toupper((unsigned char)*end));
    const unsigned long long scale = unit == 'B'   ? 1
                                     : unit == 'M' ? 1ULL << 20
                                     : unit == 'G' ? 1ULL << 30
                                                   : 1ULL << 10;
    return size_t(n * scale);
  }
  return 0;
}

}  // namespace

std::string ready_thread_pool() {
  const int want = thread_budget();
  if (want <= 1 || startable.load() > 0) return "";
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  const size_t stack = openmp_stack_size();
  if (stack) pthread_attr_setstacksize(&attr, stack);
  size_t stack_used = stack;
  if (!stack_used) pthread_attr_getstacksize(&attr, &stack_used);
  // All at once, as a team holds them: each waits on the lock until the last is started.
  static pthread_mutex_t hold = PTHREAD_MUTEX_INITIALIZER;
  pthread_mutex_lock(&hold);
  std::vector<pthread_t> started;
  int refused = 0;
  for (int k = 1; k < want; ++k) {
    pthread_t t;
    refused = pthread_create(
        &t, &attr,
        [](void*) -> void* {
          pthread_mutex_lock(&hold);
          pthread_mutex_unlock(&hold);
          return nullptr;
        },
        nullptr);
    if (refused) break;
    started.push_back(t);
  }
  pthread_mutex_unlock(&hold);
  for (pthread_t t : started) pthread_join(t, nullptr);
  pthread_attr_destroy(&attr);
  const int can = int(started.size()) + 1;
  startable = can;
  // The pool is made now, of threads just seen to start; later teams no larger reuse it.
  if (can > 1) {
#pragma omp parallel num_threads(can)
    {}
  }
  if (!refused) return "";
  return "osao draws on " + std::to_string(can) + " thread" + (can == 1 ? "" : "s") + ", not " +
         std::to_string(want) + ": the system refused to start another (" + std::strerror(refused) +
         "; a limit on processes or tasks, as ulimit -u or a cgroup's pids.max, or the address "
         "space for its stack of " +
         std::to_string(stack_used >> 20) +
         " MiB: ulimit -s, OMP_STACKSIZE). GNU OpenMP would end the run at a thread it cannot "
         "start; give the job more tasks or smaller stacks to draw faster";
}

}  // namespace osao
