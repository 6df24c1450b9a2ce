"""
The controller's own fixed-rate loop: period grid, skipped periods, callbacks served.

Driven by a simulated clock (`SimClock`): time moves only when the loop sleeps, the
executor waits or runs a callback, or a period works, so every figure is exact and no
test depends on how busy the machine is.
"""

import gc
import math

from baxter_constrained_ctrl.nodes.periodic import (margin_for, OverrunLog, QuietCollector,
                                                    QuietTasks,
                                                    spin_periodic, STARVED_PERIODS)
import pytest

PERIOD = 0.01


class SimClock:
    """Simulated monotonic time [s]; a sleep wakes ``oversleep_s`` after it was due."""

    def __init__(self, start_s=1000.0, oversleep_s=0.0):
        self.now = start_s
        self.oversleep_s = oversleep_s

    def __call__(self):
        return self.now

    def sleep(self, duration_s):
        self.now += duration_s + self.oversleep_s


class FakeExecutor:
    """Waits on the simulated clock; runs each callback of ``arrivals_s`` once it is due."""

    def __init__(self, clock, arrivals_s=(), cost_s=0.0):
        self.clock, self.cost_s = clock, cost_s
        self.pending = sorted(arrivals_s)
        self.timeouts, self.ran_at = [], []

    def spin_once(self, timeout_sec):
        self.timeouts.append(timeout_sec)
        if self.pending and self.pending[0] <= self.clock.now + timeout_sec:
            self.clock.now = max(self.clock.now, self.pending.pop(0))
            self.ran_at.append(self.clock.now)
            self.clock.now += self.cost_s
        else:
            self.clock.now += timeout_sec


def run(work_s, periods, clock=None, executor=None, **kwargs):
    clock = clock or SimClock()
    executor = executor or FakeExecutor(clock)
    calls = []

    def on_period(scheduled, started, skipped):
        calls.append((scheduled, started, skipped))
        clock.now += work_s
    overruns = spin_periodic(executor, PERIOD, on_period, lambda: len(calls) < periods,
                             clock=clock, sleep=clock.sleep, **kwargs)
    return executor, calls, overruns


def grid_index(scheduled, first):
    """Return the period number of ``scheduled`` on the grid from ``first`` (it must be one)."""
    k = (scheduled - first) / PERIOD
    assert k == pytest.approx(round(k), abs=1e-6)
    return round(k)


def test_periods_start_on_their_grid_and_callbacks_run_before_the_margin():
    quiet = []
    executor, calls, overruns = run(0.2 * PERIOD, 20, between=quiet.append)
    first = calls[0][0]
    assert [grid_index(c[0], first) for c in calls] == list(range(20))
    for scheduled, started, skipped in calls:
        assert started == pytest.approx(scheduled, abs=1e-12)     # nothing was late
        assert skipped == 0
    assert overruns.total == 0
    # the executor got the quiet time of each period, never beyond the margin
    assert max(executor.timeouts) == pytest.approx(PERIOD - margin_for(PERIOD))
    assert len(executor.timeouts) >= 20
    # between() heard, after each period, the quiet time left before the next margin
    assert quiet == pytest.approx([0.8 * PERIOD - margin_for(PERIOD)] * 20)


def test_a_late_wake_up_is_measured_and_not_carried_into_the_grid():
    clock = SimClock(oversleep_s=0.05 * PERIOD)
    _, calls, _ = run(0.2 * PERIOD, 10, clock)
    first = calls[0][0]
    assert [grid_index(c[0], first) for c in calls] == list(range(10))
    assert [c[1] - c[0] for c in calls] == pytest.approx([0.05 * PERIOD] * 10)


def test_an_overrunning_period_skips_periods_but_still_takes_the_input():
    executor, calls, overruns = run(1.45 * PERIOD, 12)
    first = calls[0][0]
    # a 1.45-period step: each period starts 0.45 periods later than the one before, until
    # one would start more than a whole period late: that period is skipped
    assert [c[2] for c in calls] == [0, 0, 0, 1, 0, 1, 0, 1, 0, 1, 0, 0]
    assert [(c[1] - c[0]) / PERIOD for c in calls] == pytest.approx(
        [0, 0.45, 0.9, 0.35, 0.8, 0.25, 0.7, 0.15, 0.6, 0.05, 0.5, 0.95])
    # every slot of the grid either ran or was counted as skipped
    last = grid_index(calls[-1][0], first)
    assert len(calls) + sum(c[2] for c in calls) == last + 1
    assert overruns.total == 4
    forced = executor.timeouts.count(0.0)
    assert forced >= len(calls) // STARVED_PERIODS - 1    # callbacks were not starved


