// best_effort_input.cpp: a filtered best-effort reader that skips samples of reliable writers.
#include "augur/dds/best_effort_input.hpp"

#include <algorithm>

#include "augur/dds/qos.hpp"

namespace augur::dds {

BestEffortInput::BestEffortInput(const Participant& participant,
                                 const dds_topic_descriptor_t* descriptor, const char* topic_name) {
  // The filter belongs to a topic entity, so this reader gets a topic entity of its own; the
  // filter is set before the reader exists, as Cyclone requires.
  topic_ = participant.topic(descriptor, topic_name);
  dds_topic_filter filter{};
  filter.mode = DDS_TOPIC_FILTER_SAMPLEINFO_ARG;
  filter.f.sampleinfo_arg = &BestEffortInput::accept;
  filter.arg = this;
  check_status(dds_set_topic_filter_extended(topic_, &filter), "dds_set_topic_filter_extended");
  const Qos qos = best_effort_input_qos();
  reader_ = check(dds_create_reader(participant.handle(), topic_, qos.get(), nullptr),
                  "dds_create_reader(best effort)");
  check_status(dds_set_status_mask(reader_, DDS_SUBSCRIPTION_MATCHED_STATUS),
               "dds_set_status_mask");
}

BestEffortInput::~BestEffortInput() {
  dds_delete(reader_);
  dds_delete(topic_);
}

bool BestEffortInput::accept(const dds_sample_info_t* info, void* self) {
  const auto* input = static_cast<const BestEffortInput*>(self);
  std::lock_guard<std::mutex> lock(input->mutex_);
  const auto& writers = input->best_effort_writers_;
  return std::find(writers.begin(), writers.end(), info->publication_handle) != writers.end();
}

bool BestEffortInput::writers_changed() const {
  uint32_t changed = 0;
  dds_take_status(reader_, &changed, DDS_SUBSCRIPTION_MATCHED_STATUS);
  return changed != 0;
}

void BestEffortInput::refresh_writers() {
  std::vector<dds_instance_handle_t> matched(64);
  dds_return_t count = 0;
  while ((count = dds_get_matched_publications(reader_, matched.data(), matched.size())) >
         static_cast<dds_return_t>(matched.size())) {
    matched.resize(static_cast<std::size_t>(count));
  }
  std::vector<dds_instance_handle_t> best_effort;
  for (dds_return_t i = 0; i < count; ++i) {
    dds_builtintopic_endpoint_t* endpoint =
        dds_get_matched_publication_data(reader_, matched[static_cast<std::size_t>(i)]);
    if (endpoint == nullptr) continue;  // unmatched meanwhile
    dds_reliability_kind_t kind = DDS_RELIABILITY_RELIABLE;
    dds_duration_t blocking = 0;
    if (dds_qget_reliability(endpoint->qos, &kind, &blocking) &&
        kind == DDS_RELIABILITY_BEST_EFFORT) {
      best_effort.push_back(matched[static_cast<std::size_t>(i)]);
    }
    dds_builtintopic_free_endpoint(endpoint);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  best_effort_writers_ = std::move(best_effort);
}

std::size_t BestEffortInput::best_effort_writers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return best_effort_writers_.size();
}

}  // namespace augur::dds
