#pragma once
// Fork-join over index ranges. Work is cut into chunks whose boundaries do not depend on the
// thread count, and every chunk writes only its own output, merged by the caller in chunk order:
// results are bit-identical for any number of threads. The threads come from the caller's pool
// (threads.hpp).
#include <cutcell/threads.hpp>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace cutcell {

inline int resolve_threads(int requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw ? int(hw) : 1;
}

// The helpers a command's pool starts before its first stage (ThreadPool(helpers)): one fewer than
// the threads requested, at most one fewer than the cores (a loop asks for no more helpers than it
// has chunks, so more threads than cores may never all be used).
inline std::size_t ready_helpers(int requested) {
  return std::size_t(std::min(resolve_threads(requested), resolve_threads(0)) - 1);
}

// `requested` threads (0: all cores) from `pool`, or from a pool of each call's own without one.
inline Threads threads_from(int requested, ThreadPool* pool) {
  return pool ? Threads(resolve_threads(requested), *pool) : Threads(resolve_threads(requested));
}

// Calls fn(chunk) for chunk = 0..chunks-1 on up to `threads` threads. An exception thrown by a
// chunk is rethrown here after all threads have stopped.
template <class Fn>
void parallel_for(std::size_t chunks, Threads threads, Fn&& fn) {
  const std::size_t workers = std::min<std::size_t>(std::size_t(threads.count()), chunks);
  if (workers <= 1) {
    for (std::size_t c = 0; c < chunks; ++c) fn(c);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::size_t error_chunk = chunks;
  std::mutex error_mutex;
  auto work = [&] {
    for (std::size_t c; (c = next.fetch_add(1)) < chunks;) {
      try {
        fn(c);
      } catch (...) {
        // Chunks below c were claimed before it and still finish, so the error reported is the
        // one of the lowest failing chunk: the same message for any thread count.
        std::lock_guard lock(error_mutex);
        if (c < error_chunk) error = std::current_exception(), error_chunk = c;
        next = chunks;
      }
    }
  };
  const std::function<void()> task = work;
  threads.run(workers - 1, task, task);
  if (error) std::rethrow_exception(error);
}

// Calls fn(chunk, out) for every chunk of `outputs`, with `out` a local moved in from
// outputs[chunk] and back when fn returns. The outputs sit side by side in one array: a chunk that
// grows its vectors in place writes their end pointers next to another thread's, and the shared
// cache line then travels between the cores with every push_back (that had halved the clip
// stage's gain from a second thread).
template <class T, class Fn>
void parallel_fill(std::vector<T>& outputs, Threads threads, Fn&& fn) {
  parallel_for(outputs.size(), threads, [&](std::size_t chunk) {
    T out = std::move(outputs[chunk]);
    fn(chunk, out);
    outputs[chunk] = std::move(out);
  });
}

// Runs `beside` on a second thread while `main` runs on this one (one after the other when
// threads < 2), and rethrows the first exception of either once both have stopped. For a task that
// can go along with one that uses a single thread (the union's corefinement).
template <class Main, class Beside>
void run_beside(Threads threads, Main&& main, Beside&& beside) {
  if (threads.count() < 2) {
    main();
    beside();
    return;
  }
  std::exception_ptr beside_error, main_error;
  threads.run(
      1,
      [&] {
        try {
          beside();
        } catch (...) {
          beside_error = std::current_exception();
        }
      },
      [&] {
        try {
          main();
        } catch (...) {
          main_error = std::current_exception();
        }
      });
  if (main_error) std::rethrow_exception(main_error);
  if (beside_error) std::rethrow_exception(beside_error);
}

// Splits [0, n) into chunks of about `grain` items (independent of the thread count).
inline std::vector<std::size_t> chunk_bounds(std::size_t n, std::size_t grain) {
  std::vector<std::size_t> b{0};
  for (std::size_t s = grain; s < n; s += grain) b.push_back(s);
  b.push_back(n);
  return b;
}

// Sorts v by `less` on up to `threads` threads: runs of a fixed size are sorted side by side and
// merged pairwise, so the result (also the order of equal elements) is the same for any count.
template <class T, class Less>
void parallel_sort(std::vector<T>& v, Less less, Threads threads) {
  constexpr std::size_t kRun = std::size_t(1) << 16;
  auto bounds = chunk_bounds(v.size(), kRun);
  parallel_for(bounds.size() - 1, threads, [&](std::size_t c) { std::sort(v.begin() + std::ptrdiff_t(bounds[c]), v.begin() + std::ptrdiff_t(bounds[c + 1]), less); });
  if (bounds.size() <= 2) return;
  std::vector<T> buffer(v.size());
  while (bounds.size() > 2) {
    std::vector<std::size_t> next{0};
    for (std::size_t c = 2; c < bounds.size(); c += 2) next.push_back(bounds[c]);
    if (next.back() != v.size()) next.push_back(v.size());
    parallel_for(next.size() - 1, threads, [&](std::size_t m) {
      const std::size_t b = bounds[2 * m], mid = bounds[2 * m + 1], e = next[m + 1];
      std::merge(v.begin() + std::ptrdiff_t(b), v.begin() + std::ptrdiff_t(mid), v.begin() + std::ptrdiff_t(mid), v.begin() + std::ptrdiff_t(e),
                 buffer.begin() + std::ptrdiff_t(b), less);
    });
    v.swap(buffer);
    bounds = std::move(next);
  }
}

}  // namespace cutcell
