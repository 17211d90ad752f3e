// ros2_service_system_test.cpp: augurd's control service in rmw_cyclonedds's form, asked by clients
// built from the IDL alone.
#include <dds/ddsi/ddsi_serdata.h>
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <thread>

#include "augur/dds/ros2_service.hpp"
#include "augur/dds/topics.hpp"
#include "system_support.hpp"

namespace augur::test {
namespace {

struct Response {
  std::uint64_t client_guid;
  std::int64_t sequence_number;
  int status_code;
  std::string message;
  std::string payload_json;
};

/// A service client as rmw_cyclonedds makes one, from augur.idl's generated C types only (not
/// augur's ControlClient): topics named from the service "/augur/control", USER_DATA
/// "clientid=...;", and the header (client id, sequence number) as the first two fields.
class IdlServiceClient {
 public:
  /// With `reply_reader` false the client has only its request writer until add_reply_reader()
  /// (a client whose reply reader the service has not discovered yet).
  IdlServiceClient(const dds::Participant& participant, std::uint64_t client_guid,
                   const std::string& client_name, bool reply_reader = true)
      : participant_(participant),
        client_guid_(client_guid),
        qos_(dds::ros2_service_qos(dds::ros2_user_data(dds::kClientIdKey, client_name))) {
    // "rq/" + "augur/control" + "Request" and "rr/" + "augur/control" + "Reply", as rmw_cyclonedds
    // names them.
    request_writer_ =
        dds::check(dds_create_writer(participant.handle(),
                                     participant.topic(&augur_msgs_srv_dds__Control_Request__desc,
                                                       "rq/augur/controlRequest"),
                                     qos_.get(), nullptr),
                   "writer(rq)");
    if (reply_reader) add_reply_reader();
  }
  void add_reply_reader() {
    response_reader_ =
        dds::check(dds_create_reader(participant_.handle(),
                                     participant_.topic(&augur_msgs_srv_dds__Control_Response__desc,
                                                        "rr/augur/controlReply"),
                                     qos_.get(), nullptr),
                   "reader(rr)");
  }
  /// The service's request reader has matched this client's request writer.
  bool request_matched() const {
    dds_publication_matched_status_t requests{};
    dds_get_publication_matched_status(request_writer_, &requests);
    return requests.current_count > 0;
  }
  /// rmw_service_server_is_available: the request writer and the response reader both matched.
  bool server_available() const {
    dds_publication_matched_status_t requests{};
    dds_subscription_matched_status_t responses{};
    dds_get_publication_matched_status(request_writer_, &requests);
    dds_get_subscription_matched_status(response_reader_, &responses);
    return requests.current_count > 0 && responses.current_count > 0;
  }
  void send(std::int64_t sequence_number, const std::string& command,
            std::uint64_t agent_id) const {
    augur_msgs_srv_dds__Control_Request_ request{};
    request.client_guid = client_guid_;
    request.sequence_number = sequence_number;
    request.command = const_cast<char*>(command.c_str());
    request.agent_id = agent_id;
    dds::check_status(dds_write(request_writer_, &request), "dds_write(rq)");
  }
  /// Every response that arrives within `duration`, for any client (the reply topic is shared).
  std::vector<Response> collect(std::chrono::milliseconds duration) const {
    std::vector<Response> responses;
    const auto deadline = std::chrono::steady_clock::now() + duration;
    while (std::chrono::steady_clock::now() < deadline) {
      void* samples[16] = {};
      dds_sample_info_t infos[16];
      const int taken = dds_take(response_reader_, samples, infos, 16, 16);
      for (int i = 0; i < taken; ++i) {
        if (!infos[i].valid_data) continue;
        const auto& r = *static_cast<const augur_msgs_srv_dds__Control_Response_*>(samples[i]);
        responses.push_back(
            {r.client_guid, r.sequence_number, r.status_code, r.message, r.payload_json});
      }
      if (taken > 0) dds_return_loan(response_reader_, samples, taken);
      std::this_thread::sleep_for(5ms);
    }
    return responses;
  }
  /// This client's responses (as rmw_cyclonedds keeps them: header guid equal to its own id).
  std::map<std::int64_t, std::vector<Response>> own(const std::vector<Response>& all) const {
    std::map<std::int64_t, std::vector<Response>> mine;
    for (const auto& response : all) {
      if (response.client_guid == client_guid_) mine[response.sequence_number].push_back(response);
    }
    return mine;
  }

