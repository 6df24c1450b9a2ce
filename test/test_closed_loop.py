"""
The live loop offline against plants on their own clock (FORMULATION sections 9-12).

Every figure asserted here is computed from the states the plant reached, not from the
commands that were meant to reach them.
"""

from baxter_constrained_ctrl.errors import InvalidParameter
from baxter_constrained_ctrl.factory import build_constrained_arm
from baxter_constrained_ctrl.model.kinematics import ArmModel
from baxter_constrained_ctrl.offline.closed_loop import _Events, PlantTiming, simulate_plant
from baxter_constrained_ctrl.offline.plant_metrics import PlantMetrics
from baxter_constrained_ctrl.offline.simulation import simulate
from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl.resources import config_path
from baxter_constrained_ctrl.runtime.mock_arm import MockArm
import numpy as np
import pytest

SHORT = {'duration': 6.0}


def start_plane_deviation_mm(config, report) -> float:
    """Return max |H_B (p_C - p_C0)| over the recorded plant states, recomputed here [mm]."""
    system = build_constrained_arm(config)
    start = system.evaluate(report.records[0].q, False)
    R_C0, p_C0 = start.constraint_rotation, start.constraint_position_m
    H_B = system.constraint.H @ R_C0.T
    return 1e3 * max(float(np.abs(H_B @ (system.evaluate(r.q, False).constraint_position_m
                                         - p_C0)).max()) for r in report.records)


@pytest.mark.parametrize('plant', ['kinematic', 'dynamic'])
@pytest.mark.parametrize('controller', ['closed_form', 'qp'])
def test_world_anchor_holds_c_on_its_start_plane(plant, controller):
    config = load_config(config_path('controller.yaml'), SHORT)
    report = simulate_plant(config, controller, plant, keep_records=True)
    deviation = start_plane_deviation_mm(config, report)
    assert deviation == pytest.approx(report.max_constraint_error_mm, rel=1e-9)
    assert deviation <= 0.1
    assert report.max_abs_error_after_settle_mm <= 1.5
    assert report.fallbacks == 0 and report.speed_box_fraction_after_settle == 0.0


@pytest.mark.parametrize('plant', ['kinematic', 'dynamic'])
def test_body_anchor_lets_the_qp_wander_off_the_start_plane(plant):
    # the paper's constraint: a velocity constraint in the moving frame; with the QP's
    # unbounded self-motion C leaves the plane it started on by centimetres
    config = load_config(config_path('paper.yaml'), SHORT)
    report = simulate_plant(config, 'qp', plant, keep_records=True)
    assert start_plane_deviation_mm(config, report) > 5.0


@pytest.mark.parametrize('controller', ['closed_form', 'qp'])
def test_world_anchor_in_the_synchronous_simulation(controller):
    world = simulate(load_config(config_path('controller.yaml'), SHORT), controller)
    body = simulate(load_config(config_path('controller.yaml'),
                                {**SHORT, 'constraint_anchor': 'body'}), controller)
    assert world.max_constraint_error_mm <= 0.01
    assert body.max_constraint_error_mm > 10 * world.max_constraint_error_mm


def test_a_run_is_reproducible_with_its_seed():
    config = load_config(config_path('controller.yaml'), {'duration': 2.0})
    timing = PlantTiming(jitter_s=0.004, seed=7)
    first = simulate_plant(config, 'qp', 'kinematic', timing, keep_records=True)
    again = simulate_plant(config, 'qp', 'kinematic', timing, keep_records=True)
    other = simulate_plant(config, 'qp', 'kinematic', PlantTiming(jitter_s=0.004, seed=8),
                           keep_records=True)
    assert [r.q.tolist() for r in first.records] == [r.q.tolist() for r in again.records]
    assert [r.q.tolist() for r in first.records] != [r.q.tolist() for r in other.records]


def test_figures_come_from_the_plant_states_not_the_commands():
    # a plant that executes commands late: the commands keep n.v_C = 0 at the state they
    # were computed for, the arm's actual velocity at its actual state does not
    config = load_config(config_path('paper.yaml'), {'duration': 3.0})
    report = simulate_plant(config, 'qp', 'kinematic', PlantTiming(latency_s=0.02),
                            keep_records=True)
    commanded = max(float(np.abs(r.constraint_velocity)) for r in report.records)
    assert report.max_actual_constraint_velocity_mm_s == pytest.approx(commanded * 1e3)
    system = build_constrained_arm(config)
    at_commands = max(float(np.abs(system.evaluate(r.q, False).constraint_velocity(
        r.theta_dot)).max()) for r in report.records)
    assert report.max_actual_constraint_velocity_mm_s > 1e3 * at_commands


def test_plant_metrics_against_a_hand_computation():
    config = load_config(config_path('controller.yaml'))
    system = build_constrained_arm(config)
    q0 = np.array(config.initial_joint_positions)
    start = system.evaluate(q0, False)
    metrics = PlantMetrics(0.01, 1.0)
    metrics.anchor(system.anchor_at(start))
    q1 = q0 + np.array([0.0, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0])
    moved = system.evaluate(q1, False)
    p_d = moved.tool_position_m + [0.002, 0.0, 0.0]
    velocity = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])     # at the box
    metrics.add(2.0, moved, velocity, velocity, p_d)
    out = metrics.summary()
    H_B = system.constraint.H @ start.constraint_rotation.T
    g = H_B @ (moved.constraint_position_m - start.constraint_position_m)
    assert out['max_constraint_error_mm'] == pytest.approx(abs(g[0]) * 1e3)
    assert out['max_abs_error_mm'] == pytest.approx(2.0)
    assert out['speed_box_fraction'] == 1.0 and out['speed_box_fraction_after_settle'] == 1.0
    assert out['W_M'] == pytest.approx(moved.w_M * 0.01)


