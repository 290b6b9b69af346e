#include "huge_pages.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

namespace osao {

bool huge_pages_for_malloc() {
  std::ifstream f("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string mode((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (mode.find("[madvise]") == std::string::npos) return true;  // `always`, or none at all
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  return tunables && std::strstr(tunables, "glibc.malloc.hugetlb=") &&
         !std::strstr(tunables, "glibc.malloc.hugetlb=0");
}

void advise_huge_pages(void* p, size_t bytes) {
  if (bytes == 0) return;
  const uintptr_t page = uintptr_t(sysconf(_SC_PAGESIZE));
  const uintptr_t lo = uintptr_t(p) & ~(page - 1);
  const uintptr_t hi = (uintptr_t(p) + bytes + page - 1) & ~(page - 1);
  madvise(reinterpret_cast<void*>(lo), hi - lo,
          MADV_HUGEPAGE);  // advice: its failure costs nothing
}

void restart_with_huge_pages(char** argv) {
  if (std::getenv("GLIBC_TUNABLES")) return;  // the user's own choice stands
  setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", 1);
  execv("/proc/self/exe", argv);  // returns only if it failed: go on without
}

}  // namespace osao
