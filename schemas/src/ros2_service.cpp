// ros2_service.cpp: USER_DATA ids and QoS of ROS 2 services as rmw_cyclonedds writes them.
#include "augur/dds/ros2_service.hpp"

#include <cstdio>

namespace augur::dds {

std::string ros2_user_data(const std::string& key, const std::string& id) {
  return key + "=" + id + ";";
}

std::string user_data_value(const dds_qos_t* qos, const std::string& key) {
  void* value = nullptr;
  std::size_t size = 0;
  if (qos == nullptr || !dds_qget_userdata(qos, &value, &size) || value == nullptr) return "";
  const std::string text(static_cast<const char*>(value), size);
  dds_free(value);
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find(';', start);
    if (end == std::string::npos) end = text.size();
    const std::string entry = text.substr(start, end - start);
    const std::size_t equals = entry.find('=');
    if (equals != std::string::npos && entry.compare(0, equals, key) == 0 && equals == key.size()) {
      return entry.substr(equals + 1);
    }
    start = end + 1;
  }
  return "";
}

std::string guid_id(dds_entity_t entity) {
  dds_guid_t guid{};
  if (dds_get_guid(entity, &guid) != DDS_RETCODE_OK) return "";
  std::string id;
  for (std::size_t i = 0; i < sizeof(guid.v); ++i) {
    char octet[4];
    std::snprintf(octet, sizeof(octet), i == 0 ? "%02x" : ".%02x", guid.v[i]);
    id += octet;
  }
  return id;
}

Qos ros2_service_qos(const std::string& user_data) {
  Qos qos = control_qos();
  dds_qset_userdata(qos.get(), user_data.data(), user_data.size());
  return qos;
}

}  // namespace augur::dds
