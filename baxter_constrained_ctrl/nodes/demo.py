"""
``baxter_ctrl demo``: mock Baxter and the controller as separate processes, recorded.

What a launch file would do: start ``mock_baxter`` and ``controller_node`` (each its own
process, the same parameter file), record every topic into a rosbag2 MCAP bag from this
process, wait for the trajectory to finish, stop both with SIGINT (the controller sends
a last zero command), and print the run's summary recomputed from the bag. Given a goal
(``--path``), the demo sends it as a FollowToolPath goal instead of starting the built-in
trajectory, once the controller hears the arm, and waits for its result. DDS discovery
is kept on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST): the demo never needs
the network.
"""

from __future__ import annotations

import os
from pathlib import Path
import threading
import time

import yaml

from .processes import NODES, start_node, stop_node
from .send_path import PathSender
from ..errors import BaxterCtrlError
from ..factory import run_duration_s
from ..interface import CONTROLLER_NODE, private_name, START_SERVICE
from ..params import ControllerConfig, two_node_parameters
from ..resources import config_path
from ..task import ToolPathGoal

STARTUP_TIMEOUT_S = 30.0
DRAIN_S = 0.5
POLL_S = 0.05
MAX_RESTARTS = 2
"""Times the demo starts tracking again after the controller stopped on stale input."""
RESTART_BLOCKERS = frozenset({'robot_disabled', 'other_commander', 'invalid_input',
                              'start_failed', 'near_singularity'})
"""A stop of tracking with one of these is not a lost joint state: the demo ends."""
START_RETRIES = 5
"""Times a ~/start refused for want of a fresh joint state is asked again."""
NO_FRESH_STATE = 'no fresh valid joint state'
"""How the controller's ~/start says it has no fresh joint state to start from."""


def _parameter_file(config_file: Path, duration_s: float | None,
                    overrides: dict | None = None,
                    mock_overrides: dict | None = None) -> tuple[str, ControllerConfig]:
    """
    Return the parameter file both nodes get (its text) and the controller's settings.

    It is ``config_file`` with the demo's overrides (`params.two_node_parameters`); the
    controller starts once the recorder hears everything, not by itself.
    """
    overrides = {**(overrides or {}), 'autostart': False}
    if duration_s is not None:
        overrides['duration'] = float(duration_s)
    document, config = two_node_parameters(config_file, overrides, mock_overrides)
    # every parameter, resolved: the bag says how the run ran, whatever the defaults become
    document[CONTROLLER_NODE] = {'ros__parameters': config.as_dict()}
    return yaml.safe_dump(document), config


def run_demo(config_file: str | None, duration_s: float | None, bag: str | None,
             overrides: dict | None = None, log=print,
             mock_overrides: dict | None = None, goal: ToolPathGoal | None = None) -> dict:
    """
    Run the demo; return the analysis of its bag (raises `BaxterCtrlError` on failure).

    With ``goal``, the analysis has the goal's result under ``'goal'``
    (`send_path.result_summary`).
    """
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env = dict(os.environ)
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from ..bagtools.analysis import analyze_bag
    from ..bagtools.bagio import BagWriter, LIVE_CHUNK_S, topics_for, write_bag_info
    from .recorder import BagRecorder
    from .lifecycle import ros_arguments

    config_file = Path(config_file) if config_file else config_path('controller')
    bag_path = Path(bag) if bag else Path('out') / time.strftime('demo-%Y%m%d-%H%M%S')
    # the nodes read their parameters from the bag itself: nothing is left behind in a
    # temporary directory when the demo is killed, and the bag says how it was run
    settings, config = _parameter_file(config_file, duration_s, overrides, mock_overrides)
    topics = topics_for(config)
    writer = BagWriter(bag_path, topics, chunk_s=LIVE_CHUNK_S)
    params = bag_path / 'parameters.yaml'
    params.write_text(settings)
    write_bag_info(bag_path)
    duration = run_duration_s(config)     # a waypoints file's, as the node's DONE
    # no rclpy signal handlers: Ctrl-C / SIGTERM reach our finally with the context alive
    rclpy.init(args=ros_arguments([]), signal_handler_options=SignalHandlerOptions.NO)
    recorder = BagRecorder(writer, topics, config.joint_state_topic,
                           config.resolved_command_topic)
    sender = None if goal is None else PathSender(recorder)
    executor = SingleThreadedExecutor()
    executor.add_node(recorder)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()                    # the recorder keeps up on its own thread
    children: list = []
    try:
        for name in NODES:
            children.append(start_node(name, params, env))
        log(f'demo: mock_baxter and controller_node started (pids '
            f'{", ".join(str(c.pid) for c in children)}); recording to {bag_path}')
        if goal is None:
            restarts = _wait_until_done(recorder, children, duration, log)
        else:
            restarts, goal_result = 0, _run_goal(recorder, sender, goal, children, log)
    finally:
        for child in reversed(children):
            stop_node(child)
        time.sleep(DRAIN_S)             # the controller's last zero command, in the bag
        executor.shutdown()
        spinner.join(timeout=5.0)
        recorder.destroy_node()
        rclpy.try_shutdown()
        writer.close()
    log(f'demo: {writer.count} messages recorded in {bag_path}')
    result = analyze_bag(bag_path)
    result['bag'] = str(bag_path)
    result['restarts'] = restarts
    if goal is not None:
        result['goal'] = goal_result
    return result


