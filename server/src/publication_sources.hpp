// publication_sources.hpp: which participant, or authenticated identity, published an input
// sample: the "source" by which augurd evicts agents fairly.
#pragma once

#include <dds/dds.h>

#include <cstddef>
#include <cstdint>
#include <unordered_map>

namespace augur::server {

/// Where a sample came from, for fair eviction (Shard, "Limits"): without DDS Security the
/// publishing participant (FNV-1a of its GUID), with it the participant's authenticated identity
/// (FNV-1a of the GUID's first kIdentityPrefixBytes bytes), so that one identity's participants
/// are one source. Cached by writer handle; 0 when the writer is gone. One thread per instance.
class PublicationSources {
 public:
  explicit PublicationSources(bool secured) : secured_(secured) {}

  /// The source of the writer `publication` matched with `reader`.
  std::uint64_t of(dds_entity_t reader, dds_instance_handle_t publication);

  /// With DDS Security, Cyclone's authentication plugin (DDS Security 1.1, 9.3.3) sets the first
  /// 6 bytes of a participant's GUID prefix to 0x80 | the first 47 bits of SHA-256 of its
  /// identity certificate's subject name, and checks them against the certificate a remote
  /// participant authenticates with ("c.pdata contains incorrect participant guid"). Cyclone
  /// 0.10 exposes no other authenticated identity of a remote participant (docs/security.md).
  static constexpr std::size_t kIdentityPrefixBytes = 6;

 private:
  /// Writers come and go; a table this large has mostly gone ones: it starts afresh.
  static constexpr std::size_t kMaxCached = 4096;
  bool secured_ = false;
  std::unordered_map<dds_instance_handle_t, std::uint64_t> cached_;
};

}  // namespace augur::server
