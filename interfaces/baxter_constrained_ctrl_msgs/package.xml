<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>baxter_constrained_ctrl_msgs</name>
  <version>0.1.0</version>
  <description>
    The interfaces of baxter_constrained_ctrl's controller: the FollowToolPath action (a
    timed path of the tool point, followed with the constraint point held on its plane)
    and its ToolPathPoint. Built in the workspace beside baxter_constrained_ctrl, or into
    a pip-installed ROS 2 Jazzy venv by tools/build_interfaces.sh.
  </description>
  <maintainer email="baxter-constrained-ctrl@example.com">baxter_constrained_ctrl developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <depend>action_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
