// Transparent huge pages for malloc'd memory. llvmpipe's render targets are malloc'd by Mesa;
// on 4 KiB pages it drew and read back several times slower (bench/RESULTS.md). On Debian the
// kernel gives huge pages only where asked (`madvise` mode), and glibc asks only when
// GLIBC_TUNABLES=glibc.malloc.hugetlb=1 is set when the process starts.
#pragma once

#include <cstddef>
#include <iterator>
#include <new>
#include <type_traits>
#include <vector>

#include "osao_export.h"

namespace osao {

// Asks the kernel to back the pages of [p, p + bytes) with transparent huge pages (madvise
// MADV_HUGEPAGE): where a whole huge page (2 MiB on x86-64) of the range can be, its first touch
// costs one fault instead of 512. Where the kernel cannot, nothing changes.
OSAO_EXPORT void advise_huge_pages(void* p, size_t bytes);

// Memory for a buffer of `bytes`: from 1 MiB on, a mapping of its own that starts on a huge-page
// boundary, its length whole huge pages (at most twice `bytes`: a touched huge page is resident
// whole), advised huge pages; all of it can then be on huge pages, where a malloc'd block starts
// anywhere and only its 2 MiB-aligned interior could be (a first cull faulted thousands of small
// pages: bench/RESULTS.md, "Numbers that were in comments"). Smaller ones from operator new. Throws
// std::bad_alloc. Given back by free_on_huge_pages with the same size. AddressSanitizer sees the
// slack past `bytes` as poisoned, but LeakSanitizer does not scan these mappings: hold no
// pointers to heap memory in them.
OSAO_EXPORT void* allocate_on_huge_pages(size_t bytes);
OSAO_EXPORT void free_on_huge_pages(void* p, size_t bytes) noexcept;

// The allocator of osao's own large buffers that live from frame to frame (the culler's per
// pixel and per sphere, the density volumes), through allocate_on_huge_pages.
template <typename T>
struct HugePageAllocator {
  using value_type = T;
  using is_always_equal = std::true_type;
  HugePageAllocator() = default;
  template <typename U>
  HugePageAllocator(const HugePageAllocator<U>&) {}
  T* allocate(size_t n) {
    if (n > size_t(-1) / sizeof(T)) throw std::bad_alloc();
    return static_cast<T*>(allocate_on_huge_pages(n * sizeof(T)));
  }
  void deallocate(T* p, size_t n) noexcept { free_on_huge_pages(p, n * sizeof(T)); }
};
template <typename T, typename U>
bool operator==(const HugePageAllocator<T>&, const HugePageAllocator<U>&) {
  return true;
}
template <typename T, typename U>
bool operator!=(const HugePageAllocator<T>&, const HugePageAllocator<U>&) {
  return false;
}
template <typename T>
using HugePageVector = std::vector<T, HugePageAllocator<T>>;

// v.reserve(n) for osao's large per-frame buffers that callers hand in as std::vector (pictures,
// packed spheres): the new memory is advised huge pages before anything touches it: the first
// touch of each small page costs microseconds, which made a first frame's buffers cost tens of
// milliseconds.
template <typename T>
void reserve_on_huge_pages(std::vector<T>& v, size_t n) {
  if (n <= v.capacity()) return;
  if (n * sizeof(T) < (size_t(1) << 21)) return v.reserve(n);
  std::vector<T> grown;
  grown.reserve(n);
  advise_huge_pages(grown.data(), n * sizeof(T));
  grown.insert(grown.end(), std::make_move_iterator(v.begin()), std::make_move_iterator(v.end()));
  v.swap(grown);
}

// v.resize(n), its new memory advised as reserve_on_huge_pages does.
template <typename T>
void resize_on_huge_pages(std::vector<T>& v, size_t n) {
  reserve_on_huge_pages(v, n);
  v.resize(n);
}

// Whether malloc'd memory may get huge pages here: the kernel's mode is `always`, or glibc was
// started with the tunable (also true where the kernel has none to give: nothing to gain).
OSAO_EXPORT bool huge_pages_for_malloc();

// For programs' main, before anything else (MPI_Init included): starts the program again with
// the tunable when GLIBC_TUNABLES is unset; returns only if it was set (or the exec failed).
OSAO_EXPORT void restart_with_huge_pages(char** argv);

}  // namespace osao
