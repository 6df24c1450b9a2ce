"""
The task interfaces against mock_baxter over DDS, on both of its plants, with the QP.

mock_baxter and controller_node run as separate processes (`nodes.processes`), the mock on
its own clock; this process is a client as a lab's script would be: FollowToolPath goals
(cancelled, preempted by a goal and by a streamed target, run to their end), and streamed
targets and velocities. Every figure is judged from the joint states the mock published
(the positions the arm reached, through the package's kinematics); the desired point the
controller publishes only says when it came to rest, and the commands only whether they
jumped.
"""

import os
import threading
import time

from baxter_constrained_ctrl.factory import build_constrained_arm, constraint_plane
from baxter_constrained_ctrl.interface import (CONTROLLER_NODE, DESIRED_TOPIC, DIAGNOSTICS_TOPIC,
                                               FOLLOW_TOOL_PATH_ACTION, JOINT_STATE_TOPIC,
                                               Metric, METRICS_TOPIC, private_name,
                                               START_SERVO_SERVICE, STOP_SERVICE,
                                               TOOL_TARGET_TOPIC, TOOL_VELOCITY_TOPIC)
from baxter_constrained_ctrl.nodes.bench_node import process_cpu_s
from baxter_constrained_ctrl.nodes.goal_messages import goal_msg
from baxter_constrained_ctrl.nodes.processes import NODES, start_node, stop_node
from baxter_constrained_ctrl.params import two_node_parameters
from baxter_constrained_ctrl.resources import config_path
from baxter_constrained_ctrl.task import ToolPathGoal
from baxter_constrained_ctrl.task.servo import servo_to_velocity, ServoLimits
from baxter_constrained_ctrl.trajectory import Sample
from helpers import ARM_LAG, wait_until
import numpy as np
import pytest
import yaml

CONTROLLER_READY_S = 180.0
"""A first start may compile the kernels (about a minute on a loaded machine)."""
NAN3 = np.full((1, 3), np.nan)
STILL_M_S = 1e-3
"""A tool slower than this is at rest [m/s]."""
LIMITS = {
    'kinematic': {'still_m_s': STILL_M_S, 'constraint_mm': 0.1, 'servo_speed_share': 1.01},
    'dynamic': {'still_m_s': 3e-3, 'constraint_mm': 0.15, 'servo_speed_share': 1.01},
}
"""
What each plant is held to where the two differ. The kinematic arm moves as commanded and
is held to the figures asked of the interfaces (its speed to 1 %: the cap acts on the
command over the period it is meant for, and the commands reach the mock a little later;
1.004 seen). The dynamic arm (MuJoCo, Baxter's inertias behind 30 ms velocity servos,
FORMULATION section 12; the controller given that lag, ARM_LAG) is held to the cap as the
kinematic arm is (0.994 seen); where its limits are wider they are what it reached here
with a margin, not targets (its joints couple, doc/tasks.md "Measured over DDS"): the
tool at up to 1.7 mm/s when a stream's stop is due (0.87 mm/s after a cancel; below
0.1 mm/s a second later), C up to 0.106 mm off its plane when a goal preempts another.
"""


def along(seconds: float, offset_m) -> ToolPathGoal:
    """Return a one-point relative goal: ``offset_m`` from where the tool is, in ``seconds``."""
    return ToolPathGoal(np.array([seconds]), np.array([offset_m], float), NAN3, relative=True)


