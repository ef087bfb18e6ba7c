// pthread_once for the static cutcell command (linked with -Wl,--wrap=pthread_once, see
// CMakeLists.txt), under std::call_once: CGAL's lazy exact numbers and points (Epeck: the union's
// corefinement and rounding, the Nef oracle of --verify nef) take their exact value through
// std::call_once, once per object.
// glibc's pthread_once ends every first call with a FUTEX_WAKE system call whether or not a thread
// waits, about 1.4 us on this virtual machine; this one wakes only where a thread waits
// (std::atomic's notify_all keeps a count of the waiters). Only libstdc++'s code and ours call
// pthread_once by that name (glibc's own once-controls go through __pthread_once, which is left
// alone), so every control it sees is in its own encoding: 0 (PTHREAD_ONCE_INIT), running, done.
#include <pthread.h>

#include <atomic>

namespace {
constexpr int kNotRun = 0, kRunning = 1, kDone = 2;
static_assert(sizeof(pthread_once_t) == sizeof(int) && alignof(pthread_once_t) >= alignof(int));
}  // namespace

extern "C" int __wrap_pthread_once(pthread_once_t* control, void (*init)()) {
  std::atomic_ref<int> state(*reinterpret_cast<int*>(control));
  int s = state.load(std::memory_order_acquire);
  for (;;) {
    if (s == kDone) return 0;
    if (s == kNotRun) {
      if (state.compare_exchange_weak(s, kRunning, std::memory_order_acquire, std::memory_order_acquire)) break;
      continue;  // s holds what another thread made of it
    }
    state.wait(kRunning, std::memory_order_acquire);  // s == kRunning: another thread runs init
    s = state.load(std::memory_order_acquire);
  }
  try {
    init();
  } catch (...) {
    // std::call_once's rule: a call that throws leaves the flag to the next caller.
    state.store(kNotRun, std::memory_order_release);
    state.notify_all();
    throw;
  }
  state.store(kDone, std::memory_order_release);
  state.notify_all();
  return 0;
}
