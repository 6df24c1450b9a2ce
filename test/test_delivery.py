"""The transport of the stand-ins: late by latency + jitter, never out of order."""

from baxter_constrained_ctrl.errors import InvalidParameter
from baxter_constrained_ctrl.runtime.delivery import Delivery
import numpy as np
import pytest


def test_messages_arrive_late_by_latency_plus_jitter_in_the_order_sent():
    link = Delivery(0.003, 0.005, np.random.default_rng(1))
    sent = np.arange(200) * 0.001                  # one a millisecond, jitter 5 ms
    arrivals = [link.send(k, t) for k, t in enumerate(sent)]
    assert np.all(np.diff(arrivals) >= 0.0)        # a message never overtakes
    assert np.all(np.asarray(arrivals) >= sent + 0.003)
    # late beyond the jitter only behind an earlier, later message
    assert np.all(np.asarray(arrivals) <= np.maximum.accumulate(sent + 0.008))
    assert np.any(np.asarray(arrivals) > sent + 0.003 + 1e-4)      # the jitter is drawn
    got = link.arrived(0.1)
    assert [m for _, m in got] == list(range(len(got))) and got[-1][0] <= 0.1
    assert link.next_arrival_s == arrivals[len(got)]
    assert [link.pop()[1] for _ in range(len(link))] == list(range(len(got), 200))
    assert link.next_arrival_s == np.inf


def test_without_jitter_nothing_is_drawn():
    rng = np.random.default_rng(5)
    link = Delivery(0.01, 0.0, rng)
    assert link.send('a', 1.0) == pytest.approx(1.01)
    assert rng.random() == np.random.default_rng(5).random()


def test_bad_delays_are_refused():
    with pytest.raises(InvalidParameter, match=r'delivery jitter_s must be a number >= 0 '
                       r'\[s\], got -0.001'):
        Delivery(0.0, -0.001, np.random.default_rng())
