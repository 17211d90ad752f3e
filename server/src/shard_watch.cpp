// shard_watch.cpp: the status topic's frame ids of a sharded set, and which shards are down.
#include "shard_watch.hpp"

#include <charconv>

namespace augur::server {

namespace {

constexpr std::string_view kShardPrefix = "augur/shard/";

/// Reads a decimal number up to the next '/' (or the end) and moves `text` past it and the '/'.
std::optional<std::uint32_t> take_number(std::string_view& text) {
  std::uint32_t value = 0;
  const char* end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, value);
  if (error != std::errc() || stop == text.data()) return std::nullopt;
  text.remove_prefix(static_cast<std::size_t>(stop - text.data()));
  if (!text.empty()) {
    if (text.front() != '/') return std::nullopt;
    text.remove_prefix(1);
  }
  return value;
}

}  // namespace

std::optional<StatusSource> parse_status_source(std::string_view frame_id) {
  if (frame_id.substr(0, kShardPrefix.size()) != kShardPrefix || frame_id.back() == '/') {
    return std::nullopt;
  }
  std::string_view rest = frame_id.substr(kShardPrefix.size());
  const std::optional<std::uint32_t> index = take_number(rest);
  const std::optional<std::uint32_t> count = index ? take_number(rest) : std::nullopt;
  if (!count || *count == 0 || *index >= *count) return std::nullopt;
  StatusSource source;
  source.shard = InstanceShard{*index, *count};
  if (rest.empty() || rest == "standby/active") {  // a primary, an active standby
    source.serving = true;
    return source;
  }
  if (rest == "standby/passive") return source;
  return std::nullopt;  // a shard-down notice, or unknown
}

std::string shard_text(InstanceShard shard) {
  return std::to_string(shard.index) + "/" + std::to_string(shard.count);
}

std::string status_frame_id(InstanceShard shard) {
  return std::string(kShardPrefix) + shard_text(shard);
}

std::string shard_down_frame_id(InstanceShard down) {
  return status_frame_id(down) + "/down";
}

ShardWatch::ShardWatch(InstanceShard self, Clock::duration down_after, Clock::time_point started,
                       Clock::duration start_grace)
    : self_(self), down_after_(down_after), last_serving_(self.count, started + start_grace) {}

void ShardWatch::status_seen(std::string_view frame_id, Clock::time_point now) {
  const std::optional<StatusSource> source = parse_status_source(frame_id);
  if (!source || !source->serving || source->shard.count != self_.count) return;
  Clock::time_point& last = last_serving_[source->shard.index];
  if (now > last) last = now;
}

std::vector<std::uint32_t> ShardWatch::down(Clock::time_point now) const {
  std::vector<std::uint32_t> shards;
  for (std::uint32_t k = 0; k < self_.count; ++k) {
    if (k != self_.index && now - last_serving_[k] >= down_after_) shards.push_back(k);
  }
  return shards;
}

}  // namespace augur::server
