"""
The statistics of ``bench --node``, without ROS.

The controller's per-period metrics, the command gaps, the same step timed offline, and
the machine's floor measured in a run of its own.

`summarize` reads the columns of ``~/metrics`` the benchmark keeps (`METRIC_KEYS`); the
gap between two published commands is taken from the controller's own clock: a period's
command went out at ``scheduled + publish_latency``, and ``scheduled = t - lateness``
(``t_s`` is the period's start on the trajectory's clock). A pair of metrics messages with
a period between them that neither ran nor was skipped lost a message on the way and is
not counted. `floor_summary` reads what `runtime.floor.deadline_floor` printed.
"""

from __future__ import annotations

import numpy as np

from ..errors import BaxterCtrlError
from ..interface import Metric
from ..stats import distribution

M = Metric
METRIC_KEYS = (M.PERIOD_LATENESS_MS, M.PUBLISH_LATENCY_MS, M.INPUT_AGE_MS,
               M.SKIPPED_PERIODS, M.STEP_TIME_MS, M.PREVIOUS_PERIOD_BUSY_MS, M.T_S,
               M.FALLBACKS, M.ERROR_NORM_MM)
"""The per-period metrics the benchmark keeps, in this order."""
LATE_FRACTION = 0.1
"""A period is late when it starts more than this fraction of the period after its time."""


def stats(x: np.ndarray) -> dict:
    """Return the median, p99 and max of ``x`` [ms] (zeros for no data)."""
    return distribution(x, empty=0.0)


def late_share(lateness_ms: np.ndarray, skipped: int, period_ms: float) -> float:
    """Share of periods late by more than `LATE_FRACTION`, a skipped period counting as late."""
    late = int(np.sum(lateness_ms > LATE_FRACTION * period_ms)) + skipped
    return late / max(lateness_ms.size + skipped, 1)


def command_gaps(columns: dict[str, np.ndarray], period_s: float) -> dict:
    """
    Return the time between consecutive published commands, from the controller's metrics.

    Returns the gap statistics [ms], the largest gap in periods, and how many pairs were
    left out because a metrics message between them was lost.
    """
    t = columns[M.T_S]
    scheduled = t - columns[M.PERIOD_LATENESS_MS] * 1e-3
    published = scheduled + columns[M.PUBLISH_LATENCY_MS] * 1e-3
    if t.size < 2:
        return {**stats(np.array([])), 'max_periods': 0.0, 'pairs_left_out': 0}
    periods_apart = np.rint(np.diff(scheduled) / period_s)
    skipped_between = np.diff(columns[M.SKIPPED_PERIODS])
    whole = (periods_apart - skipped_between == 1) & (periods_apart >= 1)
    gaps_ms = np.diff(published)[whole] * 1e3
    return {**stats(gaps_ms), 'max_periods': float(gaps_ms.max() / (period_s * 1e3))
            if gaps_ms.size else 0.0, 'pairs_left_out': int(np.sum(~whole))}


def arrival_gaps(arrivals_s: np.ndarray, period_s: float) -> dict:
    """Return the time between consecutive commands as another process received them [ms]."""
    gaps_ms = np.diff(arrivals_s) * 1e3
    return {**stats(gaps_ms), 'max_periods': float(gaps_ms.max() / (period_s * 1e3))
            if gaps_ms.size else 0.0, 'received': int(arrivals_s.size)}


def floor_summary(floor: dict) -> dict:
    """
    Return the late share, lateness and skipped periods of the deadline sleeper.

    With its fixed work (``work_ms``) also that work's times and the target it was
    calibrated to (the controller's median step), ``work_target_ms``.
    """
    lateness = np.asarray(floor['lateness_ms'], dtype=float)
    period_ms = 1e3 / floor['rate_hz']
    summary = {'late_share': late_share(lateness, floor['skipped'], period_ms),
               'periods': int(lateness.size), 'skipped': int(floor['skipped']),
               'lateness': stats(lateness), 'refused': list(floor.get('refused', []))}
    if floor.get('work_ms'):
        summary['work'] = stats(np.asarray(floor['work_ms'], dtype=float))
        summary['work_target_ms'] = float(floor['work_target_ms'])
        # the same computation paced against back-to-back (its calibration): the machine's
        # own slowdown of work done once a period
        summary['work_paced_over_calibrated'] = summary['work']['median'] / max(
            summary['work_target_ms'], 1e-9)
    return summary


