// The thread pool and the loops on it under ThreadSanitizer (scripts/test-sanitized builds this
// alone: the library's other code is single-threaded per chunk and checked by ASan there). Exits
// non-zero when a loop's result or error is wrong; TSan fails the run on a data race.
#include <cutcell/parallel.hpp>

#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

using namespace cutcell;

int main() {
  ThreadPool pool;
  std::vector<long> v(10000, 0);
  int errors = 0;
  for (int round = 0; round < 200; ++round) {
    parallel_for(v.size(), Threads(3, pool), [&](std::size_t k) { v[k] += long(k); });
    run_beside(
        Threads(2, pool), [&] { parallel_for(100, Threads(2, pool), [&](std::size_t k) { v[k] += 1; }); },
        [&] { parallel_for(100, Threads(2, pool), [&](std::size_t k) { v[k + 200] += 1; }); });
    try {
      parallel_for(64, Threads(2, pool), [](std::size_t k) {
        if (k % 16 == 3) throw std::runtime_error(std::to_string(k));
      });
      ++errors;
    } catch (const std::runtime_error& e) {
      errors += std::string(e.what()) != "3";
    }
  }
  parallel_for(v.size(), Threads(3), [&](std::size_t k) { v[k] -= 1; });  // a pool of the call's own
  for (std::size_t k = 0; k < v.size(); ++k) {
    const long want = 200 * long(k) + ((k < 100 || (k >= 200 && k < 300)) ? 200 : 0) - 1;
    if (v[k] != want) {
      std::fprintf(stderr, "thread_pool_stress: v[%zu] = %ld, want %ld\n", k, v[k], want);
      return 1;
    }
  }
  if (errors) {
    std::fprintf(stderr, "thread_pool_stress: %d loops rethrew no error or the wrong one\n", errors);
    return 1;
  }
  if (pool.size() != 3) {
    std::fprintf(stderr, "thread_pool_stress: %zu threads in the pool, want 3\n", pool.size());
    return 1;
  }
  // Claims on the cores (the union's corefinements) while a thread beside waits for a core between
  // its steps (the self-intersection tests): no race, no waiter left behind.
  CoreClaims claims(2);
  std::vector<long> claimed(2, 0);
  long beside_steps = 0;
  for (int round = 0; round < 100; ++round)
    run_beside(
        Threads(2, pool),
        [&] {
          parallel_for(2, Threads(2, pool), [&](std::size_t k) {
            const CoreClaims::Claim core(&claims);
            for (int i = 0; i < 100; ++i) claimed[k] += i;
          });
        },
        [&] {
          for (int i = 0; i < 20; ++i) claims.wait_for_a_core(), ++beside_steps;
        });
  if (claimed[0] != 100 * 4950 || claimed[1] != 100 * 4950 || beside_steps != 100 * 20) {
    std::fprintf(stderr, "thread_pool_stress: claims' loops %ld %ld, steps beside %ld\n", claimed[0], claimed[1], beside_steps);
    return 1;
  }
  // Helpers started with the pool, then loops back to back: each task handed to a helper that is
  // still spinning after its last, and the caller spinning for its helpers' ends.
  {
    ThreadPool ready(2);
    std::vector<long> w(64, 0);
    for (int round = 0; round < 2000; ++round) parallel_for(w.size(), Threads(3, ready), [&](std::size_t k) { w[k] += 1; });
    for (std::size_t k = 0; k < w.size(); ++k)
      if (w[k] != 2000) {
        std::fprintf(stderr, "thread_pool_stress: w[%zu] = %ld after back-to-back loops, want 2000\n", k, w[k]);
        return 1;
      }
    if (ready.size() != 2) {
      std::fprintf(stderr, "thread_pool_stress: %zu threads in a pool started with 2, want 2\n", ready.size());
      return 1;
    }
  }
  std::puts("thread_pool_stress: passed");
  return 0;
}
