"""
``baxter_ctrl bench --node``: the live controller's timing against the mock over DDS.

Starts ``mock_baxter`` and ``controller_node`` (``controller`` at ``rate_hz``, QP at 500 Hz
by default) as separate processes, lets the controller track for ``duration`` seconds, and
reads its per-period metrics from DDS: how often a period starts late by more than 10 %
of the period, the time from the start of a period to the publication of its command, the
step, the largest gap between two published commands, and the age of the joint state each
command was computed from. Before the nodes start, the same step of the same
configuration is timed in this process without ROS (`offline.step_timing`), back-to-back
and paced to the rate, in the controller's scheduling class. After they stop, with
nothing of the benchmark beside it, a bare deadline sleeper (`runtime.floor`, in the
controller's scheduling class) measures the machine's floor: what the same schedule gets
on this machine, and how long a fixed computation the size of the controller's median
step takes on it (`floor.FixedWork`). With ``goal``, a FollowToolPath goal runs over the
second half of the measurement (`bench_goal`), and the step is reported for both halves.
"""

from __future__ import annotations

from array import array
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np
import yaml

from .bench_goal import circle_goal, goal_summary, GoalRun
from .processes import NODES, start_node, stop_node
from ..errors import BaxterCtrlError
from ..interface import CONTROLLER_NODE, Metric, METRICS_TOPIC, MOCK_NODE, private_name
from ..offline.live_timing import (arrival_gaps, first_periods, floor_summary,
                                   format_node_bench, METRIC_KEYS, summarize)
from ..offline.step_timing import offline_steps
from ..params import load_config, SPECS, two_node_parameters
from ..resources import config_path
from ..runtime import floor

__all__ = ['bench_node', 'format_node_bench']

RSS_EVERY_S = 1.0
"""The controller's resident memory is read this often during the measurement."""
WARM_UP_PERIODS = 100
"""Tracking periods before the measurement."""
FLOOR_MAX_S = 10.0
"""The floor runs as long as the measurement, at most this long [s]."""


class _Columns:
    """The `METRIC_KEYS` of every metrics message, kept flat (nothing for the collector)."""

    def __init__(self) -> None:
        self.flat = array('d')
        self.count = 0
        self._names: list[str] = []
        self._index: list[int] = []

    def add(self, msg) -> None:
        if msg.name != self._names:
            self._names = list(msg.name)
            self._index = [self._names.index(k) if k in self._names else -1
                           for k in METRIC_KEYS]
        if -1 in self._index:
            return
        position = msg.position
        self.flat.extend([position[i] for i in self._index])
        self.count += 1

    def columns(self, first: int = 0, last: int | None = None) -> dict[str, np.ndarray]:
        rows = np.frombuffer(self.flat, dtype=float).reshape(-1, len(METRIC_KEYS))[first:last]
        return {k: rows[:, i].copy() for i, k in enumerate(METRIC_KEYS)}


def _parameter_document(config_file: Path, controller_name: str, rate_hz: float,
                        duration_s: float, mock_rate_hz: float,
                        rt: bool | None) -> tuple[dict, dict]:
    """Return the parameter file of both nodes and the controller's section in it."""
    document, config = two_node_parameters(
        config_file, {'controller': controller_name, 'rate_hz': float(rate_hz),
                      'autostart': True, 'trajectory': 'figure8', 'allow_overload': True,
                      'duration': float(duration_s) + 5.0},
        {'publish_rate_hz': float(mock_rate_hz)})
    if rt is not None:
        priority = (config.thread_priority or SPECS['thread_priority'].default) if rt else 0
        config = config.with_values(thread_priority=int(priority))
        document[CONTROLLER_NODE]['ros__parameters']['thread_priority'] = int(priority)
    if rt is False:                   # --rt leaves the mock as its file says (normal by
        document[MOCK_NODE]['ros__parameters']['thread_priority'] = 0    # default: README)
    return document, dict(config.values)


def _start_floor(rate_hz: float, duration_s: float, controller: dict,
                 work_ms: float) -> subprocess.Popen:
    """Start the deadline sleeper, doing ``work_ms`` of fixed work, as the controller runs."""
    command = [sys.executable, floor.__file__, '--rate', str(rate_hz),
               '--duration', str(duration_s), '--work-ms', f'{work_ms:.4f}',
               '--thread-priority', str(controller['thread_priority'])]
    if controller['lock_memory']:
        command.append('--lock-memory')
    if controller['cpu_affinity']:
        command += ['--cpu-affinity', controller['cpu_affinity']]
    if controller['poll_idle']:
        command.append('--poll-idle')
    return subprocess.Popen(command, stdout=subprocess.PIPE, text=True)


