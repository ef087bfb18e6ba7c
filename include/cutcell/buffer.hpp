#pragma once
// A std::vector whose resize() leaves new elements default-initialised (for Vec3 and BodyFace:
// untouched) instead of zeroing them. The stages that fill a large array side by side size it
// first; a value-initialising resize wrote every byte on one thread, so the kernel's first-touch
// page faults (and their zeroing of the pages, slow on the virtual machines this runs on) all
// happened there, before the threads wrote the same bytes again.
#include <cstddef>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

namespace cutcell {

template <class T>
struct DefaultInitAllocator : std::allocator<T> {
  using value_type = T;
  DefaultInitAllocator() = default;
  template <class U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

template <class T>
using Buffer = std::vector<T, DefaultInitAllocator<T>>;

// Fresh zeroed memory straight from the kernel (an anonymous mapping, marked for huge pages when
// large): a page is faulted in (and zeroed by the kernel) only where something is written, and
// reads of the rest map the shared zero page. Defined in src/mesh/zeroed_memory.cpp.
void* allocate_zeroed(std::size_t bytes);
void free_zeroed(void* p, std::size_t bytes) noexcept;

// n zeros, for the dense per-cell arrays, whose zero is the common value (outer, body 0): an
// assign() wrote all 3 bytes a cell on one thread before the stages wrote the few that are not
// zero (3 GB and about 5 s at 10^9 cells). A fixed size: no resize that could leave old values
// where zeros are expected.
template <class T>
class ZeroedArray {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_default_constructible_v<T>);

 public:
  ZeroedArray() = default;
  explicit ZeroedArray(std::size_t n) : data_(static_cast<T*>(allocate_zeroed(n * sizeof(T))), Free{n * sizeof(T)}), size_(n) {}
  T& operator[](std::size_t i) { return data_.get()[i]; }
  const T& operator[](std::size_t i) const { return data_.get()[i]; }
  T* data() { return data_.get(); }
  const T* data() const { return data_.get(); }
  std::size_t size() const { return size_; }
  T* begin() { return data(); }
  T* end() { return data() + size_; }
  const T* begin() const { return data(); }
  const T* end() const { return data() + size_; }

 private:
  struct Free {
    std::size_t bytes = 0;
    void operator()(T* p) const noexcept { free_zeroed(p, bytes); }
  };
  std::unique_ptr<T, Free> data_;
  std::size_t size_ = 0;
};

}  // namespace cutcell
