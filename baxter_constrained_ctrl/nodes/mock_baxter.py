"""
mock_baxter: a stand-in for Baxter that executes right-arm velocity commands.

Publishes ``/robot/joint_states`` for all of Baxter's joints (positions, velocities and
efforts of the plant) on its own clock at ``publish_rate_hz``, each ``latency`` (+ up to
``jitter``) after it was sampled; the arm executes each command ``command_latency`` (+ up
to ``command_jitter``) after it arrived, in order (`Delivery`). The plant (parameter
``plant``) is the kinematic `MockArm` (speed and angle limits clamped) or the MuJoCo
`DynamicArm` (Baxter's inertias, gravity compensation, velocity servo), stepped in fixed
steps of ``1 / integration_rate_hz`` when a command takes effect and before each state is
published (`advance`). The arm holds after ``command_timeout`` s without a command. Optional faults
for tests: dropped messages, position noise.

Baxter's own interface as well: ``command_type: baxter_joint_command`` takes
baxter_core_msgs/JointCommand (VELOCITY_MODE, the arm's names in any order); the timeout
published on ``command_timeout_topic`` replaces ``command_timeout``, the rate published on
``joint_state_rate_topic`` replaces ``publish_rate_hz``; ``/robot/state`` (AssemblyState)
is published at ``robot_state_rate_hz``. Parameters ``robot_enabled`` and ``estop``
(settable at run time) disable or e-stop the robot: commands are then ignored, the arm holds.
``first_state_delay`` holds the first joint state back, as a robot slow to come up.
"""

from __future__ import annotations

from collections import deque
import math
import sys
import time

from baxter_core_msgs.msg import AssemblyState, JointCommand
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray, UInt16

from .executors import spin_until_stopped
from .lifecycle import run_node
from .messages import command_message
from .parameters import declare_all, StartupParameters
from .ros_common import LATCHED
from ..errors import BaxterCtrlError, InvalidInput
from ..interface import command_topic_for, MOCK_NODE
from ..model.kinematics import ARM_JOINTS, ArmModel
from ..params import MOCK_PARAMETERS, MOCK_SPECS, validate
from ..runtime.baxter_robot import MAX_JOINT_STATE_RATE_HZ, values_by_name
from ..runtime.delivery import Delivery
from ..runtime.mock_arm import BAXTER_JOINTS, check_command
from ..runtime.plants import build_plant


