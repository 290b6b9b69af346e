// How many threads osao's own OpenMP loops use. Several MPI ranks on one node share its cores;
// the adaptor then sets a budget so that osao does not oversubscribe them.
#pragma once

#include "osao_export.h"

namespace osao {

// 0: no budget (omp_get_max_threads()).
OSAO_EXPORT void set_thread_budget(int threads);
// The threads to ask for: the budget, or omp_get_max_threads(), whichever is smaller.
OSAO_EXPORT int thread_budget();

}  // namespace osao
