// spsc_queue.hpp: a bounded single-producer single-consumer queue that sleeps on semaphores.
#pragma once

#include <semaphore.h>

#include <cerrno>
#include <chrono>
#include <cstddef>
#include <ctime>
#include <vector>

namespace augur::server {

/// Bounded FIFO between exactly one producer thread and one consumer thread.
///
/// No mutex: the producer owns head_, the consumer owns tail_, and two POSIX semaphores
/// (futex-based: no system call unless a side must sleep) count the filled and free slots and
/// order the slot accesses. push() blocks while the queue is full, which passes back-pressure
/// to the DDS reader and, through reliable QoS, to the publisher: nothing is dropped.
template <class T>
class SpscQueue {
 public:
  explicit SpscQueue(std::size_t capacity) : slots_(capacity) {
    sem_init(&filled_, 0, 0);
    sem_init(&free_, 0, static_cast<unsigned>(capacity));
  }
  ~SpscQueue() {
    sem_destroy(&filled_);
    sem_destroy(&free_);
  }
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  /// Producer side. Blocks while the queue is full.
  void push(T value) {
    while (sem_wait(&free_) != 0 && errno == EINTR) {
    }
    slots_[head_] = std::move(value);
    head_ = (head_ + 1) % slots_.size();
    sem_post(&filled_);
  }

  /// Consumer side. Waits up to `timeout` for an item; false when none came. The deadline is on
  /// the monotonic clock: a step of the wall clock (NTP, an operator) neither stretches the wait
  /// (which would look like a hung worker to the watchdog) nor cuts it short.
  bool pop(T& out, std::chrono::nanoseconds timeout) {
    timespec deadline{};
    clock_gettime(CLOCK_MONOTONIC, &deadline);
    const auto total = deadline.tv_nsec + timeout.count();
    deadline.tv_sec += static_cast<time_t>(total / 1000000000);
    deadline.tv_nsec = static_cast<long>(total % 1000000000);
    while (true) {
      if (sem_trywait(&filled_) == 0) break;
      if (sem_clockwait(&filled_, CLOCK_MONOTONIC, &deadline) == 0) break;
      if (errno == ETIMEDOUT) return false;
    }
    out = std::move(slots_[tail_]);
    slots_[tail_] = T{};
    tail_ = (tail_ + 1) % slots_.size();
    sem_post(&free_);
    return true;
  }

 private:
  std::vector<T> slots_;
  std::size_t head_ = 0;  // producer only
  std::size_t tail_ = 0;  // consumer only
  sem_t filled_;
  sem_t free_;
};

}  // namespace augur::server
