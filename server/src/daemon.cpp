// daemon.cpp: wiring augurd together and running its main, ingest and status loops.
#include "daemon.hpp"

#include <dds/ddsi/ddsi_serdata.h>
#include <malloc.h>
#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <optional>

#include "augur/dds/input_limits.hpp"
#include "augur/dds/topics.hpp"
#include "latency_trace.hpp"
#include "log.hpp"

namespace augur::server {
namespace {

Stamp stamp_of(const dds::Time& time) {
  return Stamp{time.sec, time.nanosec};
}

/// The largest serialized input sample the listener takes (config "listener_intake"): about 90
/// tracks or 400 observations, a few tens of microseconds of scoring on the receive thread.
constexpr std::uint32_t kListenerIntakeBytes = 16 * 1024;

/// True when the oldest sample `reader` holds is at most kListenerIntakeBytes serialized. (A
/// read marks it read; the ingest thread's read conditions and takes are for any state.)
bool small_sample_waiting(dds_entity_t reader) {
  ddsi_serdata* sample = nullptr;
  dds_sample_info_t info;
  if (dds_readcdr(reader, &sample, 1, &info, DDS_ANY_STATE) != 1) return false;
  const bool small = ddsi_serdata_size(sample) <= kListenerIntakeBytes;
  ddsi_serdata_unref(sample);
  return small;
}

/// The frame id every input taken from one sample shares.
std::shared_ptr<const std::string> shared_frame_id(const char* frame_id) {
  return std::make_shared<const std::string>(frame_id != nullptr ? frame_id : "");
}

std::int64_t steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// How long a thread may go without coming round its loop before the watchdog stops: the
/// loops wake at least every 250 ms, so 2 s (or half the watchdog period, if longer) is a hang.
constexpr auto kMinStallLimit = std::chrono::seconds(2);

sigset_t service_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  return set;
}

/// Takes every sample `reader` holds, 64 at a time, until it is empty or `stop` is set (only
/// the first one with `only_one`): `use(sample, info, taken_ns)` for each valid one while the
/// batch is on loan, then `after_batch()` once its loan is returned.
template <class Sample, class Use, class AfterBatch>
void take_all(dds_entity_t reader, const std::atomic<bool>& stop, const Use& use,
              const AfterBatch& after_batch, bool only_one = false) {
  constexpr int kBatch = 64;
  const int batch = only_one ? 1 : kBatch;
  while (!stop.load(std::memory_order_relaxed)) {
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int count = dds_take(reader, samples, infos, kBatch, static_cast<std::uint32_t>(batch));
    if (count <= 0) break;
    const std::int64_t taken_ns = trace::enabled() ? dds_time() : 0;
    for (int i = 0; i < count; ++i) {
      if (infos[i].valid_data) use(*static_cast<const Sample*>(samples[i]), infos[i], taken_ns);
    }
    dds_return_loan(reader, samples, count);
    after_batch();
    if (only_one || count < kBatch) break;
  }
}

/// One take's observations per worker, posted to the workers together.
class ObservationBuckets {
 public:
  explicit ObservationBuckets(WorkerPool& pool) : pool_(pool), buckets_(pool.size()) {}
  std::vector<ObservationInput>& for_agent(std::uint64_t agent_id) {
    return buckets_[pool_.shard_of(agent_id)];
  }
  void post() {
    for (std::size_t worker = 0; worker < buckets_.size(); ++worker) {
      if (buckets_[worker].empty()) continue;
      pool_.post(worker, std::move(buckets_[worker]));
      buckets_[worker] = {};
    }
  }

 private:
  WorkerPool& pool_;
  std::vector<std::vector<ObservationInput>> buckets_;
};

/// True when `participant` runs with DDS Security. Cyclone DDS 0.10 keeps the security settings
/// (from the config's <Security> or the QoS) as dds.sec.* properties in the participant's own
/// DCPSParticipant sample, not in dds_get_qos(); an identity certificate there means security.
bool participant_is_secured(dds_entity_t participant) {
  dds_guid_t own{};
  if (dds_get_guid(participant, &own) != DDS_RETCODE_OK) return false;
  const dds_entity_t reader =
      dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr);
  if (reader < 0) return false;
  bool secured = false;
  bool found = false;
  while (!found) {
    constexpr int kBatch = 16;
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int count = dds_take(reader, samples, infos, kBatch, kBatch);
    if (count <= 0) break;
    for (int i = 0; i < count; ++i) {
      const auto* sample = static_cast<const dds_builtintopic_participant_t*>(samples[i]);
      if (!infos[i].valid_data || std::memcmp(sample->key.v, own.v, sizeof(own.v)) != 0) continue;
      found = true;
      char* certificate = nullptr;
      if (dds_qget_prop(sample->qos, "dds.sec.auth.identity_certificate", &certificate)) {
        secured = certificate != nullptr && certificate[0] != '\0';
        dds_free(certificate);
      }
    }
    dds_return_loan(reader, samples, count);
  }
  dds_delete(reader);
  return secured;
}

}  // namespace

