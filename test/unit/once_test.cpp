// The command's pthread_once (src/cli/once.cpp), called directly: the unit tests are not linked
// with --wrap, so std::call_once here is glibc's.
#include <gtest/gtest.h>
#include <pthread.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

extern "C" int __wrap_pthread_once(pthread_once_t* control, void (*init)());

namespace {

// init takes no argument (as pthread_once's): it finds its counter through the caller's thread.
thread_local std::atomic<int>* counter = nullptr;
thread_local bool slow = false;
void count_once() {
  if (slow) std::this_thread::sleep_for(std::chrono::microseconds(200));  // the others wait meanwhile
  counter->fetch_add(1, std::memory_order_relaxed);
}

// Every control's init runs once whatever the callers, and each caller returns after it ran (it
// sees its effect): a missing wake-up hangs the test, a lost state runs init twice. The threads
// start on each control together (a start line a round), so that they race for it.
TEST(Once, RunsInitOnceAndEveryCallerReturnsAfterIt) {
  constexpr int kControls = 1000, kThreads = 4;
  std::vector<pthread_once_t> controls(kControls, PTHREAD_ONCE_INIT);
  std::vector<std::atomic<int>> counts(kControls);
  std::atomic<int> arrived{0}, seen_before_init{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&] {
      for (int i = 0; i < kControls; ++i) {
        arrived.fetch_add(1);
        while (arrived.load() < kThreads * (i + 1)) std::this_thread::yield();
        counter = &counts[i];
        slow = i % 97 == 0;
        if (__wrap_pthread_once(&controls[i], count_once) != 0 || counts[i].load(std::memory_order_relaxed) != 1) seen_before_init.fetch_add(1);
      }
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(seen_before_init.load(), 0);
  for (int i = 0; i < kControls; ++i) ASSERT_EQ(counts[i].load(), 1) << "control " << i;
}

int throwing_calls = 0;
void throw_the_first_time() {
  if (throwing_calls++ == 0) throw std::runtime_error("first");
}

// As std::call_once: an init that throws leaves the control to the next caller.
TEST(Once, AnInitThatThrowsLeavesTheControlToTheNextCall) {
  throwing_calls = 0;  // --gtest_repeat runs this again
  pthread_once_t control = PTHREAD_ONCE_INIT;
  EXPECT_THROW(__wrap_pthread_once(&control, throw_the_first_time), std::runtime_error);
  EXPECT_EQ(__wrap_pthread_once(&control, throw_the_first_time), 0);
  EXPECT_EQ(__wrap_pthread_once(&control, throw_the_first_time), 0);
  EXPECT_EQ(throwing_calls, 2);
}

}  // namespace