def summarize(columns: dict[str, np.ndarray], rate_hz: float, duration_s: float,
              fallbacks_before: float | None = None) -> dict:
    """
    Statistics of the per-period metrics of a live run (columns of `METRIC_KEYS`).

    ``fallbacks_before`` is the running fallback count of the period before the first
    row (so a fallback in that first row counts); None: the first row's.
    """
    lateness = columns[M.PERIOD_LATENESS_MS]
    if lateness.size == 0:
        raise BaxterCtrlError('no metrics received during the measurement')
    period_ms = 1e3 / rate_hz
    skipped = columns[M.SKIPPED_PERIODS]
    skipped_count = int(skipped[-1] - skipped[0])
    return {
        'rate_hz': rate_hz, 'duration_s': duration_s, 'periods_measured': int(lateness.size),
        'periods_expected': int(round(duration_s * rate_hz)), 'periods_skipped': skipped_count,
        'late_share': late_share(lateness, skipped_count, period_ms),
        'period_lateness': stats(lateness),
        'period_start_to_publish': stats(columns[M.PUBLISH_LATENCY_MS]),
        'joint_state_age': stats(columns[M.INPUT_AGE_MS]),
        'step_time': stats(columns[M.STEP_TIME_MS]),
        'period_busy': stats(columns[M.PREVIOUS_PERIOD_BUSY_MS]),
        'command_gap': command_gaps(columns, 1.0 / rate_hz),
        'fallbacks': int(columns[M.FALLBACKS][-1] - (columns[M.FALLBACKS][0]
                                                     if fallbacks_before is None
                                                     else fallbacks_before)),
        'max_error_mm': float(columns[M.ERROR_NORM_MM].max()),
    }


def first_periods(columns: dict[str, np.ndarray], count: int = 50) -> dict:
    """Return the first tracking periods (cold paths): first step, largest step and busy."""
    step = columns[M.STEP_TIME_MS][:count]
    busy = columns[M.PREVIOUS_PERIOD_BUSY_MS][1:count + 1]   # each row holds the one before
    return {'first_step_ms': float(step[0]) if step.size else 0.0,
            'max_step_ms': float(step.max()) if step.size else 0.0,
            'max_busy_ms': float(busy.max()) if busy.size else 0.0, 'periods': int(step.size)}


