# The paper's reproduction settings (Cardoso & Lizarralde 2017, FORMULATION.md sections 4-6):
# theta(0), T = 0.01 s, the 40 s figure-8 (eq. 22), raw scaling, QP speed box +-1 rad/s.
controller_node:
  ros__parameters:
    controller: qp
    rate_hz: 100.0
    alpha: 0.5
    kp: 10.0
    delta: 0.001
    qp_speed_limit: 1.0
    scaling: raw
    constraint_anchor: body         # the paper's constraint in the moving frame C (section 9)
    self_motion_speed: 0.0          # unbounded self-motion, the paper's QP (section 10)
    max_joint_acceleration: 0.0     # no limit on the change of a command, as in the paper
    error_time_constant: 0.0        # the paper's one-period error bound (17)
    rest_speed: 0.0                 # the band delta also at rest (doc/converge_at_rest.md)
    qp_fallback_hold: 0.0           # a failed QP falls back for that period only (section 6)
    trajectory: figure8
    figure8_amplitude: [0.015, 0.066, 0.030]
    figure8_period: 40.0
    duration: 40.0
    initial_joint_positions: [0.0, -0.5235987755982988, 1.5707963267948966, 0.7853981633974483,
                              -1.0471975511965976, 0.7853981633974483, 0.0]

mock_baxter:
  ros__parameters:
    initial_joint_positions: [0.0, -0.5235987755982988, 1.5707963267948966, 0.7853981633974483,
                              -1.0471975511965976, 0.7853981633974483, 0.0]
