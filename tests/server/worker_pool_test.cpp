// worker_pool_test.cpp: the worker queues' bound in bytes of queued input, and the per-worker
// sinks.
#include "worker_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

namespace augur::server {
namespace {

using namespace std::chrono_literals;

/// Counts flushes; publishes nothing (the tests post no catalogue, so no estimate is made).
class CountingSink : public EstimateSink {
 public:
  void publish(const EstimateRecord&) override {}
  void publish(const DetectionRecord&) override {}
  void flush() override { flushes.fetch_add(1); }
  std::atomic<int> flushes{0};
};

/// A latch a ShardTask waits on, so that a worker stays busy until the test opens it.
class Gate {
 public:
  void wait() {
    std::unique_lock<std::mutex> lock(mutex_);
    opened_.wait(lock, [this] { return open_; });
  }
  void open() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      open_ = true;
    }
    opened_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable opened_;
  bool open_ = false;
};

/// Makes worker 0 busy until `gate` opens; returns once it is.
void occupy_worker(WorkerPool& pool, Gate& gate) {
  std::atomic<bool> busy{false};
  pool.post(0, ShardTask{[&](Shard&) {
              busy = true;
              gate.wait();
            }});
  while (!busy) std::this_thread::sleep_for(1ms);
}

TrackBatch batch_of(std::size_t tracks) {
  TrackBatch batch;
  batch.tracks.resize(tracks);
  for (std::size_t i = 0; i < tracks; ++i) batch.tracks[i].agent_id = i + 1;
  return batch;
}

DaemonConfig one_worker() {
  DaemonConfig config;
  config.models_dir = "unused";
  config.workers = 1;
  return config;
}

TEST(WorkerPool, QueuedTracksAreBoundedInBytesNotMessages) {
  CountingSink sink;
  const std::size_t budget = 1000 * sizeof(TrackInput);  // room for 1000 queued tracks
  WorkerPool pool(one_worker(), std::vector<EstimateSink*>{&sink}, budget);
  Gate gate;
  occupy_worker(pool, gate);

  // Two messages of 400 tracks fit (800 tracks queued); the third would make 1200.
  pool.post(0, batch_of(400));
  pool.post(0, batch_of(400));
  EXPECT_EQ(pool.queued_bytes(0), 800 * sizeof(TrackInput));
  std::atomic<bool> third_posted{false};
  std::thread producer([&] {
    pool.post(0, batch_of(400));
    third_posted = true;
  });
  std::this_thread::sleep_for(300ms);
  EXPECT_FALSE(third_posted) << "post() must wait while the queue holds its budget of tracks";
  EXPECT_EQ(pool.queued_bytes(0), 800 * sizeof(TrackInput));

  gate.open();  // the worker drains: room again
  producer.join();
  EXPECT_TRUE(third_posted);
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (pool.queued_bytes(0) != 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(1ms);
  EXPECT_EQ(pool.queued_bytes(0), 0u);
}

TEST(WorkerPool, AMessageLargerThanTheBudgetStillPassesAlone) {
  CountingSink sink;
  WorkerPool pool(one_worker(), std::vector<EstimateSink*>{&sink}, 10 * sizeof(TrackInput));
  pool.post(0, batch_of(5000));  // an empty queue takes any one message: no deadlock
  pool.post(0, batch_of(5000));  // waits for the first to be handled, then goes in
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (pool.queued_bytes(0) != 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(1ms);
  EXPECT_EQ(pool.queued_bytes(0), 0u);
}

// Shutdown of an overloaded daemon: the ingest thread, blocked posting to a full worker, must be
// let go at once, not after the worker has scored its way down the queue.
TEST(WorkerPool, DiscardingReleasesAProducerBlockedOnAFullWorker) {
  CountingSink sink;
  WorkerPool pool(one_worker(), std::vector<EstimateSink*>{&sink}, 100 * sizeof(TrackInput));
  Gate gate;
  occupy_worker(pool, gate);
  pool.post(0, batch_of(100));  // the byte budget is now full
  std::atomic<bool> posted{false};
  std::thread producer([&] {
    pool.post(0, batch_of(100));
    posted = true;
  });
  std::this_thread::sleep_for(200ms);
  EXPECT_FALSE(posted) << "post() must wait while the worker's budget is full";
  pool.discard_queued();  // the worker is still busy: only discarding can release the producer
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!posted && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
  EXPECT_TRUE(posted) << "discard_queued() must release a producer blocked on a full worker";
  std::atomic<bool> ran{false};
  pool.post(0, ShardTask{[&](Shard&) { ran = true; }});  // dropped, not queued
  gate.open();
  producer.join();
  pool.stop();
  EXPECT_FALSE(ran) << "a message posted after discard_queued() must not be handled";
}

/// A batch of one track each for the agents `ids` (finite, stamped: a shard takes them in).
TrackBatch tracks_of(const std::vector<std::uint64_t>& ids) {
  TrackBatch batch;
  for (std::uint64_t id : ids) {
    TrackInput track;
    track.agent_id = id;
    track.stamp = Stamp{100, 0};
    batch.tracks.push_back(track);
  }
  return batch;
}

/// Waits until every message posted so far to `worker` has been handled.
void drain(WorkerPool& pool, std::size_t worker) {
  std::atomic<bool> done{false};
  pool.post(worker, ShardTask{[&](Shard&) { done = true; }});
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!done && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
  ASSERT_TRUE(done);
}

// max_agents bounds the agents of all workers together, not an even share of each: the agent
// hash never splits them exactly evenly, and a worker with more than half must not evict while
// augurd holds fewer than max_agents.
TEST(WorkerPool, MaxAgentsIsSharedByTheWorkersNotSplitEvenly) {
  DaemonConfig config = one_worker();
  config.workers = 2;
  config.max_agents = 10;
  CountingSink first, second;
  WorkerPool pool(config, std::vector<EstimateSink*>{&first, &second});
  pool.post(0, tracks_of({1, 2, 3, 4, 5, 6, 7, 8}));  // 8 of 10 on one worker
  pool.post(1, tracks_of({11, 12}));
  drain(pool, 0);
  drain(pool, 1);
  EXPECT_EQ(pool.counters(0).agents_evicted.load(), 0u);
  EXPECT_EQ(pool.counters(1).agents_evicted.load(), 0u);

  // Now all 10 are held. A new agent of the worker under its fair share (5) is taken in; the
  // worker over its share gives way, at its next new agent, for that one and for its own.
  pool.post(1, tracks_of({13}));
  drain(pool, 1);
  pool.post(0, tracks_of({9, 10}));
  drain(pool, 0);
  EXPECT_EQ(pool.counters(0).agents_evicted.load(), 3u);
  EXPECT_EQ(pool.counters(1).agents_evicted.load(), 0u);
  const auto agents_of = [&](std::size_t worker) {
    std::atomic<std::size_t> agents{0};
    pool.post(worker, ShardTask{[&](Shard& shard) { agents = shard.num_agents(); }});
    drain(pool, worker);
    return agents.load();
  };
  EXPECT_EQ(agents_of(0), 7u);
  EXPECT_EQ(agents_of(1), 3u);
}

TEST(WorkerPool, EachWorkerFlushesItsOwnSinkAfterEveryMessage) {
  DaemonConfig config = one_worker();
  config.workers = 2;
  CountingSink first, second;
  WorkerPool pool(config, std::vector<EstimateSink*>{&first, &second});
  for (int i = 0; i < 3; ++i) pool.post(0, batch_of(1));
  pool.post(1, batch_of(1));
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while ((first.flushes < 3 || second.flushes < 1) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(1ms);
  pool.stop();
  EXPECT_GE(first.flushes.load(), 3);
  EXPECT_GE(second.flushes.load(), 1);
}

}  // namespace
}  // namespace augur::server
