"""`offline.step_timing`: the node's step on a simulated clock, back-to-back or paced."""

from baxter_constrained_ctrl.offline.step_timing import loop_step_times, WARM_UP_PERIODS
from baxter_constrained_ctrl.params import load_config
import numpy as np


class FakeClock:
    """A clock that only `sleep` advances."""

    def __init__(self) -> None:
        self.now, self.slept = 0.0, []

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now += seconds


def test_every_period_is_timed_and_a_paced_run_sleeps_to_each_deadline():
    config = load_config(None, {'controller': 'closed_form', 'rate_hz': 500.0})
    times = loop_step_times(config, 20)
    assert times.shape == (20,) and np.all(times > 0.0)
    clock = FakeClock()
    paced = loop_step_times(config, 20, paced=True, clock=clock, sleep=clock.sleep)
    assert paced.shape == (20,) and np.all(paced > 0.0)
    # one sleep a period, warm-up included, to deadlines a period apart
    assert len(clock.slept) == 20 + WARM_UP_PERIODS
    assert abs(clock.now - (20 + WARM_UP_PERIODS) * config.dt_s) < 1e-9
