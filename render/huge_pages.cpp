#include "huge_pages.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <new>
#include <string>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OSAO_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(OSAO_ASAN)
#include <sanitizer/asan_interface.h>
#else
#define ASAN_POISON_MEMORY_REGION(p, n) ((void)(p), (void)(n))
#define ASAN_UNPOISON_MEMORY_REGION(p, n) ((void)(p), (void)(n))
#endif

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

namespace {
constexpr size_t kHugePage = size_t(1) << 21;  // x86-64's; elsewhere still a valid alignment
constexpr size_t kOwnMapping = size_t(1) << 20;
size_t mapped_length(size_t bytes) {
  return (bytes + kHugePage - 1) / kHugePage * kHugePage;
}
}  // namespace

void* allocate_on_huge_pages(size_t bytes) {
  if (bytes < kOwnMapping) return ::operator new(bytes);
  if (bytes > size_t(-1) / 2) throw std::bad_alloc();
  const size_t length = mapped_length(bytes);
  // A huge page more than needed, then the ends cut off, so that what is kept starts on one.
  void* p =
      mmap(nullptr, length + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
  const uintptr_t start = uintptr_t(p), aligned = (start + kHugePage - 1) & ~(kHugePage - 1);
  // The tail is never empty: aligned - start < kHugePage.
  if (aligned > start) munmap(p, aligned - start);
  munmap(reinterpret_cast<void*>(aligned + length), start + kHugePage - aligned);
  advise_huge_pages(reinterpret_cast<void*>(aligned), length);
  ASAN_POISON_MEMORY_REGION(reinterpret_cast<void*>(aligned + bytes), length - bytes);
  return reinterpret_cast<void*>(aligned);
}

void free_on_huge_pages(void* p, size_t bytes) noexcept {
  if (!p) return;
  if (bytes < kOwnMapping) return ::operator delete(p);
  ASAN_UNPOISON_MEMORY_REGION(p, mapped_length(bytes));
  munmap(p, mapped_length(bytes));
}

void restart_with_huge_pages(char** argv) {
  if (std::getenv("GLIBC_TUNABLES")) return;  // the user's own choice stands
  setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", 1);
  // By the program's own path, so that the process keeps its name (ps, pgrep, top, killall
  // know it; through /proc/self/exe it is "exe"); through that link where the file is gone.
  char path[4096];
  const ssize_t n = readlink("/proc/self/exe", path, sizeof path - 1);
  if (n > 0) {
    path[n] = '\0';
    execv(path, argv);
  }
  execv("/proc/self/exe", argv);  // returns only if it failed: go on without
}

}  // namespace osao
