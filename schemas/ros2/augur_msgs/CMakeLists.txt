# augur_msgs: ROS 2 messages and the control service identical on the wire to schemas/augur.idl (build with colcon).
cmake_minimum_required(VERSION 3.8)
project(augur_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Track.msg"
  "msg/TrackArray.msg"
  "msg/Observation.msg"
  "msg/ObservationArray.msg"
  "msg/ModelScore.msg"
  "msg/BehaviorEstimate.msg"
  "msg/BehaviorEstimateArray.msg"
  "msg/BehaviorDetection.msg"
  "msg/ModelInfo.msg"
  "msg/ModelCatalog.msg"
  "msg/Counter.msg"
  "msg/DaemonStatus.msg"
  "msg/ControlRequest.msg"
  "msg/ControlReply.msg"
  "msg/GroundTruth.msg"
  "msg/TruthSegment.msg"
  "msg/ShardHeartbeat.msg"
  "srv/Control.srv"
  DEPENDENCIES builtin_interfaces std_msgs)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
