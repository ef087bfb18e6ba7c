// The CLI's allocator policy: huge pages for large blocks, and (for ASM) freed memory kept for reuse.
//
// Why: on the virtual machines this runs on, a first touch of a 4 KiB page costs about 10 us, and
// a 16-million-cell run touches about 1 GB: 260,000 faults, more system time than the meshing
// itself, and the threads queue on the page-fault lock (clip stage 2.4 s on 2 threads, 0.95 s
// with huge pages; the effect of glibc's tunable glibc.malloc.hugetlb=1). Blocks of 2 MiB and
// more (the dense per-cell arrays, the body-face buffers) have the 2 MiB pages inside them marked
// for huge pages, so they fault 512 times less often.
//
// The blocks themselves come from malloc exactly as before, unaligned: CGAL's corefinement breaks
// ties by comparing box addresses across two arrays, so the union's triangulation depends on the
// heap layout, and aligning blocks to 2 MiB made that layout depend on where ASLR put the heap
// (a different union in every run). Advice changes no address.
#include "cli/commands.hpp"

#include <malloc.h>

// ASM maps step after step with the same buffer sizes; glibc hands blocks above its mmap
// threshold back to the kernel when freed, and trims the heap top above 128 KiB, so every step
// faulted in (and the kernel zeroed) fresh pages: 15-17 ms a step at 129,500 cells, 9.5 ms with
// freed blocks kept for the next step (peak memory 164 -> 191 MB). Not used by `mesh`: one pass,
// where retained blocks would only raise the peak.
void cutcell::cli::reuse_freed_memory() {
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest; bigger blocks are still mapped
  ::mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

// The replacement operator new is left out of sanitizer builds: their allocators check new/delete
// pairs themselves.
#if !defined(__SANITIZE_ADDRESS__) && !defined(CUTCELL_NO_LARGE_PAGES)

#include <sys/mman.h>

#include <cstdint>
#include <cstdlib>
#include <new>

namespace {
constexpr std::uintptr_t kHugePage = std::uintptr_t(2) << 20;
constexpr std::size_t kLargeBlock = kHugePage;

void advise_huge_pages(void* p, std::size_t n) {
  const auto begin = (reinterpret_cast<std::uintptr_t>(p) + kHugePage - 1) & ~(kHugePage - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(p) + n) & ~(kHugePage - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // a refusal leaves plain pages
}

void* allocate(std::size_t n) {
  void* p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  if (n >= kLargeBlock) advise_huge_pages(p, n);
  return p;
}
}  // namespace

void* operator new(std::size_t n) { return allocate(n); }
void* operator new[](std::size_t n) { return allocate(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

#endif
