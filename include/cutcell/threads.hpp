#pragma once
// The threads a stage may use: a count and the pool their helpers come from. One pool serves a
// whole command (read, mesh, write; or every step of `cutcell asm`), so that the 17-21 fork-joins
// of a run reuse threads whose stacks and malloc caches are already in memory instead of starting
// new ones (first touches of memory are most of a small run's cost on this machine).
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

namespace cutcell {

// Threads that wait between tasks. A task always gets a thread at once: an idle one, else a new
// one that stays in the pool afterwards. So a task may itself run tasks on the pool (the union
// beside the self-intersection tests, a parallel loop inside it), no task waits behind another, and
// the concurrency is what the callers ask for, as with threads started for each call.
class ThreadPool {
 public:
  ThreadPool();
  // With `helpers` idle threads started at once, so that the first stage's helpers are running
  // when it hands them work: a thread started there took 0.7-3.4 ms before its first task on this
  // virtual machine (a halted virtual CPU woken for it), on the self-intersection test's critical
  // path; one started beside the reading is up by then (0.03 ms). Where the system refuses a
  // thread, fewer are started: run() starts the rest when it needs them (and reports the refusal).
  explicit ThreadPool(std::size_t helpers);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  // Calls helper() on `helpers` threads of the pool and main() on this one; returns once all
  // have returned. Neither may throw (parallel.hpp's loops catch and rethrow on this thread).
  void run(std::size_t helpers, const std::function<void()>& helper, const std::function<void()>& main);
  // Threads started so far (each idle or busy).
  std::size_t size() const;

 private:
  struct Batch;
  struct Worker;
  void serve(Worker& w);
  void start_worker();  // under mutex_: one more idle thread

  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<Worker>> workers_;
  std::vector<Worker*> idle_;
  std::atomic<bool> stopping_ = false;  // set under mutex_; read without it while spinning
  // Waits spin first (see threads.cpp) only while the busy helpers and a caller leave a core free:
  // not where more threads work than there are cores (the union's corefinements beside the
  // self-intersection tests), whose work a spinning thread would hold up.
  const unsigned cores_;
  std::atomic<unsigned> busy_ = 0;  // helpers with a task; changed under mutex_
};

// A count of threads (this one included, at least 1) and, where there is one, the pool the others
// come from. A count alone (what tests pass) runs each call's helpers in a pool of its own, that
// is on threads started for the call.
class Threads {
 public:
  Threads(int count = 1) : count_(count < 1 ? 1 : count) {}  // NOLINT(google-explicit-constructor): a count is a Threads
  Threads(int count, ThreadPool& pool) : count_(count < 1 ? 1 : count), pool_(&pool) {}
  int count() const { return count_; }
  // The same pool, `count` threads.
  Threads with_count(int count) const { return pool_ ? Threads(count, *pool_) : Threads(count); }
  // ThreadPool::run on the pool, or on a pool of this call's own.
  void run(std::size_t helpers, const std::function<void()>& helper, const std::function<void()>& main) const;

 private:
  int count_;
  ThreadPool* pool_ = nullptr;  // not owned: the command's
};

// Cores claimed by tasks that hold a result up (the union's corefinements side by side), which
// work that can wait (the inputs' self-intersection tests beside the union) waits for between its
// steps: with every core claimed, one more busy thread would only slow those tasks down.
class CoreClaims {
 public:
  explicit CoreClaims(int cores) : cores_(cores < 1 ? 1 : cores) {}
  CoreClaims(const CoreClaims&) = delete;
  CoreClaims& operator=(const CoreClaims&) = delete;

  // One core, for the claim's life.
  class Claim {
   public:
    explicit Claim(CoreClaims* claims);
    ~Claim();
    Claim(const Claim&) = delete;
    Claim& operator=(const Claim&) = delete;

   private:
    CoreClaims* claims_;  // none: no claim
  };
  // Returns once fewer than all the cores are claimed.
  void wait_for_a_core();

 private:
  std::mutex mutex_;
  std::condition_variable released_;
  int cores_;
  int claimed_ = 0;
};

}  // namespace cutcell
