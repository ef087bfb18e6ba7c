// The CLI's allocator policy: huge pages for malloc's heaps and for large blocks, and (for ASM)
// freed memory kept for reuse.
//
// Why: on the virtual machines this runs on, a first touch of a 4 KiB page costs about 10 us, and
// a 16-million-cell run touches about 1 GB: 260,000 faults, more system time than the meshing
// itself, and the threads queue on the page-fault lock (clip stage 2.4 s on 2 threads, 0.95 s
// with huge pages; the effect of glibc's tunable glibc.malloc.hugetlb=1). Blocks of 2 MiB and
// more (the dense per-cell arrays, the body-face buffers) have the 2 MiB pages inside them marked
// for huge pages, so they fault 512 times less often.
// The blocks themselves come from malloc exactly as before (advice changes no address).
#include "cli/commands.hpp"

#include <malloc.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

// ASM maps step after step with the same buffer sizes; glibc hands blocks above its mmap
// threshold back to the kernel when freed, and trims the heap top above 128 KiB, so every step
// faulted in (and the kernel zeroed) fresh pages: 15-17 ms a step at 129,500 cells, 9.5 ms with
// freed blocks kept for the next step (peak memory 164 -> 191 MB). `mesh` too: its stages free
// chunk buffers that the next stage allocates again (the clip stage's chunks, then the finish
// chunks, then the writers' rows). A/B in one loop (same binary, the settings by tunables, output
// on tmpfs, 2 threads): clip stage at 3.5 million cells turbine 0.30-0.35 -> 0.20-0.22 s, fandisk
// 0.25 -> 0.17 s, pulley 0.39-0.42 -> 0.33-0.35 s; at 16 million cells pulley wall 1.63-2.01 ->
// 1.43-1.47 s in three of four pairs; peak memory 3-10% higher.
// The first step's many small buffers fault in less since the heaps use huge pages (below).
//
// The heaps grow 64 MiB at a time (glibc's default: 128 KiB beyond the request), so that their
// growth is in whole huge pages where the kernel has them: the casting set at 129,500 cells
// faulted 5,000 times, 560 times so (most were 4 KiB pages at the heap's top, each grown a little).
// Only the address space is taken: pages are touched as the blocks are used (peak memory +5 MiB
// at 16 million cells). A/B in one loop (the same binary, the setting by tunable, 2 threads,
// output on tmpfs, medians of per-round differences): at 129,500 cells pulley total -13 ms (9 of
// 9), casting set -34 ms (6 of 9, its union -24); at 3.5 million -21 and -36 ms; at 16 million
// -19 and -38 ms; 4 MiB gained half as much, 256 MiB no more than 64.
//
// The main heap starts where the program's data ends, not on a 2 MiB boundary, and its first 2 MiB
// or so are not advised for huge pages (glibc advises what the heap grows by, and a huge page needs
// a whole 2 MiB inside advised memory, untouched): blocks there come in 4 KiB pages, and that is
// where the reader's first blocks went (its table of positions, the triangles, the vertices: 500
// of the pulley's 920 faults at 129,500 cells, about 10 us each, on the serial path). A pad that is
// never touched past its first bytes now fills the heap up to the first huge page of its growth:
// the pulley's run faults 410 times. A/B in one loop (9 rounds, 129,500 cells): read -4.6 ms
// pulley, -5.5 turbine, -6.9 fandisk_large, -3.7 the casting set (9 of 9 each).
cutcell::cli::HeapPad cutcell::cli::tune_heap_for_reuse_and_growth() {
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest; bigger blocks are still mapped
  ::mallopt(M_TRIM_THRESHOLD, 1 << 30);
  ::mallopt(M_TOP_PAD, 64 << 20);
  HeapPad pad(nullptr, &std::free);
#if !defined(__SANITIZE_ADDRESS__) && !defined(CUTCELL_NO_LARGE_PAGES)
  // A block larger than any freed yet comes from the heap's top, which it shows; freed, it joins
  // the top again. The pad reaches to the first huge page above the heap's end, where the heap's
  // next growth (which glibc advises for huge pages) begins: the pages below it were touched
  // already, or lie in a huge page that the heap did not wholly hold when it was first touched.
  constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
  void* probe = std::malloc(1 << 20);
  if (!probe) return pad;
  const auto top = reinterpret_cast<std::uintptr_t>(probe);
  std::free(probe);
  const auto end = reinterpret_cast<std::uintptr_t>(::sbrk(0));  // only asks where the heap ends
  // No pad (the heap as before) where the probe came from elsewhere than the top, or had to grow
  // the heap (by 64 MiB) itself.
  if (end == std::uintptr_t(-1) || end < top || end - top > (std::uintptr_t(64) << 20)) return pad;
  pad.reset(std::malloc((end + kHuge - 1) / kHuge * kHuge - top));
#endif
  return pad;
}

// glibc's malloc can ask for huge pages for its own heaps (the tunable glibc.malloc.hugetlb=1):
// that covers what the advice below cannot, the small blocks and the worker threads' arenas.
// Pulley at 3.5 million cells on one thread: 38,400 -> 11,600 page faults, 1.22 -> 0.91 s CPU;
// 16 million cells on two threads, A/B in one loop: wall 10-25% lower. Tunables are read only
// when a process starts, so the CLI starts itself once more with the tunable added. A user's own
// setting of it (glibc.malloc.hugetlb=0, say) is left alone, and where the restart is impossible
// (no /proc) the run goes on as it is. The union's triangulation does not change (checked on the
// casting set, 1 and 2 threads, with and without).
void cutcell::cli::restart_with_huge_page_heap(char** argv) {
#if !defined(__SANITIZE_ADDRESS__) && !defined(CUTCELL_NO_LARGE_PAGES)
  const char* before = std::getenv("GLIBC_TUNABLES");
  if (before && std::strstr(before, "glibc.malloc.hugetlb")) return;  // set already: by us or by the user
  const std::string saved = before ? before : "";
  const std::string value = saved.empty() ? "glibc.malloc.hugetlb=1" : saved + ":glibc.malloc.hugetlb=1";
  if (::setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  ::execv("/proc/self/exe", argv);
  if (before) ::setenv("GLIBC_TUNABLES", saved.c_str(), 1);  // not restarted: as before
  else ::unsetenv("GLIBC_TUNABLES");
#else
  (void)argv;
#endif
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
