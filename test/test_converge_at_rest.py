"""
Coming to rest (doc/converge_at_rest.md): the tool settles within ``goal_tolerance``.

A short waypoints path that ends at rest and holds its last point, run in the offline
closed loop with each controller against the kinematic and the dynamic plant. Every
error is computed from the states the plant reached, not from the commands. While the
desired point moves (until ``rest_lookahead`` before its end), the run is the paper's
band's run, period for period.
"""

from baxter_constrained_ctrl.offline.closed_loop import simulate_plant
from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl.resources import config_path
import numpy as np
import pytest

END_S = 1.0          # the path's end: the desired point is at rest from here
HOLD_END_S = 2.5     # the last waypoint: the same point, held
ROWS = [[0.0, 0.0, 0.0, 0.0], [0.5, 0.010, -0.010, 0.005], [END_S, 0.015, -0.005, 0.0],
        [HOLD_END_S, 0.015, -0.005, 0.0]]


@pytest.fixture(scope='module')
def path_file(tmp_path_factory):
    """Write the waypoints (t, x, y, z) [s, m] of a path that ends at rest."""
    path = tmp_path_factory.mktemp('rest') / 'to_rest.csv'
    np.savetxt(path, np.array(ROWS), delimiter=',')
    return path


def errors_m(report) -> tuple[np.ndarray, np.ndarray]:
    """Return the task times [s] and |p_d - p| [m] of the states the plant reached."""
    t = np.array([r.t for r in report.records])
    return t, np.array([np.linalg.norm(r.p_d - r.p) for r in report.records])


@pytest.mark.parametrize('plant', ['kinematic', 'dynamic'])
@pytest.mark.parametrize('controller', ['closed_form', 'qp'])
def test_the_tool_settles_within_the_goal_tolerance_within_one_second_of_rest(
        path_file, plant, controller):
    config = load_config(config_path('controller.yaml'), {
        'trajectory': 'waypoints', 'waypoints_file': str(path_file), 'duration': HOLD_END_S})
    report = simulate_plant(config, controller, plant, keep_records=True)
    paper_band = simulate_plant(config.with_values(rest_speed=0.0), controller, plant,
                                keep_records=True)
    t, e = errors_m(report)
    assert t[-1] >= HOLD_END_S - 2 * config.dt_s
    settled = t >= END_S + 1.0
    assert settled.sum() >= 40
    assert e[settled].max() <= config.goal_tolerance
    # while the desired point moves (until the period that sees its end, rest_lookahead
    # ahead) nothing changes; the constraint error stays as with the paper's band
    moving = t < END_S - config.rest_lookahead - 1.5 * config.dt_s
    assert [r.q.tolist() for r, m in zip(report.records, moving) if m] == \
        [r.q.tolist() for r, m in zip(paper_band.records, moving) if m]
    assert report.max_constraint_error_mm <= paper_band.max_constraint_error_mm * 1.1 + 0.01
    assert report.fallbacks == 0 and not report.tracking_lost
    if controller == 'qp':
        # the paper's band leaves the tool on its corner, sqrt(3) delta away
        assert errors_m(paper_band)[1][settled].min() > 10 * config.goal_tolerance


@pytest.mark.parametrize('plant', ['kinematic', 'dynamic'])
def test_the_qp_holds_a_point_within_the_goal_tolerance(plant):
    config = load_config(config_path('controller.yaml'), {'trajectory': 'hold',
                                                          'duration': 2.0})
    report = simulate_plant(config, 'qp', plant, keep_records=True)
    t, e = errors_m(report)
    assert e[t >= 1.0].max() <= config.goal_tolerance
    assert report.fallbacks == 0
