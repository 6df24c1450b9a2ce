"""The controller's own fixed-rate loop: period grid, skipped periods, callbacks served."""

import time

from baxter_constrained_ctrl.nodes.periodic import margin_for, spin_periodic, STARVED_PERIODS
import pytest

PERIOD = 0.01


class FakeExecutor:
    """Records every spin_once timeout; waits like an executor with nothing to do."""

    def __init__(self):
        self.timeouts = []

    def spin_once(self, timeout_sec):
        self.timeouts.append(timeout_sec)
        time.sleep(timeout_sec)


def run(work_s, periods):
    executor, calls = FakeExecutor(), []

    def on_period(scheduled, started, skipped):
        calls.append((scheduled, started, skipped))
        time.sleep(work_s)
    spin_periodic(executor, PERIOD, on_period, lambda: len(calls) < periods)
    return executor, calls


def test_periods_start_on_their_grid_and_callbacks_run_before_the_margin():
    executor, calls = run(0.2 * PERIOD, 20)
    first = calls[0][0]
    for scheduled, started, skipped in calls:
        assert (scheduled - first) / PERIOD == pytest.approx(round((scheduled - first) / PERIOD))
        assert started >= scheduled
    assert sum(c[2] for c in calls) == 0
    # the executor got the quiet time of each period, never beyond the margin
    assert max(executor.timeouts) <= PERIOD - margin_for(PERIOD)
    assert len(executor.timeouts) >= 20


def test_an_overrunning_period_skips_periods_but_still_takes_the_input():
    executor, calls = run(1.5 * PERIOD, 12)
    assert sum(c[2] for c in calls) >= 4                  # about one period lost in two
    forced = executor.timeouts.count(0.0)
    assert forced >= len(calls) // STARVED_PERIODS - 1    # callbacks were not starved
