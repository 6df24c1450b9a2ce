"""
``baxter_ctrl replay``: feed a recorded run's joint states through a controller offline.

Every tracking period of the recording left, in its metrics, the time ``t_s`` on the
trajectory, the age of its joint state and the command sent; its measured tool position is
stamped with that joint state. Replay rebuilds the controller from the run's settings (or
others, ``--set alpha=0.9``), starts it where the recording started, and for each period
computes the command from the same joint state, time and age, then compares it with the
recorded one. With the recording's own settings the difference is at rounding level; with
others it answers "what would alpha = 0.9 have commanded here".
"""

from __future__ import annotations

import bisect
from pathlib import Path

import numpy as np

from .analysis import (collect, METRICS, read_records, run_config, run_starts,
                       start_stamp)
from ..errors import BagError, SingularConfiguration
from ..factory import (build_constrained_arm, build_controller, build_trajectory,
                       constraint_anchor)
from ..interface import (Metric, private_name, theta_dot_metrics, TOOL_TARGET_TOPIC,
                         TOOL_VELOCITY_TOPIC)
from ..params import ControllerConfig, load_config
from ..runtime.period import acting_latency_s, compute_period
from ..runtime.prediction import CommandHistory

STREAMED = (private_name(TOOL_TARGET_TOPIC), private_name(TOOL_VELOCITY_TOPIC))
"""The streamed inputs' topics: a run that followed them replays no built-in path."""


def replay_bag(bag: str | Path, config_file: str | None = None,
               overrides: dict | None = None) -> dict:
    """
    Replay ``bag`` with its settings (``config_file`` instead, plus ``overrides``).

    A bag cut off or not closed is replayed as far as it reads: ``complete`` is then False
    and ``read_error`` says what is missing, as `analyze_bag` does.
    """
    base = run_config(bag, config_file)
    config = load_config(None, {**base.values, **(overrides or {})})
    records, error = read_records(bag)
    data = collect(records, list(config.joints), config.joint_state_topic,
                   config.resolved_command_topic)
    try:
        result = replay_run(data, config)
    except BagError as exc:
        raise BagError(f'{exc} ({error})' if error else str(exc)) from None
    result.update(complete=error is None, skipped=dict(data.skipped))
    if error:
        result['read_error'] = error
    return result


def replay_run(data, config: ControllerConfig) -> dict:
    """Recompute every recorded period's command; return the max and RMS differences."""
    if data.goals:
        raise BagError(f'the run followed {len(data.goals)} goal(s) given at run time '
                       '(~/goal_records): replay rebuilds the built-in trajectory only; '
                       '`baxter_ctrl analyze` checks each goal against the joint states')
    streamed = {t: data.topics[t] for t in STREAMED if data.topics.get(t)}
    if streamed:
        raise BagError('the run followed streamed inputs (' + ', '.join(
            f'{n} on {t}' for t, n in streamed.items()) + '): replay rebuilds the built-in '
            'trajectory only; `baxter_ctrl analyze` reads the joint states it reached')
    joints = list(config.joints)
    starts = run_starts(data)
    tracking = [(stamp, m) for stamp, m in data.metrics
                if all(name in m for name in theta_dot_metrics(joints))]
    if len(starts) > 1:     # tracking began again (lost joint states): the first run only
        tracking = [(stamp, m) for stamp, m in tracking if stamp < starts[1][0]]
    periods = [(stamp, m) for stamp, m in tracking if stamp in data.states]
    if not periods:
        raise BagError(f'the recording holds no tracking period to replay: no {METRICS} '
                       'message with theta_dot_<joint> entries stamped with a recorded joint '
                       f'state of {", ".join(joints)} on {data.joint_state_topic}')
    system = build_constrained_arm(config)
    controller = build_controller(config, system)
    # the pose tracking started from: the trajectory's p0 and the anchor are its
    start = system.evaluate(data.states[start_stamp(data, periods[0])][0], False)
    if Metric.START_STATE_AGE_MS in periods[0][1]:
        p0 = start.tool_position_m
    else:      # recorded before the start state was: the first desired position less
        offsets = build_trajectory(config, np.zeros(3))   # its offset then
        p0 = data.desired[0][1] - offsets.sample(periods[0][1][Metric.T_S]).position_m
    anchor = constraint_anchor(config, system, start)
    controller.start(system.evaluate(start.q, controller.needs_gradients),
                     build_trajectory(config, p0))
    recorded, replayed = [], []
    T = config.dt_s
    latency = acting_latency_s(config)
    history = CommandHistory.for_config(config)
    halts = _halts(data, tracking, joints, T)
    for k, (stamp, m) in enumerate(tracking):
        if k in halts:                      # zeros from the first halted period on
            history.record(_loop_clock(tracking[k - 1][1]) + T + latency, None)
        # section 11, as the live loop did: the lag it predicted over is in the metrics
        lag = m.get(Metric.PREDICTION_LAG_MS, 0.0) * 1e-3 if config.delay_compensation else 0.0
        executed = _executed(m, joints)          # what the arm got
        if stamp in data.states:                 # else its joint state was not recorded
            try:
                outcome = compute_period(system, controller, history, anchor,
                                         data.states[stamp][0], clock_s=_loop_clock(m),
                                         t_s=m[Metric.T_S], lag_s=lag, latency_s=latency)
            except SingularConfiguration:
                outcome = None
            if outcome is not None:
                replayed.append(outcome.command.theta_dot)
                recorded.append(executed)
        history.record(_loop_clock(m) + latency, executed)
    difference = np.array(replayed) - np.array(recorded)
    unmatched = _not_recorded(data, tracking, joints)
    return {
        'commands_not_recorded': unmatched,
        'periods': len(replayed), 'controller': controller.name, 'alpha': config.alpha,
        'max_abs_difference_rad_s': float(np.abs(difference).max()),
        'rms_difference_rad_s': float(np.sqrt((difference ** 2).mean())),
        'max_abs_recorded_rad_s': float(np.abs(np.array(recorded)).max()),
        'runs': max(len(starts), 1), 'runs_replayed': 1,
    }


