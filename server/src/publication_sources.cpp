// publication_sources.cpp: hashing the GUID (or identity prefix) of an input sample's writer.
#include "publication_sources.hpp"

namespace augur::server {

std::uint64_t PublicationSources::of(dds_entity_t reader, dds_instance_handle_t publication) {
  const auto cached = cached_.find(publication);
  if (cached != cached_.end()) return cached->second;
  dds_builtintopic_endpoint_t* endpoint = dds_get_matched_publication_data(reader, publication);
  if (endpoint == nullptr) return 0;
  const std::size_t key_bytes =
      secured_ ? kIdentityPrefixBytes : sizeof(endpoint->participant_key.v);
  std::uint64_t hash = 14695981039346656037ull;
  for (std::size_t i = 0; i < key_bytes; ++i) {
    hash = (hash ^ endpoint->participant_key.v[i]) * 1099511628211ull;
  }
  dds_builtintopic_free_endpoint(endpoint);
  if (cached_.size() >= kMaxCached) cached_.clear();
  cached_.emplace(publication, hash);
  return hash;
}

}  // namespace augur::server
