// agent_table.hpp: a shard's agents by id, in least-recently-seen order overall and per source,
// found with one hash lookup per input and kept without allocating per input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <unordered_map>
#include <vector>

#include "agent_hash.hpp"

namespace augur::server {

/// The agents of one shard, each a `Value` in a slot of a vector, addressed by a slot index.
///
///  - find(): one lookup in a flat open-addressing table (linear probing, at most half full,
///    backward-shift deletion) from agent id to slot.
///  - Recency: an intrusive doubly linked list over the slots (most recently seen first), and one
///    such list per source (what published the agent's latest input, Shard "Limits"), so that
///    touching an agent moves two links and looks nothing up.
///  - eviction_victim(): the least recently seen agent of the source with the most agents, ties
///    going against the given source, then to the source met first in the iteration of the
///    sources' std::unordered_map. That map sees the same inserts and erases, in the same order,
///    as the std::list-based table before it, so even the ties between two other sources fall as
///    they did.
///
/// Slot indices stay valid until their agent is erased; value references until the next insert.
/// Not thread-safe: owned by one shard thread.
template <class Value>
class AgentTable {
 public:
  using Slot = std::uint32_t;
  static constexpr Slot kNone = 0xFFFFFFFFu;

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }

  /// The slot of agent `id`, or kNone.
  Slot find(std::uint64_t id) const {
    if (buckets_.empty()) return kNone;
    for (std::size_t b = home(id);; b = (b + 1) & mask_) {
      const Bucket& bucket = buckets_[b];
      if (bucket.slot == kNone) return kNone;
      if (bucket.id == id) return bucket.slot;
    }
  }

  /// Adds agent `id` (@pre not present) as the most recently seen, with `source`, and a
  /// default-constructed value; returns its slot.
  Slot insert(std::uint64_t id, std::uint64_t source) {
    if (2 * (size_ + 1) > buckets_.size()) grow();
    Slot slot;
    if (!free_.empty()) {
      slot = free_.back();
      free_.pop_back();
    } else {
      slot = static_cast<Slot>(slots_.size());
      slots_.emplace_back();
    }
    Entry& entry = slots_[slot];
    entry.id = id;
    entry.in_use = true;
    place(id, slot);
    ++size_;
    link_front(all_, slot, &Entry::all);
    entry.source = source;
    entry.source_list = &sources_[source];
    link_front(*entry.source_list, slot, &Entry::same_source);
    return slot;
  }

  /// Marks the agent in `slot` as seen now, from `source` (moving it to that source's agents
  /// when it changed).
  void touch(Slot slot, std::uint64_t source) {
    Entry& entry = slots_[slot];
    unlink(all_, slot, &Entry::all);
    link_front(all_, slot, &Entry::all);
    if (entry.source != source) {
      leave_source(slot);
      entry.source = source;
      entry.source_list = &sources_[source];
    } else {
      unlink(*entry.source_list, slot, &Entry::same_source);
    }
    link_front(*entry.source_list, slot, &Entry::same_source);
  }

  /// Forgets the agent in `slot`; its value is replaced by a default-constructed one (so what it
  /// held is released now) and the slot is reused by a later insert.
  void erase(Slot slot) {
    Entry& entry = slots_[slot];
    unlink(all_, slot, &Entry::all);
    leave_source(slot);
    remove_bucket(entry.id);
    entry.value = Value{};
    entry.in_use = false;
    free_.push_back(slot);
    --size_;
  }

  Value& value(Slot slot) { return slots_[slot].value; }
  const Value& value(Slot slot) const { return slots_[slot].value; }
  std::uint64_t id(Slot slot) const { return slots_[slot].id; }
  std::uint64_t source(Slot slot) const { return slots_[slot].source; }

  /// The most recently seen agent, or kNone; older() walks on to the least recently seen.
  Slot most_recent() const { return all_.head; }
  Slot least_recent() const { return all_.tail; }
  Slot older(Slot slot) const { return slots_[slot].all.next; }

  /// The agent to evict for a new one from `source` (see the class comment), or kNone when the
  /// table is empty.
  Slot eviction_victim(std::uint64_t source) const {
    const auto own = sources_.find(source);
    const List* largest = own != sources_.end() ? &own->second : nullptr;
    for (const auto& [other, agents] : sources_) {
      if (largest == nullptr || agents.count > largest->count) largest = &agents;
    }
    return largest != nullptr ? largest->tail : kNone;
  }

