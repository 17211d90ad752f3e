// standby.cpp: the shard heartbeat a primary writes, and the standby that reads it and takes
// over or yields (docs/protocol.md, "Hot standby").
#include "standby.hpp"

#include <pthread.h>

#include <random>

#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "log.hpp"

namespace augur::server {
namespace {

/// A random instance id, never 0.
std::uint64_t new_instance_id() {
  std::random_device device;
  std::uint64_t id = 0;
  while (id == 0) id = (static_cast<std::uint64_t>(device()) << 32) ^ device();
  return id;
}

dds::Time wall_clock_now() {
  const dds_time_t now = dds_time();
  return dds::Time{static_cast<std::int32_t>(now / DDS_NSECS_IN_SEC),
                   static_cast<std::uint32_t>(now % DDS_NSECS_IN_SEC)};
}

}  // namespace

void GatedReplySink::publish_reply(const std::string& client_id, std::uint64_t sequence_number,
                                   int status_code, const std::string& message,
                                   const std::string& payload_json) {
  if (!gate_.open()) {
    withheld_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  replies_.publish_reply(client_id, sequence_number, status_code, message, payload_json);
}

StandbyRule::StandbyRule(Clock::duration lease, Clock::time_point started)
    : lease_(lease), may_take_over_from_(started + lease + kDiscoveryGrace) {}

void StandbyRule::heartbeat(Clock::time_point now, std::uint64_t instance_id) {
  if (active_) {
    active_ = false;
    ++yields_;
    if (instance_id != last_instance_) ++yields_to_new_instance_;
  }
  seen_heartbeat_ = true;
  last_heartbeat_ = now;
  last_instance_ = instance_id;
  liveliness_lost_ = false;
}

void StandbyRule::alive_writers(std::uint32_t count) {
  // Only a change to none alive is a loss: a count of 0 before any writer matched, or one read
  // just before the heartbeat that revived the writer was taken, is not.
  if (count == 0 && alive_writers_ > 0) liveliness_lost_ = true;
  alive_writers_ = count;
}

bool StandbyRule::update(Clock::time_point now) {
  const bool primary_alive = seen_heartbeat_ && !liveliness_lost_ && now - last_heartbeat_ < lease_;
  if (!active_ && !primary_alive && now >= may_take_over_from_) {
    active_ = true;
    ++takeovers_;
  }
  return active_;
}

ShardFailover::ShardFailover(const dds::Participant& participant, const DaemonConfig& config,
                             WriteGate& gate)
    : standby_(config.standby),
      shard_(config.shard),
      lease_(std::chrono::duration_cast<std::chrono::nanoseconds>(
          std::chrono::duration<double>(config.standby_lease_s))),
      gate_(gate),
      instance_id_(new_instance_id()) {
  const dds::Qos qos = dds::shard_heartbeat_qos(lease_.count());
  const std::string topic_name = dds::shard_heartbeat_topic(shard_.index, shard_.count);
  // With DDS Security, permissions without the topic refuse the topic itself (and the writer).
  const dds_entity_t topic =
      dds_create_topic(participant.handle(), &augur_msgs_msg_dds__ShardHeartbeat__desc,
                       topic_name.c_str(), nullptr, nullptr);
  if (!standby_) {
    gate_.set_open(true);
    writer_ =
        topic < 0 ? topic : dds_create_writer(participant.handle(), topic, qos.get(), nullptr);
    if (writer_ < 0) {
      log(LogLevel::warning,
          "cannot write the shard heartbeat {} ({}): a standby of this shard will take over "
          "while this primary runs (with DDS Security, allow augurd to publish and subscribe "
          "to it)",
          topic_name, dds_strretcode(writer_));
      writer_ = 0;
      return;
    }
    thread_ = std::thread([this] { run_primary(); });
    pthread_setname_np(thread_.native_handle(), "augur-heartbeat");
    return;
  }
  gate_.set_open(false);  // passive until the rule says otherwise
  dds::check(topic, "dds_create_topic(shard heartbeat)");
  reader_ = dds::check(dds_create_reader(participant.handle(), topic, qos.get(), nullptr),
                       "dds_create_reader(shard heartbeat)");
  dds::check_status(
      dds_set_status_mask(reader_, DDS_LIVELINESS_CHANGED_STATUS | DDS_DATA_AVAILABLE_STATUS),
      "dds_set_status_mask(shard heartbeat)");
  waitset_ = dds::check(dds_create_waitset(participant.handle()), "dds_create_waitset(standby)");
  wakeup_ = dds::check(dds_create_guardcondition(participant.handle()),
                       "dds_create_guardcondition(standby)");
  dds::check_status(dds_waitset_attach(waitset_, reader_, reader_), "dds_waitset_attach(standby)");
  dds::check_status(dds_waitset_attach(waitset_, wakeup_, 0), "dds_waitset_attach(standby)");
  thread_ = std::thread([this] { run_standby(); });
  pthread_setname_np(thread_.native_handle(), "augur-standby");
}

ShardFailover::~ShardFailover() {
  {
    std::lock_guard<std::mutex> lock(stop_mutex_);
    stop_ = true;
  }
  stop_signal_.notify_all();
  if (wakeup_ > 0) dds_set_guardcondition(wakeup_, true);
  if (thread_.joinable()) thread_.join();
  if (waitset_ > 0) dds_delete(waitset_);
  if (wakeup_ > 0) dds_delete(wakeup_);
  if (reader_ > 0) dds_delete(reader_);
  if (writer_ > 0) dds_delete(writer_);
}

void ShardFailover::run_primary() {
  const auto period = lease_ / 4;
  std::uint64_t sequence = 0;
  std::unique_lock<std::mutex> lock(stop_mutex_);
  while (!stop_) {
    dds::ShardHeartbeat heartbeat{};
    heartbeat.stamp = wall_clock_now();
    heartbeat.shard_index = shard_.index;
    heartbeat.shard_count = shard_.count;
    heartbeat.instance_id = instance_id_;
    heartbeat.role = const_cast<char*>(dds::kPrimaryRole);
    heartbeat.sequence_number = ++sequence;
    const dds_return_t result = dds_write(writer_, &heartbeat);
    // augurd's writes are batched (write_batch): a heartbeat goes out now, not with the next batch.
    dds_write_flush(writer_);
    if (result < 0) {
      log(LogLevel::warning, "dds_write(shard heartbeat) failed: {}", dds_strretcode(result));
    } else {
      heartbeats_sent_.fetch_add(1, std::memory_order_relaxed);
    }
    stop_signal_.wait_for(lock, period, [this] { return stop_; });
  }
}

void ShardFailover::run_standby() {
  StandbyRule rule(lease_, StandbyRule::Clock::now());
  const dds_duration_t poll = std::max<dds_duration_t>(lease_.count() / 8, DDS_MSECS(5));
  log(LogLevel::notice,
      "hot standby of shard {}/{}: passive; takes over once no primary has been alive for {:.3f} "
      "s (from {:.3f} s after start)",
      shard_.index, shard_.count, std::chrono::duration<double>(lease_).count(),
      std::chrono::duration<double>(lease_ + StandbyRule::kDiscoveryGrace).count());
  while (true) {
    {
      std::lock_guard<std::mutex> lock(stop_mutex_);
      if (stop_) break;
    }
    dds_attach_t triggered[2];
    dds_waitset_wait(waitset_, triggered, 2, poll);
    bool unused = false;
    dds_take_guardcondition(wakeup_, &unused);
    // Status first, then samples: a heartbeat taken after a loss report revives the primary.
    dds_liveliness_changed_status_t liveliness{};
    if (dds_get_liveliness_changed_status(reader_, &liveliness) == DDS_RETCODE_OK) {
      live_primaries_.store(liveliness.alive_count, std::memory_order_relaxed);
      rule.alive_writers(liveliness.alive_count);
    }
    constexpr int kBatch = 8;
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int count = dds_take(reader_, samples, infos, kBatch, kBatch);
    for (int i = 0; i < count; ++i) {
      if (!infos[i].valid_data) continue;
      const auto& heartbeat = *static_cast<const dds::ShardHeartbeat*>(samples[i]);
      const bool from_a_primary_of_this_shard =
          heartbeat.shard_index == shard_.index && heartbeat.shard_count == shard_.count &&
          heartbeat.role != nullptr && std::string(heartbeat.role) == dds::kPrimaryRole &&
          heartbeat.instance_id != instance_id_;
      if (!from_a_primary_of_this_shard) continue;
      heartbeats_received_.fetch_add(1, std::memory_order_relaxed);
      const bool was_active = rule.active();
      rule.heartbeat(StandbyRule::Clock::now(), heartbeat.instance_id);
      if (was_active) {
        gate_.set_open(false);  // at once, before anything else
        log(LogLevel::notice,
            "hot standby of shard {}/{}: primary {:016x} alive (heartbeat {}): yielding, passive",
            shard_.index, shard_.count, heartbeat.instance_id, heartbeat.sequence_number);
      }
    }
    if (count > 0) dds_return_loan(reader_, samples, count);
    const bool was_active = rule.active();
    const bool active = rule.update(StandbyRule::Clock::now());
    gate_.set_open(active);
    if (active && !was_active) {
      log(LogLevel::notice,
          "hot standby of shard {}/{}: no live primary for {:.3f} s: taking over, active",
          shard_.index, shard_.count, std::chrono::duration<double>(lease_).count());
    }
    takeovers_.store(rule.takeovers(), std::memory_order_relaxed);
    yields_.store(rule.yields(), std::memory_order_relaxed);
    yields_to_new_instance_.store(rule.yields_to_new_instance(), std::memory_order_relaxed);
  }
}

std::string ShardFailover::role_text() const {
  if (!standby_) return "primary";
  return active() ? "standby/active" : "standby/passive";
}

nlohmann::json ShardFailover::to_json() const {
  nlohmann::json json = {{"role", standby_ ? "standby" : "primary"},
                         {"active", active()},
                         {"lease_s", std::chrono::duration<double>(lease_).count()}};
  if (!standby_) {
    json["heartbeats_sent"] = heartbeats_sent_.load(std::memory_order_relaxed);
    return json;
  }
  json["heartbeats_received"] = heartbeats_received_.load(std::memory_order_relaxed);
  json["live_primaries"] = live_primaries_.load(std::memory_order_relaxed);
  json["takeovers"] = takeovers_.load(std::memory_order_relaxed);
  json["yields"] = yields_.load(std::memory_order_relaxed);
  json["yields_to_new_instance"] = yields_to_new_instance_.load(std::memory_order_relaxed);
  json["duplicate_windows"] = yields_.load(std::memory_order_relaxed);
  return json;
}

}  // namespace augur::server
