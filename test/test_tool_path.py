"""`task.tool_path`: the goal's Hermite path, sampled as scipy's spline evaluates it."""

from baxter_constrained_ctrl.task.tool_path import ToolPath
from baxter_constrained_ctrl.trajectory import Sample
import numpy as np


def test_a_sample_is_the_splines_own_value_and_slope_to_the_last_bit():
    rng = np.random.default_rng(1)
    for _ in range(20):
        n = int(rng.integers(1, 8))
        times = np.cumsum(rng.uniform(0.1, 2.0, n))
        given = np.where(rng.uniform(size=(n, 1)) < 0.5, np.nan, rng.normal(size=(n, 3)))
        path = ToolPath(Sample(rng.normal(size=3), rng.normal(size=3)), times,
                        rng.normal(size=(n, 3)), given)
        # inside pieces, on the knots, before the start (held at the start)
        for t in np.concatenate([rng.uniform(-0.5, times[-1], 200), path.times_s[:-1]]):
            sample = path.sample(t)
            spline_t = max(t, 0.0)
            assert np.array_equal(sample.position_m, path._spline(spline_t))
            assert np.array_equal(sample.velocity_m_s, path._spline(spline_t, 1))


def test_after_its_end_the_path_holds_its_last_point_at_rest():
    path = ToolPath(Sample(np.zeros(3), np.zeros(3)), [1.0, 2.0],
                    [[0.01, 0.0, 0.0], [0.02, 0.0, 0.0]], np.full((2, 3), np.nan))
    for t in (2.0, 5.0):
        sample = path.sample(t)
        assert np.array_equal(sample.position_m, [0.02, 0.0, 0.0])
        assert np.array_equal(sample.velocity_m_s, np.zeros(3))
