# Defaults of controller_node (and of the offline tools: simulate, sweep, bench, replay).
# Units: s, Hz, m, rad, rad/s. `ros2 run baxter_constrained_ctrl controller_node
#   --ros-args --params-file config/controller.yaml`
controller_node:
  ros__parameters:
    controller: qp                  # closed_form | qp   (sqp: offline reference only)
    rate_hz: 100.0                  # control rate 1/T
    alpha: 0.5                      # QP weight: 1 -> w_M only, 0 -> w_C only
    kp: 10.0                        # closed-form gain K_p [1/s]
    delta: 0.001                    # QP bound on the predicted error per axis [m]
    qp_lambda: 0.01                 # QP regularisation on |theta_dot|^2
    qp_rho: 1.0e12                  # QP slack weight
    qp_speed_limit: 1.0             # speed box of every command and the QP [rad/s]
    max_joint_acceleration: 10.0    # |command change| <= this * T per joint; 0 = none
    qp_max_iter: 4000
    error_time_constant: 0.05       # QP: an error beyond delta shrinks exp(-T/this) a period
    goal_tolerance: 0.0001          # at rest the tool settles within this of the target [m]
    rest_speed: 0.002               # QP: below this desired speed (17) narrows, self-motion winds down [m/s]; 0 = off
    rest_lookahead: 0.2             # QP: ... or that speed this much later [s]
    qp_time_limit: 0.25             # live node: OSQP time per solve, share of T; 0 = none
    qp_fallback_hold: 0.2           # QP: the longest hold of the fallback after recurring failures [s]
    scaling: normalized             # normalized | raw
    wc_damping: 0.01                # mu of w_C^mu (QP objective only) [m]
    constrained_jacobian: paper     # paper | nullspace
    singular_sigma_min: 0.001       # halt below this singular value of J_C / J_er [m]
    trajectory: figure8             # figure8 | hold | waypoints
    figure8_amplitude: [0.015, 0.066, 0.030]
    figure8_period: 40.0
    duration: 40.0
    waypoints_file: ''
    waypoints_interpolation: linear
    initial_joint_positions: [0.0, -0.5235987755982988, 1.5707963267948966, 0.7853981633974483,
                              -1.0471975511965976, 0.7853981633974483, 0.0]
    joints: [right_s0, right_s1, right_e0, right_e1, right_w0, right_w1, right_w2]
    tool_link: right_hand
    tool_offset: [0.0, 0.0, 0.051675]
    constraint_link: right_lower_elbow
    constraint_offset: [0.05, 0.0, 0.0]
    constraint_k: 4
    constraint_normals: [0.0, 1.0, 0.0]
    constraint_anchor: world        # world: the start plane held in the base frame | body
    # constraint_plane_point: [x, y, z] and constraint_plane_normals: [3m numbers] place the
    # plane in the base frame (C must start on it within constraint_tolerance); unset (the
    # default): the plane through C at the start
    constraint_tolerance: 0.001     # [m]
    constraint_kp: 10.0             # world anchor feedback gain [1/s] (k_c T < 1)
    self_motion_speed: 0.5          # QP self-motion bound [rad/s]; 0 = unbounded (paper)
    self_motion_ramp: 2.0           # ... ramped in over this long from the start [s]
    joint_state_topic: /robot/joint_states
    command_topic: ''               # '' = the command type's default topic (interface.COMMAND_TOPICS)
    command_type: float64_array     # float64_array | joint_state | baxter_joint_command
    baxter_command_timeout: 0.2     # baxter_joint_command only (see config/baxter.yaml) [s]
    command_timeout_topic: /robot/limb/right/joint_command_timeout
    joint_state_rate_topic: /robot/joint_state_publish_rate
    robot_state_topic: /robot/state
    robot_state_timeout: 1.0        # an older /robot/state does not count [s]
    executor: events                # events | single_threaded (see README, timing)
    thread_priority: 40             # SCHED_FIFO of the control thread; 0 = off (README)
    lock_memory: false              # mlockall (README, real-time scheduling)
    poll_idle: false                # idle CPUs poll: /dev/cpu_dma_latency 0 (doc/performance.md)
    cpu_affinity: ''                # CPUs of the control thread, e.g. '1'; '' = any
    step_budget: 0.5                # the step's p99 must fit this share of T at start
    allow_overload: false           # ... or the node refuses to start
    joint_state_timeout: 0.1
    max_clock_offset: 0.1           # a stamp further than this from our clock is refused [s]
    autostart: true                 # start the first run on the first joint state
    resume_timeout: 1.0             # a paused run resumes by itself within this long [s]
    path_tolerance: 0.005           # ... with the tool this close to its path [m]
    delay_compensation: true        # compute for where the arm will be (section 11)
    command_latency: 0.0            # period start -> command acting on the arm [s]

mock_baxter:
  ros__parameters:
    publish_rate_hz: 100.0
    integration_rate_hz: 1000.0
    thread_priority: 0              # normal scheduler: it stands in for another computer
    command_timeout: 0.2
    executor: events
    initial_joint_positions: [0.0, -0.5235987755982988, 1.5707963267948966, 0.7853981633974483,
                              -1.0471975511965976, 0.7853981633974483, 0.0]