def test_bad_plant_timing_is_refused():
    with pytest.raises(InvalidParameter, match='latency_s out of range'):
        PlantTiming(latency_s=-1.0)
    with pytest.raises(InvalidParameter, match='plant must be one of kinematic, dynamic'):
        simulate_plant(load_config(), 'qp', 'hydraulic')


# --- a constraint plane given in the base frame (constraint_plane_point / _normals) -------

def plane_at_theta0(config, offset_m=0.0):
    """Return the parameters of the plane through C at theta(0), moved ``offset_m`` along it."""
    start = build_constrained_arm(config).evaluate(config.initial_joint_positions, False)
    normals = np.array(start.constraint_normals_base)
    point = np.array(start.constraint_position_m) + offset_m * normals[0]
    return {'constraint_plane_point': point.tolist(),
            'constraint_plane_normals': (3.0 * normals).ravel().tolist()}   # any length


@pytest.mark.parametrize('plant', ['synchronous', 'kinematic'])
def test_a_plane_given_through_c_at_the_start_runs_as_the_default(plant):
    config = load_config(config_path('controller.yaml'), {'duration': 1.0})
    given = config.with_values(**plane_at_theta0(config))
    run = (lambda c: simulate(c, 'qp', keep_records=True)) if plant == 'synchronous' else (
        lambda c: simulate_plant(c, 'qp', 'kinematic', keep_records=True))
    default, placed = run(config), run(given)
    assert len(placed.records) == len(default.records) > 90
    for a, b in zip(default.records, placed.records):
        assert b.p == pytest.approx(a.p, abs=1e-9)
        assert b.theta_dot == pytest.approx(a.theta_dot, abs=1e-9)
    assert placed.max_constraint_error_mm == pytest.approx(default.max_constraint_error_mm,
                                                           abs=1e-6)


def test_a_plane_that_misses_c_is_refused_with_the_distance():
    config = load_config(config_path('controller.yaml'), {'duration': 1.0})
    missed = config.with_values(**plane_at_theta0(config, 0.0123))
    with pytest.raises(InvalidParameter) as raised:
        simulate(missed)
    assert str(raised.value) == ('cannot start from initial_joint_positions: C is 12.3 mm from '
                                 'constraint_plane (constraint_tolerance 1 mm)')
    with pytest.raises(InvalidParameter, match='C is 12.3 mm from constraint_plane'):
        simulate_plant(missed, plant='kinematic')
    # within the tolerance it runs
    assert simulate(config.with_values(constraint_tolerance=0.013,
                                       **plane_at_theta0(config, 0.0123))).steps == 100


def test_a_waypoints_run_lasts_the_file_offline_as_live(tmp_path):
    # duration (40 s) is a figure-8's and a hold's; a waypoints run ends at the file's
    # last time, as the live loop is DONE there
    path = tmp_path / 'path.csv'
    path.write_text('t,x,y,z\n0,0,0,0\n0.5,0.01,0,0\n1.5,0.01,0.01,0\n')
    config = load_config(None, {'trajectory': 'waypoints', 'waypoints_file': str(path)})
    assert config.duration == 40.0
    synchronous = simulate(config)
    assert synchronous.steps == 150
    plant = simulate_plant(config, plant='kinematic')
    assert plant.tracking_lost == '' and abs(plant.steps - synchronous.steps) <= 1


def first_motion_period(report) -> int:
    """Return the first recorded period at which the arm has left its start angles."""
    q0 = report.records[0].q
    return next(k for k, r in enumerate(report.records) if np.any(r.q != q0))


@pytest.mark.parametrize('delay_periods', [0, 5])
def test_the_arm_moves_only_once_the_first_command_is_delivered(delay_periods):
    # seen from the angles the arm reached: at once, the first command has moved it by the
    # next period; delivered 5 periods late, the arm stays put 5 periods longer
    config = load_config(config_path('controller.yaml'), {'duration': 0.5})
    T = config.dt_s
    report = simulate_plant(config, 'qp', 'kinematic',
                            PlantTiming(command_latency_s=delay_periods * T), keep_records=True)
    assert first_motion_period(report) == 1 + delay_periods


class RecordingArm(MockArm):
    """A kinematic plant that notes each command as it takes effect."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.executed = []

    def command(self, theta_dot, now_s):
        super().command(theta_dot, now_s)
        self.executed.append((now_s, float(theta_dot[0])))


def test_commands_with_jitter_take_effect_late_and_in_the_order_sent():
    arm = RecordingArm(ArmModel(), np.array(load_config(config_path('controller.yaml'))
                                            .initial_joint_positions))
    timing = PlantTiming(command_latency_s=0.004, command_jitter_s=0.008)
    events = _Events(arm, timing, np.random.default_rng(3))
    for k in range(100):                            # a command every 2 ms, jitter 8 ms
        events.run_until(0.002 * k)
        events.commands.send(np.full(7, 1e-3 * k), 0.002 * k)
    events.run_until(1.0)
    sent = [1e-3 * k for k in range(100)]
    assert [v for _, v in arm.executed] == pytest.approx(sent)     # none overtaken
    delays = np.array([t for t, _ in arm.executed]) - 0.002 * np.arange(100)
    assert delays.min() >= 0.004 - 1e-12 and delays.max() > 0.004 + 0.001