class Arm:
    """
    A client node of the running pair: what the mock's arm did, and the controller's inputs.

    Joint states are kept with the tool and C positions of each (the package's
    kinematics), the commands with their arrival time; requests are made from the thread
    that spins the node (rclpy's ActionClient drops a response that arrives before it
    filed the request).
    """

    def __init__(self, config) -> None:
        import rclpy
        from baxter_constrained_ctrl_msgs.action import FollowToolPath
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PointStamped, TwistStamped
        from rclpy.action import ActionClient
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        from std_srvs.srv import Trigger
        self.config, self.system = config, build_constrained_arm(config)
        self.period_s = 1.0 / config.rate_hz
        self.context = Context()
        rclpy.init(context=self.context, args=[])
        self.node = node = rclpy.create_node('tasks_over_dds_test', context=self.context)
        self.lock = threading.Lock()
        self.states, self.commands, self.desired, self.modes = [], [], [], []
        self.paused = []                  # (arrival, the run's paused time so far [s])
        joints = list(config.joints)

        def state(msg):
            index = [list(msg.name).index(j) for j in joints]
            q = np.array(msg.position)[index]
            qd = np.array(msg.velocity)[index] if len(msg.velocity) else np.zeros(7)
            evaluation = self.system.evaluate(q, gradients=False)
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            with self.lock:
                self.states.append((time.monotonic(), stamp, q, evaluation.J_p @ qd,
                                    evaluation.tool_position_m,
                                    evaluation.constraint_position_m))

        def diagnostics(msg):
            for status in msg.status:
                if status.name == f'{CONTROLLER_NODE}: constrained controller':
                    self.modes.append({v.key: v.value for v in status.values}.get('mode'))
        node.create_subscription(JointState, JOINT_STATE_TOPIC, state, 1000)
        node.create_subscription(Float64MultiArray, config.resolved_command_topic,
                                 lambda m: self._keep(self.commands, np.array(m.data)), 1000)
        node.create_subscription(PointStamped, private_name(DESIRED_TOPIC), lambda m: self._keep(
            self.desired, np.array([m.point.x, m.point.y, m.point.z])), 1000)
        node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, diagnostics, 10)

        def metrics(msg):
            values = dict(zip(msg.name, msg.position))
            if Metric.PAUSED_S in values:
                self._keep(self.paused, values[Metric.PAUSED_S])
        node.create_subscription(JointState, private_name(METRICS_TOPIC), metrics, 1000)
        self.action = ActionClient(node, FollowToolPath, private_name(FOLLOW_TOOL_PATH_ACTION))
        self.services = {name: node.create_client(Trigger, private_name(name))
                         for name in (START_SERVO_SERVICE, STOP_SERVICE)}
        self.target = node.create_publisher(PointStamped, private_name(TOOL_TARGET_TOPIC), 10)
        self.velocity = node.create_publisher(TwistStamped, private_name(TOOL_VELOCITY_TOPIC),
                                              10)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(node)
        self.spinner = threading.Thread(target=self.executor.spin, daemon=True)
        self.spinner.start()

    def _keep(self, where: list, value: np.ndarray) -> None:
        with self.lock:
            where.append((time.monotonic(), value))

    def close(self) -> None:
        import rclpy
        self.executor.shutdown()
        self.spinner.join(timeout=5.0)
        self.action.destroy()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    # --- requests, made in the spinning thread -----------------------------------------
    def _in_spinner(self, call):
        task = self.executor.create_task(call)
        wait_until(task.done, 10.0, 'the node to spin')
        return task.result()

    def _answer(self, future, what: str, timeout_s: float = 10.0):
        wait_until(future.done, timeout_s, what)
        return future.result()

    def send(self, goal: ToolPathGoal):
        """Send ``goal``; return its accepted handle."""
        msg = goal_msg(goal)
        handle = self._answer(self._in_spinner(lambda: self.action.send_goal_async(msg)),
                              'the goal answer')
        assert handle.accepted
        return handle

    def result_future(self, handle):
        return self._in_spinner(handle.get_result_async)

    def cancel(self, handle) -> None:
        self._answer(self._in_spinner(handle.cancel_goal_async), 'the cancel answer')

    def call(self, service: str, check: bool = True):
        """Call the Trigger ``service``; return its response (``check``: it must succeed)."""
        from std_srvs.srv import Trigger
        client = self.services[service]
        assert client.wait_for_service(timeout_sec=10.0)
        response = self._answer(self._in_spinner(lambda: client.call_async(Trigger.Request())),
                                f'the answer of {service}')
        assert response.success or not check, response.message
        return response

    def stream_target(self, target_m: np.ndarray) -> None:
        from geometry_msgs.msg import PointStamped
        msg = PointStamped()
        msg.point.x, msg.point.y, msg.point.z = map(float, target_m)
        self.target.publish(msg)

    def stream_velocity(self, velocity_m_s) -> None:
        from geometry_msgs.msg import TwistStamped
        msg = TwistStamped()
        msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = map(float, velocity_m_s)
        self.velocity.publish(msg)

    # --- what the arm did -----------------------------------------------------------------
    def now_tool(self) -> np.ndarray:
        with self.lock:
            return self.states[-1][4].copy()

    def window(self, since: float, until: float = np.inf):
        """Return (stamps [s], q, tool velocity [m/s], tool [m], C [m]) of the states heard."""
        with self.lock:
            rows = [s for s in self.states if since <= s[0] < until]
        assert rows, 'no joint states in the window'
        return tuple(np.array([r[i] for r in rows]) for i in range(1, 6))

    def tool_speeds(self, since: float, until: float = np.inf) -> np.ndarray:
        """
        Return the tool's speed [m/s] in each joint state: ``|J_p(theta) theta_dot|``.

        The state's own velocities give the speed at its instant, with no differencing of
        positions over stamps (and their jitter).
        """
        return np.linalg.norm(self.window(since, until)[2], axis=1)

    def commands_since(self, since: float, until: float = np.inf) -> np.ndarray:
        """Return the commands heard in the window, in order."""
        with self.lock:
            return np.array([c for t, c in self.commands if since <= t < until])

    def desired_at_rest_since(self, since: float) -> tuple[float, np.ndarray]:
        """Return when the desired point stopped moving after ``since``, and where."""
        with self.lock:
            rows = [(t, p) for t, p in self.desired if t >= since]
        last = rows[-1][1]
        moving = [t for t, p in rows if np.linalg.norm(p - last) > 1e-6]
        return (max(moving, default=rows[0][0]), last)

    def paused_since(self, since: float) -> float:
        """
        Return how long the run's task clock stood still since ``since`` [s].

        A controller starved of joint states (a busy machine) pauses its task: the stop
        then ends that much later on the wall clock.
        """
        with self.lock:
            before = [p for t, p in self.paused if t < since]
            after = [p for t, p in self.paused if t >= since]
        return max(after[-1] - (before[-1] if before else after[0]), 0.0) if after else 0.0