 private:
  const dds::Participant& participant_;
  std::uint64_t client_guid_;
  dds::Qos qos_;
  dds_entity_t request_writer_ = 0;
  dds_entity_t response_reader_ = 0;
};

// Two service clients ask at once: each gets exactly one response per request, carrying its
// own id and sequence number, with the same results as the rt/augur/control channel gives.
TEST(Ros2ServiceSystem, ClientsBuiltFromTheIdlGetTheirOwnResponses) {
  EXPECT_STREQ(dds::kControlServiceRequestTopic, "rq/augur/controlRequest");
  EXPECT_STREQ(dds::kControlServiceReplyTopic, "rr/augur/controlReply");
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 102});
  Daemon daemon(102, models.path(), {"--workers", "2"});
  TestBus bus(102);
  bus.wait_for_daemon();
  bus.publish_observation(7, "test", 2, 1, 1.0);
  bus.publish_observation(7, "test", 0, 2, 2.0);
  const auto estimates = bus.take_estimates(2);
  ASSERT_EQ(estimates.size(), 2u) << daemon.log();

  const IdlServiceClient first(bus.participant(), 0x0123456789abcdefull, "01.02.03.04");
  const IdlServiceClient second(bus.participant(), 0xfedcba9876543210ull, "05.06.07.08");
  ASSERT_TRUE(eventually([&] { return first.server_available() && second.server_available(); }))
      << daemon.log();
  first.send(1, dds::kListModels, 0);
  second.send(1, dds::kGetEstimate, 7);
  first.send(2, dds::kGetEstimate, 7);
  second.send(2, dds::kListAgents, 0);
  first.send(3, dds::kGetEstimate, 999);
  const auto all = first.collect(1500ms);
  EXPECT_EQ(all.size(), 5u);

  const auto mine = first.own(all);
  const auto theirs = second.own(all);
  ASSERT_EQ(mine.size(), 3u);
  ASSERT_EQ(theirs.size(), 2u);
  for (const auto& replies : {mine, theirs}) {
    for (const auto& [sequence_number, responses] : replies)
      EXPECT_EQ(responses.size(), 1u) << sequence_number;
  }
  const nlohmann::json plain_models =
      nlohmann::json::parse(bus.control(dds::kListModels).payload_json);
  EXPECT_EQ(mine.at(1)[0].status_code, dds::kReplyOk);
  EXPECT_EQ(nlohmann::json::parse(mine.at(1)[0].payload_json), plain_models);
  for (const Response& estimate : {mine.at(2)[0], theirs.at(1)[0]}) {
    EXPECT_EQ(estimate.status_code, dds::kReplyOk);
    EXPECT_EQ(nlohmann::json::parse(estimate.payload_json).at("estimate"), estimates[1]);
  }
  EXPECT_EQ(theirs.at(2)[0].status_code, dds::kReplyOk);
  EXPECT_EQ(nlohmann::json::parse(theirs.at(2)[0].payload_json).at("agents")[0].at("agent_id"), 7);
  EXPECT_EQ(mine.at(3)[0].status_code, dds::kReplyUnknownAgent);
  EXPECT_EQ(mine.at(3)[0].message, "unknown agent 999");
}

// A request sent twice with the same id and sequence number (a client that retries) is
// executed once: the reset opens one new episode and both copies get the same response.
TEST(Ros2ServiceSystem, RepeatedRequestIsExecutedOnce) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 103});
  Daemon daemon(103, models.path(), {"--workers", "0"});
  TestBus bus(103);
  bus.wait_for_daemon();
  bus.publish_observation(8, "test", 1, 1, 1.0);
  ASSERT_EQ(bus.take_estimates(1).size(), 1u) << daemon.log();

  const IdlServiceClient client(bus.participant(), 42, "0a.0b");
  ASSERT_TRUE(eventually([&] { return client.server_available(); }));
  client.send(9, dds::kResetAgent, 8);
  client.send(9, dds::kResetAgent, 8);
  const auto responses = client.own(client.collect(1000ms));
  ASSERT_EQ(responses.count(9), 1u);
  ASSERT_EQ(responses.at(9).size(), 2u);
  for (const Response& response : responses.at(9)) {
    EXPECT_EQ(response.status_code, dds::kReplyOk);
    EXPECT_EQ(nlohmann::json::parse(response.payload_json).at("episodes").begin().value(), 2);
  }
  bus.publish_observation(8, "test", 1, 2, 2.0);
  const auto next = bus.take_estimates(1);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(next[0].at("episode"), 2);
}

