// topics.hpp: the DDS topic names of Augur's API and the C types that travel on them.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "augur.h"

namespace augur::dds {

// ROS 2 shows "rt/augur/x" as "/augur/x". See docs/protocol.md for the QoS of each.
inline constexpr const char* kTracksTopic = "rt/augur/tracks";
inline constexpr const char* kObservationsTopic = "rt/augur/observations";
inline constexpr const char* kLikelihoodsTopic = "rt/augur/likelihoods";
// The same estimates, one BehaviorEstimateArray_ per augurd worker per input message (augurd's
// "estimate_topics": "array" or "both").
inline constexpr const char* kLikelihoodArraysTopic = "rt/augur/likelihood_arrays";
// Behavior instances found in the continuous stream (docs/recognition.md).
inline constexpr const char* kDetectionsTopic = "rt/augur/detections";
inline constexpr const char* kModelsTopic = "rt/augur/models";
inline constexpr const char* kStatusTopic = "rt/augur/status";
inline constexpr const char* kControlRequestTopic = "rt/augur/control/request";
inline constexpr const char* kControlReplyTopic = "rt/augur/control/reply";
// The same commands as the ROS 2 service /augur/control, the way rmw_cyclonedds names its
// topics ("rq/" + service + "Request", "rr/" + service + "Reply").
inline constexpr const char* kControlServiceRequestTopic = "rq/augur/controlRequest";
inline constexpr const char* kControlServiceReplyTopic = "rr/augur/controlReply";
// State-changing requests (reset_agent) travel on their own topic, so that DDS Security
// permissions can allow it to the admin role only (docs/security.md). augurd refuses them on
// kControlRequestTopic.
inline constexpr const char* kControlAdminRequestTopic = "rt/augur/control/admin_request";
// Published by augur-sim: the laser scan (RViz shows it) and ground truth for evaluation.
inline constexpr const char* kScanTopic = "rt/augur/scan";
inline constexpr const char* kGroundTruthTopic = "rt/augur/ground_truth";
// Published by augur-sim: the true behavior segments of each agent, once each has ended.
inline constexpr const char* kTruthTopic = "rt/augur/truth";
/// Internal, augurd to augurd (hot standby, docs/protocol.md): the heartbeat of the primary of
/// shard `index` of `count`, "augur_internal/shard_heartbeat/K/N". One topic per shard, so that
/// a standby's reader matches (and its liveliness counts) the primaries of its own shard only.
/// Without the "rt/" prefix: ROS 2 does not show it.
inline std::string shard_heartbeat_topic(std::uint32_t index, std::uint32_t count) {
  return "augur_internal/shard_heartbeat/" + std::to_string(index) + "/" + std::to_string(count);
}
/// Every shard's heartbeat topic, as a DDS Security permissions pattern (the augurd role
/// publishes and subscribes to it: docs/security.md).
inline constexpr const char* kShardHeartbeatTopics = "augur_internal/shard_heartbeat/*";
/// ShardHeartbeat_.role of a primary.
inline constexpr const char* kPrimaryRole = "primary";

using Time = builtin_interfaces_msg_dds__Time_;
using Header = std_msgs_msg_dds__Header_;
using Track = augur_msgs_msg_dds__Track_;
using TrackArray = augur_msgs_msg_dds__TrackArray_;
using Observation = augur_msgs_msg_dds__Observation_;
using ObservationArray = augur_msgs_msg_dds__ObservationArray_;
using ModelScore = augur_msgs_msg_dds__ModelScore_;
using BehaviorEstimate = augur_msgs_msg_dds__BehaviorEstimate_;
using BehaviorEstimateArray = augur_msgs_msg_dds__BehaviorEstimateArray_;
using BehaviorDetection = augur_msgs_msg_dds__BehaviorDetection_;
using ModelInfo = augur_msgs_msg_dds__ModelInfo_;
using ModelCatalog = augur_msgs_msg_dds__ModelCatalog_;
using Counter = augur_msgs_msg_dds__Counter_;
using DaemonStatus = augur_msgs_msg_dds__DaemonStatus_;
using ControlRequest = augur_msgs_msg_dds__ControlRequest_;
using ControlReply = augur_msgs_msg_dds__ControlReply_;
using GroundTruth = augur_msgs_msg_dds__GroundTruth_;
using TruthSegment = augur_msgs_msg_dds__TruthSegment_;
using ShardHeartbeat = augur_msgs_msg_dds__ShardHeartbeat_;
using ControlServiceRequest = augur_msgs_srv_dds__Control_Request_;
using ControlServiceResponse = augur_msgs_srv_dds__Control_Response_;
using LaserScan = sensor_msgs_msg_dds__LaserScan_;

/// Control commands (ControlRequest_.command) and reply status codes (ControlReply_.status_code).
inline constexpr const char* kListModels = "list_models";
inline constexpr const char* kGetEstimate = "get_estimate";
inline constexpr const char* kListAgents = "list_agents";
inline constexpr const char* kResetAgent = "reset_agent";
inline constexpr const char* kStats = "stats";

/// BehaviorDetection_.state values, in the order an instance goes through them.
inline constexpr const char* kDetectionStarted = "started";
inline constexpr const char* kDetectionConfirmed = "confirmed";
inline constexpr const char* kDetectionEnded = "ended";
inline constexpr const char* kDetectionAbandoned = "abandoned";
/// TruthSegment_.behavior between behaviors (pauses and aimless motion).
inline constexpr const char* kNoBehavior = "none";

enum ReplyStatus : int {
  kReplyOk = 0,
  kReplyUnknownCommand = 1,
  kReplyUnknownAgent = 2,
  kReplyNoEstimateYet = 3,
  kReplyInternalError = 4,
  kReplyNotPermitted = 5,  ///< a state-changing command that did not come on the admin topic
};

/// True for the commands that change augurd's state (reset_agent): they are accepted only on
/// kControlAdminRequestTopic.
inline bool changes_state(const char* command) {
  return command != nullptr && std::string_view(command) == kResetAgent;
}

}  // namespace augur::dds