def test_a_callback_never_delays_a_period():
    clock = SimClock()
    start = clock.now
    margin = margin_for(PERIOD)
    # one callback early in period 3's quiet time, one inside the margin before period 6
    arrivals = [start + 3.3 * PERIOD, start + 7 * PERIOD - 0.5 * margin]
    executor = FakeExecutor(clock, arrivals, cost_s=0.3 * PERIOD)
    _, calls, _ = run(0.2 * PERIOD, 10, clock, executor)
    assert all(c[1] == pytest.approx(c[0], abs=1e-12) for c in calls)
    assert executor.ran_at[0] == pytest.approx(arrivals[0])
    # the one inside the margin waited for the period, and ran right after it
    period_6 = calls[6][0]
    assert period_6 == pytest.approx(start + 7 * PERIOD)
    assert executor.ran_at[1] == pytest.approx(period_6 + 0.2 * PERIOD)


def test_overruns_are_warned_at_most_once_a_second_with_their_count():
    clock = SimClock()
    warnings = []
    _, calls, overruns = run(1.45 * PERIOD, 300, clock,
                             warn=lambda text: warnings.append((clock.now, text)))
    skipped = sum(c[2] for c in calls)
    span_s = calls[-1][1] - calls[0][0]
    assert skipped == overruns.total > 100
    assert len(warnings) <= math.ceil(span_s) + 1
    assert all(b[0] - a[0] >= 1.0 for a, b in zip(warnings, warnings[1:]))
    counts = [int(text.split(' period(s)')[0].split()[-1]) for _, text in warnings]
    assert sum(counts) <= skipped and skipped - sum(counts) <= 100   # < 1 s pending at most
    assert warnings[-1][1].endswith('the next one started on the grid)')
    assert f'{sum(counts)} in all' in warnings[-1][1]


def test_the_overrun_log_reports_what_piled_up_since_its_last_warning():
    warnings = []
    log = OverrunLog(warnings.append, 0.002)
    log.add(0, 0.0)
    assert warnings == []
    log.add(3, 0.1)                    # the first overrun: at once
    log.add(2, 0.5)                    # within the second: counted, not said
    log.add(0, 1.0)
    log.add(0, 2.0)                    # nothing new: nothing said
    assert warnings == [
        'overrun: 3 period(s) of 2 ms skipped since the last warning, 3 in all (the period '
        'took longer than its time; the next one started on the grid)',
        'overrun: 2 period(s) of 2 ms skipped since the last warning, 5 in all (the period '
        'took longer than its time; the next one started on the grid)']
    assert log.total == 5


class _Cycle:
    def __init__(self):
        self.me = self


@pytest.fixture
def gc_watch():
    """Yield the list of collections (generation) the interpreter runs meanwhile."""
    collections = []

    def record(phase, info):
        if phase == 'start':
            collections.append(info['generation'])
    gc.collect()
    gc.callbacks.append(record)
    yield collections
    gc.callbacks.remove(record)
    gc.enable()


def test_the_quiet_collector_collects_only_between_periods_and_only_when_it_fits(gc_watch):
    threshold = gc.get_threshold()[0]
    with QuietCollector() as collector:
        assert not gc.isenabled()
        for _ in range(3 * threshold):                     # cyclic garbage: only gc frees it
            _Cycle()
        assert gc_watch == []                               # nothing ran while allocating
        assert collector.due() is not None
        collector(0.0)                                      # no quiet time: it waits
        assert gc_watch == []
        collector(1.0)                                      # room for it: it runs
        assert len(gc_watch) == 1 and sum(collector.collections) == 1
        assert gc.get_count()[0] < threshold
    assert gc.isenabled()


def test_the_quiet_collector_collects_young_garbage_that_piles_up_regardless(gc_watch):
    with QuietCollector() as collector:
        garbage = [_Cycle() for _ in range(QuietCollector.FORCE_FACTOR * gc.get_threshold()[0])]
        del garbage
        collector(0.0)
        assert gc_watch == [0] and collector.collections == [1, 0, 0]