void block_service_signals() {
  const sigset_t set = service_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

Daemon::Daemon(DaemonConfig config) : config_(std::move(config)) {
  registry::RegistryOptions options;
  options.log = [](std::string_view line) {
    const bool is_error = line.find("[augur.") != std::string_view::npos;
    log_line(is_error ? LogLevel::warning : LogLevel::info, line);
  };
  registry_ = std::make_unique<registry::ModelRegistry>(config_.models_dir, options);
  // Cyclone's sample limit and delivery queue depth laid over the config (built-in or the
  // user's): with the readers' sample limits they bound what augurd's input holds in bytes.
  dds::set_config_overlay(dds::input_limits_config_xml());
  participant_ = std::make_unique<dds::Participant>(config_.domain, config_.dds_config);
  // Cyclone DDS 0.10 batches writes per process (every domain, every writer; there is no
  // per-writer QoS for it): augurd's process has this one participant, and every writer of
  // augurd flushes after its writes (DaemonEndpoints at once, WorkerPublisher per message).
  // Before any writer exists, so that all of them get it.
  if (config_.write_batch) dds_write_set_batch(true);
  endpoints_ = std::make_unique<DaemonEndpoints>(*participant_);
  secured_ = participant_is_secured(participant_->handle());
  observation_sources_ = std::make_unique<PublicationSources>(secured_);
  if (!config_.latency_trace.empty()) enable_latency_trace();
  write_gate_.set_open(!config_.standby);  // a standby starts passive (ShardFailover decides)
  // Each worker publishes through writers of its own (no lock shared between workers).
  std::vector<EstimateSink*> sinks;
  const EstimateTopics estimate_topics{config_.publishes_single_estimates(),
                                       config_.publishes_estimate_arrays()};
  for (int i = 0; i < std::max(1, config_.workers); ++i) {
    publishers_.push_back(
        std::make_unique<WorkerPublisher>(*participant_, estimate_topics, &write_gate_));
    sinks.push_back(publishers_.back().get());
  }
  // The ingest thread reads every track sample once and hands each worker its agents' tracks
  // (of this instance's agents only, config "shard").
  reliable_tracks_ = std::make_unique<TrackIntake>(endpoints_->tracks_reader(), secured_, input_,
                                                   sinks.size(), config_.shard);
  best_effort_tracks_ = std::make_unique<TrackIntake>(
      endpoints_->best_effort_tracks().reader(), secured_, input_, sinks.size(), config_.shard);
  pool_ = std::make_unique<WorkerPool>(config_, sinks);
  // A passive standby executes every request (its state stays its primary's) but answers none.
  replies_ = std::make_unique<GatedReplySink>(*endpoints_, write_gate_);
  control_ = std::make_unique<ControlService>(
      *replies_, *pool_, [this] { return current_snapshot(); }, [this] { return status_json(); },
      config_.shard);

  waitset_ = dds::check(dds_create_waitset(participant_->handle()), "dds_create_waitset");
  wakeup_ =
      dds::check(dds_create_guardcondition(participant_->handle()), "dds_create_guardcondition");
  dds::check_status(dds_waitset_attach(waitset_, wakeup_, 0), "dds_waitset_attach(guard)");
  for (dds_entity_t reader :
       {endpoints_->tracks_reader(), endpoints_->observations_reader(),
        endpoints_->request_reader(), endpoints_->service_request_reader(),
        endpoints_->admin_request_reader(), endpoints_->best_effort_tracks().reader(),
        endpoints_->best_effort_observations().reader()}) {
    const dds_entity_t condition =
        dds::check(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition");
    dds::check_status(dds_waitset_attach(waitset_, condition, reader),
                      "dds_waitset_attach(reader)");
  }
  set_input_listeners();
  // The best-effort readers themselves trigger on SUBSCRIPTION_MATCHED (their status mask).
  for (dds::BestEffortInput* input :
       {&endpoints_->best_effort_tracks(), &endpoints_->best_effort_observations()}) {
    dds::check_status(dds_waitset_attach(waitset_, input->reader(), 0),
                      "dds_waitset_attach(matched)");
  }

  registry_->subscribe([this](const registry::Snapshot& snapshot) {
    {
      std::lock_guard<std::mutex> lock(snapshot_mutex_);
      if (latest_snapshot_ == nullptr || snapshot->revision > latest_snapshot_->revision) {
        latest_snapshot_ = snapshot;
      }
    }
    catalog_changed_ = true;
    dds_set_guardcondition(wakeup_, true);
  });
}

void Daemon::enable_latency_trace() {
  // The input readers' listener (set_input_listeners) notes when each sample is stored in its
  // reader, on Cyclone's receive thread.
  trace::enable(1u << 17);  // 131,072 traced samples (10 MiB)
}

Daemon::~Daemon() {
  stop_ = true;
  if (wakeup_ > 0) dds_set_guardcondition(wakeup_, true);
  if (pool_ != nullptr) pool_->discard_queued();  // lets an ingest thread blocked in post() go
  close_listener_intake();
  if (ingest_.joinable()) ingest_.join();
  if (pool_ != nullptr) pool_->stop();
  if (registry_ != nullptr) registry_->stop();
  failover_.reset();
  control_.reset();
  pool_.reset();
  publishers_.clear();
  replies_.reset();
  endpoints_.reset();
  participant_.reset();  // deletes every DDS entity
}

registry::Snapshot Daemon::current_snapshot() const {
  std::lock_guard<std::mutex> lock(snapshot_mutex_);
  return latest_snapshot_ != nullptr ? latest_snapshot_ : registry_->snapshot();
}

void Daemon::distribute_catalog() {
  const registry::Snapshot snapshot = current_snapshot();
  endpoints_->publish_catalog(*snapshot);
  for (std::size_t worker = 0; worker < pool_->size(); ++worker) {
    pool_->post(worker, CatalogUpdate{snapshot});
  }
  log(LogLevel::notice, "catalogue revision {}: {} models loaded, {} errors", snapshot->revision,
      snapshot->models.size(), snapshot->num_errors());
}

void Daemon::refresh_best_effort_writers() {
  for (dds::BestEffortInput* input :
       {&endpoints_->best_effort_tracks(), &endpoints_->best_effort_observations()}) {
    if (input->writers_changed()) input->refresh_writers();
  }
}

void Daemon::take_tracks(TrackIntake& intake) {
  std::vector<TrackBatch> per_worker(pool_->size());
  while (!stop_) {
    const int taken = intake.take(woke_ns_, per_worker);
    post_tracks(per_worker);
    take_control_requests();
    if (taken < TrackIntake::kBatch) break;
  }
}

void Daemon::post_tracks(std::vector<TrackBatch>& per_worker) {
  for (std::size_t worker = 0; worker < per_worker.size(); ++worker) {
    if (per_worker[worker].tracks.empty()) continue;
    pool_->post(worker, std::move(per_worker[worker]));
    per_worker[worker] = {};
  }
}

void Daemon::on_input_available(dds_entity_t reader, void* arg) {
  if (trace::enabled()) trace::note_delivery(dds_time());
  static_cast<Daemon*>(arg)->take_on_listener(reader);
}

void Daemon::take_on_listener(dds_entity_t reader) {
  if (!config_.listener_intake) return;
  std::unique_lock<std::mutex> lock(intake_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || !listener_intake_open_ || stop_) return;
  if (catalog_changed_.load() || !pool_->idle() || !small_sample_waiting(reader)) return;
  woke_ns_ = trace::enabled() ? dds_time() : 0;  // no wake-up: the sample is just stored
  if (reader == reliable_tracks_->reader() || reader == best_effort_tracks_->reader()) {
    TrackIntake& intake =
        reader == reliable_tracks_->reader() ? *reliable_tracks_ : *best_effort_tracks_;
    std::vector<TrackBatch> per_worker(pool_->size());
    if (intake.take(woke_ns_, per_worker, 1) > 0)
      InputCounters::bump(input_.samples_taken_on_listener);
    post_tracks(per_worker);
  } else {
    take_observations(reader, true);
    InputCounters::bump(input_.samples_taken_on_listener);
  }
}

void Daemon::set_input_listeners() {
  if (!config_.listener_intake && !trace::enabled()) return;
  dds_listener_t* listener = dds_create_listener(this);
  dds_lset_data_available(listener, &Daemon::on_input_available);
  for (dds_entity_t reader :
       {endpoints_->tracks_reader(), endpoints_->best_effort_tracks().reader(),
        endpoints_->observations_reader(), endpoints_->best_effort_observations().reader()}) {
    dds::check_status(dds_set_listener(reader, listener), "dds_set_listener(input)");
  }
  dds_delete_listener(listener);
}

void Daemon::close_listener_intake() {
  std::lock_guard<std::mutex> lock(intake_mutex_);
  listener_intake_open_ = false;
}

void Daemon::take_observations(dds_entity_t reader, bool only_one) {
  ObservationBuckets buckets(*pool_);
  const InstanceShard shard = config_.shard;
  take_all<dds::ObservationArray>(
      reader, stop_,
      [&](const dds::ObservationArray& batch, const dds_sample_info_t& info,
          std::int64_t taken_ns) {
        if (!admit_sample(batch.observations._length, batch.header.frame_id, input_)) return;
        const std::uint32_t slot =
            batch.observations._length == 1 && shard.owns(batch.observations._buffer[0].agent_id)
                ? trace::begin_taken(batch.observations._buffer[0].agent_id, info.source_timestamp,
                                     woke_ns_, taken_ns)
                : 0;
        const auto frame_id = shared_frame_id(batch.header.frame_id);
        const std::uint64_t source = observation_sources_->of(reader, info.publication_handle);
        std::uint64_t other_shards = 0;
        for (uint32_t k = 0; k < batch.observations._length; ++k) {
          const dds::Observation& observation = batch.observations._buffer[k];
          if (!shard.owns(observation.agent_id)) {
            ++other_shards;  // another augurd instance's agent: neither received nor rejected
            continue;
          }
          if (too_long(observation.encoder)) {
            InputCounters::bump(input_.strings_too_long);
            continue;
          }
          buckets.for_agent(observation.agent_id)
              .push_back(ObservationInput{observation.agent_id,
                                          observation.encoder != nullptr ? observation.encoder : "",
                                          observation.symbol, observation.sequence_number,
                                          stamp_of(observation.stamp), frame_id, slot, source});
        }
        InputCounters::bump(input_.observations_received,
                            batch.observations._length - other_shards);
        if (other_shards > 0) InputCounters::bump(input_.observations_other_shards, other_shards);
      },
      [&] {
        buckets.post();
        if (!only_one) take_control_requests();
      },
      only_one);
}

void Daemon::take_requests_from(dds_entity_t reader, ControlService::Channel channel) {
  take_all<dds::ControlRequest>(
      reader, stop_,
      [&](const dds::ControlRequest& request, const dds_sample_info_t&, std::int64_t) {
        try {
          control_->handle(request, channel);
        } catch (const std::exception& e) {
          log(LogLevel::error, "control request failed: {}", e.what());
        }
      },
      [] {});
}

void Daemon::take_control_requests() {
  take_requests_from(endpoints_->request_reader(), ControlService::Channel::request);
  take_requests_from(endpoints_->admin_request_reader(), ControlService::Channel::admin_request);
  take_service_requests();
  serve_ready_service_calls();
}

void Daemon::take_service_requests() {
  const auto now = std::chrono::steady_clock::now();
  take_all<dds::ControlServiceRequest>(
      endpoints_->service_request_reader(), stop_,
      [&](const dds::ControlServiceRequest& call, const dds_sample_info_t& info, std::int64_t) {
        PendingServiceCall pending;
        pending.reply_to = endpoints_->service_client_of(info.publication_handle);
        pending.client_id = service_client_id(call.client_guid);
        pending.sequence_number = static_cast<std::uint64_t>(call.sequence_number);
        pending.command = call.command != nullptr ? call.command : "";
        pending.agent_id = call.agent_id;
        pending.deadline = now + kServiceReplyWait;
        if (pending_service_calls_.size() >= kMaxPendingServiceCalls) {
          // A flood of calls whose clients never match: serve the oldest now, matched or not.
          serve_service_call(pending_service_calls_.front());
          pending_service_calls_.pop_front();
        }
        pending_service_calls_.push_back(std::move(pending));
      },
      [] {});
}

void Daemon::serve_ready_service_calls() {
  if (pending_service_calls_.empty()) return;
  const auto now = std::chrono::steady_clock::now();
  // rmw_cyclonedds's rule: reply only once the client's reply reader can receive it; a call
  // waits for that (without holding up ingest) until its deadline, then is served anyway.
  for (auto call = pending_service_calls_.begin(); call != pending_service_calls_.end();) {
    if (now >= call->deadline || endpoints_->service_client_ready(call->reply_to)) {
      serve_service_call(*call);
      call = pending_service_calls_.erase(call);
    } else {
      ++call;
    }
  }
}

void Daemon::serve_service_call(const PendingServiceCall& call) {
  dds::ControlRequest request{};
  request.client_id = const_cast<char*>(call.client_id.c_str());
  request.sequence_number = call.sequence_number;
  request.command = const_cast<char*>(call.command.c_str());
  request.agent_id = call.agent_id;
  try {
    // The ROS 2 service may change state (reset): with DDS Security only the admin role
    // may write its request topic (docs/security.md), as for rt/augur/control/admin_request.
    control_->handle(request, ControlService::Channel::admin_request);
  } catch (const std::exception& e) {
    log(LogLevel::error, "control service request failed: {}", e.what());
  }
}

Daemon::Triggered Daemon::wait_for_input() {
  Triggered triggered;
  const auto wait = [&](dds_duration_t timeout) {
    const dds_return_t count =
        dds_waitset_wait(waitset_, triggered.attached.data(), triggered.attached.size(), timeout);
    triggered.count = std::clamp<int>(count, 0, static_cast<int>(triggered.attached.size()));
    return triggered.count > 0;
  };
  if (config_.spin_us > 0) {
    // Poll (zero timeout) for a while: input that comes this soon needs no thread wake-up.
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::microseconds(config_.spin_us);
    do {
      if (wait(0)) return triggered;
    } while (std::chrono::steady_clock::now() < until);
  }
  // Service calls waiting for their client's reply reader are looked at again soon.
  wait(pending_service_calls_.empty() ? DDS_MSECS(250) : DDS_MSECS(5));
  return triggered;
}

void Daemon::ingest_loop() {
  auto next_sweep = std::chrono::steady_clock::now();
  while (!stop_) {
    ingest_heartbeat_ns_.store(steady_now_ns(), std::memory_order_relaxed);
    const Triggered triggered = wait_for_input();
    const std::lock_guard<std::mutex> intake(intake_mutex_);
    if (trace::enabled()) woke_ns_ = dds_time();
    if (std::chrono::steady_clock::now() >= next_sweep) {
      pool_->expire_idle();  // inline mode only (workers = 0)
      next_sweep = std::chrono::steady_clock::now() + std::chrono::milliseconds(250);
    }
    bool unused = false;
    dds_take_guardcondition(wakeup_, &unused);
    if (stop_) break;
    if (catalog_changed_.exchange(false)) distribute_catalog();
    refresh_best_effort_writers();
    // Control requests first, and again between input batches (take_control_requests in
    // take_tracks and take_observations): a request never waits behind a long drain of input.
    if (triggered.has(endpoints_->request_reader()) ||
        triggered.has(endpoints_->admin_request_reader()) ||
        triggered.has(endpoints_->service_request_reader())) {
      take_control_requests();
    }
    // Only the readers whose read conditions fired hold samples (the conditions stay triggered
    // while any sample is there, so none is missed).
    if (triggered.has(reliable_tracks_->reader())) take_tracks(*reliable_tracks_);
    if (triggered.has(best_effort_tracks_->reader())) take_tracks(*best_effort_tracks_);
    for (dds_entity_t reader :
         {endpoints_->observations_reader(), endpoints_->best_effort_observations().reader()}) {
      if (triggered.has(reader)) take_observations(reader);
    }
    serve_ready_service_calls();
    const std::uint64_t oversized = oversized_inputs();
    if (oversized != oversized_seen_) {
      // Cyclone DDS decoded the oversized sample before augurd could drop it; give what that
      // took back to the system now, instead of leaving it in the allocator's free lists.
      oversized_seen_ = oversized;
      malloc_trim(0);
    }
    listener_intake_open_ = !stop_;  // the shards have what this round handed out
  }
}

std::uint64_t Daemon::oversized_inputs() const {
  return input_.samples_too_large.load(std::memory_order_relaxed) +
         input_.strings_too_long.load(std::memory_order_relaxed) + control_->too_large();
}

bool Daemon::threads_progressing() {
  std::chrono::steady_clock::duration limit = kMinStallLimit;
  if (systemd_.watchdog_interval().has_value()) {
    limit = std::max(limit, std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                *systemd_.watchdog_interval() / 2));
  }
  // The ingest thread progresses while it comes round its loop, takes batch after batch of a
  // long drain, or waits on a full worker queue that its (slow but working) worker empties: an
  // overloaded augurd slows its senders down through reliable QoS, it is not hung.
  const std::int64_t since_ingest_ns =
      steady_now_ns() -
      std::max(ingest_heartbeat_ns_.load(std::memory_order_relaxed), pool_->producer_progress_ns());
  std::string stuck;
  if (since_ingest_ns > std::chrono::duration_cast<std::chrono::nanoseconds>(limit).count()) {
    stuck = "the ingest thread (augur-ingest)";
  } else if (const auto worker = pool_->stalled_worker(limit)) {
    stuck = "worker " + std::to_string(*worker) + " (augur-worker-" + std::to_string(*worker) + ")";
  }
  if (stuck.empty()) {
    if (stall_reported_)
      log(LogLevel::notice, "all threads progressing again; watchdog pings resume");
    stall_reported_ = false;
    return true;
  }
  if (!stall_reported_) {
    log(LogLevel::error,
        "{} has made no progress for more than {:.1f} s (a hung model or plugin?): "
        "withholding the watchdog ping so that systemd restarts augurd",
        stuck, std::chrono::duration<double>(limit).count());
  }
  stall_reported_ = true;
  return false;
}

StatusRecord Daemon::collect_status() {
  StatusRecord status;
  const auto now = std::chrono::steady_clock::now();
  status.uptime_s = std::chrono::duration<double>(now - started_).count();
  const registry::Snapshot snapshot = current_snapshot();
  status.models_loaded = static_cast<std::uint32_t>(snapshot->models.size());
  status.model_errors = static_cast<std::uint32_t>(snapshot->num_errors());
  status.max_agents = config_.max_agents;
  if (config_.shard.sharded() || config_.standby) status.frame_id = status_frame_id(config_.shard);
  // A standby says so, and whether it writes: "augur/shard/K/N/standby/active" or ".../passive".
  if (config_.standby) status.frame_id += "/" + standby_role_text();
  status.tracks_received = input_.tracks_received.load(std::memory_order_relaxed);
  status.observations_received = input_.observations_received.load(std::memory_order_relaxed);
  std::array<std::uint64_t, kRejectionCount> rejected{};
  std::uint64_t sessions_ended = 0;
  for (std::size_t worker = 0; worker < pool_->size(); ++worker) {
    const ShardCounters& counters = pool_->counters(worker);
    status.agents += counters.agents.load(std::memory_order_relaxed);
    status.agents_evicted += counters.agents_evicted.load(std::memory_order_relaxed);
    status.agents_expired += counters.agents_expired.load(std::memory_order_relaxed);
    status.estimates_published += counters.estimates.load(std::memory_order_relaxed);
    status.detections_published += counters.detections.load(std::memory_order_relaxed);
    sessions_ended += counters.sessions_ended_model_removed.load(std::memory_order_relaxed);
    for (std::size_t r = 0; r < kRejectionCount; ++r) {
      rejected[r] += counters.rejected[r].load(std::memory_order_relaxed);
    }
  }
  for (std::size_t r = 0; r < kRejectionCount; ++r) {
    status.rejected.emplace_back(to_string(static_cast<Rejection>(r)), rejected[r]);
  }
  status.rejected.emplace_back("sample_too_large",
                               input_.samples_too_large.load(std::memory_order_relaxed));
  status.rejected.emplace_back("string_too_long",
                               input_.strings_too_long.load(std::memory_order_relaxed));
  status.rejected.emplace_back("sample_unreadable",
                               input_.samples_unreadable.load(std::memory_order_relaxed));
  if (control_ != nullptr) {
    status.rejected.emplace_back("request_not_permitted", control_->not_permitted());
    status.rejected.emplace_back("request_rate_limited", control_->rate_limited());
    status.rejected.emplace_back("request_too_large", control_->too_large());
    status.control_requests = control_->received();
  }
  status.sessions_ended.emplace_back("model_removed", sessions_ended);
  for (const auto& publisher : publishers_) {
    status.estimate_arrays_published += publisher->arrays_published();
    status.estimates_withheld += publisher->estimates_withheld();
    status.detections_withheld += publisher->detections_withheld();
  }
  // Published = scored less withheld (a passive standby's): the instances' estimates_published
  // add up to the estimates on the topic.
  status.estimates_published -= std::min(status.estimates_published, status.estimates_withheld);
  status.detections_published -= std::min(status.detections_published, status.detections_withheld);
  return status;
}

nlohmann::json Daemon::status_json() {
  const StatusRecord status = collect_status();
  nlohmann::json rejected = nlohmann::json::object();
  for (const auto& [name, value] : status.rejected) rejected[name] = value;
  nlohmann::json sessions_ended = nlohmann::json::object();
  for (const auto& [name, value] : status.sessions_ended) sessions_ended[name] = value;
  nlohmann::json stats = {
      {"uptime_s", status.uptime_s},
      {"workers", config_.workers},
      {"models_loaded", status.models_loaded},
      {"model_errors", status.model_errors},
      {"agents", status.agents},
      {"max_agents", status.max_agents},
      {"agents_evicted", status.agents_evicted},
      {"agents_expired", status.agents_expired},
      {"tracks_received", status.tracks_received},
      {"observations_received", status.observations_received},
      {"tracks_other_shards", input_.tracks_other_shards.load(std::memory_order_relaxed)},
      {"observations_other_shards",
       input_.observations_other_shards.load(std::memory_order_relaxed)},
      {"samples_taken_on_listener",
       input_.samples_taken_on_listener.load(std::memory_order_relaxed)},
      {"estimates_published", status.estimates_published},
      {"estimate_arrays_published", status.estimate_arrays_published},
      {"detections_published", status.detections_published},
      {"control_requests", status.control_requests},
      {"rejected", rejected},
      {"sessions_ended", sessions_ended}};
  // A shard says which one it is; its clients gather one reply per shard (docs/protocol.md).
  if (config_.shard.sharded())
    stats["shard"] = {{"index", config_.shard.index}, {"count", config_.shard.count}};
  // Hot standby (docs/operations.md): role, whether it writes, takeovers, yields, withheld.
  nlohmann::json failover = failover_ != nullptr
                                ? failover_->to_json()
                                : nlohmann::json{{"role", config_.standby ? "standby" : "primary"},
                                                 {"active", write_gate_.open()}};
  if (config_.standby) {
    failover["estimates_withheld"] = status.estimates_withheld;
    failover["detections_withheld"] = status.detections_withheld;
    failover["replies_withheld"] = replies_->withheld();
  }
  stats["failover"] = failover;
  return stats;
}

std::string Daemon::standby_role_text() const {
  return write_gate_.open() ? "standby/active" : "standby/passive";
}

std::optional<ShardWatch> Daemon::start_shard_watch() {
  if (!config_.shard.sharded()) return std::nullopt;
  const std::string refused = endpoints_->watch_status();
  if (!refused.empty()) {
    log(LogLevel::warning,
        "cannot read {} ({}): the shards of this set that are down are not announced on it (with "
        "DDS Security, a profile made by `augur security init` lets augurd subscribe to it)",
        dds::kStatusTopic, refused);
    return std::nullopt;
  }
  const auto down_after = std::chrono::duration_cast<ShardWatch::Clock::duration>(
      std::chrono::duration<double>(kStatusPeriodsToDown * config_.status_period_s));
  return ShardWatch(config_.shard, down_after, ShardWatch::Clock::now());
}

void Daemon::announce_down_shards(ShardWatch& watch, ShardWatch::Clock::time_point now) {
  for (const std::string& frame_id : endpoints_->take_status_frame_ids()) {
    watch.status_seen(frame_id, now);
  }
  const std::vector<std::uint32_t> down = watch.down(now);
  for (const std::uint32_t k : down) {
    if (std::find(shards_down_.begin(), shards_down_.end(), k) == shards_down_.end()) {
      log(LogLevel::warning,
          "shard {}/{} is down: no status from an instance serving it for {:.1f} s; its agents "
          "are not scored",
          k, config_.shard.count, kStatusPeriodsToDown * config_.status_period_s);
    }
  }
  for (const std::uint32_t k : shards_down_) {
    if (std::find(down.begin(), down.end(), k) == down.end()) {
      log(LogLevel::notice, "shard {}/{} is back", k, config_.shard.count);
    }
  }
  shards_down_ = down;
  // Only an instance that serves its shard announces (a passive standby stays silent).
  std::vector<std::string> notices;
  if (write_gate_.open()) {
    for (const std::uint32_t k : down) {
      notices.push_back(shard_down_frame_id(InstanceShard{k, config_.shard.count}));
    }
  }
  endpoints_->publish_shard_down_notices(notices);
}

int Daemon::run() {
  registry_->start();  // loads every model before READY
  {
    std::lock_guard<std::mutex> lock(snapshot_mutex_);
    const registry::Snapshot loaded = registry_->snapshot();
    if (latest_snapshot_ == nullptr || loaded->revision > latest_snapshot_->revision) {
      latest_snapshot_ = loaded;
    }
  }
  catalog_changed_ = true;
  // The heartbeat (primary) or the standby's watch of it, once the models are loaded: a standby
  // takes over, and a primary claims its shard, only when it can score.
  failover_ = std::make_unique<ShardFailover>(*participant_, config_, write_gate_);
  ingest_heartbeat_ns_ = steady_now_ns();
  ingest_ = std::thread([this] { ingest_loop(); });
  pthread_setname_np(ingest_.native_handle(), "augur-ingest");
  dds_set_guardcondition(wakeup_, true);
  systemd_.ready();
  std::string estimate_topics;  // said only when not the default, rt/augur/likelihoods alone
  if (config_.publishes_estimate_arrays()) {
    estimate_topics = ", estimates on ";
    if (config_.publishes_single_estimates()) {
      estimate_topics += std::string(dds::kLikelihoodsTopic) + " and ";
    }
    estimate_topics += dds::kLikelihoodArraysTopic;
  }
  const std::string shard =
      (config_.shard.sharded()
           ? fmt::format(", shard {} (the agents whose shard hash mod {} is {})",
                         shard_text(config_.shard), config_.shard.count, config_.shard.index)
           : "") +
      (config_.standby ? fmt::format(", hot standby (lease {:.3f} s)", config_.standby_lease_s)
                       : "");
  log(LogLevel::notice, "augurd ready: domain {}, models {}, {} workers, max_agents {}{}{}{}{}",
      config_.domain, config_.models_dir, config_.workers, config_.max_agents, shard,
      config_.dds_config.empty() ? ", DDS on loopback only (built-in config)"
                                 : ", DDS config " + config_.dds_config,
      secured_ ? ", DDS Security on (evictions per authenticated identity)" : "", estimate_topics);

  const sigset_t signals = service_signals();
  std::optional<ShardWatch> shard_watch = start_shard_watch();
  auto period = std::chrono::duration<double>(config_.status_period_s);
  if (systemd_.watchdog_interval().has_value()) {
    period = std::min(period, std::chrono::duration<double>(*systemd_.watchdog_interval()) / 2.0);
  }
  auto next_status = std::chrono::steady_clock::now();
  while (true) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= next_status) {
      StatusRecord status = collect_status();
      const double elapsed = std::chrono::duration<double>(now - last_status_time_).count();
      if (elapsed > 0) {
        status.track_rate_hz = static_cast<double>(status.tracks_received - last_tracks_) / elapsed;
        status.estimate_rate_hz =
            static_cast<double>(status.estimates_published - last_estimates_) / elapsed;
      }
      last_status_time_ = now;
      last_tracks_ = status.tracks_received;
      last_estimates_ = status.estimates_published;
      endpoints_->publish_status(status);
      if (shard_watch) announce_down_shards(*shard_watch, now);
      systemd_.status(
          fmt::format("{}{} models ({} errors), {} agents, {:.0f} tracks/s, {:.0f} estimates/s",
                      config_.shard.sharded() || config_.standby
                          ? "shard " + shard_text(config_.shard) +
                                (config_.standby ? " " + standby_role_text() : "") + ": "
                          : "",
                      status.models_loaded, status.model_errors, status.agents,
                      status.track_rate_hz, status.estimate_rate_hz));
      if (threads_progressing()) systemd_.watchdog();
      next_status = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    }
    const auto wait =
        std::max(std::chrono::nanoseconds(0), std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                  next_status - std::chrono::steady_clock::now()));
    timespec timeout{static_cast<time_t>(wait.count() / 1000000000),
                     static_cast<long>(wait.count() % 1000000000)};
    const int signal = sigtimedwait(&signals, nullptr, &timeout);
    if (signal == SIGTERM || signal == SIGINT) {
      log(LogLevel::notice, "received {}, shutting down", signal == SIGTERM ? "SIGTERM" : "SIGINT");
      break;
    }
    if (signal == SIGHUP) {
      systemd_.reloading();
      log(LogLevel::notice, "received SIGHUP, rescanning {}", config_.models_dir);
      registry_->rescan();
      systemd_.ready();
    }
  }
  systemd_.stopping();
  stop_ = true;
  dds_set_guardcondition(wakeup_, true);
  // The ingest thread may be blocked posting to a full worker: discarding lets it go at once,
  // where it would otherwise wait for the worker to score up to a batch of queued frames.
  pool_->discard_queued();
  close_listener_intake();
  if (ingest_.joinable()) ingest_.join();
  pool_->stop();
  registry_->stop();
  if (!config_.latency_trace.empty()) trace::write_csv(config_.latency_trace);
  log(LogLevel::notice, "augurd stopped");
  return 0;
}

}  // namespace augur::server
