"""
The package's names on the ROS graph, without ROS: the one owner of each.

Node names, default topics, the base frame, the message type of each ``command_type``,
the plants and the per-period metric names are defined here once; the nodes, the bag
tools, the offline tools and the parameter schema ask this module. Message types are
named as rosbag2 names them (``std_msgs/msg/Float64MultiArray``); the nodes turn a name
into its class (`nodes.messages.message_class`).
"""

from __future__ import annotations

from enum import StrEnum
from typing import Sequence

CONTROLLER_NODE = 'controller_node'
"""The controller's node name (its private topics are ``/controller_node/...``)."""
MOCK_NODE = 'mock_baxter'
"""The stand-in robot's node name."""
NODE_NAMES = (CONTROLLER_NODE, MOCK_NODE)
"""The nodes a parameter file configures."""

BASE_FRAME = 'right_arm_mount'
"""Frame ``B`` of every Cartesian position (FORMULATION section 1)."""
HARDWARE_ID = 'baxter_right_arm'
"""The ``hardware_id`` of the controller's diagnostics."""

JOINT_STATE_TOPIC = '/robot/joint_states'
"""sensor_msgs/JointState of the arm (Baxter's own topic)."""
VELOCITY_COMMAND_TOPIC = '/right_arm_velocity_controller/commands'
"""The ros2_control-style velocity command topic."""
BAXTER_COMMAND_TOPIC = '/robot/limb/right/joint_command'
"""baxter_core_msgs/JointCommand of Baxter's right limb."""
ROBOT_STATE_TOPIC = '/robot/state'
"""baxter_core_msgs/AssemblyState: enabled, stopped, error, e-stop."""
COMMAND_TIMEOUT_TOPIC = '/robot/limb/right/joint_command_timeout'
"""std_msgs/Float64: Baxter's command timeout [s]."""
JOINT_STATE_RATE_TOPIC = '/robot/joint_state_publish_rate'
"""std_msgs/UInt16: Baxter's joint-state rate [Hz]."""
DIAGNOSTICS_TOPIC = '/diagnostics'
ROBOT_DESCRIPTION_TOPIC = '/robot_description'
"""std_msgs/String, the URDF (transient local)."""

DESIRED_TOPIC = '~/desired_tool_position'
TOOL_TOPIC = '~/tool_position'
METRICS_TOPIC = '~/metrics'
MARKERS_TOPIC = '~/markers'
START_SERVICE = '~/start'
STOP_SERVICE = '~/stop'
START_SERVO_SERVICE = '~/start_servo'
TOOL_TARGET_TOPIC = '~/tool_target'
TOOL_VELOCITY_TOPIC = '~/tool_velocity'
FOLLOW_TOOL_PATH_ACTION = '~/follow_tool_path'
GOAL_RECORDS_TOPIC = '~/goal_records'
"""baxter_constrained_ctrl_msgs/GoalRecord: each goal's end, its window and result (latched)."""
"""baxter_constrained_ctrl_msgs/action/FollowToolPath: a timed path of the tool point."""


def private_name(name: str, node: str = CONTROLLER_NODE) -> str:
    """Return the absolute name of ``~/name`` of ``node`` in the root namespace."""
    return f'/{node}/{name.removeprefix("~/")}'


COMMAND_TOPICS = {'float64_array': VELOCITY_COMMAND_TOPIC,
                  'joint_state': VELOCITY_COMMAND_TOPIC,
                  'baxter_joint_command': BAXTER_COMMAND_TOPIC}
"""The default command topic of each ``command_type`` (``command_topic: ''``)."""
COMMAND_MESSAGES = {'float64_array': 'std_msgs/msg/Float64MultiArray',
                    'joint_state': 'sensor_msgs/msg/JointState',
                    'baxter_joint_command': 'baxter_core_msgs/msg/JointCommand'}
"""The message type of each ``command_type``."""
COMMAND_TYPES = tuple(COMMAND_MESSAGES)
VELOCITY_MODE = 2
"""``baxter_core_msgs/JointCommand.VELOCITY_MODE``: the only mode read as velocities."""


def command_topic_for(command_type: str, command_topic: str = '') -> str:
    """Return ``command_topic``, or the default topic of ``command_type`` when it is ''."""
    return command_topic or COMMAND_TOPICS[command_type]