class MockBaxter(StartupParameters, Node):
    """Thin shell around a plant (`MockArm` or `DynamicArm`, `build_plant`)."""

    parameter_specs = MOCK_PARAMETERS

    def __init__(self, **kwargs) -> None:
        super().__init__(MOCK_NODE, **kwargs)
        p = declare_all(self, MOCK_PARAMETERS)
        self.params = p
        self.arm = build_plant(p['plant'], ArmModel(), np.array(p['initial_joint_positions']),
                               p['command_timeout'],
                               **({'servo_time_constant_s': p['servo_time_constant'],
                                   'timestep_s': 1.0 / p['integration_rate_hz']}
                                  if p['plant'] == 'dynamic' else {}))
        self._last_due = -np.inf
        self.rng = np.random.default_rng(p['seed'])
        self.pending: deque = deque()
        self.commands = Delivery(p['command_latency'], p['command_jitter'], self.rng)
        self.index = [BAXTER_JOINTS.index(j) for j in ARM_JOINTS]
        self.state_pub = self.create_publisher(JointState, p['joint_state_topic'], 10)
        topic = command_topic_for(p['command_type'], p['command_topic'])
        on_command = {'baxter_joint_command': self._on_baxter_command,
                      'joint_state': self._on_joint_command,
                      'float64_array': self._on_command}[p['command_type']]
        self.create_subscription(command_message(p['command_type']), topic, on_command, 10)
        self.create_subscription(Float64, p['command_timeout_topic'], self._on_command_timeout,
                                 LATCHED)
        self.create_subscription(UInt16, p['joint_state_rate_topic'], self._on_joint_state_rate,
                                 LATCHED)
        self.robot_state_pub = self.create_publisher(AssemblyState, p['robot_state_topic'], 10)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._step_s = 1.0 / p['integration_rate_hz']
        self.arm.advance(time.monotonic(), self._step_s)
        self._first_state_s = time.monotonic() + p['first_state_delay']
        self.publish_timer = self.create_timer(1.0 / p['publish_rate_hz'], self._publish)
        self.create_timer(1.0 / p['robot_state_rate_hz'], self._publish_robot_state)
        self.get_logger().info(f'mock Baxter at {np.round(self.arm.q, 4).tolist()}')

    def _on_command(self, msg: Float64MultiArray) -> None:
        self._command(msg.data)

    def _on_joint_command(self, msg: JointState) -> None:
        try:
            self._command([msg.velocity[list(msg.name).index(j)] for j in ARM_JOINTS])
        except (ValueError, IndexError):
            self.get_logger().warn('command refused: it must name every right-arm joint '
                                   'with a velocity', throttle_duration_sec=1.0)

    def _on_baxter_command(self, msg: JointCommand) -> None:
        if msg.mode != JointCommand.VELOCITY_MODE:
            self.get_logger().warn(f'command refused: mode {msg.mode}; only VELOCITY_MODE '
                                   f'({JointCommand.VELOCITY_MODE}) is simulated',
                                   throttle_duration_sec=1.0)
            return
        try:
            self._command(values_by_name(msg.names, msg.command, ARM_JOINTS))
        except InvalidInput as exc:
            self.get_logger().warn(f'command refused: {exc}', throttle_duration_sec=1.0)

    def _on_command_timeout(self, msg: Float64) -> None:
        if not (math.isfinite(msg.data) and msg.data > 0.0):
            self.get_logger().warn(f'command timeout refused: {msg.data} (must be > 0 s)')
        elif msg.data != self.arm.command_timeout_s:
            self.arm.command_timeout_s = msg.data
            self.get_logger().info(f'command timeout {msg.data:g} s')

    def _on_joint_state_rate(self, msg: UInt16) -> None:
        if msg.data == 0:
            self.get_logger().warn('joint state rate refused: 0 Hz')
            return
        period_ns = round(1e9 / min(msg.data, MAX_JOINT_STATE_RATE_HZ))
        if period_ns != self.publish_timer.timer_period_ns:
            self.publish_timer.timer_period_ns = period_ns
            self.get_logger().info(f'joint states at {1e9 / period_ns:g} Hz')

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        """Apply ``robot_enabled`` and ``estop``: the others are refused (`StartupParameters`)."""
        for parameter in parameters:
            if parameter.name in ('robot_enabled', 'estop'):
                try:
                    self.params[parameter.name] = validate(parameter.name, parameter.value,
                                                           MOCK_SPECS)
                except BaxterCtrlError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
        if not self.enabled:                 # the arm holds where it is
            now = time.monotonic()
            self._advance(now)
            self.commands.clear()
            self.arm.command(np.zeros(len(ARM_JOINTS)), now)
        return SetParametersResult(successful=True)

    @property
    def enabled(self) -> bool:
        """Return whether the robot is enabled and not e-stopped (it executes commands)."""
        return self.params['robot_enabled'] and not self.params['estop']

    def _publish_robot_state(self) -> None:
        estop = self.params['estop']
        self.robot_state_pub.publish(AssemblyState(
            ready=self.enabled, enabled=self.enabled, stopped=estop, error=False,
            estop_button=(AssemblyState.ESTOP_BUTTON_PRESSED if estop
                          else AssemblyState.ESTOP_BUTTON_UNPRESSED),
            estop_source=(AssemblyState.ESTOP_SOURCE_USER if estop
                          else AssemblyState.ESTOP_SOURCE_NONE)))

    def _command(self, values) -> None:
        now = time.monotonic()
        self._advance(now)                           # the old commands up to now
        if not self.enabled:
            if np.any(np.asarray(values) != 0.0):
                self.get_logger().warn('command ignored: the robot is disabled or e-stopped',
                                       throttle_duration_sec=1.0)
            return
        try:
            values = check_command(self.arm.arm, values)
        except BaxterCtrlError as exc:
            self.get_logger().warn(f'command refused: {exc}', throttle_duration_sec=1.0)
            return
        self.commands.send(values, now)
        self._advance(now)

    def _advance(self, now: float) -> None:
        """Integrate the plant up to ``now``, each command taking effect when it arrives."""
        while self.commands.next_arrival_s <= now:
            arrival, values = self.commands.pop()
            self.arm.advance(arrival, self._step_s)
            self.arm.command(values, arrival)
        self.arm.advance(now, self._step_s)

    def _publish(self) -> None:
        now = time.monotonic()
        self._advance(now)
        if now < self._first_state_s:                # fault injection: a slow start
            return
        if self.rng.random() >= self.params['drop_probability']:
            delay = self.params['latency'] + self.params['jitter'] * self.rng.random()
            self._last_due = max(self._last_due, now + delay)       # in order
            self.pending.append((self._last_due, self._state_message()))
        while self.pending and self.pending[0][0] <= now:
            self.state_pub.publish(self.pending.popleft()[1])

    def _state_message(self) -> JointState:
        position = np.zeros(len(BAXTER_JOINTS))
        velocity = np.zeros(len(BAXTER_JOINTS))
        q = self.arm.q
        if self.params['position_noise'] > 0:
            q = q + self.rng.normal(0.0, self.params['position_noise'], q.size)
        position[self.index] = q
        velocity[self.index] = self.arm.velocity
        effort = np.zeros(len(BAXTER_JOINTS))
        effort[self.index] = self.arm.effort
        msg = JointState(name=list(BAXTER_JOINTS), position=position.tolist(),
                         velocity=velocity.tolist(), effort=effort.tolist())
        msg.header.stamp = self.get_clock().now().to_msg()
        return msg


def main(argv: list[str] | None = None) -> int:
    """Run the mock until Ctrl-C or SIGTERM."""
    return run_node(MOCK_NODE, __doc__.strip().split('\n\n')[0], MOCK_PARAMETERS,
                    MockBaxter, (), argv=argv,
                    spin=lambda node: spin_until_stopped(node, node.params['executor'],
                                                         realtime=node.params),
                    interrupt_raises=False)


if __name__ == '__main__':
    sys.exit(main())