def _not_recorded(data, tracking: list[tuple[int, dict]], joints: list[str]) -> int:
    """
    Return how many periods' commands are not among the recorded command messages.

    The metrics say what each period commanded; the command topic, what the arm was
    sent. Each period's command must be found, bit for bit and in order, among the command
    messages (periods after the last recorded command, a bag cut off, are not counted).
    """
    sent = [tuple(c) for _, c in data.commands]
    missing, j = 0, 0
    for _, m in tracking:
        wanted = tuple(_executed(m, joints))
        k = j
        while k < len(sent) and sent[k] != wanted:
            k += 1
        if k < len(sent):
            j = k + 1
        elif j < len(sent):
            missing += 1
    return missing


def _loop_clock(m: dict) -> float:
    """Return a period's time on the loop's clock from the start [s]: path time + paused."""
    return m[Metric.T_S] + m.get(Metric.PAUSED_S, 0.0)


def _executed(m: dict, joints: list[str]) -> np.ndarray:
    """Return the command a period published, from its metrics [rad/s]."""
    return np.array([m[name] for name in theta_dot_metrics(joints)])


def _halts(data, tracking: list[tuple[int, dict]], joints: list[str], T: float) -> set[int]:
    """
    Return the indices ``k`` of the tracking periods that a halt came before.

    Between two tracking periods the loop either halted (it published zero commands) or
    did not run (a skipped period: the last command went on acting), or a message was lost
    by the recording. A zero command received between the two periods' own commands (found
    by their values) is a halt; where one of them was not recorded, a gap in the periods'
    scheduled times that ``skipped_periods`` does not explain counts as one.
    """
    received = {}
    for t_ns, command in data.commands:
        received.setdefault(tuple(command), t_ns)
    zeros = [t_ns for t_ns, command in data.commands if not np.any(command)]

    def scheduled(m: dict) -> float:
        return _loop_clock(m) - m.get(Metric.PERIOD_LATENESS_MS, 0.0) * 1e-3

    halts = set()
    for k in range(1, len(tracking)):
        before, after = tracking[k - 1][1], tracking[k][1]
        t_before = received.get(tuple(_executed(before, joints)))
        t_after = received.get(tuple(_executed(after, joints)))
        if t_before is not None and t_after is not None:
            i = bisect.bisect_right(zeros, t_before)
            if i < len(zeros) and zeros[i] < t_after:
                halts.add(k)
            continue
        missing = round((scheduled(after) - scheduled(before)) / T) - 1
        skipped = Metric.SKIPPED_PERIODS
        if missing > after.get(skipped, 0.0) - before.get(skipped, 0.0):
            halts.add(k)
    return halts