def bench_node(config_file: str | None = None, rate_hz: float = 500.0,
               duration_s: float = 20.0, mock_rate_hz: float = 500.0, log=print, *,
               controller: str = 'qp', rt: bool | None = None, goal: bool = False) -> dict:
    """
    Run the timing benchmark; return the statistics (milliseconds, shares).

    ``rt`` True gives the controller and the floor SCHED_FIFO (the file's
    ``thread_priority``, or the default where it is 0) and leaves the mock as its section
    says (the normal scheduler by default); False puts all three on the normal scheduler;
    None keeps the file's. ``goal``: a FollowToolPath goal over the second half.
    """
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import JointState
    from .messages import command_message
    from .lifecycle import ros_arguments

    config_file = Path(config_file) if config_file else config_path('controller')
    document, values = _parameter_document(config_file, controller, rate_hz, duration_s,
                                           mock_rate_hz, rt)
    config = load_config(None, values)
    log(f'bench --node: timing the {controller} step at {rate_hz:g} Hz offline')
    offline = offline_steps(config, int(values['thread_priority']))
    metrics, arrivals = _Columns(), array('d')
    with tempfile.TemporaryDirectory() as tmp:
        params = Path(tmp) / 'bench.yaml'
        params.write_text(yaml.safe_dump(document))
        # no rclpy signal handlers: Ctrl-C / SIGTERM reach our finally with the context alive
        rclpy.init(args=ros_arguments([]), signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node('baxter_ctrl_bench')
        node.create_subscription(JointState, private_name(METRICS_TOPIC), metrics.add, 1000)
        node.create_subscription(command_message(values['command_type']),
                                 config.resolved_command_topic,
                                 lambda _: arrivals.append(time.monotonic()), 1000, raw=True)
        executor = EventsExecutor(context=node.context)      # a tenth of the Python one
        executor.add_node(node)
        stop = threading.Event()

        def serve():                  # an observer: normal scheduling, not competing
            while not stop.is_set():
                executor.spin_once(timeout_sec=0.05)
        spinner = threading.Thread(target=serve, daemon=True)
        spinner.start()
        children, floor, goal_run = [], None, None
        try:
            children += [start_node(name, params, dict(os.environ)) for name in NODES]
            pid = children[NODES.index(CONTROLLER_NODE)].pid
            deadline = time.monotonic() + 30.0
            while metrics.count < WARM_UP_PERIODS and time.monotonic() < deadline:
                time.sleep(0.05)
            if metrics.count < WARM_UP_PERIODS:
                raise BaxterCtrlError('the controller never started tracking')
            log(f'bench --node: {controller} tracking at {rate_hz:g} Hz, measuring '
                f'{duration_s:g} s{", a goal over the second half" if goal else ""}')
            if goal:
                goal_run = GoalRun(node.context, lambda: metrics.count)
                goal_run.send_at(time.monotonic() + 0.5 * duration_s,
                                 circle_goal(0.4 * duration_s))
            first, first_arrival = metrics.count, len(arrivals)
            ours = [os.getpid()] + [child.pid for child in children]
            rss_start, faults_start, cpu_start = _rss_mb(pid), _faults(pid), _cpu(ours)
            rss = [rss_start] + _watch_rss(pid, duration_s)
            last, last_arrival = metrics.count, len(arrivals)
            faults_end, cpu_end = _faults(pid), _cpu(ours)
            scheduling = {'controller': _policy(pid),
                          'mock': _policy(children[NODES.index(MOCK_NODE)].pid)}
            if goal_run is not None:
                goal_run.close()
            for child in reversed(children):
                stop_node(child)
            children = []
            # the floor in a run of its own, doing each period the controller's median step
            work_ms = float(np.median(metrics.columns(first, last)[Metric.STEP_TIME_MS]))
            floor_s = min(duration_s, FLOOR_MAX_S)
            log(f'bench --node: the machine floor, {floor_s:g} s with nothing beside it')
            floor = _start_floor(rate_hz, floor_s, values, work_ms)
            floor_out, _ = floor.communicate(timeout=floor_s + 30.0)
        finally:
            if floor is not None and floor.poll() is None:
                floor.kill()
            if goal_run is not None:
                goal_run.close(timeout_s=0.0)
            for child in reversed(children):
                stop_node(child)
            stop.set()
            spinner.join(timeout=5)
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown()
    result = _result(metrics, first, last, np.frombuffer(arrivals, dtype=float)[
        first_arrival:last_arrival], floor_out, rate_hz, duration_s, controller,
        scheduling, rss, (faults_start, faults_end), (cpu_start, cpu_end))
    result['offline'] = offline
    result['live_over_offline_step'] = (result['step_time']['median']
                                        / max(offline['step']['median'], 1e-9))
    result['live_over_paced_step'] = (result['step_time']['median']
                                      / max(offline['step_paced']['median'], 1e-9))
    if goal_run is not None:
        result['goal'] = goal_summary(
            metrics.columns(first, last)[Metric.STEP_TIME_MS], first, last, goal_run)
    return result


def _result(metrics: _Columns, first: int, last: int, arrivals: np.ndarray, floor_out: str,
            rate_hz: float, duration_s: float, controller: str, scheduling: dict,
            rss: list, faults: tuple, cpu: tuple) -> dict:
    """Gather the statistics of a run (`live_timing`) and what /proc said of the controller."""
    measured = metrics.columns(first, last)
    before = metrics.columns(first - 1, first)[Metric.FALLBACKS][0] if first > 0 else None
    result = summarize(measured, rate_hz, duration_s, fallbacks_before=before)
    result['controller'] = controller
    result['first_periods'] = first_periods(metrics.columns(0, first + 51))
    result['command_arrival_gap'] = arrival_gaps(arrivals, 1.0 / rate_hz)
    floor = json.loads(floor_out)
    result['floor'] = floor_summary(floor)
    scheduling['floor'] = 'refused: ' + '; '.join(floor['refused']) if floor['refused'] else (
        'as the controller')
    result['scheduling'] = scheduling
    result['late_share_over_floor'] = result['late_share'] / max(
        result['floor']['late_share'], 1.0 / max(result['floor']['periods'], 1))
    if rss[0] is not None and len(rss) > 1:
        result['controller_rss_mb'] = {'start': rss[0], 'middle': rss[len(rss) // 2],
                                       'end': rss[-1], 'max': max(rss)}
    if faults[0] is not None and faults[1] is not None:
        result['controller_faults'] = {k: faults[1][k] - faults[0][k] for k in faults[0]}
    if cpu[0] is not None and cpu[1] is not None:
        busy, ours, steal = (cpu[1][i] - cpu[0][i] for i in range(3))
        result['machine'] = {'other_cpu_cores': max(busy - ours, 0.0) / duration_s,
                             'steal_cores': steal / duration_s, 'cores': os.cpu_count()}
    window = min(int(60 * rate_hz), len(measured[Metric.T_S]) // 2)
    if duration_s >= 120 and window > 0:        # a soak: the first and the last minute
        result['first_minute'] = summarize(metrics.columns(first, first + window), rate_hz,
                                           window / rate_hz)
        result['last_minute'] = summarize(metrics.columns(last - window, last), rate_hz,
                                          window / rate_hz)
    return result


def _policy(pid: int) -> str:
    """Return the scheduling policy of a process's main thread: 'SCHED_FIFO 40' or 'normal'."""
    try:
        if os.sched_getscheduler(pid) == os.SCHED_FIFO:
            return f'SCHED_FIFO {os.sched_getparam(pid).sched_priority}'
    except (OSError, AttributeError):
        return 'unknown'
    return 'normal'


def process_cpu_s(pid: int) -> float:
    """Return the CPU time [s] process ``pid`` has used so far (user + system, /proc)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')   # utime, stime


def _cpu(pids: list[int]) -> tuple[float, float, float] | None:
    """
    Return the CPU time [s] the machine was busy, the part of it ``pids`` used, and steal.

    From /proc/stat and /proc/<pid>/stat: what other processes used during a run is the
    difference of two readings (the benchmark reports it next to its figures).
    """
    tick = os.sysconf('SC_CLK_TCK')
    try:
        fields = [int(x) for x in Path('/proc/stat').read_text().split('\n', 1)[0].split()[1:]]
        ours = sum(process_cpu_s(pid) for pid in pids)
    except (OSError, ValueError, IndexError):
        return None
    idle = fields[3] + fields[4]                                  # idle, iowait
    steal = fields[7] if len(fields) > 7 else 0
    return (sum(fields[:8]) - idle - steal) / tick, ours, steal / tick


def _faults(pid: int) -> dict | None:
    """Return a process's page faults and its main thread's involuntary switches (/proc)."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
        status = Path(f'/proc/{pid}/status').read_text()
    except OSError:
        return None
    switches = next((int(line.split()[1]) for line in status.splitlines()
                     if line.startswith('nonvoluntary_ctxt_switches')), 0)
    return {'minor': int(fields[7]), 'major': int(fields[9]), 'involuntary_switches': switches}


def _watch_rss(pid: int, duration_s: float, every_s: float = RSS_EVERY_S) -> list[float]:
    """Wait ``duration_s`` [s], reading the RSS of ``pid`` every ``every_s``; return them [MiB]."""
    readings = []
    end = time.monotonic() + duration_s
    while (left := end - time.monotonic()) > 0.0:
        time.sleep(min(every_s, left))
        rss = _rss_mb(pid)
        if rss is not None:
            readings.append(rss)
    return readings


def _rss_mb(pid: int) -> float | None:
    """Resident memory of a process [MiB] from /proc, or None where there is no /proc."""
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None