def test_housekeeping_runs_between_periods_when_due_and_when_it_fits():
    clock = SimClock()
    ran = []

    def task(name, cost_s):
        def call():
            ran.append((name, round(clock.now - 1000.0, 6)))
            clock.now += cost_s
        return call
    tasks = QuietTasks([(0.5, task('markers', 0.4e-3)), (0.5, task('graph', 0.1e-3))], clock)
    assert QuietTasks([], clock)(1e-3) == 1e-3                   # nothing to do
    assert tasks(1e-3) == 1e-3 and ran == []                    # nothing due yet
    clock.now += 0.5
    assert tasks(0.3e-3) == 0.3e-3 and ran == []                # 0.5 ms (a first guess) > 0.3
    assert tasks(1e-3) == pytest.approx(0.6e-3)                  # one task per call: 0.4 ms
    assert tasks(1e-3) == pytest.approx(0.9e-3)                  # then the next one
    assert ran == [('markers', 0.5), ('graph', 0.5004)]
    clock.now = 1001.001                                         # both due again: the one due
    assert tasks(0.3e-3) == 0.3e-3 and tasks.runs == [1, 1]      # first (0.4 ms) doesn't fit,
    clock.now = 1001.1                                           # until 0.2 x 0.5 s late
    assert tasks(0.1e-3) == pytest.approx(-0.3e-3)
    assert tasks(0.2e-3) == pytest.approx(0.1e-3)                # then graph, which fits
    assert tasks.runs == [2, 2] and ran[-2:] == [('markers', 1.1), ('graph', 1.1004)]


def test_housekeeping_in_the_loop_never_delays_a_period_when_it_fits():
    clock = SimClock()
    ran = []

    def markers():                       # 2 ms of work every 50 ms
        ran.append(clock.now)
        clock.now += 2e-3
    tasks = QuietTasks([(0.05, markers)], clock)
    _, calls, _ = run(3e-3, 100, clock=clock, between=tasks)
    first = calls[0][0]
    assert [s - first for s, _, _ in calls] == pytest.approx([k * PERIOD for k in range(100)])
    assert all(started == scheduled for scheduled, started, _ in calls)
    gaps = [b - a for a, b in zip(ran, ran[1:])]  # each after the period when it fell due
    assert len(ran) == 20 and all(0.05 - 1e-9 <= gap < 0.05 + PERIOD for gap in gaps)


def test_housekeeping_that_never_fits_runs_a_fifth_of_its_period_late_at_most():
    clock = SimClock()
    ran = []

    def graph_check():                   # 1 ms every 50 ms, after 9.8 ms periods of 10 ms
        ran.append(clock.now)
        clock.now += 1e-3
    tasks = QuietTasks([(0.05, graph_check)], clock)
    _, calls, _ = run(9.8e-3, 200, clock=clock, between=tasks)
    gaps = [b - a for a, b in zip(ran, ran[1:])]
    assert len(ran) >= 30 and all(gap <= 1.2 * 0.05 + PERIOD + 1e-9 for gap in gaps)
    # a run delays the next periods by what it did not fit, never by more than its own
    # length, and no period is lost to it
    lateness = [started - scheduled for scheduled, started, _ in calls]
    assert 0.5e-3 < max(lateness) <= 1e-3 + 1e-9
    assert all(skipped == 0 for _, _, skipped in calls)


def test_a_period_late_after_a_stall_first_takes_what_arrived_meanwhile():
    clock = SimClock()
    start = clock.now
    # joint states every period; the first period stalls the loop for 10 periods
    executor = FakeExecutor(clock, [start + (k + 0.5) * PERIOD for k in range(1, 14)])
    seen = []

    def on_period(scheduled, started, skipped):
        seen.append((skipped, len(executor.ran_at), started))
        clock.now += 10.2 * PERIOD if len(seen) == 1 else 0.1 * PERIOD
    spin_periodic(executor, PERIOD, on_period, lambda: len(seen) < 3, clock=clock,
                  sleep=clock.sleep)
    skipped, taken, started = seen[1]
    assert skipped >= 9
    # every state that arrived during the stall ran before the late period computed
    assert taken == sum(1 for t in [start + (k + 0.5) * PERIOD for k in range(1, 14)]
                        if t <= started)
