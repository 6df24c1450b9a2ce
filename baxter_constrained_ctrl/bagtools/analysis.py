"""
``baxter_ctrl analyze``: recompute a recorded run with the core and check the node.

From the recorded joint states alone it recomputes ``W_M``, ``W_C``, the tool position,
the tracking error per axis against the published desired positions, and the constraint
velocity (from the recorded joint velocities and from finite differences of positions);
from the commands, their rate and jitter; from the metrics, the step times. It then
compares its recomputation with what the node published and reports the disagreement.
`analyze_messages` takes any iterable of ``(topic, msg, t_ns)``, so it runs without a bag.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import numpy as np

from .bagio import bag_format_version, check_bag_directory, read_bag, read_until_damaged
from ..errors import BagError, BaxterCtrlError, SingularConfiguration
from ..factory import build_constrained_arm, constraint_plane
from ..interface import (COMMAND_MESSAGES, CONTROLLER_NODE, DESIRED_TOPIC, GOAL_RECORDS_TOPIC,
                         JOINT_STATE_TOPIC,
                         Metric, METRICS_TOPIC, private_name, TOOL_TOPIC, VELOCITY_COMMAND_TOPIC,
                         VELOCITY_MODE)
from ..params import ControllerConfig, load_config, read_node_parameters
from ..stats import distribution

DESIRED = private_name(DESIRED_TOPIC)
ACTUAL = private_name(TOOL_TOPIC)
METRICS = private_name(METRICS_TOPIC)
GOALS = private_name(GOAL_RECORDS_TOPIC)
SETTLE_S = 1.0
"""Errors are also reported from this long after the first tracked sample on [s]."""
STAMP_TOLERANCE_NS = 500_000
"""A tool position or metrics stamp names the joint state nearest to it within this [ns]."""
COMMAND_TYPE_OF = {message: kind for kind, message in COMMAND_MESSAGES.items()}
"""The ``command_type`` of each command message type."""


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@dataclass
class RunData:
    """The topics of one run, by what they mean (stamps and times in ns)."""

    states: dict[int, tuple]            # joint-state stamp -> (q, joint velocities or None)
    desired: list[tuple[int, np.ndarray]]
    actual: list[tuple[int, np.ndarray]]   # stamped with the joint state they come from
    metrics: list[tuple[int, dict]]
    commands: list[tuple[int, np.ndarray]]  # receive time
    goals: list = field(default_factory=list)   # GoalRecord messages: each goal's end
    skipped: dict[str, int] = field(default_factory=dict)   # what was left out, and why
    topics: dict[str, int] = field(default_factory=dict)    # messages read per topic
    joint_state_topic: str = JOINT_STATE_TOPIC
    joints: tuple[str, ...] = ()


def collect(messages: Iterable, joints: list[str], joint_state_topic: str = JOINT_STATE_TOPIC,
            command_topic: str = VELOCITY_COMMAND_TOPIC) -> RunData:
    """
    Sort ``(topic, msg, t_ns)`` records into a `RunData`.

    Commands are read as recorded: ``std_msgs/Float64MultiArray``, ``sensor_msgs/
    JointState`` (names + velocities) or ``baxter_core_msgs/JointCommand`` (names +
    command, VELOCITY_MODE). A joint state with a NaN or infinite value is left
    out and counted in ``skipped``; tool positions and metrics are stamped with the joint
    state they were computed from and keep the stamp of the nearest one within
    `STAMP_TOLERANCE_NS` (others are left out and counted).
    """
    data = RunData({}, [], [], [], [], joint_state_topic=joint_state_topic,
                   joints=tuple(joints))
    skipped: Counter = Counter()
    for topic, msg, t_ns in messages:
        data.topics[topic] = data.topics.get(topic, 0) + 1
        if topic == joint_state_topic:
            names = list(msg.name)
            if all(j in names for j in joints) and len(msg.position) == len(names):
                index = [names.index(j) for j in joints]
                position = np.asarray(msg.position, float)[index]
                velocity = np.asarray(msg.velocity, float)
                velocity = velocity[index] if velocity.size == len(names) else None
                if np.all(np.isfinite(position)) and (velocity is None
                                                      or np.all(np.isfinite(velocity))):
                    data.states[_stamp_ns(msg)] = (position, velocity)
                else:
                    skipped['joint_states_not_finite'] += 1
        elif topic in (DESIRED, ACTUAL):
            point = (_stamp_ns(msg), np.array([msg.point.x, msg.point.y, msg.point.z]))
            (data.desired if topic == DESIRED else data.actual).append(point)
        elif topic == METRICS:
            data.metrics.append((_stamp_ns(msg), dict(zip(msg.name, msg.position))))
        elif topic == GOALS:
            data.goals.append(msg)
        elif topic == command_topic:
            command = _command_velocities(msg, joints)
            if command is None:
                skipped['commands_without_the_arm_joints'] += 1
            else:
                data.commands.append((t_ns, command))
    _match_stamps(data, skipped)
    data.skipped = dict(skipped)
    return data


def _command_velocities(msg, joints) -> np.ndarray | None:
    """Return a command message's joint velocities in ``joints`` order, None if it has none."""
    command_type = COMMAND_TYPE_OF.get(getattr(msg, '__msgtype__', ''))
    if command_type == 'float64_array':          # in the joints order
        return np.asarray(msg.data, float)
    if command_type == 'baxter_joint_command':   # velocity mode, names in any order
        names, velocities = list(msg.names), msg.command
        if msg.mode != VELOCITY_MODE:
            return None
    elif command_type == 'joint_state':          # names + velocities
        names, velocities = list(msg.name), msg.velocity
    else:
        return None
    if len(velocities) != len(names) or not all(j in names for j in joints):
        return None
    return np.asarray(velocities, float)[[names.index(j) for j in joints]]


