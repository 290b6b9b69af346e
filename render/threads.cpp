#include "threads.h"

#include <omp.h>

#include <algorithm>
#include <atomic>

namespace osao {

namespace {
std::atomic<int> budget{0};
}

void set_thread_budget(int threads) {
  budget = std::max(0, threads);
}

int thread_budget() {
  int most = omp_get_max_threads();
  int b = budget.load();
  return std::max(1, b > 0 ? std::min(b, most) : most);
}

}  // namespace osao
