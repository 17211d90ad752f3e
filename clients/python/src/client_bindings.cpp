// client_bindings.cpp: augur.Client, the online API over the DDS binding (augur::dds): the model
// catalogue, control requests (agents, query, reset on the admin topic, stats), a watch()
// iterator of estimates and detections, and publish_tracks(). Topic names, QoS and the JSON
// shape of every message come from the binding; nothing here spells them.
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "augur/dds/control_client.hpp"
#include "augur/dds/json_views.hpp"
#include "augur/dds/participant.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "bindings.hpp"

namespace augur::python {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

/// A control reply that is not ok: its ReplyStatus and message.
class ControlFailure : public std::runtime_error {
 public:
  ControlFailure(int status_code, const std::string& message)
      : std::runtime_error(message), status_code_(status_code) {}
  int status_code() const { return status_code_; }

 private:
  int status_code_;
};

/// Raises Python's TimeoutError.
[[noreturn]] void raise_timeout(const std::string& message) {
  PyErr_SetString(PyExc_TimeoutError, message.c_str());
  throw py::error_already_set();
}

std::chrono::milliseconds milliseconds(double seconds) {
  return std::chrono::milliseconds(static_cast<long long>(std::llround(seconds * 1000.0)));
}

dds_entity_t make_reader(const dds::Participant& participant, const dds_topic_descriptor_t* type,
                         const char* topic_name, const dds::Qos& qos) {
  return dds::check(dds_create_reader(participant.handle(), participant.topic(type, topic_name),
                                      qos.get(), nullptr),
                    "dds_create_reader");
}

/// Every valid sample available on `reader`, as the binding's JSON.
template <class Message>
std::vector<json> take_all(dds_entity_t reader) {
  std::vector<json> taken;
  constexpr int kBatch = 64;
  while (true) {
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int count = dds_take(reader, samples, infos, kBatch, kBatch);
    if (count <= 0) break;
    for (int i = 0; i < count; ++i) {
      if (infos[i].valid_data)
        taken.push_back(dds::to_json(*static_cast<const Message*>(samples[i])));
    }
    dds_return_loan(reader, samples, count);
    if (count < kBatch) break;
  }
  return taken;
}

/// Where Client.watch() reads estimates from: the two forms augurd publishes them in (its
/// "estimate_topics"), as `augur watch --estimates single|array`.
enum class EstimateSource { kNone, kSingle, kArray };

/// The iterator Client.watch() returns: estimates (rt/augur/likelihoods, or each element of the
/// arrays on rt/augur/likelihood_arrays) and detections (rt/augur/detections) as recording lines
/// {"topic", "time_ns", "sample"}; an estimate from an array is a "likelihoods" line like any.
class Watch {
 public:
  Watch(const dds::Participant& participant, EstimateSource estimates, bool detections,
        std::optional<std::uint64_t> agent, double duration_s, std::size_t count)
      : agent_(agent), duration_s_(duration_s), count_(count), start_(Clock::now()) {
    const dds::Qos lossless = dds::lossless_reader_qos();
    waitset_ = dds::check(dds_create_waitset(participant.handle()), "dds_create_waitset");
    if (estimates == EstimateSource::kSingle) {
      estimates_reader_ = make_reader(participant, &augur_msgs_msg_dds__BehaviorEstimate__desc,
                                      dds::kLikelihoodsTopic, lossless);
      attach(estimates_reader_);
    } else if (estimates == EstimateSource::kArray) {
      arrays_reader_ = make_reader(participant, &augur_msgs_msg_dds__BehaviorEstimateArray__desc,
                                   dds::kLikelihoodArraysTopic, lossless);
      attach(arrays_reader_);
    }
    if (detections) {
      detections_reader_ = make_reader(participant, &augur_msgs_msg_dds__BehaviorDetection__desc,
                                       dds::kDetectionsTopic, lossless);
      attach(detections_reader_);
    }
  }
  ~Watch() { close(); }
  Watch(const Watch&) = delete;
  Watch& operator=(const Watch&) = delete;

  void close() {
    for (dds_entity_t* entity :
         {&estimates_reader_, &arrays_reader_, &detections_reader_, &waitset_}) {
      if (*entity > 0) dds_delete(*entity);
      *entity = 0;
    }
  }

