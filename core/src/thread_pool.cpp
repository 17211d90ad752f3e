// thread_pool.cpp: the caller-owned worker threads of thread_pool.hpp.
#include "augur/core/thread_pool.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace augur {

ThreadPool::ThreadPool(int threads) {
  if (threads < 1) {
    throw std::invalid_argument("threads = " + std::to_string(threads) + ", expected >= 1");
  }
  workers_.reserve(static_cast<std::size_t>(threads - 1));
  for (int w = 0; w < threads - 1; ++w) workers_.emplace_back([this, w] { work_loop(w); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (std::thread& worker : workers_) worker.join();
}

void ThreadPool::run(int count, const std::function<void()>& task) {
  std::lock_guard<std::mutex> one_run(run_mutex_);
  const int helpers = std::max(0, std::min(count, size()) - 1);
  if (helpers > 0) {
    std::lock_guard<std::mutex> lock(mutex_);
    task_ = &task;
    active_ = helpers;
    running_ = helpers;
    error_ = nullptr;
    ++generation_;
  }
  if (helpers > 0) wake_.notify_all();
  std::exception_ptr own_error;
  try {
    task();
  } catch (...) {
    own_error = std::current_exception();
  }
  if (helpers == 0) {
    if (own_error != nullptr) std::rethrow_exception(own_error);
    return;
  }
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [this] { return running_ == 0; });
  task_ = nullptr;
  const std::exception_ptr error = own_error != nullptr ? own_error : error_;
  error_ = nullptr;
  lock.unlock();
  if (error != nullptr) std::rethrow_exception(error);
}

void ThreadPool::work_loop(int index) {
  std::size_t seen = 0;
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    // Worker `index` takes part in a run when it is among the first active_ workers.
    wake_.wait(lock, [&] { return stopping_ || (generation_ != seen && index < active_); });
    if (stopping_) return;
    seen = generation_;
    const std::function<void()>* task = task_;
    lock.unlock();
    std::exception_ptr error;
    try {
      (*task)();
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    if (error != nullptr && error_ == nullptr) error_ = error;
    if (--running_ == 0) done_.notify_one();
  }
}

}  // namespace augur
