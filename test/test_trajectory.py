"""Trajectories: the paper's figure-8, hold, and timed waypoints from files."""

from baxter_constrained_ctrl.errors import InvalidParameter
from baxter_constrained_ctrl.trajectory import Figure8, Hold, Waypoints
from helpers import central_difference
import numpy as np
import pytest

P0 = np.array([0.8, -0.5, 0.4])


def test_figure8_is_eq_22_and_its_velocity_is_its_derivative():
    fig8 = Figure8(P0)
    w = 2 * np.pi / 40
    for t in (0.0, 3.0, 10.0, 27.5):
        p, v = fig8.sample(t)
        np.testing.assert_allclose(p - P0, [0.015 * np.sin(w * t),
                                            0.066 * np.cos(2 * w * t) - 0.066,
                                            0.030 * np.sin(2 * w * t)], atol=1e-15)
        if t > 0:   # the trajectory is clamped to [0, duration]: no central difference at 0
            numeric = central_difference(lambda x: fig8.sample(x[0]).position_m,
                                         np.array([t]))
            np.testing.assert_allclose(v, numeric[:, 0], atol=1e-9)
    np.testing.assert_allclose(fig8.sample(0.0).velocity_m_s, [0.015 * w, 0.0, 0.060 * w])
    np.testing.assert_allclose(fig8.sample(0.0).position_m, P0)
    np.testing.assert_allclose(fig8.sample(40.0).position_m, P0, atol=1e-15)
    np.testing.assert_array_equal(fig8.sample(45.0).velocity_m_s, 0.0)


def test_hold_stays_put():
    p, v = Hold(P0).sample(12.0)
    np.testing.assert_array_equal(p, P0)
    np.testing.assert_array_equal(v, 0.0)


@pytest.mark.parametrize('interpolation', ['linear', 'cubic'])
def test_waypoints_pass_through_their_points(interpolation):
    times = [0.0, 1.0, 3.0]
    offsets = [[0, 0, 0], [0.01, 0, 0], [0.01, 0.02, -0.01]]
    path = Waypoints(P0, times, offsets, interpolation)
    for t, offset in zip(times, offsets):
        np.testing.assert_allclose(path.sample(t).position_m, P0 + offset, atol=1e-12)
    numeric = central_difference(lambda x: path.sample(x[0]).position_m, np.array([2.0]))
    np.testing.assert_allclose(path.sample(2.0).velocity_m_s, numeric[:, 0], atol=1e-6)
    np.testing.assert_array_equal(path.sample(5.0).velocity_m_s, 0.0)
    assert path.duration_s == 3.0


@pytest.mark.parametrize('times, offsets, message', [
    ([0.0, 1.0], [[0, 0, 0.01], [0, 0, 0]], 'first waypoint must be t = 0 at offset'),
    ([0.0, 0.0], [[0, 0, 0], [0, 0, 0]], 'strictly increasing'),
    ([0.0], [[0, 0, 0]], 'at least 2 rows'),
    ([0.0, np.nan], [[0, 0, 0], [0, 0, 0]], 'non-finite'),
])
def test_bad_waypoints_are_refused(times, offsets, message):
    with pytest.raises(InvalidParameter, match=message):
        Waypoints(P0, times, offsets)


@pytest.mark.parametrize('path', [Figure8(P0), Hold(P0), Waypoints(
    P0, [0.0, 1.0, 3.0], [[0, 0, 0], [0.01, 0, 0], [0.01, 0.02, -0.01]], 'cubic')],
    ids=['figure8', 'hold', 'waypoints'])
def test_a_path_moved_to_another_start_is_the_same_path_shifted(path):
    p1 = P0 + [0.1, -0.2, 0.05]
    moved = path.moved_to(p1)
    for t in (0.0, 0.7, 2.5, 50.0):
        np.testing.assert_allclose(moved.sample(t).position_m - p1,
                                   path.sample(t).position_m - P0, atol=1e-15)
        np.testing.assert_array_equal(moved.sample(t).velocity_m_s, path.sample(t).velocity_m_s)
    assert moved.duration_s == path.duration_s
    np.testing.assert_array_equal(path.sample(0.0).position_m, P0)        # the original kept