def _nearest_states(state_stamps: np.ndarray, stamps: list[int]) -> list[int | None]:
    """Return the joint-state stamp nearest to each of ``stamps`` within tolerance, or None."""
    if not stamps or state_stamps.size == 0:
        return [None] * len(stamps)
    query = np.asarray(stamps, dtype=np.int64)
    right = np.clip(np.searchsorted(state_stamps, query), 0, state_stamps.size - 1)
    left = np.clip(right - 1, 0, state_stamps.size - 1)
    nearest = np.where(np.abs(state_stamps[left] - query) <= np.abs(state_stamps[right] - query),
                       state_stamps[left], state_stamps[right])
    within = np.abs(nearest - query) <= STAMP_TOLERANCE_NS
    return [int(s) if ok else None for s, ok in zip(nearest, within)]


def _match_stamps(data: RunData, skipped: Counter) -> None:
    """Re-stamp tool positions and metrics with their joint state; drop the unmatched."""
    state_stamps = np.array(sorted(data.states), dtype=np.int64)
    matched = _nearest_states(state_stamps, [s for s, _ in data.actual])
    # desired[i] and actual[i] are one period's pair: drop them together
    data.desired = [d for i, d in enumerate(data.desired)
                    if i >= len(matched) or matched[i] is not None]
    data.actual = [(m, p) for m, (_, p) in zip(matched, data.actual) if m is not None]
    skipped['tool_positions_without_a_joint_state'] += matched.count(None)
    matched = _nearest_states(state_stamps, [s for s, _ in data.metrics])
    data.metrics = [(m, values) for m, (_, values) in zip(matched, data.metrics)
                    if m is not None]
    skipped['metrics_without_a_joint_state'] += matched.count(None)
    for key in [k for k, n in skipped.items() if n == 0]:
        del skipped[key]


def _no_states(data: RunData) -> str:
    held = ', '.join(f'{t} ({n})' for t, n in sorted(data.topics.items())) or 'no messages'
    bad = data.skipped.get('joint_states_not_finite', 0)
    return (f'no joint states of the arm were recorded: looked for sensor_msgs/JointState on '
            f'{data.joint_state_topic} with the joints {", ".join(data.joints)}'
            + (f' ({bad} had NaN or infinite values)' if bad else '')
            + f'; the recording holds {held}')


def analyze_messages(messages: Iterable, config: ControllerConfig) -> dict:
    """Analyse ``(topic, msg, t_ns)`` records of one run with ``config``'s model."""
    return analyze_run(collect(messages, list(config.joints), config.joint_state_topic,
                               config.resolved_command_topic), config)[0]