TOPIC_TYPES: dict[str, str] = {
    JOINT_STATE_TOPIC: 'sensor_msgs/msg/JointState',
    VELOCITY_COMMAND_TOPIC: COMMAND_MESSAGES['float64_array'],
    BAXTER_COMMAND_TOPIC: COMMAND_MESSAGES['baxter_joint_command'],
    ROBOT_STATE_TOPIC: 'baxter_core_msgs/msg/AssemblyState',
    private_name(DESIRED_TOPIC): 'geometry_msgs/msg/PointStamped',
    private_name(TOOL_TOPIC): 'geometry_msgs/msg/PointStamped',
    private_name(METRICS_TOPIC): 'sensor_msgs/msg/JointState',
    DIAGNOSTICS_TOPIC: 'diagnostic_msgs/msg/DiagnosticArray',
    ROBOT_DESCRIPTION_TOPIC: 'std_msgs/msg/String',
    private_name(MARKERS_TOPIC): 'visualization_msgs/msg/MarkerArray',
    private_name(GOAL_RECORDS_TOPIC): 'baxter_constrained_ctrl_msgs/msg/GoalRecord',
    private_name(TOOL_TARGET_TOPIC): 'geometry_msgs/msg/PointStamped',
    private_name(TOOL_VELOCITY_TOPIC): 'geometry_msgs/msg/TwistStamped',
}
"""Every topic a run records with the default names, with its type."""

PLANTS = ('kinematic', 'dynamic')
"""The stand-in arms with a clock of their own (mock_baxter's ``plant``)."""
SYNCHRONOUS = 'synchronous'
"""The paper's plant: theta <- theta + theta_dot T, in step with the controller."""
SIMULATION_PLANTS = (SYNCHRONOUS, *PLANTS)


class Metric(StrEnum):
    """The per-period metrics on ``~/metrics``, one named value each (units in the name)."""

    START_STATE_AGE_MS = 'start_state_age_ms'
    CONSTRAINT_ERROR_MM = 'constraint_error_mm'
    PREDICTION_LAG_MS = 'prediction_lag_ms'
    W_M = 'w_M'
    W_C = 'w_C'
    CONSTRAINT_VELOCITY_MM_S = 'constraint_velocity_mm_s'
    ERROR_X_MM = 'error_x_mm'
    ERROR_Y_MM = 'error_y_mm'
    ERROR_Z_MM = 'error_z_mm'
    ERROR_NORM_MM = 'error_norm_mm'
    STEP_TIME_MS = 'step_time_ms'
    INPUT_AGE_MS = 'input_age_ms'
    T_S = 't_s'
    ALPHA = 'alpha'
    FALLBACKS = 'fallbacks'
    PAUSED_S = 'paused_s'
    # added by the node: the period's timing on the wall clock
    PERIOD_LATENESS_MS = 'period_lateness_ms'
    PUBLISH_LATENCY_MS = 'publish_latency_ms'
    SKIPPED_PERIODS = 'skipped_periods'
    PREVIOUS_PERIOD_BUSY_MS = 'previous_period_busy_ms'


THETA_DOT_PREFIX = 'theta_dot_'
"""The command of joint ``j`` is the metric ``theta_dot_<j>`` [rad/s]."""


def theta_dot_metrics(joints: Sequence[str]) -> list[str]:
    """Return the metric names of the commanded joint velocities, in ``joints`` order."""
    return [THETA_DOT_PREFIX + joint for joint in joints]


__all__ = ['BASE_FRAME', 'BAXTER_COMMAND_TOPIC', 'COMMAND_MESSAGES', 'COMMAND_TIMEOUT_TOPIC',
           'COMMAND_TOPICS', 'COMMAND_TYPES', 'command_topic_for', 'CONTROLLER_NODE',
           'DESIRED_TOPIC', 'DIAGNOSTICS_TOPIC', 'FOLLOW_TOOL_PATH_ACTION', 'GOAL_RECORDS_TOPIC',
           'HARDWARE_ID',
           'JOINT_STATE_RATE_TOPIC', 'JOINT_STATE_TOPIC', 'MARKERS_TOPIC', 'Metric',
           'METRICS_TOPIC', 'MOCK_NODE', 'NODE_NAMES', 'PLANTS', 'private_name',
           'ROBOT_DESCRIPTION_TOPIC', 'ROBOT_STATE_TOPIC', 'SIMULATION_PLANTS', 'START_SERVICE',
           'START_SERVO_SERVICE', 'STOP_SERVICE', 'SYNCHRONOUS', 'theta_dot_metrics',
           'THETA_DOT_PREFIX', 'TOOL_TARGET_TOPIC', 'TOOL_TOPIC', 'TOOL_VELOCITY_TOPIC',
           'TOPIC_TYPES', 'VELOCITY_COMMAND_TOPIC', 'VELOCITY_MODE']