def _run_goal(recorder, sender, goal: ToolPathGoal, children, log) -> dict:
    """Send ``goal`` once the controller hears the arm; return its result (`PathSender.run`)."""
    def check() -> None:
        for child in children:
            if child.poll() is not None:
                raise BaxterCtrlError(f'a node exited early with status {child.returncode}')
    deadline = time.monotonic() + STARTUP_TIMEOUT_S
    while not (recorder.hears_everything() and sender.client.server_is_ready()):
        check()
        if time.monotonic() > deadline:
            raise BaxterCtrlError(f'the controller was not ready within {STARTUP_TIMEOUT_S:g} '
                                  f's: waiting for {recorder.waiting_for()}')
        time.sleep(POLL_S)
    log(f'demo: sending the path as a FollowToolPath goal ({len(goal.times_s)} points, '
        f'{goal.times_s[-1]:g} s)')
    result = sender.run(goal, check=check)
    if result.get('interrupted'):
        raise KeyboardInterrupt       # canceled: the demo ends as on Ctrl-C anywhere else
    if not result['accepted']:
        raise BaxterCtrlError(f"the controller rejected the goal: {result['reason']}")
    log(f"demo: the goal ended {result['code']}")
    time.sleep(DRAIN_S)                  # the last periods at rest, in the bag
    return result


def _wait_until_done(recorder, children, duration_s: float, log) -> int:
    """
    Start tracking once the recorder receives both nodes' topics; return when done.

    The first ~/start goes once the controller has joint states too (`BagRecorder.
    hears_everything`); a ~/start refused for want of a fresh joint state is asked again,
    at most `START_RETRIES` times. The demo is the operator: when the controller stopped
    tracking because its joint states stopped coming (it then waits, idle, for a
    ~/start), the demo starts it again from the arm's pose once they are back, at most
    `MAX_RESTARTS` times, each with a new deadline. Returns how many times it did; any
    other stop of tracking (a ~/stop, `RESTART_BLOCKERS`) raises `BaxterCtrlError` with
    its faults.
    """
    from std_srvs.srv import Trigger
    started = time.monotonic()
    deadline = started + duration_s + STARTUP_TIMEOUT_S
    last_report = started
    start_client = recorder.create_client(Trigger, private_name(START_SERVICE))
    start_future = None               # a ~/start call not answered yet
    start_due = True                  # a ~/start is to be sent once the controller can take it
    handled = restarts = refusals = 0  # stops of tracking dealt with; restarts; refusals
    tracked = False                   # a ~/start succeeded
    while time.monotonic() < deadline:
        time.sleep(POLL_S)
        for child in children:
            if child.poll() is not None:
                raise BaxterCtrlError(f'a node exited early with status {child.returncode}')
        if start_due and recorder.hears_everything() and start_client.service_is_ready():
            start_future, start_due = start_client.call_async(Trigger.Request()), False
        if start_future is not None and start_future.done():
            response = start_future.result()
            start_future = None
            if response.success:
                tracked = True
                log(f'demo: {response.message}')
            elif NO_FRESH_STATE in response.message and refusals < START_RETRIES:
                refusals += 1
                start_due = True      # again, once the controller's joint states are fresh
                log(f'demo: the controller has no fresh joint state yet; asking again '
                    f'({refusals} of at most {START_RETRIES})')
            else:
                raise BaxterCtrlError(f'the controller refused to start: {response.message}')
        if recorder.finished:
            return restarts
        if start_future is None and not start_due and len(recorder.stops) > handled:
            faults = recorder.stops[handled]
            if faults & RESTART_BLOCKERS or 'stale_input' not in faults:
                raise BaxterCtrlError('the controller stopped tracking' + (
                    f' ({", ".join(sorted(faults))})' if faults else ' (~/stop)'))
            if restarts == MAX_RESTARTS:
                raise BaxterCtrlError(f'the controller lost its joint states {restarts + 1} '
                                      'times (stale_input); the run was stopped')
            if not recorder.faults:               # the joint states are back: start again
                handled += 1
                restarts += 1
                log(f'demo: the controller stopped on stale joint states (no joint state '
                    f"for longer than joint_state_timeout); starting it again from the arm's "
                    f'pose ({restarts} of at most {MAX_RESTARTS})')
                start_due = True
                deadline = time.monotonic() + duration_s + STARTUP_TIMEOUT_S
        if time.monotonic() - last_report > 5.0:
            last_report = time.monotonic()
            log(f'demo: {last_report - started:5.1f} s, {recorder.writer.count} messages '
                'recorded')
    if not tracked:
        raise BaxterCtrlError(f'tracking did not start within {duration_s + STARTUP_TIMEOUT_S:g}'
                              f' s: waiting for {recorder.waiting_for()}')
    raise BaxterCtrlError(f'the run did not finish within {duration_s + STARTUP_TIMEOUT_S:g} s'
                          ' of its start')