  py::object next() {
    while (pending_.empty()) {
      if (waitset_ <= 0 || (count_ > 0 && delivered_ >= count_) || expired()) {
        throw py::stop_iteration();
      }
      {
        py::gil_scoped_release release;
        if (dds_waitset_wait(waitset_, nullptr, 0, DDS_MSECS(100)) < 0) {
          waitset_ = 0;  // deleted with its participant (Client.close()): the iterator ends
          continue;
        }
        collect<dds::BehaviorEstimate>(estimates_reader_, "likelihoods");
        collect_arrays();
        collect<dds::BehaviorDetection>(detections_reader_, "detections");
      }
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    }
    if (count_ > 0 && delivered_ >= count_) throw py::stop_iteration();
    json line = std::move(pending_.front());
    pending_.pop_front();
    ++delivered_;
    return json_to_python(line);
  }

 private:
  void attach(dds_entity_t reader) {
    const dds_entity_t condition =
        dds::check(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition");
    dds::check_status(dds_waitset_attach(waitset_, condition, 0), "dds_waitset_attach");
  }

  bool expired() const {
    return duration_s_ > 0 && Clock::now() - start_ >= std::chrono::duration<double>(duration_s_);
  }

  template <class Message>
  void collect(dds_entity_t reader, const char* topic) {
    if (reader <= 0) return;
    const auto time_ns = elapsed_ns();
    for (json& sample : take_all<Message>(reader)) add(topic, time_ns, std::move(sample));
  }

  /// Each estimate of each array, in order, as the "likelihoods" line it would be on its own.
  void collect_arrays() {
    if (arrays_reader_ <= 0) return;
    const auto time_ns = elapsed_ns();
    for (json& array : take_all<dds::BehaviorEstimateArray>(arrays_reader_)) {
      for (json& estimate : array.at("estimates")) add("likelihoods", time_ns, std::move(estimate));
    }
  }

  void add(const char* topic, std::int64_t time_ns, json sample) {
    if (agent_.has_value() && sample.at("agent_id").get<std::uint64_t>() != *agent_) return;
    pending_.push_back({{"topic", topic}, {"time_ns", time_ns}, {"sample", std::move(sample)}});
  }

  std::int64_t elapsed_ns() const {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start_).count();
  }

  std::optional<std::uint64_t> agent_;
  double duration_s_;
  std::size_t count_;
  Clock::time_point start_;
  std::size_t delivered_ = 0;
  dds_entity_t waitset_ = 0;
  dds_entity_t estimates_reader_ = 0;
  dds_entity_t arrays_reader_ = 0;
  dds_entity_t detections_reader_ = 0;
  std::deque<json> pending_;
};

/// Client.watch()'s `estimates`: "single" or True, "array", or False or None for none.
EstimateSource estimate_source(const py::object& estimates) {
  if (estimates.is_none()) return EstimateSource::kNone;
  if (py::isinstance<py::bool_>(estimates)) {
    return estimates.cast<bool>() ? EstimateSource::kSingle : EstimateSource::kNone;
  }
  if (py::isinstance<py::str>(estimates)) {
    const std::string name = estimates.cast<std::string>();
    if (name == "single") return EstimateSource::kSingle;
    if (name == "array") return EstimateSource::kArray;
  }
  throw py::value_error("estimates must be 'single', 'array', True or False, not " +
                        py::repr(estimates).cast<std::string>());
}

/// One frame to publish: its time and either tracks from an array or a TrackArray sample made
/// from its JSON.
struct OutgoingFrame {
  double t = 0;
  std::vector<dds::Track> tracks;
  std::unique_ptr<dds::OwnedSample<dds::TrackArray>> message;
};

class Client {
 public:
  Client(std::uint32_t domain, const std::string& dds_config, double timeout_s)
      : timeout_s_(timeout_s) {
    participant_ = std::make_unique<dds::Participant>(domain, dds_config);
    // The catalogue is transient-local: reading from the start, a late joiner gets it at once.
    catalog_reader_ = make_reader(*participant_, &augur_msgs_msg_dds__ModelCatalog__desc,
                                  dds::kModelsTopic, dds::latest_state_qos());
  }

  const dds::Participant& participant() const {
    if (!participant_) throw py::value_error("the client is closed");
    return *participant_;
  }
  double timeout_s() const { return timeout_s_; }

  void close() {
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(mutex_);
    control_.reset();
    participant_.reset();
  }

