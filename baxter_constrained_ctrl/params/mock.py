"""
The parameters of ``mock_baxter``, without ROS: the node declares them, the tools check them.

The offline tools read a parameter file's ``mock_baxter:`` section against these specs, so
a file the mock would refuse is refused offline too (`files.read_parameter_file`).
"""

from __future__ import annotations

from dataclasses import replace

import math

from .controller import PAPER_THETA0, SPECS
from .schema import ParameterSpec
from ..interface import (COMMAND_TIMEOUT_TOPIC, COMMAND_TYPES, JOINT_STATE_RATE_TOPIC,
                         JOINT_STATE_TOPIC, PLANTS, ROBOT_STATE_TOPIC)

_S = ParameterSpec
MOCK_PARAMETERS: tuple[ParameterSpec, ...] = (
    _S('publish_rate_hz', 100.0, 'joint state rate [Hz]', lo=1.0, hi=1000.0),
    _S('integration_rate_hz', 1000.0, 'integration rate [Hz]', lo=10.0, hi=5000.0),
    _S('command_timeout', 0.2, 'stop the arm after this long without a command [s]',
       lo=0.001, hi=10.0),
    _S('initial_joint_positions', list(PAPER_THETA0), 'start pose of the right arm [rad]',
       lo=-2 * math.pi, hi=2 * math.pi, length=7),
    _S('joint_state_topic', JOINT_STATE_TOPIC, 'sensor_msgs/JointState output'),
    _S('command_topic', '', "velocity command input; '' = the command type's default "
       '(interface.COMMAND_TOPICS)'),
    _S('command_type', 'float64_array', 'float64_array | joint_state | baxter_joint_command '
       '(baxter_core_msgs/JointCommand, VELOCITY_MODE, names in any order)',
       choices=COMMAND_TYPES),
    _S('command_timeout_topic', COMMAND_TIMEOUT_TOPIC,
       'std_msgs/Float64 input (transient local): replaces command_timeout [s]'),
    _S('joint_state_rate_topic', JOINT_STATE_RATE_TOPIC,
       'std_msgs/UInt16 input (transient local): replaces publish_rate_hz [Hz]'),
    _S('robot_state_topic', ROBOT_STATE_TOPIC, 'baxter_core_msgs/AssemblyState output'),
    _S('robot_state_rate_hz', 10.0, 'robot state rate [Hz]', lo=0.1, hi=100.0),
    _S('robot_enabled', True, 'the robot is enabled (false: commands ignored, the arm '
       'holds; settable at run time)', dynamic=True),
    _S('estop', False, 'the e-stop button is pressed (the robot is stopped and disabled '
       'while it is; settable at run time)', dynamic=True),
    _S('drop_probability', 0.0, 'fault injection: probability of not publishing a state',
       lo=0.0, hi=1.0),
    _S('plant', 'kinematic', 'kinematic: integrate the commands (MockArm); dynamic: MuJoCo arm '
       "with Baxter's inertias, gravity compensation and velocity servo (DynamicArm)",
       choices=PLANTS),
    _S('servo_time_constant', 0.03, 'dynamic plant: velocity time constant of every joint [s]',
       lo=0.005, hi=0.5),
    _S('latency', 0.0, 'transport delay added to every joint state [s]', lo=0.0, hi=5.0),
    _S('jitter', 0.0, 'extra random delay of every joint state, uniform in [0, jitter] [s] '
       '(order kept)', lo=0.0, hi=1.0),
    _S('command_latency', 0.0, 'transport delay of every velocity command before the arm '
       "executes it [s] (the link's; the controller's command_latency is its estimate)",
       lo=0.0, hi=5.0),
    _S('command_jitter', 0.0, 'extra random delay of every command, uniform in '
       '[0, command_jitter] [s] (order kept: a command never overtakes the one before)',
       lo=0.0, hi=1.0),
    _S('position_noise', 0.0, 'fault injection: std of noise added to positions [rad]',
       lo=0.0, hi=1.0),
    _S('seed', 0, 'random seed of the fault injection', lo=0, hi=2 ** 31 - 1),
    _S('first_state_delay', 0.0, 'fault injection: the first joint state is published this '
       'long after the start, as by a robot slow to come up [s]', lo=0.0, hi=60.0),
    SPECS['executor'],                 # the controller's: same choice, same meaning
    replace(SPECS['thread_priority'], default=0, description=(
        "SCHED_FIFO priority of the mock's loop, 1-99; 0 = the normal scheduler (default: "
        'the mock stands in for a robot, which is another computer; on the same machine at '
        "the controller's priority it takes the CPU the controller needs, README real-time "
        'scheduling)')),
    SPECS['lock_memory'], SPECS['cpu_affinity'],
)
"""Every parameter ``mock_baxter`` declares."""
MOCK_SPECS: dict[str, ParameterSpec] = {spec.name: spec for spec in MOCK_PARAMETERS}

__all__ = ['MOCK_PARAMETERS', 'MOCK_SPECS']
