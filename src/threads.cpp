#include <cutcell/threads.hpp>

#include <condition_variable>
#include <system_error>
#include <thread>

namespace cutcell {

// The helpers of one run() still working; the caller waits for none.
struct ThreadPool::Batch {
  std::size_t working = 0;
  std::condition_variable done;
};

struct ThreadPool::Worker {
  const std::function<void()>* task = nullptr;  // the caller's, alive until its batch is done
  Batch* batch = nullptr;
  std::condition_variable wake;
  std::jthread thread;
};

ThreadPool::ThreadPool() = default;

ThreadPool::ThreadPool(std::size_t helpers) {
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
    w.wake.wait(lock, [&] { return w.task != nullptr || stopping_; });
    if (!w.task) return;  // stopping, and run() hands out no task then
    const std::function<void()>& task = *w.task;
    lock.unlock();
    task();
    lock.lock();
    Batch& batch = *w.batch;
    w.task = nullptr, w.batch = nullptr;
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
      w.task = &helper, w.batch = &batch;
      ++batch.working;
      w.wake.notify_one();
    }
  }
  main();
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