def start_stamp(data: RunData, period: tuple[int, dict]) -> int:
    """Return the stamp of the joint state a period's run started from, else its own."""
    stamp, m = period
    if Metric.START_STATE_AGE_MS not in m:
        return stamp
    wanted = stamp - int(round(m[Metric.START_STATE_AGE_MS] * 1e6))
    return min(data.states, key=lambda s: abs(s - wanted))


def run_starts(data: RunData) -> list[tuple[int, int]]:
    """
    Return each run of a recording: its first period's stamp, its start state's stamp.

    A node that lost its joint states stops, and a new ``~/start`` begins a new run from
    the pose the arm is in: its trajectory time ``t_s`` goes back, and its periods carry
    the new start state (``start_state_age_ms``; a recording without it: the run's first
    period's own state).
    """
    starts: list[tuple[int, int]] = []
    previous_t = None
    for stamp, m in data.metrics:
        if 't_s' not in m:
            continue
        if previous_t is None or m[Metric.T_S] < previous_t:
            starts.append((stamp, start_stamp(data, (stamp, m))))
        previous_t = m[Metric.T_S]
    return starts


def analyze_run(data: RunData, config: ControllerConfig) -> tuple[dict, dict]:
    """Return the analysis of a run and its time series (for the plots)."""
    system = build_constrained_arm(config)
    arm = system.arm
    states, desired, actual = data.states, data.desired, data.actual
    metrics, commands = data.metrics, data.commands
    if not states:
        raise BagError(_no_states(data))
    if not actual or not desired:
        unmatched = data.skipped.get('tool_positions_without_a_joint_state', 0)
        raise BagError(f'the controller never tracked: no tool positions on {ACTUAL} and '
                       f'{DESIRED}' + (f' stamped within {STAMP_TOLERANCE_NS * 1e-6:g} ms of a '
                                       f'joint state ({unmatched} were not)' if unmatched
                                       else ''))
    origin = min(states)
    t_start, t_end = actual[0][0], actual[-1][0]
    stamps = sorted(s for s in states if t_start <= s <= t_end)
    times = (np.array(stamps) - origin) * 1e-9
    evaluations: dict[int, object] = {}
    # the run's plane (line, point), given or of the start pose: the first state the node
    # tracked from, and for each later run (a ~/start after lost joint states) the state
    # it started from; the run's constraint_anchor decides whether the controller held it
    # (section 9)
    runs = run_starts(data)
    later = [s for _, s in runs[1:] if s > stamps[0]] if stamps else []
    run_of = {stamp: max((s for s in later if s <= stamp), default=stamps[0])
              for stamp in stamps}
    starts: dict[int, object] = {}            # each run's start plane, by its key

    def plane_of(key: int, stamp: int):
        # the first run: its first state that evaluates; a later one: its start state,
        # or else its first state that evaluates (None: none has yet)
        if key not in starts:
            for at in ((stamp,) if key == stamps[0] else (key, stamp)):
                try:
                    starts[key] = constraint_plane(
                        config, system, system.evaluate(states[at][0], gradients=False))
                    break
                except SingularConfiguration:
                    pass
        return starts.get(key)

    for stamp in stamps:
        plane = plane_of(run_of[stamp], stamp)
        evaluations[stamp] = None                # singular, or no plane for its run yet
        if plane is not None:
            anchor = plane if config.constraint_anchor == 'world' else None
            try:
                evaluations[stamp] = system.evaluate(states[stamp][0], False, anchor)
            except SingularConfiguration:
                pass
    # C off its run's plane (line, point) [m], at each state that evaluates
    deviation_at = {s: float(np.abs(starts[run_of[s]].deviation_m(
        evaluations[s].constraint_position_m)).max())
        for s in stamps if evaluations[s] is not None}
    deviation = list(deviation_at.values())
    # rectangle rule, one sample per period as in simulate: the last sample gets the
    # period before it
    dt = np.diff(times, append=2 * times[-1] - times[-2]) if times.size > 1 else np.zeros(1)
    W_M = float(sum(evaluations[s].w_M * d for s, d in zip(stamps, dt) if evaluations[s]))
    W_C = float(sum(evaluations[s].w_C * d for s, d in zip(stamps, dt) if evaluations[s]))

    # constraint velocity: recorded joint velocities, and differences of C's position
    cv = [float(np.abs(evaluations[s].constraint_velocity(states[s][1])).max())
          for s in stamps if evaluations[s] is not None and states[s][1] is not None]
    cv_fd = []
    for (a, ta), (b, tb) in zip(zip(stamps, times), zip(stamps[1:], times[1:])):
        if evaluations[a] is not None and evaluations[b] is not None and tb > ta:
            dp = evaluations[b].constraint_position_m - evaluations[a].constraint_position_m
            cv_fd.append(float(np.abs(evaluations[a].constraint_normals_base @ dp).max())
                         / (tb - ta))

    # tracking error: each period's desired position against the tool recomputed from
    # the joint state the node used (the stamp of its published tool position)
    errors, error_times, disagreement_mm = [], [], 0.0
    for (_, p_d), (stamp, p_published) in zip(desired, actual):
        ev = evaluations.get(stamp)
        if ev is None:
            continue
        errors.append(p_d - ev.tool_position_m)
        error_times.append((stamp - origin) * 1e-9)
        disagreement_mm = max(disagreement_mm,
                              float(np.abs(p_published - ev.tool_position_m).max()) * 1e3)
    errors = np.array(errors) * 1e3

    command_times = np.array([t for t, _ in commands if t_start <= t]) * 1e-9
    periods_ms = np.diff(command_times) * 1e3
    checked = command_violations(commands, config, arm)
    qs = np.array([states[s][0] for s in stamps])
    series = {
        'times_s': times, 'origin_ns': origin,
        'w_M': [evaluations[s].w_M if evaluations[s] else np.nan for s in stamps],
        'w_C': [evaluations[s].w_C if evaluations[s] else np.nan for s in stamps],
        'constraint_velocity_mm_s': [
            float(evaluations[s].constraint_velocity(states[s][1])[0]) * 1e3
            if evaluations[s] is not None and states[s][1] is not None else np.nan
            for s in stamps],
        'constraint_error_mm': np.array([deviation_at.get(s, np.nan) for s in stamps]) * 1e3,
        'error_times_s': np.array(error_times),
        'errors_mm': errors,
        'desired_m': np.array([p for _, p in desired]),
        'actual_m': np.array([evaluations[s].tool_position_m for s in stamps
                              if evaluations[s] is not None]),
    }
    summary = {
        'samples': len(stamps), 'duration_s': float(times[-1] - times[0]),
        'W_M': W_M, 'W_C': W_C,
        'max_abs_error_mm': float(np.abs(errors).max()) if errors.size else None,
        # after the first second of tracking, as the robustness matrix reports it
        'max_abs_error_after_settle_mm': _max_after(errors, error_times, SETTLE_S),
        'error_rms_mm': np.sqrt((errors ** 2).mean(axis=0)).tolist() if errors.size else None,
        'max_constraint_velocity_mm_s': max(cv, default=0.0) * 1e3,
        'max_actual_constraint_velocity_mm_s': max(cv, default=0.0) * 1e3,
        'max_constraint_error_mm': max(deviation, default=0.0) * 1e3,
        'constraint_anchor': config.constraint_anchor,
        'runs': max(len(runs), 1),
        'max_constraint_velocity_fd_mm_s': max(cv_fd, default=0.0) * 1e3,
        'joint_limit_violations': int(np.sum(np.any(
            (qs < arm.lower_limits_rad - 1e-9) | (qs > arm.upper_limits_rad + 1e-9), axis=1))),
        **checked,
        'commands': len(commands),
        'command_rate_hz': float(1e3 / np.median(periods_ms)) if periods_ms.size else None,
        'command_period_ms': distribution(periods_ms),
        'command_period_jitter_ms': float(np.std(periods_ms)) if periods_ms.size else None,
        'step_time_ms': distribution([m[Metric.STEP_TIME_MS] for _, m in metrics
                                      if Metric.STEP_TIME_MS in m]),
        'fallbacks': int(max((m.get(Metric.FALLBACKS, 0) for _, m in metrics), default=0)),
        'disagreement': {'tool_position_mm': disagreement_mm,
                         **_index_disagreement(metrics, evaluations)},
        'skipped': dict(data.skipped),
        'goals': [goal_figures(goal, desired, actual, evaluations,
                               lambda s: starts.get(run_of.get(s)), config.dt_s)
                  for goal in data.goals],
    }
    summary['failed'] = failures(summary)
    return summary, series


