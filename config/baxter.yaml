# A real Baxter through the ROS 2 port of baxter_common and its ros1_bridge (README,
# "Bring-up on a real Baxter"). Every parameter not named here keeps its default
# (config/controller.yaml). Units: s, Hz, m, rad, rad/s.
#   controller_node --ros-args --params-file config/baxter.yaml
# The mock_baxter section lets the same file rehearse the run against the mock first.
controller_node:
  ros__parameters:
    command_type: baxter_joint_command   # baxter_core_msgs/JointCommand, VELOCITY_MODE
    command_topic: ''                    # '' = /robot/limb/right/joint_command
    baxter_command_timeout: 0.2          # the arm holds after this long without a command
    command_timeout_topic: /robot/limb/right/joint_command_timeout
    joint_state_rate_topic: /robot/joint_state_publish_rate   # raised above rate_hz 100
    robot_state_topic: /robot/state      # no tracking unless enabled, not stopped, no error
    robot_state_timeout: 1.0
    joint_state_topic: /robot/joint_states
    rate_hz: 100.0                       # > 100 raises Baxter's joint-state rate to match
    controller: qp
    qp_speed_limit: 0.3                  # start slow [rad/s]; the default is 1.0
    autostart: false                     # track only on `ros2 service call .../start`
    joint_state_timeout: 0.1
    command_latency: 0.03                # Baxter's velocity servos lag 20-40 ms: computed
                                         # for where the arm will be (doc/tasks.md)

mock_baxter:
  ros__parameters:
    command_type: baxter_joint_command
    command_topic: ''
    plant: dynamic                       # Baxter's inertias behind 30 ms velocity servos
