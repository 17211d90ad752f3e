// json_views.hpp: Augur's DDS messages as JSON (for `--json`, control replies, record and replay).
#pragma once

#include <dds/dds.h>

#include <nlohmann/json.hpp>

#include "augur/dds/topics.hpp"

namespace augur::dds {

// Every double is written as augur::json_number: full precision, -inf (and NaN) as null.
// Field names are the IDL's; times are {"sec": s, "nanosec": ns}.
nlohmann::json to_json(const Time& time);
/// `seconds` as a DDS time (rounded to the nanosecond).
Time time_from_seconds(double seconds);
nlohmann::json to_json(const Header& header);
nlohmann::json to_json(const TrackArray& frame);
nlohmann::json to_json(const ObservationArray& batch);
nlohmann::json to_json(const BehaviorEstimate& estimate);
/// {"header": ..., "estimates": [each as to_json(BehaviorEstimate)]}.
nlohmann::json to_json(const BehaviorEstimateArray& estimates);
nlohmann::json to_json(const BehaviorDetection& detection);
nlohmann::json to_json(const TruthSegment& segment);
/// {"revision": n, "models": [{"name", "version", "source", "kind", "status", "error", ...}]};
/// "error" is null for a loaded entry (the `augur models --json` contract).
nlohmann::json to_json(const ModelCatalog& catalog);
nlohmann::json to_json(const DaemonStatus& status);

/// A sample of a generated type that owns its strings and sequences (allocated with dds_alloc
/// and freed with dds_sample_free), built by the *_from_json functions below.
template <class T>
class OwnedSample {
 public:
  explicit OwnedSample(const dds_topic_descriptor_t* descriptor) : descriptor_(descriptor) {}
  ~OwnedSample() { dds_sample_free(&sample_, descriptor_, DDS_FREE_CONTENTS); }
  OwnedSample(const OwnedSample&) = delete;
  OwnedSample& operator=(const OwnedSample&) = delete;
  T& get() { return sample_; }
  const T& get() const { return sample_; }

 private:
  const dds_topic_descriptor_t* descriptor_;
  T sample_{};
};

/// Parse the JSON written by to_json back into a sample (record/replay, publish-tracks).
/// Missing fields take their zero value; a null double reads as -inf.
/// @throws nlohmann::json::exception when a field has the wrong JSON type.
void from_json(const nlohmann::json& json, OwnedSample<TrackArray>& frame);
void from_json(const nlohmann::json& json, OwnedSample<ObservationArray>& batch);
void from_json(const nlohmann::json& json, OwnedSample<BehaviorEstimate>& estimate);
/// {"header": ..., "estimates": [...]}, each element as for a BehaviorEstimate.
void from_json(const nlohmann::json& json, OwnedSample<BehaviorEstimateArray>& estimates);
void from_json(const nlohmann::json& json, OwnedSample<BehaviorDetection>& detection);
void from_json(const nlohmann::json& json, OwnedSample<TruthSegment>& segment);
void from_json(const nlohmann::json& json, OwnedSample<ModelCatalog>& catalog);

}  // namespace augur::dds