@pytest.fixture(scope='module', params=['kinematic', 'dynamic'])
def pair(request, tmp_path_factory):
    """Start mock_baxter (the plant) and controller_node (QP, idle until a task comes)."""
    document, config = two_node_parameters(config_path('controller'), {
        'autostart': False, 'qp_time_limit': 0.0, **ARM_LAG[request.param]},
        {'plant': request.param})
    params = tmp_path_factory.mktemp(f'tasks_{request.param}') / 'parameters.yaml'
    params.write_text(yaml.safe_dump(document))
    children = [start_node(name, params, dict(os.environ)) for name in NODES]
    arm = Arm(config)
    arm.plant = request.param
    arm.controller_pid = children[NODES.index(CONTROLLER_NODE)].pid
    try:
        wait_until(lambda: arm.modes and arm.modes[-1] == 'idle' and arm.states,
                   CONTROLLER_READY_S, lambda: f'the controller idle (heard {arm.modes[-1:]})')
        assert arm.action.wait_for_server(timeout_sec=10.0)
        # idle is said before the controller has heard the mock (DDS discovery): ready
        # once it takes a task, which needs a fresh joint state
        wait_until(lambda: arm.call(START_SERVO_SERVICE, check=False).success, 30.0,
                   'the controller to hear the mock (~/start_servo accepted)')
        arm.call(STOP_SERVICE)
        wait_until(lambda: arm.modes[-1] == 'idle', 5.0, 'the controller idle')
        yield arm
    finally:
        arm.close()
        for child in reversed(children):
            stop_node(child)


@pytest.fixture
def arm(pair):
    """Yield the pair with the controller idle: each test's first task begins a run."""
    yield pair
    pair.call(STOP_SERVICE, check=False)
    wait_until(lambda: pair.modes[-1] == 'idle', 5.0, 'the controller idle')


def plane_deviation_mm(arm, since: float, until: float = np.inf) -> float:
    """
    Return the largest distance [mm] of C from the run's plane over the states in the window.

    The run began from idle at ``since``: its plane passes through C where the arm stood
    (FORMULATION section 9, the plane of the start pose).
    """
    _, q, _, _, C = arm.window(since, until)
    plane = constraint_plane(arm.config, arm.system, arm.system.evaluate(q[0], False))
    return float(max(np.abs(plane.deviation_m(c)).max() for c in C)) * 1e3


def sleep_until(instant_s: float) -> None:
    """Sleep until ``instant_s`` on the monotonic clock (at once if it has passed)."""
    time.sleep(max(instant_s - time.monotonic(), 0.0))


def cpu_share(pid: int, seconds: float) -> float:
    """Return the share of a core the process ``pid`` used in the next ``seconds`` (Linux)."""
    before, started = process_cpu_s(pid), time.monotonic()
    time.sleep(seconds)
    return (process_cpu_s(pid) - before) / (time.monotonic() - started)


