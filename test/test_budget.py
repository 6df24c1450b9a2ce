"""runtime/budget.py: the step timed against its budget before a run, overruns during it."""

import gc

from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl.runtime.budget import measure_step, OverloadMonitor, StepBudget
from baxter_constrained_ctrl.runtime.control_loop import ControlLoop
from baxter_constrained_ctrl.runtime.faults import FaultName
import pytest


def test_the_refusal_names_the_step_the_budget_and_the_rate_this_machine_holds():
    budget = StepBudget(median_s=0.3e-3, p99_s=0.4e-3, budget_s=0.25e-3, period_s=0.5e-3,
                        step_budget=0.5)
    assert budget.max_rate_hz == pytest.approx(1250.0)
    why = budget.refusal()
    assert 'takes 0.400 ms (p99; median 0.300 ms)' in why and 'T = 0.5 ms' in why
    assert 'at most 1250 Hz here' in why and 'allow_overload: true' in why
    assert StepBudget(0.1e-3, 0.2e-3, 0.25e-3, 0.5e-3, 0.5).refusal() == ''


@pytest.mark.parametrize('controller', ['closed_form', 'qp'])
def test_the_whole_period_is_timed_and_fits_at_100_hz(controller):
    config = load_config(None, {'controller': controller, 'autostart': False})
    loop = ControlLoop(config)
    budget = measure_step(loop, samples=50)
    assert loop.mode == 'tracking'                  # it timed tracking periods
    assert 0.0 < budget.median_s <= budget.p99_s < budget.budget_s == 0.005


def test_the_periods_timed_are_a_run_the_arm_follows_not_failed_solves():
    # 220 periods at 50 Hz are 4.4 s of the trajectory: an arm left at its start pose
    # falls so far behind after about 3 s that the QP's error bound has no solution
    config = load_config(None, {'controller': 'qp', 'rate_hz': 50.0})
    loop = ControlLoop(config)
    budget = measure_step(loop)
    assert loop.mode == 'tracking' and loop.fallbacks == 0
    assert 0.0 < budget.median_s <= budget.p99_s < budget.budget_s
    assert gc.isenabled()                # off while timing, as in the node's periods


def test_automatic_collection_stays_off_where_it_was_off():
    config = load_config(None, {'controller': 'closed_form'})
    gc.disable()
    try:
        measure_step(ControlLoop(config), samples=20)
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_overruns_over_one_percent_of_two_seconds_are_a_fault_that_clears():
    monitor = OverloadMonitor(0.01)
    t = 0.0
    for k in range(200):                           # 2 s at 100 Hz, none late
        t += 0.01
        assert monitor.add(t, 0.002, 0) is None
    faults = []
    for k in range(5):                             # 5 late of the last 205: 2.4 %
        t += 0.01
        faults.append(monitor.add(t, 0.015, 0))
    assert faults[0] is None                       # 1 of 201: 0.5 %
    assert faults[-1].name is FaultName.OVERLOADED and '5 of the last' in faults[-1].message
    assert not FaultName.OVERLOADED.is_error       # a warning
    for k in range(250):                           # 2.5 s on time again
        t += 0.01
        fault = monitor.add(t, 0.002, 0)
    assert fault is None
    assert monitor.add(t + 0.05, 0.002, 4).name is FaultName.OVERLOADED   # 4 skipped