def goal_figures(goal, desired, actual, evaluations, plane_at, dt_s: float) -> dict:
    r"""
    Return one goal's result as the node sent it, and recomputed from the joint states.

    Over the periods whose joint state lies in the goal's window (its record's first and
    last stamp): ``max |e|``, ``sqrt(mean |e|^2)`` [mm] with ``e = p_d - p(theta)``, the
    largest ``max |g|`` against the run's plane [mm], ``W_M = sum w_M dt``,
    ``W_C = sum w_C dt`` (``dt`` the time between periods, ``T`` for the first), the
    relative difference of each, and the largest of those (``agreement``).
    """
    errors, deviations, W_M, W_C, last_t = [], [], 0.0, 0.0, None
    for (t_ns, p_d), (stamp, _) in zip(desired, actual):
        ev = evaluations.get(stamp)
        if not goal.first_stamp_ns <= stamp <= goal.last_stamp_ns or ev is None:
            continue
        errors.append(float(np.linalg.norm(p_d - ev.tool_position_m)))
        plane = plane_at(stamp)
        if plane is not None:
            deviations.append(float(np.abs(plane.deviation_m(ev.constraint_position_m)).max()))
        dt = dt_s if last_t is None else (t_ns - last_t) * 1e-9
        last_t = t_ns
        W_M += ev.w_M * dt
        W_C += ev.w_C * dt
    errors = np.array(errors)
    recomputed = {
        'max_error_mm': float(errors.max()) * 1e3 if errors.size else 0.0,
        'rms_error_mm': float(np.sqrt((errors ** 2).mean())) * 1e3 if errors.size else 0.0,
        'max_constraint_error_mm': max(deviations, default=0.0) * 1e3,
        'W_M': W_M, 'W_C': W_C}
    result = {'max_error_mm': goal.max_error * 1e3, 'rms_error_mm': goal.rms_error * 1e3,
              'max_constraint_error_mm': goal.max_constraint_error * 1e3,
              'W_M': goal.w_m, 'W_C': goal.w_c}
    relative = {k: abs(recomputed[k] - v) / abs(v) if v else abs(recomputed[k])
                for k, v in result.items()}
    return {'goal_id': goal.goal_id, 'error_code': int(goal.error_code),
            'error_string': goal.error_string, 'fallbacks': int(goal.fallbacks),
            'periods': int(errors.size), 'result': result, 'recomputed': recomputed,
            'relative_difference': relative, 'agreement': max(relative.values(), default=0.0)}