def format_node_bench(r: dict) -> str:
    """Return readable lines of a ``bench --node`` result."""
    def line(name, s):
        return (f'{name:26s} median {s["median"]:7.3f} ms  p99 {s["p99"]:7.3f} ms  '
                f'max {s["max"]:7.3f} ms')
    lines = []
    rss = r.get('controller_rss_mb', {})
    if rss.get('start') is not None:
        lines.append(f"controller memory (RSS): {rss['start']:.1f} MiB at the start, "
                     f"{rss['middle']:.1f} halfway, {rss['end']:.1f} at the end (growth "
                     f"{rss['end'] - rss['start']:+.2f} MiB, over the second half "
                     f"{rss['end'] - rss['middle']:+.2f} MiB), at most {rss['max']:.1f} MiB")
    for key in ('first_minute', 'last_minute'):
        if key in r:
            m = r[key]
            lines.append(f"{key.replace('_', ' ')}: late {m['late_share'] * 100:.2f} %, "
                         f"start->publish p99 {m['period_start_to_publish']['p99']:.3f} ms, "
                         f"step max {m['step_time']['max']:.3f} ms")
    if 'scheduling' in r:
        lines.append(f"scheduling: controller {r['scheduling']['controller']}, mock "
                     f"{r['scheduling']['mock']}, floor {r['scheduling']['floor']}")
    lines += [
        f"{r.get('controller', 'qp')} controller at {r['rate_hz']:g} Hz for "
        f"{r['duration_s']:g} s: {r['periods_measured']} periods measured "
        f"({r['periods_expected']} expected, {r['periods_skipped']} skipped)",
        f"periods starting late by > 10 % of the period: {r['late_share'] * 100:.2f} %"]
    if 'floor' in r:
        f = r['floor']
        lines.append('machine floor (bare deadline sleeper, run alone): late '
                     f"{f['late_share'] * 100:.2f} % ({f['skipped']} skipped), lateness p99 "
                     f"{f['lateness']['p99']:.3f} ms, max {f['lateness']['max']:.3f} ms")
    lines += [line('period lateness', r['period_lateness']),
              line('period start -> publish', r['period_start_to_publish']),
              line('joint state age', r['joint_state_age']),
              line('step (ControlLoop.step)', r['step_time'])]
    if 'offline' in r:                           # the same step, same config, no ROS
        lines += [line('step offline, back-to-back', r['offline']['step']),
                  line('step offline, paced', r['offline']['step_paced']),
                  f"step median live / offline: {r['live_over_offline_step']:.2f}x "
                  f"back-to-back, {r['live_over_paced_step']:.2f}x paced to the rate"]
    if 'work' in r.get('floor', {}):             # the same work, fixed, in the floor
        f = r['floor']
        lines += [line('floor: as much fixed work', f['work']),
                  f"floor's fixed work paced / back-to-back (calibrated to "
                  f"{f['work_target_ms']:.3f} ms): {f['work_paced_over_calibrated']:.2f}x"]
    lines += [line('period busy (all of it)', r['period_busy']),
              line('gap between commands', r['command_gap'])]
    if 'fallbacks' in r:
        error = f"largest tracking error {r['max_error_mm']:.3f} mm (|e| of the measured states)"
        if r.get('controller', 'qp') == 'qp':          # the closed form has no fallback
            error = (f"section 6 fallbacks (QP not solved, or out of time): {r['fallbacks']} "
                     f"of {r['periods_measured']} periods; {error}")
        lines.append(error)
    gap = r['command_gap']
    lines.append(f"largest command gap: {gap['max_periods']:.2f} periods (controller clock; "
                 f"{gap['pairs_left_out']} pairs left out, metrics lost)")
    if 'command_arrival_gap' in r:
        a = r['command_arrival_gap']
        lines.append(f"as received by the bench: {a['received']} commands, largest gap "
                     f"{a['max']:.3f} ms = {a['max_periods']:.2f} periods")
    if 'goal' in r:
        g = r['goal']
        if 'goal_periods' in g:
            lines += [line(f"step, built-in path ({g['path_periods']})", g['path_step']),
                      line(f"step, goal active ({g['goal_periods']})", g['goal_step']),
                      f"step median goal / path: {g['goal_over_path_step']:.2f}x"]
        result = g.get('result') or {}
        lines.append(f"goal: {result.get('code', 'no result')} {g.get('error', '')}".rstrip())
    if 'first_periods' in r:
        p = r['first_periods']
        lines.append(f"first {p['periods']} tracking periods: first step {p['first_step_ms']:.3f}"
                     f" ms, largest step {p['max_step_ms']:.3f} ms, largest busy "
                     f"{p['max_busy_ms']:.3f} ms")
    if 'machine' in r:
        m = r['machine']
        lines.append(f"machine meanwhile: other processes used {m['other_cpu_cores']:.2f} of "
                     f"{m['cores']} cores, the host took {m['steal_cores']:.2f} (steal)")
    if 'controller_faults' in r:
        c = r['controller_faults']
        lines.append(f"controller during the measurement: {c['minor']} minor / {c['major']} "
                     f"major page faults, {c['involuntary_switches']} involuntary context "
                     'switches of the control thread')
    return '\n'.join(lines)
