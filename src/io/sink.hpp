#pragma once
// Binary output through a 1 MiB buffer: per-value ostream::write calls cost more than the data
// (the ASM writers' stream write per value took as long as a step's quality figures).
#include <cstddef>
#include <cstring>
#include <memory>
#include <ostream>
#include <type_traits>

namespace cutcell::io {

class Sink {
 public:
  explicit Sink(std::ostream& o) : o_(o), buf_(std::make_unique_for_overwrite<char[]>(kSize)) {}
  Sink(const Sink&) = delete;
  // Flushing may throw (disk full), and a destructor must not (it would end the program before
  // the error could be reported and the temporary files removed): every writer calls flush()
  // itself, and what is left in the buffer of a failed writer is dropped with it.
  void bytes(const void* p, std::size_t n) {
    if (used_ + n > kSize) flush();
    if (n >= kSize) {
      o_.write(static_cast<const char*>(p), std::streamsize(n));
      return;
    }
    std::memcpy(buf_.get() + used_, p, n);
    used_ += n;
  }
  void flush() {
    o_.write(buf_.get(), std::streamsize(used_));
    used_ = 0;
  }

 private:
  static constexpr std::size_t kSize = 1 << 20;
  std::ostream& o_;
  std::unique_ptr<char[]> buf_;
  std::size_t used_ = 0;
};

template <class T>
void put(Sink& o, const T& v) {
  static_assert(std::is_trivially_copyable_v<T>);
  o.bytes(&v, sizeof v);
}

}  // namespace cutcell::io