  py::object models(std::optional<double> timeout_s) {
    participant();
    const auto deadline = Clock::now() + milliseconds(timeout_s.value_or(timeout_s_));
    {
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mutex_);
      do {
        for (json& catalog : take_all<dds::ModelCatalog>(catalog_reader_))
          catalog_ = std::move(catalog);
        if (catalog_.has_value()) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      } while (Clock::now() < deadline);
    }
    if (!catalog_.has_value()) {
      raise_timeout("no catalogue from augurd on domain " +
                    std::to_string(participant().domain_id()) + " (is augurd running?)");
    }
    return json_to_python(*catalog_);
  }

  json control(const char* command, std::uint64_t agent_id) {
    return control_exchange([&](dds::ControlClient& client) {
      return client.request(command, agent_id, milliseconds(timeout_s_));
    });
  }

  /// stats from every shard (dds::stats_of_every_shard).
  json stats() {
    return control_exchange([&](dds::ControlClient& client) {
      return dds::stats_of_every_shard(client, milliseconds(timeout_s_));
    });
  }

  /// Every agent, from every page of list_agents.
  json agents() {
    return control_exchange([&](dds::ControlClient& client) {
      return dds::list_all_agents(client, milliseconds(timeout_s_));
    });
  }

  /// Runs `exchange` on this client's control client (made and matched on first use) and
  /// returns the reply's payload; raises TimeoutError without one, ControlError on an error.
  json control_exchange(
      const std::function<std::optional<dds::ControlResult>(dds::ControlClient&)>& exchange) {
    const dds::Participant& bus = participant();
    std::optional<dds::ControlResult> reply;
    {
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mutex_);
      if (!control_) {
        control_ = std::make_unique<dds::ControlClient>(bus);
        control_->wait_for_daemon(milliseconds(timeout_s_));
      }
      reply = exchange(*control_);
    }
    if (!reply.has_value()) {
      raise_timeout("no reply from augurd on domain " + std::to_string(bus.domain_id()) +
                    " within " + py::repr(py::float_(timeout_s_)).cast<std::string>() +
                    " s (is augurd running?)");
    }
    if (reply->status_code != dds::kReplyOk)
      throw ControlFailure(reply->status_code, reply->message);
    return json::parse(reply->payload_json);
  }

  py::dict publish_tracks(py::handle tracks, double rate, const std::string& frame_id,
                          double wait_s, std::uint32_t subscribers) {
    const std::vector<OutgoingFrame> frames = frames_from_python(tracks);
    const dds::Participant& bus = participant();
    std::size_t published = 0;
    std::size_t samples = 0;
    {
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mutex_);
      const dds_entity_t writer = tracks_writer(bus, wait_s, subscribers);
      const auto start = Clock::now();
      for (const OutgoingFrame& frame : frames) {
        if (rate > 0) {
          const double due = (frame.t - frames.front().t) / rate;
          std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                                    std::chrono::duration<double>(due)));
        }
        std::size_t written_tracks = 0;
        if (frame.message) {
          written_tracks = frame.message->get().tracks._length;
          dds::check_status(dds_write(writer, &frame.message->get()), "dds_write");
        } else {
          dds::TrackArray message{};
          message.header.stamp = dds::time_from_seconds(frame.t);
          message.header.frame_id = const_cast<char*>(frame_id.c_str());
          message.tracks._buffer = const_cast<dds::Track*>(frame.tracks.data());
          message.tracks._length = static_cast<std::uint32_t>(frame.tracks.size());
          message.tracks._maximum = message.tracks._length;
          message.tracks._release = false;  // the vector owns the tracks
          written_tracks = frame.tracks.size();
          dds::check_status(dds_write(writer, &message), "dds_write");
        }
        ++published;
        samples += written_tracks;
      }
      // Reliable delivery: return once the readers have every frame (or after 5 s).
      dds_wait_for_acks(writer, DDS_SECS(5));
    }
    py::dict result;
    result["published"] = published;
    result["tracks"] = samples;
    return result;
  }

 private:
  /// The writer of rt/augur/tracks, made on first use; then waits up to wait_s for
  /// `subscribers` readers, and a little longer, since the reader side may not have matched the
  /// writer yet when the writer has matched it.
  dds_entity_t tracks_writer(const dds::Participant& bus, double wait_s,
                             std::uint32_t subscribers) {
    if (tracks_writer_ > 0) return tracks_writer_;
    const dds::Qos qos = dds::input_stream_qos();
    tracks_writer_ = dds::check(
        dds_create_writer(bus.handle(),
                          bus.topic(&augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic),
                          qos.get(), nullptr),
        "dds_create_writer");
    dds::wait_for_readers(tracks_writer_, wait_s, subscribers);
    return tracks_writer_;
  }

  /// Frames from an n×6 array (t, agent_id, x, y, vx, vy; consecutive rows with the same t form
  /// a frame), or from an iterable of TrackArray dicts or of recording lines (those whose topic
  /// is "tracks"; others are skipped).
  static std::vector<OutgoingFrame> frames_from_python(py::handle tracks) {
    std::vector<OutgoingFrame> frames;
    if (py::isinstance<py::array>(tracks) &&
        py::reinterpret_borrow<py::array>(tracks).ndim() == 2) {
      const auto rows =
          py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(tracks);
      if (rows.shape(1) != 6) {
        throw py::value_error("expected an n×6 array of rows (t, agent_id, x, y, vx, vy)");
      }
      const auto view = rows.unchecked<2>();
      for (py::ssize_t row = 0; row < view.shape(0); ++row) {
        if (frames.empty() || frames.back().t != view(row, 0)) {
          frames.emplace_back();
          frames.back().t = view(row, 0);
        }
        dds::Track track{};
        track.agent_id = static_cast<std::uint64_t>(view(row, 1));
        track.x = view(row, 2);
        track.y = view(row, 3);
        track.vx = view(row, 4);
        track.vy = view(row, 5);
        frames.back().tracks.push_back(track);
      }
      return frames;
    }
    for (py::handle item : py::iter(tracks)) {
      json message = json_from_python(item, "tracks");
      if (message.contains("topic")) {
        if (message.at("topic") != "tracks") continue;
        message = message.at("sample");
      }
      OutgoingFrame frame;
      frame.message = std::make_unique<dds::OwnedSample<dds::TrackArray>>(
          &augur_msgs_msg_dds__TrackArray__desc);
      try {
        const json& stamp = message.at("header").at("stamp");
        frame.t = stamp.at("sec").get<double>() + stamp.at("nanosec").get<double>() * 1e-9;
        dds::from_json(message, *frame.message);
      } catch (const json::exception& error) {
        throw py::value_error("frame " + std::to_string(frames.size()) + " is not a TrackArray (" +
                              error.what() + ")");
      }
      frames.push_back(std::move(frame));
    }
    return frames;
  }

  double timeout_s_;
  // One DDS call of this client at a time (the control client is not thread-safe), taken with
  // the GIL released so that other Python threads run meanwhile.
  std::mutex mutex_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::ControlClient> control_;
  dds_entity_t catalog_reader_ = 0;
  dds_entity_t tracks_writer_ = 0;
  std::optional<json> catalog_;
};

}  // namespace

