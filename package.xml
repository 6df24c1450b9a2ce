<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>baxter_constrained_ctrl</name>
  <version>0.1.0</version>
  <description>
    Trajectory tracking for Baxter's 7-joint arm with a point of its forearm held on a plane
    (a kinematic constraint inside the chain), keeping two manipulability indices high:
    the closed-form constrained-Jacobian controller and a linearised multiobjective QP solved
    with OSQP (Cardoso and Lizarralde, SBAI 2017), a mock Baxter, and offline tools.
  </description>
  <maintainer email="baxter-constrained-ctrl@example.com">baxter_constrained_ctrl developers</maintainer>
  <license>Apache-2.0</license>

  <!-- rosdep keys only; the PyPI-only dependencies (osqp, mcap, mcap-ros2-support, viser;
       for the tests example-robot-data) have no rosdep key: README, "Install" -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>baxter_core_msgs</exec_depend>
  <exec_depend>baxter_constrained_ctrl_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