def judged(arm, what: str, value: float) -> float:
    """Print ``value`` (the figure measured) for the log; return the plant's limit of it."""
    print(f'{arm.plant}: {what} {value:.4g}')
    return LIMITS[arm.plant][what]


def test_cancel_mid_path_brings_the_arm_to_rest_within_stop_time_and_holds(arm):
    from baxter_constrained_ctrl_msgs.action import FollowToolPath
    started = time.monotonic()
    handle = arm.send(along(4.0, [0.0, -0.04, 0.0]))
    result = arm.result_future(handle)
    time.sleep(1.5)
    assert np.max(arm.tool_speeds(time.monotonic() - 0.3)) > 5e-3       # moving
    canceled = time.monotonic()
    arm.cancel(handle)
    wait_until(result.done, 10.0, 'the result')
    answer = result.result().result
    assert answer.error_code == FollowToolPath.Result.STOPPED, answer.error_string
    assert 'canceled' in answer.error_string
    assert answer.max_error > 0 and answer.w_m > 0 and answer.w_c > 0        # its statistics
    time.sleep(arm.config.stop_time + 0.3)
    at_rest = (canceled + arm.config.stop_time + 2 * arm.period_s
               + arm.paused_since(canceled))
    sleep_until(at_rest + 1.3)
    speed = np.max(arm.tool_speeds(at_rest))
    assert speed < judged(arm, 'still_m_s', speed)
    assert np.max(arm.tool_speeds(at_rest + 1.0)) < STILL_M_S / 10      # a second later
    _, _, _, tool, _ = arm.window(started)
    bound = arm.config.max_joint_acceleration / arm.config.rate_hz
    assert np.abs(np.diff(arm.commands_since(started), axis=0)).max() <= bound + 1e-9
    assert np.linalg.norm(tool[-1] - arm.window(at_rest)[3][0]) < 1e-4       # held
    deviation = plane_deviation_mm(arm, started)
    assert deviation <= judged(arm, 'constraint_mm', deviation)


def test_a_running_goal_costs_the_controller_no_more_cpu_than_holding_its_end(arm):
    # the control thread waits between periods while a goal runs: Jazzy's executors resume
    # an execute callback that awaits its goal's end at every spin, and the controller would
    # run a whole core at SCHED_FIFO (0.95 of a core against 0.22 holding; 0.22-0.36 here)
    from baxter_constrained_ctrl_msgs.action import FollowToolPath
    result = arm.result_future(arm.send(along(3.5, [0.0, -0.02, 0.0])))
    time.sleep(0.5)
    running = cpu_share(arm.controller_pid, 2.0)
    wait_until(result.done, 10.0, 'the result')
    assert result.result().result.error_code == FollowToolPath.Result.SUCCESSFUL
    holding = cpu_share(arm.controller_pid, 2.0)
    print(f'{arm.plant}: the controller used {running:.2f} of a core running a goal, '
          f'{holding:.2f} holding its end')
    assert running < 2.0 * holding


def test_a_second_goal_and_a_streamed_target_each_preempt_a_goal_without_a_jump(arm):
    from baxter_constrained_ctrl_msgs.action import FollowToolPath
    started = time.monotonic()
    first = arm.result_future(arm.send(along(4.0, [0.0, 0.0, 0.04])))
    time.sleep(1.0)
    second = arm.result_future(arm.send(along(4.0, [0.0, 0.03, 0.0])))
    wait_until(first.done, 10.0, 'the first result')
    assert first.result().result.error_code == FollowToolPath.Result.ABORTED
    assert 'preempted' in first.result().result.error_string
    time.sleep(1.0)
    target = arm.now_tool()
    arm.call(START_SERVO_SERVICE)                  # a streamed target from here on
    wait_until(second.done, 10.0, 'the second result')
    assert second.result().result.error_code == FollowToolPath.Result.ABORTED
    end = time.monotonic() + 1.5
    while time.monotonic() < end:
        arm.stream_target(target)
        time.sleep(0.02)
    ended = time.monotonic()
    arm.call(STOP_SERVICE)
    bound = arm.config.max_joint_acceleration / arm.config.rate_hz
    assert np.abs(np.diff(arm.commands_since(started, ended), axis=0)).max() <= bound + 1e-9
    deviation = plane_deviation_mm(arm, started, ended)
    assert deviation <= judged(arm, 'constraint_mm', deviation)


