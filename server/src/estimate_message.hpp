// estimate_message.hpp: estimate and detection records viewed as the generated C structs.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "augur/dds/topics.hpp"
#include "estimate.hpp"

namespace augur::server {

/// `value` as the char* the generated C types hold (DDS only reads through it): valid while
/// `value` lives unchanged.
inline char* c_text(const std::string& value) {
  return const_cast<char*>(value.c_str());
}

/// A BehaviorEstimate_ whose strings and sequences point into `record` (no copies): valid while
/// both live, for one dds_write or one to_json. One message can be assigned record after record:
/// its score array keeps its storage, so a writer that reuses it allocates nothing per estimate.
class EstimateMessage {
 public:
  EstimateMessage() = default;
  explicit EstimateMessage(const EstimateRecord& record) { assign(record); }
  /// Points the message at `record` (valid while `record` lives unchanged).
  void assign(const EstimateRecord& record);
  const dds::BehaviorEstimate& get() const { return message_; }

 private:
  dds::BehaviorEstimate message_{};
  std::vector<dds::ModelScore> scores_;
};

/// The estimate as JSON, exactly as `augur query --json` and record print it.
nlohmann::json to_json(const EstimateRecord& record);

/// A BehaviorDetection_ whose strings point into `record`: valid while both live.
class DetectionMessage {
 public:
  explicit DetectionMessage(const DetectionRecord& record);
  const dds::BehaviorDetection& get() const { return message_; }

 private:
  dds::BehaviorDetection message_{};
};

}  // namespace augur::server
