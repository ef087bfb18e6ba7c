#include <cutcell/buffer.hpp>

#include <sys/mman.h>

#include <cstdlib>
#include <new>

namespace cutcell {
namespace {
// Below this, calloc (the heap's own zeroing is cheap for small blocks, and a mapping per block
// would waste most of a page).
constexpr std::size_t kMapped = std::size_t(2) << 20;
}  // namespace

void* allocate_zeroed(std::size_t bytes) {
  if (bytes < kMapped) {
    if (void* p = std::calloc(bytes ? bytes : 1, 1)) return p;
    throw std::bad_alloc();
  }
  void* p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
  // 512 times fewer first-touch faults where the kernel has huge pages; a refusal leaves plain ones.
  ::madvise(p, bytes, MADV_HUGEPAGE);
  return p;
}

void free_zeroed(void* p, std::size_t bytes) noexcept {
  if (!p) return;
  if (bytes < kMapped) std::free(p);
  else ::munmap(p, bytes);
}

}  // namespace cutcell
