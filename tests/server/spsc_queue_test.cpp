// spsc_queue_test.cpp: SpscQueue's timed pop keeps to its timeout when the wall clock steps.
//
// The test binary interposes clock_gettime (its own definition wins over libc's for every caller
// outside libc) and moves CLOCK_REALTIME by an hour while `wall_clock_shift_s` is set: what a
// wall-clock step (NTP, an operator) looks like to code that computes a deadline from it.
#include "spsc_queue.hpp"  // private (server/src)

#include <dlfcn.h>
#include <gtest/gtest.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace {
std::atomic<long> wall_clock_shift_s{0};
}  // namespace

extern "C" int clock_gettime(clockid_t clock, struct timespec* time) noexcept {
  using ClockGettime = int (*)(clockid_t, struct timespec*);
  static const auto libc_clock_gettime =
      reinterpret_cast<ClockGettime>(dlsym(RTLD_NEXT, "clock_gettime"));
  const int result = libc_clock_gettime(clock, time);
  if (result == 0 && clock == CLOCK_REALTIME) time->tv_sec += wall_clock_shift_s.load();
  return result;
}

namespace augur::server {
namespace {

using namespace std::chrono_literals;

// How long pop(timeout) waits on an empty queue with the wall clock moved by `shift_s`; gives
// up (and frees the waiting thread by pushing an item) after `limit`.
std::chrono::milliseconds timed_pop_wait(long shift_s, std::chrono::milliseconds timeout,
                                         std::chrono::milliseconds limit) {
  SpscQueue<int> queue(4);
  std::atomic<bool> returned{false};
  wall_clock_shift_s = shift_s;
  const auto start = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point end;
  std::thread consumer([&] {
    int value = 0;
    queue.pop(value, timeout);
    end = std::chrono::steady_clock::now();
    returned = true;
  });
  while (!returned && std::chrono::steady_clock::now() - start < limit) {
    std::this_thread::sleep_for(1ms);
  }
  wall_clock_shift_s = 0;
  const bool in_time = returned;
  if (!in_time) queue.push(1);  // wake the consumer, still waiting for its deadline
  consumer.join();
  return in_time ? std::chrono::duration_cast<std::chrono::milliseconds>(end - start) : limit;
}

TEST(SpscQueue, TimedPopIgnoresAWallClockAnHourBehind) {
  // A wall clock an hour behind the deadline's (a step backwards): the wait must not last an hour.
  const auto waited = timed_pop_wait(3600, 50ms, 2000ms);
  EXPECT_LT(waited.count(), 2000) << "pop waited for the wall clock";
  EXPECT_GE(waited.count(), 45);
}

TEST(SpscQueue, TimedPopIgnoresAWallClockAnHourAhead) {
  // A wall clock an hour ahead (a step forwards): the wait must still last its timeout.
  const auto waited = timed_pop_wait(-3600, 50ms, 2000ms);
  EXPECT_GE(waited.count(), 45) << "pop returned before its timeout";
  EXPECT_LT(waited.count(), 2000);
}

TEST(SpscQueue, PopReturnsWhatWasPushedInOrder) {
  SpscQueue<int> queue(3);
  for (int value : {1, 2, 3}) queue.push(value);
  for (int expected : {1, 2, 3}) {
    int value = 0;
    ASSERT_TRUE(queue.pop(value, 10ms));
    EXPECT_EQ(value, expected);
  }
  int value = 0;
  EXPECT_FALSE(queue.pop(value, 10ms));
}

}  // namespace
}  // namespace augur::server