def command_violations(commands: list[tuple[int, np.ndarray]], config: ControllerConfig,
                       arm) -> dict[str, int]:
    """
    Count the recorded commands that broke a rule: what the arm was sent, checked.

    ``non_finite_commands`` (a NaN or an infinity on any joint), ``speed_limit_violations``
    (a joint beyond its speed limit, or beyond the speed box ``qp_speed_limit`` that every
    command is scaled into) and, with ``max_joint_acceleration`` on,
    ``acceleration_violations``: a command that differs from the one received a period
    before by more than ``a T`` on a joint (a halt's zero command is exempt: it stops at
    once; a pair further apart than 1.5 periods, a period lost, is not compared).
    """
    values = [c for _, c in commands if c.size == arm.n]
    if not values:
        return {'non_finite_commands': 0, 'speed_limit_violations': 0,
                'acceleration_violations': 0}
    stacked = np.array(values)
    finite = np.all(np.isfinite(stacked), axis=1)
    limit = np.minimum(arm.speed_limits_rad_s, config.qp_speed_limit) + 1e-9
    over = np.zeros(len(values), dtype=bool)
    over[finite] = np.any(np.abs(stacked[finite]) > limit, axis=1)
    jumps = 0
    if config.max_joint_acceleration > 0.0:
        step = config.max_joint_acceleration * config.dt_s * (1 + 1e-6) + 1e-12
        timed = [(t, c) for t, c in commands if c.size == arm.n]
        for (t0, a), (t1, b) in zip(timed, timed[1:]):
            if (t1 - t0) * 1e-9 > 1.5 * config.dt_s or not np.any(b):
                continue
            with np.errstate(invalid='ignore'):
                jumps += bool(np.all(np.isfinite(a)) and np.all(np.isfinite(b))
                              and np.abs(b - a).max() > step)
    return {'non_finite_commands': int(np.sum(~finite)),
            'speed_limit_violations': int(np.sum(over)), 'acceleration_violations': jumps}