// Calls whose client's reply reader has not matched yet wait without holding up ingest: 16 of
// them (which used to stall the ingest thread 100 ms each) leave an observation's estimate on
// time; a client whose reply reader appears 300 ms after its call still gets its reply; and a
// call whose client never gets one is served at its deadline (its reset takes effect).
TEST(Ros2ServiceSystem, CallsWaitingForTheirClientDoNotHoldUpIngest) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 175});
  Daemon daemon(175, models.path(), {"--workers", "0"});
  TestBus bus(175);
  bus.wait_for_daemon();
  bus.publish_observation(9, "test", 1, 1, 1.0);
  ASSERT_EQ(bus.take_estimates(1).size(), 1u) << daemon.log();

  const IdlServiceClient silent(bus.participant(), 0xdead, "de.ad", false);
  ASSERT_TRUE(eventually([&] { return silent.request_matched(); })) << daemon.log();
  for (int call = 1; call <= 16; ++call) silent.send(call, dds::kListModels, 0);
  silent.send(17, dds::kResetAgent, 9);
  std::this_thread::sleep_for(300ms);  // the calls have arrived and wait for their client
  const auto published = std::chrono::steady_clock::now();
  bus.publish_observation(9, "test", 2, 2, 2.0);
  const auto estimates = bus.take_estimates(1);
  ASSERT_EQ(estimates.size(), 1u) << daemon.log();
  EXPECT_EQ(estimates[0].at("episode"), 1);
  const auto waited = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::steady_clock::now() - published);
  EXPECT_LT(waited.count(), 700) << "ms: ingest waited for the service calls";

  IdlServiceClient late(bus.participant(), 0x1a7e, "1a.7e", false);
  ASSERT_TRUE(eventually([&] { return late.request_matched(); })) << daemon.log();
  late.send(1, dds::kListAgents, 0);
  std::this_thread::sleep_for(300ms);
  late.add_reply_reader();
  const auto replies = late.own(late.collect(1500ms));
  ASSERT_EQ(replies.count(1), 1u) << daemon.log();
  EXPECT_EQ(replies.at(1).size(), 1u);
  EXPECT_EQ(replies.at(1)[0].status_code, dds::kReplyOk);

  // By now the silent client's calls are past their deadline: served, the reset included.
  bus.publish_observation(9, "test", 0, 3, 3.0);
  const auto after = bus.take_estimates(1);
  ASSERT_EQ(after.size(), 1u) << daemon.log();
  EXPECT_EQ(after[0].at("episode"), 2) << daemon.log();
}

/// Little-endian CDR as rmw_cyclonedds writes a request, by hand: the 4-byte encapsulation
/// header (CDR_LE), the header's uint64 guid and int64 seq, then the request's own fields with
/// CDR alignment counted from the end of the encapsulation header.
class CdrBytes {
 public:
  CdrBytes() { bytes_ = {0x00, 0x01, 0x00, 0x00}; }
  CdrBytes& u64(std::uint64_t value) { return put(&value, 8); }
  CdrBytes& i64(std::int64_t value) { return put(&value, 8); }
  CdrBytes& i32(std::int32_t value) { return put(&value, 4); }
  CdrBytes& str(const std::string& value) {
    const auto length = static_cast<std::uint32_t>(value.size() + 1);
    put(&length, 4);
    bytes_.insert(bytes_.end(), value.begin(), value.end());
    bytes_.push_back(0);
    return *this;
  }
  const std::vector<unsigned char>& bytes() const { return bytes_; }