def test_a_5_cm_target_step_is_reached_never_faster_than_the_servo_speed_then_rests(arm):
    arm.call(START_SERVO_SERVICE)
    started = time.monotonic()
    target = arm.now_tool() + [0.0, -0.05, 0.0]
    end = started + 4.0
    while time.monotonic() < end:
        arm.stream_target(target)
        time.sleep(0.02)
    stopped = time.monotonic()
    time.sleep(arm.config.servo_timeout + 1.5)
    ended = time.monotonic()                       # servoing ends: the run's states
    arm.call(STOP_SERVICE)
    tool = arm.window(started, ended)[3]
    assert np.linalg.norm(tool[-1] - target) <= 1e-3
    share = np.max(arm.tool_speeds(started, ended)) / arm.config.servo_max_speed
    assert share <= judged(arm, 'servo_speed_share', share)
    rest_from, desired = arm.desired_at_rest_since(started)
    assert np.linalg.norm(desired - target) < 1e-6        # the desired point at the target
    reached = arm.window(rest_from + 1.0, ended)[3]
    assert np.max(np.linalg.norm(reached - target, axis=1)) <= 1e-4
    assert np.max(arm.tool_speeds(stopped + arm.config.servo_timeout + 0.5, ended)) < 1e-4
    deviation = plane_deviation_mm(arm, started, ended)
    assert deviation <= judged(arm, 'constraint_mm', deviation)


def test_a_velocity_stream_of_2_cm_s_for_2_s_moves_the_tool_4_cm_then_rests(arm):
    arm.call(START_SERVO_SERVICE)
    started, start = time.monotonic(), arm.now_tool()
    end = started + 2.0
    while time.monotonic() < end:
        arm.stream_velocity([0.0, 0.0, 0.02])
        time.sleep(0.02)
    # the inputs stopped: at rest once servo_timeout and the stop profile have passed
    limits = ServoLimits(arm.config.servo_max_speed, arm.config.servo_max_acceleration,
                         arm.config.servo_max_jerk)
    stop_s = servo_to_velocity(Sample(np.zeros(3), np.array([0.0, 0.0, 0.02])), np.zeros(3),
                               np.zeros(3), limits).duration_s
    time.sleep(arm.config.servo_timeout + stop_s + 0.5)
    at_rest = (end + arm.config.servo_timeout + stop_s + 2 * arm.period_s
               + arm.paused_since(end))
    sleep_until(at_rest + 1.3)
    ended = time.monotonic()
    arm.call(STOP_SERVICE)
    tool = arm.window(started, ended)[3]
    moved = tool[-1] - start
    assert abs(moved[2] - 0.04) <= 2e-3 and np.linalg.norm(moved[:2]) <= 1e-3
    speed = np.max(arm.tool_speeds(at_rest, ended))
    assert speed < judged(arm, 'still_m_s', speed)
    assert np.max(arm.tool_speeds(at_rest + 1.0, ended)) < STILL_M_S / 10
    rest_from, desired = arm.desired_at_rest_since(started)
    reached = arm.window(rest_from + 1.0, ended)[3]
    assert np.max(np.linalg.norm(reached - desired, axis=1)) <= 1e-4
    deviation = plane_deviation_mm(arm, started, ended)
    assert deviation <= judged(arm, 'constraint_mm', deviation)


def test_at_the_end_of_a_path_the_tool_settles_within_the_goal_tolerance_in_1_s(arm):
    from baxter_constrained_ctrl_msgs.action import FollowToolPath
    started, start = time.monotonic(), arm.now_tool()
    result = arm.result_future(arm.send(along(3.0, [0.0, 0.02, -0.02])))
    wait_until(result.done, 15.0, 'the result')
    assert result.result().result.error_code == FollowToolPath.Result.SUCCESSFUL
    time.sleep(0.5)
    rest_from, desired = arm.desired_at_rest_since(started)
    sleep_until(rest_from + 1.5)
    assert np.linalg.norm(desired - start - [0.0, 0.02, -0.02]) < 2e-3     # relative to it
    assert np.max(np.linalg.norm(arm.window(rest_from + 1.0)[3] - desired, axis=1)) <= 1e-4
    deviation = plane_deviation_mm(arm, started)
    assert deviation <= judged(arm, 'constraint_mm', deviation)