def failures(result: dict) -> list[str]:
    """Return why an analysed run failed (empty: it did not): what the arm was sent."""
    reasons = []
    for key, what in (('non_finite_commands', 'non-finite commands'),
                      ('speed_limit_violations', 'commands beyond a speed limit or the box'),
                      ('acceleration_violations', 'commands beyond the acceleration limit'),
                      ('joint_limit_violations', 'joint states beyond an angle limit')):
        if result.get(key):
            reasons.append(f'{result[key]} {what}')
    if result.get('max_abs_error_mm') is None:
        reasons.append('no tracking error could be computed')
    return reasons


def _max_after(errors_mm: np.ndarray, times_s: list[float], settle_s: float) -> float | None:
    """Return max |e| [mm] of the samples ``settle_s`` or more after the first one."""
    if not errors_mm.size:
        return None
    late = np.asarray(times_s) >= times_s[0] + settle_s
    return float(np.abs(errors_mm[late]).max()) if np.any(late) else None


def _index_disagreement(metrics, evaluations) -> dict:
    """Largest relative difference between published and recomputed w_M, w_C."""
    worst = {'w_M_relative': 0.0, 'w_C_relative': 0.0}
    for stamp, m in metrics:
        ev = evaluations.get(stamp)
        if ev is None or 'w_M' not in m:
            continue
        worst['w_M_relative'] = max(worst['w_M_relative'], abs(m[Metric.W_M] - ev.w_M) / ev.w_M)
        worst['w_C_relative'] = max(worst['w_C_relative'],
                                    abs(m[Metric.W_C] - ev.w_C) / max(ev.w_C, 1e-12))
    return worst


def run_config(path: str | Path, config_file: str | None = None) -> ControllerConfig:
    """Return the settings of a recorded run: ``config_file`` if given, else parameters.yaml."""
    recorded = check_bag_directory(path) / 'parameters.yaml'
    if config_file is not None:
        return load_config(config_file)
    if not recorded.is_file():
        raise BagError(f'{path} has no parameters.yaml (the settings of the run); give them '
                       'with --config FILE')
    config = load_config(recorded)
    keys = read_node_parameters(recorded, CONTROLLER_NODE)
    # a bag lacks the parameters added after it was recorded: its run ran without them
    absent = dict(ADDED_SINCE_FORMAT_2)
    if bag_format_version(path) < 2:           # format 2 and later record every parameter
        absent.update(FORMAT_1_DEFAULTS)
    return config.with_values(**{k: v for k, v in absent.items() if k not in keys})


FORMAT_1_DEFAULTS = {'constraint_anchor': 'body', 'self_motion_speed': 0.0,
                     'self_motion_ramp': 0.0, 'command_latency': 0.0,
                     'max_joint_acceleration': 0.0, 'error_time_constant': 0.0}
"""How a run of a format-1 bag whose parameters.yaml lacks these keys ran."""
ADDED_SINCE_FORMAT_2 = {'rest_speed': 0.0, 'rest_lookahead': 0.0, 'qp_fallback_hold': 0.0}
"""How a run of any bag whose parameters.yaml lacks these keys ran (added after format 2)."""


def read_records(path: str | Path) -> tuple[list, str | None]:
    """Return the messages of a bag as far as they read, and why reading stopped (or None)."""
    return read_until_damaged(read_bag(path))


def analyze_bag(path: str | Path, config_file: str | None = None) -> dict:
    """Analyse a rosbag2 directory; a truncated bag is analysed as far as it can be read."""
    config = run_config(path, config_file)
    records, error = read_records(path)
    try:
        result = analyze_messages(records, config)
    except BaxterCtrlError:
        if error:
            raise BagError(error) from None
        raise
    if error:
        result['read_error'] = error
        result['complete'] = False
    else:
        result['complete'] = True
    return result