void register_client(py::module_& module) {
  static py::exception<ControlFailure> control_error(module, "ControlError", PyExc_RuntimeError);
  control_error.attr("__module__") = "augur";
  control_error.doc() =
      "augurd refused a control request. status_code is its ReplyStatus (1 unknown command,\n"
      "2 unknown agent, 3 no estimate yet in this episode, 4 internal error, 5 not permitted:\n"
      "reset needs the admin role under DDS Security); str() is augurd's message.";
  py::register_exception_translator([](std::exception_ptr thrown) {
    try {
      if (thrown) std::rethrow_exception(thrown);
    } catch (const ControlFailure& failure) {
      py::object instance =
          py::reinterpret_borrow<py::object>(control_error.ptr())(std::string(failure.what()));
      instance.attr("status_code") = failure.status_code();
      instance.attr("message") = std::string(failure.what());
      PyErr_SetObject(control_error.ptr(), instance.ptr());
    }
  });

  py::class_<Watch>(module, "Watch",
                    "Iterator of estimates and detections from Client.watch(), as recording "
                    "lines.")
      .def("__iter__", [](Watch& self) -> Watch& { return self; })
      .def("__next__", &Watch::next)
      .def("close", &Watch::close, "Stops reading (the iterator then ends).")
      .def("__enter__", [](Watch& self) -> Watch& { return self; })
      .def("__exit__", [](Watch& self, py::args) { self.close(); });

  py::class_<Client>(module, "Client",
                     "augurd's online API over DDS. Client(domain=0, dds_config='', timeout=5.0):\n"
                     "the binding's loopback-only participant unless dds_config names a Cyclone "
                     "XML file\n(a DDS Security profile of `augur security init`, or a network "
                     "config). timeout is\nhow long each call waits for augurd, in seconds.")
      .def(py::init<std::uint32_t, const std::string&, double>(), py::arg("domain") = 0,
           py::arg("dds_config") = "", py::arg("timeout") = 5.0)
      .def(
          "models",
          [](Client& self, std::optional<double> timeout_s) { return self.models(timeout_s); },
          py::arg("timeout") = py::none(),
          "augurd's model catalogue: {'revision', 'models': [{'name', 'version', 'source',\n"
          "'kind', 'status', 'error', ...}], 'header'}, the latest one seen. Raises TimeoutError\n"
          "when none arrives (also how one waits for augurd to start).")
      .def(
          "agents", [](Client& self) { return json_to_python(self.agents().at("agents")); },
          "The agents augurd tracks: a list of {'agent_id', 'encoders': [{'encoder', 'episode',\n"
          "'t', 'most_likely'}]}, every one in ascending id order (augurd answers in pages; this\n"
          "asks for each).")
      .def(
          "query",
          [](Client& self, std::uint64_t agent_id, bool every_encoder) {
            const json payload = self.control(dds::kGetEstimate, agent_id);
            return json_to_python(payload.at(every_encoder ? "estimates" : "estimate"));
          },
          py::arg("agent_id"), py::arg("every_encoder") = false,
          "The agent's latest BehaviorEstimate as a dict (as `augur query --json`); with\n"
          "every_encoder, the latest of each encoder, a list. ControlError with status_code 2\n"
          "for an unknown agent, 3 when its episode has no estimate yet.")
      .def(
          "reset",
          [](Client& self, std::uint64_t agent_id) {
            return json_to_python(self.control(dds::kResetAgent, agent_id));
          },
          py::arg("agent_id"),
          "Starts a new episode for the agent: {'agent_id', 'episodes'}. Sent on the admin\n"
          "request topic (under DDS Security only the admin role may).")
      .def(
          "stats", [](Client& self) { return json_to_python(self.stats()); },
          "augurd's counters (as `augur stats --json`): one dict for an unsharded augurd; for "
          "shards {\"shard_count\", \"shards\": [each one's counters], \"missing_shards\": "
          "[those that did not answer within the timeout], \"shard_counts_disagree\"}.")
      .def(
          "watch",
          [](Client& self, const py::object& estimates, bool detections,
             std::optional<std::uint64_t> agent, std::optional<double> duration,
             std::optional<std::size_t> count) {
            return std::make_unique<Watch>(self.participant(), estimate_source(estimates),
                                           detections, agent, duration.value_or(0.0),
                                           count.value_or(0));
          },
          py::kw_only(), py::arg("estimates") = "single", py::arg("detections") = true,
          py::arg("agent") = py::none(), py::arg("duration") = py::none(),
          py::arg("count") = py::none(), py::keep_alive<0, 1>(),
          "An iterator of what augurd publishes from now on: {'topic': 'likelihoods' or\n"
          "'detections', 'time_ns' (since the call), 'sample': the BehaviorEstimate or\n"
          "BehaviorDetection dict}, the lines of `augur record`. It ends after `count` lines or\n"
          "`duration` s, if given (else runs until close() or Ctrl-C); `agent` keeps one agent.\n"
          "estimates: 'single' (or True; the default) reads rt/augur/likelihoods, 'array' reads\n"
          "rt/augur/likelihood_arrays (an augurd with \"estimate_topics\": \"array\") and yields\n"
          "each estimate of an array as its own 'likelihoods' line, the same as a single one;\n"
          "False or None reads no estimates.")
      .def("publish_tracks", &Client::publish_tracks, py::arg("tracks"), py::kw_only(),
           py::arg("rate") = 0.0, py::arg("frame_id") = "map", py::arg("wait") = 2.0,
           py::arg("subscribers") = 1,
           "Publishes tracks on rt/augur/tracks: an n×6 array of rows (t, agent_id, x, y, vx, "
           "vy)\n(consecutive rows with one t are a frame; read_track_file() gives one), or an "
           "iterable\nof TrackArray dicts or recording lines. rate is the speed-up over the "
           "frames' times\n(0: as fast as possible). The first call waits up to `wait` s for "
           "`subscribers`\nreaders; each returns once they have every frame: {'published': "
           "frames, 'tracks': samples}.")
      .def("close", &Client::close, "Leaves DDS (also on garbage collection).")
      .def("__enter__", [](Client& self) -> Client& { return self; })
      .def("__exit__", [](Client& self, py::args) { self.close(); });
}

}  // namespace augur::python
