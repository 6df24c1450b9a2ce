"""
The soak: 10 minutes of the trajectory at 500 Hz against the mock (marked slow).

Not in the default run (``-m "not slow"`` in setup.cfg); run it with
``.venv/bin/python -m pytest -m slow test/test_bench_node.py`` or ``baxter_ctrl bench --node
--duration 600``. The README reports its figures. ``BAXTER_SOAK_S`` sets a shorter
duration [s] (to try the test itself, not to measure).
"""

import os

from baxter_constrained_ctrl.nodes.bench_node import bench_node
from baxter_constrained_ctrl.params import MOCK_SPECS
import pytest

RATE_HZ = 500.0
LOST_SHARE = 0.01
"""At most this share of the periods may be skipped, or run without their metrics arriving."""


@pytest.mark.slow
def test_ten_minutes_at_500_hz_without_growing_memory():
    duration_s = float(os.environ.get('BAXTER_SOAK_S', '600'))
    result = bench_node(rate_hz=RATE_HZ, duration_s=duration_s, log=lambda *_: None)
    expected = result['periods_expected']
    assert expected == round(duration_s * RATE_HZ)
    # every period ran (its metrics arrived) or was counted as skipped, and at most 1 %
    # of them were skipped or lost
    skipped, measured = result['periods_skipped'], result['periods_measured']
    assert skipped <= LOST_SHARE * expected, result
    assert measured >= (1.0 - LOST_SHARE) * expected - skipped, result
    # the commands kept coming: as many as periods ran, never a gap that would let the
    # arm's command timeout stop it
    arrivals = result['command_arrival_gap']
    assert arrivals['received'] >= (1.0 - LOST_SHARE) * expected - skipped, result
    assert arrivals['max'] < MOCK_SPECS['command_timeout'].default * 1e3, result
    rss = result['controller_rss_mb']
    assert rss['end'] - rss['start'] < 50.0
