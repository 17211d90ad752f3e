// ros2_service.hpp: the pieces of a ROS 2 service the way rmw_cyclonedds puts it on DDS (USER_DATA
// ids, QoS).
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <string>

#include "augur/dds/qos.hpp"

namespace augur::dds {

/// rmw_cyclonedds marks both endpoints of a service with USER_DATA "serviceid=<id>;" and both
/// endpoints of a client with "clientid=<id>;". A client treats the service as available once
/// a reply writer with the service's id has matched; a service waits (up to 100 ms) before a
/// reply until the asking client's reply reader, found by its id, has matched.
inline constexpr const char* kServiceIdKey = "serviceid";
inline constexpr const char* kClientIdKey = "clientid";

/// "<key>=<id>;", the USER_DATA text of an endpoint of a service or client.
std::string ros2_user_data(const std::string& key, const std::string& id);
/// The value of `key` in a QoS's USER_DATA written as "k1=v1;k2=v2;" (ROS 2's form); "" when
/// the QoS has no USER_DATA or no such key.
std::string user_data_value(const dds_qos_t* qos, const std::string& key);
/// A service id unique to an entity: its GUID as 16 dot-separated hex octets.
std::string guid_id(dds_entity_t entity);

/// The QoS of both topics of a ROS 2 service (rmw_qos_profile_services_default: reliable,
/// volatile, keep-last 10; here keep-last 64 like control_qos) carrying `user_data`.
Qos ros2_service_qos(const std::string& user_data);

}  // namespace augur::dds
