#include <cutcell/parallel.hpp>
#include <cutcell/threads.hpp>

#include <chrono>
#include <condition_variable>
#include <system_error>
#include <thread>

namespace cutcell {
namespace {

// How long a thread that waits for work (a helper between tasks) or for the rest of a batch (the
// caller) checks for it before it sleeps. A sleeping thread was woken 10-50 us after the notify
// on this virtual machine when it was quiet (3-12 ms at times with a build beside it), and the
// caller woke 2-90 us after its last helper finished: about 1 ms a run over the 18 fork-joins of a
// mesh at 129,500 cells. Most gaps between a helper's tasks are shorter than this (6-300 us; the
// rest 0.5-9 ms). A/B (11-25 rounds, 2 threads): ASM -0.09 to -0.12 ms a step at 129,500 cells
// (2.1 ms), -0.26 at 3.5 million (15.7 ms); mesh sections -0.13 ms, whole runs within the noise.
constexpr auto kSpin = std::chrono::microseconds(300);

void relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#else
  std::this_thread::yield();
#endif
}

// Whether ready() became true within kSpin.
template <class Ready>
bool spin_until(Ready&& ready) {
  const auto until = std::chrono::steady_clock::now() + kSpin;
  for (unsigned k = 1;; ++k) {
    if (ready()) return true;
    if (k % 64 == 0 && std::chrono::steady_clock::now() >= until) return false;
    relax();
  }
}

}  // namespace

// The helpers of one run() still working; the caller waits for none. Changed under the pool's
// mutex, read without it while the caller spins.
struct ThreadPool::Batch {
  std::atomic<std::size_t> working = 0;
  std::condition_variable done;
};

struct ThreadPool::Worker {
  // The caller's, alive until its batch is done. Set and cleared under the mutex (with `batch`
  // first), read without it while the worker spins.
  std::atomic<const std::function<void()>*> task = nullptr;
  Batch* batch = nullptr;
  std::condition_variable wake;
  std::jthread thread;
};

ThreadPool::ThreadPool() : cores_(unsigned(resolve_threads(0))) {}

ThreadPool::ThreadPool(std::size_t helpers) : ThreadPool() {
  std::lock_guard lock(mutex_);
  try {
    for (std::size_t h = 0; h < helpers; ++h) start_worker();
  } catch (const std::system_error&) {
    // Started early only to be ready: the threads that did start serve as usual.
  }
}

void ThreadPool::start_worker() {
  workers_.push_back(std::make_unique<Worker>());
  Worker& w = *workers_.back();
  try {
    w.thread = std::jthread([this, &w] { serve(w); });  // waits for mutex_, held by the caller
  } catch (...) {
    workers_.pop_back();  // no thread: the destructor would join none
    throw;
  }
  idle_.push_back(&w);
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    for (auto& w : workers_) w->wake.notify_one();
  }
  for (auto& w : workers_) w->thread.join();
}

std::size_t ThreadPool::size() const {
  std::lock_guard lock(mutex_);
  return workers_.size();
}

void ThreadPool::serve(Worker& w) {
  std::unique_lock lock(mutex_);
  for (;;) {
    if (busy_ + 1 < cores_) {  // a core to spare besides the busy helpers and a caller
      lock.unlock();
      spin_until([&] { return w.task.load(std::memory_order_relaxed) != nullptr || stopping_.load(std::memory_order_relaxed); });
      lock.lock();
    }
    w.wake.wait(lock, [&] { return w.task != nullptr || stopping_; });
    if (!w.task) return;  // stopping, and run() hands out no task then
    const std::function<void()>& task = *w.task.load();
    lock.unlock();
    task();
    lock.lock();
    Batch& batch = *w.batch;
    w.task = nullptr, w.batch = nullptr;
    --busy_;
    idle_.push_back(&w);
    // Under the lock: the caller cannot see the count reach zero (and end the batch's life) before
    // this notification is made.
    if (--batch.working == 0) batch.done.notify_one();
  }
}

void ThreadPool::run(std::size_t helpers, const std::function<void()>& helper, const std::function<void()>& main) {
  Batch batch;
  if (helpers > 0) {
    std::lock_guard lock(mutex_);
    for (std::size_t h = 0; h < helpers; ++h) {
      if (idle_.empty()) start_worker();
      Worker& w = *idle_.back();
      idle_.pop_back();
      w.batch = &batch, w.task = &helper;
      ++batch.working, ++busy_;
      w.wake.notify_one();
    }
  }
  main();
  if (helpers > 0 && busy_ < cores_) spin_until([&] { return batch.working.load(std::memory_order_relaxed) == 0; });
  // Under the lock even when the count is seen at zero: the last helper notifies under it, so the
  // batch outlives that call.
  std::unique_lock lock(mutex_);
  batch.done.wait(lock, [&] { return batch.working == 0; });
}

void Threads::run(std::size_t helpers, const std::function<void()>& helper, const std::function<void()>& main) const {
  if (pool_) return pool_->run(helpers, helper, main);
  ThreadPool own;
  own.run(helpers, helper, main);
}

CoreClaims::Claim::Claim(CoreClaims* claims) : claims_(claims) {
  if (!claims_) return;
  std::lock_guard lock(claims_->mutex_);
  ++claims_->claimed_;
}

CoreClaims::Claim::~Claim() {
  if (!claims_) return;
  {
    std::lock_guard lock(claims_->mutex_);
    --claims_->claimed_;
  }
  claims_->released_.notify_all();
}

void CoreClaims::wait_for_a_core() {
  std::unique_lock lock(mutex_);
  released_.wait(lock, [&] { return claimed_ < cores_; });
}

}  // namespace cutcell
