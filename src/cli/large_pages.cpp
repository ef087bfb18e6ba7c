// Large blocks on transparent huge pages, for the CLI only.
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
//
// Left out of sanitizer builds: their allocators check new/delete pairs themselves.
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
