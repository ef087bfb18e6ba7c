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
#include <sys/mman.h>

#include <cstdint>
#include <cstdlib>

namespace {
constexpr std::uintptr_t kHugePage = std::uintptr_t(2) << 20;

void advise_huge_pages(void* p, std::size_t n) {
  const auto begin = (reinterpret_cast<std::uintptr_t>(p) + kHugePage - 1) & ~(kHugePage - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(p) + n) & ~(kHugePage - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // a refusal leaves plain pages
}
}  // namespace

// ASM maps step after step with the same buffer sizes; glibc hands blocks above its mmap
// threshold back to the kernel when freed, and trims the heap top above 128 KiB, so every step
// faulted in (and the kernel zeroed) fresh pages: 15-17 ms a step at 129,500 cells, 9.5 ms with
// freed blocks kept for the next step (peak memory 164 -> 191 MB). Not used by `mesh`: one pass,
// where retained blocks would only raise the peak.
// The first step still faulted in its many small buffers (945 faults, 14 ms against 4-7 ms for
// the next steps): 30 MiB at the heap top are marked for huge pages and freed again, so they stay
// in the heap and the small blocks cut from them fault once per 2 MiB (237 faults, 6-7.5 ms; the
// rest are the worker threads' own malloc arenas, which one shared arena would serialise).
void cutcell::cli::reuse_freed_memory() {
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest; bigger blocks are still mapped
  ::mallopt(M_TRIM_THRESHOLD, 1 << 30);
  constexpr std::size_t kArena = 30 << 20;  // below the mmap threshold: from the heap itself
  if (void* p = std::malloc(kArena)) {
    advise_huge_pages(p, kArena);
    std::free(p);
  }
}

// The replacement operator new is left out of sanitizer builds: their allocators check new/delete
// pairs themselves.
#if !defined(__SANITIZE_ADDRESS__) && !defined(CUTCELL_NO_LARGE_PAGES)

#include <sys/mman.h>

#include <cstdint>
#include <cstdlib>
#include <new>

namespace {
constexpr std::size_t kLargeBlock = kHugePage;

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