 private:
  CdrBytes& put(const void* value, std::size_t size) {
    while ((bytes_.size() - 4) % size != 0) bytes_.push_back(0);
    const auto* raw = static_cast<const unsigned char*>(value);
    bytes_.insert(bytes_.end(), raw, raw + size);
    return *this;
  }
  std::vector<unsigned char> bytes_;
};

/// The serialised form (encapsulation header included) of `sample` as Cyclone puts it on the wire.
std::vector<unsigned char> wire_bytes(const dds::Participant& participant,
                                      const dds_topic_descriptor_t* descriptor,
                                      const char* topic_name, const void* sample) {
  const dds_entity_t topic = participant.topic(descriptor, topic_name);
  const dds::Qos qos = dds::ros2_service_qos("");
  const dds_entity_t reader =
      dds::check(dds_create_reader(participant.handle(), topic, qos.get(), nullptr), "reader");
  const dds_entity_t writer =
      dds::check(dds_create_writer(participant.handle(), topic, qos.get(), nullptr), "writer");
  dds::check_status(dds_write(writer, sample), "dds_write");
  std::vector<unsigned char> bytes;
  for (int attempt = 0; attempt < 200 && bytes.empty(); ++attempt) {
    ddsi_serdata* serdata = nullptr;
    dds_sample_info_t info;
    if (dds_takecdr(reader, &serdata, 1, &info, DDS_ANY_STATE) == 1) {
      bytes.resize(ddsi_serdata_size(serdata));
      ddsi_serdata_to_ser(serdata, 0, bytes.size(), bytes.data());
      ddsi_serdata_unref(serdata);
    } else {
      std::this_thread::sleep_for(5ms);
    }
  }
  dds_delete(writer);
  dds_delete(reader);
  return bytes;
}

/// The payload of `bytes` after the encapsulation header (checked to be CDR_LE; its options
/// octets count the padding at the end, which is cut off: `length` is the unpadded size).
std::vector<unsigned char> payload(const std::vector<unsigned char>& bytes, std::size_t length) {
  EXPECT_GE(bytes.size(), length);
  EXPECT_LT(bytes.size(), length + 4);
  if (bytes.size() < 4 || bytes.size() < length) return {};
  EXPECT_EQ(bytes[0], 0x00);
  EXPECT_EQ(bytes[1], 0x01);  // CDR, little endian
  return std::vector<unsigned char>(bytes.begin() + 4, bytes.begin() + static_cast<long>(length));
}

// What augur.idl's srv types put on the wire is byte for byte what rmw_cyclonedds writes for
// augur_msgs/srv/Control: its header (guid, seq) first, then the .srv's fields.
TEST(Ros2ServiceSystem, SrvTypesAreTheRmwCycloneddsLayoutByteForByte) {
  dds::Participant participant(104, "");
  augur_msgs_srv_dds__Control_Request_ request{};
  request.client_guid = 0x1122334455667788ull;
  request.sequence_number = -3;  // any int64; rmw_cyclonedds counts from 1
  request.command = const_cast<char*>("reset_agent");
  request.agent_id = 0x0102030405060708ull;
  const auto expected_request =
      CdrBytes().u64(request.client_guid).i64(-3).str("reset_agent").u64(request.agent_id).bytes();
  EXPECT_EQ(payload(wire_bytes(participant, &augur_msgs_srv_dds__Control_Request__desc,
                               "rq/augur/controlRequest", &request),
                    expected_request.size()),
            payload(expected_request, expected_request.size()));

  augur_msgs_srv_dds__Control_Response_ response{};
  response.client_guid = request.client_guid;
  response.sequence_number = 7;
  response.status_code = 2;
  response.message = const_cast<char*>("unknown agent 9");
  response.payload_json = const_cast<char*>("{}");
  const auto expected_response =
      CdrBytes().u64(response.client_guid).i64(7).i32(2).str("unknown agent 9").str("{}").bytes();
  EXPECT_EQ(payload(wire_bytes(participant, &augur_msgs_srv_dds__Control_Response__desc,
                               "rr/augur/controlReply", &response),
                    expected_response.size()),
            payload(expected_response, expected_response.size()));
}

}  // namespace
}  // namespace augur::test
