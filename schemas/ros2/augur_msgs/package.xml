<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- package.xml: the ROS 2 message package of Augur's DDS API (same types as schemas/augur.idl). -->
<package format="3">
  <name>augur_msgs</name>
  <version>0.1.0</version>
  <description>Messages of the Augur behavior recognition daemon (augurd): tracks in, behavior likelihoods and predictions out.</description>
  <maintainer email="augur@example.org">Augur maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
