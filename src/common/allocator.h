// Allocator settings for the command-line programs (gltf-tdct, tdct_bench_encode): call first thing in main().
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#if defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace tdct {

// The encoder allocates and frees many buffers of megabytes (spectra, residuals, decoded frames). By default glibc
// maps each large one anew and returns freed heap tops to the system, so every buffer costs its pages' faults
// again, and a fault per 4 kB page is most of the cost of first use (on this project's 2-core VMs a third of the
// CPU time of cow.glb was page faults and the zeroing around them). So: keep freed memory for reuse (no mmap,
// which would also serve buffers above the largest mmap threshold, 32 MB; no trimming), in one arena (the
// threads allocate a few large buffers, not many small ones, so they do not contend), and ask for transparent
// huge pages on the heap (one fault per 2 MB where the system allows them on request, as glibc's own
// glibc.malloc.hugetlb=1 tunable does): the heap is grown once by a large pad, which only reserves addresses,
// and that range is marked.
inline void tune_allocator() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_ARENA_MAX, 1);
#if defined(MADV_HUGEPAGE)
  constexpr size_t kPad = size_t(512) << 20, kHugePage = size_t(2) << 20;
  mallopt(M_TOP_PAD, int(kPad));
  char* const before = static_cast<char*>(sbrk(0));
  // More than the heap can have left from before main(): grows it by this and the pad (addresses, not memory).
  // volatile: a malloc whose result is only freed may be left out by the compiler.
  void* volatile probe = std::malloc(size_t(64) << 20);
  char* const after = static_cast<char*>(sbrk(0));
  if (before != reinterpret_cast<char*>(-1) && after > before) {
    char* const first = reinterpret_cast<char*>((reinterpret_cast<uintptr_t>(before) + kHugePage - 1) & ~(kHugePage - 1));
    if (after > first) madvise(first, size_t(after - first), MADV_HUGEPAGE);  // advice only: no error to handle
  }
  std::free(probe);
  // Later growth as usual: a failed reservation of that size (strict overcommit) must not fail small allocations.
  mallopt(M_TOP_PAD, 128 << 10);
#endif
#endif
}

}  // namespace tdct