  /// Agents of `source` now (0 when it has none).
  std::size_t agents_of(std::uint64_t source) const {
    const auto it = sources_.find(source);
    return it != sources_.end() ? it->second.count : 0;
  }

 private:
  struct Links {
    Slot prev = kNone;  ///< toward the most recently seen
    Slot next = kNone;  ///< toward the least recently seen
  };
  struct List {
    Slot head = kNone;  ///< most recently seen
    Slot tail = kNone;  ///< least recently seen
    std::size_t count = 0;
  };
  struct Entry {
    std::uint64_t id = 0;
    std::uint64_t source = 0;
    Links all;
    Links same_source;
    List* source_list = nullptr;  // in sources_ (unordered_map nodes never move)
    bool in_use = false;
    Value value{};
  };
  struct Bucket {
    std::uint64_t id = 0;
    Slot slot = kNone;  ///< kNone: empty
  };

  /// An id's first bucket. The key is drawn per table, so that a tracker cannot choose ids that
  /// share a home (and make every lookup walk them all) without knowing it.
  std::size_t home(std::uint64_t id) const {
    return static_cast<std::size_t>(spread_agent_id(id ^ key_)) & mask_;
  }
  static std::uint64_t random_key() {
    std::random_device device;
    return (static_cast<std::uint64_t>(device()) << 32) ^ device();
  }

  void place(std::uint64_t id, Slot slot) {
    std::size_t b = home(id);
    while (buckets_[b].slot != kNone) b = (b + 1) & mask_;
    buckets_[b] = Bucket{id, slot};
  }

  void grow() {
    std::vector<Bucket> old;
    old.swap(buckets_);
    buckets_.assign(old.empty() ? 16 : 2 * old.size(), Bucket{});
    mask_ = buckets_.size() - 1;
    for (const Bucket& bucket : old) {
      if (bucket.slot != kNone) place(bucket.id, bucket.slot);
    }
  }

  /// Linear probing's deletion without tombstones: the buckets after the hole that would no
  /// longer be reached from their home move back into it.
  void remove_bucket(std::uint64_t id) {
    std::size_t hole = home(id);
    while (buckets_[hole].slot == kNone || buckets_[hole].id != id) hole = (hole + 1) & mask_;
    for (std::size_t b = (hole + 1) & mask_; buckets_[b].slot != kNone; b = (b + 1) & mask_) {
      const std::size_t wanted = home(buckets_[b].id);
      // Movable when its home is not in the cyclic interval (hole, b].
      const bool reachable_without_hole =
          hole <= b ? (wanted > hole && wanted <= b) : (wanted > hole || wanted <= b);
      if (reachable_without_hole) continue;
      buckets_[hole] = buckets_[b];
      hole = b;
    }
    buckets_[hole] = Bucket{};
  }

  void link_front(List& list, Slot slot, Links Entry::*links) {
    Links& own = slots_[slot].*links;
    own.prev = kNone;
    own.next = list.head;
    if (list.head != kNone) (slots_[list.head].*links).prev = slot;
    list.head = slot;
    if (list.tail == kNone) list.tail = slot;
    ++list.count;
  }

  void unlink(List& list, Slot slot, Links Entry::*links) {
    Links& own = slots_[slot].*links;
    if (own.prev != kNone) {
      (slots_[own.prev].*links).next = own.next;
    } else {
      list.head = own.next;
    }
    if (own.next != kNone) {
      (slots_[own.next].*links).prev = own.prev;
    } else {
      list.tail = own.prev;
    }
    own = Links{};
    --list.count;
  }

  /// Takes the agent out of its source's list, and the source out of sources_ when that was
  /// its last agent.
  void leave_source(Slot slot) {
    Entry& entry = slots_[slot];
    unlink(*entry.source_list, slot, &Entry::same_source);
    if (entry.source_list->count == 0) sources_.erase(entry.source);
    entry.source_list = nullptr;
  }

  std::vector<Entry> slots_;
  std::vector<Slot> free_;
  std::vector<Bucket> buckets_;
  std::uint64_t key_ = random_key();
  std::size_t mask_ = 0;
  std::size_t size_ = 0;
  List all_;
  std::unordered_map<std::uint64_t, List> sources_;  ///< no empty lists
};

}  // namespace augur::server
