// Transparent huge pages for malloc'd memory. llvmpipe's render targets are malloc'd by Mesa;
// on 4 KiB pages it drew and read back 2-3x slower (bench/RESULTS.md). On Debian the kernel
// gives huge pages only where asked (`madvise` mode), and glibc asks only when
// GLIBC_TUNABLES=glibc.malloc.hugetlb=1 is set when the process starts.
#pragma once

#include "osao_export.h"

namespace osao {

// Whether malloc'd memory may get huge pages here: the kernel's mode is `always`, or glibc was
// started with the tunable (also true where the kernel has none to give: nothing to gain).
OSAO_EXPORT bool huge_pages_for_malloc();

// For programs' main, before anything else (MPI_Init included): starts the program again with
// the tunable when GLIBC_TUNABLES is unset; returns only if it was set (or the exec failed).
OSAO_EXPORT void restart_with_huge_pages(char** argv);

}  // namespace osao
