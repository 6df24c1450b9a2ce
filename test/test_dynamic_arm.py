"""The dynamic stand-in: URDF inertias, MuJoCo against Pinocchio, servo, limits, hold, clock."""

import importlib.metadata
import time
import xml.etree.ElementTree as ElementTree

from baxter_constrained_ctrl.errors import InvalidInput
from baxter_constrained_ctrl.model.kinematics import ARM_LINKS, ArmModel
from baxter_constrained_ctrl.resources import urdf_path
from baxter_constrained_ctrl.runtime.dynamic_arm import DynamicArm
from baxter_constrained_ctrl.runtime.mock_arm import MockArm
from helpers import random_configurations, THETA0
import mujoco
import numpy as np
import pinocchio as pin
import pytest

STEP = 1e-3
COMMAND_PERIOD_STEPS = 10
MOVING_LINKS = ARM_LINKS[1:]          # right_upper_shoulder ... right_hand
CANONICAL_NAME = {'right_hand': 'right_hand_link'}   # example-robot-data's name for it
EFFORT_LIMITS = [50.0, 50.0, 50.0, 50.0, 15.0, 15.0, 15.0]   # FORMULATION.md section 12
# 63 % rise times at THETA0 stated in dynamic_arm's docstring [s], s0..w2
DOCUMENTED_TIME_CONSTANT_S = [0.0308, 0.0310, 0.0314, 0.0310, 0.0308, 0.0308, 0.0308]


@pytest.fixture(scope='module')
def arm():
    return ArmModel()


def canonical_urdf():
    files = [f for f in importlib.metadata.files('example-robot-data')
             if str(f).endswith('baxter_description/urdf/baxter.urdf')]
    assert files, 'example-robot-data does not ship baxter_description'
    return files[0].locate()


def inertials(path):
    """``{link: (mass, xyz, rpy, [ixx, ixy, ixz, iyy, iyz, izz])}`` of a URDF's links."""
    out = {}
    for link in ElementTree.parse(path).getroot().iter('link'):
        inertial = link.find('inertial')
        if inertial is None:
            continue
        origin = inertial.find('origin')
        tensor = inertial.find('inertia')
        out[link.get('name')] = (
            float(inertial.find('mass').get('value')),
            [float(x) for x in origin.get('xyz').split()],
            [float(x) for x in origin.get('rpy').split()],
            [float(tensor.get(k)) for k in ('ixx', 'ixy', 'ixz', 'iyy', 'iyz', 'izz')])
    return out


def run(plant, commands, seconds, start_s=0.0):
    """Drive ``plant`` for ``seconds``: ``commands(t)`` every 10 ms (None: no command)."""
    plant.advance(start_s, STEP)
    log = []
    for k in range(int(round(seconds / STEP))):
        now = start_s + k * STEP
        if k % COMMAND_PERIOD_STEPS == 0:
            theta_dot = commands(now)
            if theta_dot is not None:
                plant.command(theta_dot, now)
        plant.advance(now + STEP, STEP)
        log.append((plant.q.copy(), plant.velocity.copy(), plant.effort.copy()))
    return [np.array(x) for x in zip(*log)]


# --- part 1: the URDF's inertias and MuJoCo's reading of it ---------------------------------

def test_every_moving_link_has_baxters_mass_com_and_inertia():
    ours = inertials(urdf_path())
    canonical = inertials(canonical_urdf())
    assert set(ours) == set(MOVING_LINKS)
    for link in MOVING_LINKS:
        mass, xyz, rpy, tensor = ours[link]
        c_mass, c_xyz, c_rpy, c_tensor = canonical[CANONICAL_NAME.get(link, link)]
        assert mass == c_mass, link
        np.testing.assert_array_equal(xyz, c_xyz, err_msg=link)
        np.testing.assert_array_equal(rpy, c_rpy, err_msg=link)
        np.testing.assert_array_equal(tensor, c_tensor, err_msg=link)
    assert sum(ours[link][0] for link in MOVING_LINKS) == pytest.approx(19.71082)


def test_pinocchio_reads_the_same_inertias(arm):
    canonical = inertials(canonical_urdf())
    for joint_id in range(1, arm.model.njoints):
        body = arm.model.inertias[joint_id]
        child = [f for f in arm.model.frames
                 if f.type == pin.FrameType.BODY and f.parentJoint == joint_id]
        expected = pin.Inertia.Zero()
        for frame in child:
            mass, xyz, _, (ixx, ixy, ixz, iyy, iyz, izz) = canonical[
                CANONICAL_NAME.get(frame.name, frame.name)]
            tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
            expected += frame.placement.act(pin.Inertia(mass, np.array(xyz), tensor))
        np.testing.assert_allclose(body.toDynamicParameters(),
                                   expected.toDynamicParameters(), atol=1e-12)


def test_mujoco_model_has_the_urdf_joints_limits_and_options(arm):
    model = DynamicArm(arm, THETA0).mj_model
    assert [model.joint(i).name for i in range(model.njnt)] == list(arm.joint_names)
    np.testing.assert_array_equal(model.jnt_range[:, 0], arm.lower_limits_rad)
    np.testing.assert_array_equal(model.jnt_range[:, 1], arm.upper_limits_rad)
    assert np.all(model.jnt_limited)
    np.testing.assert_array_equal(model.jnt_actfrcrange[:, 1], EFFORT_LIMITS)
    assert model.opt.timestep == STEP
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    np.testing.assert_array_equal(model.opt.gravity, [0.0, 0.0, -9.81])
    assert model.ngeom == 0                       # no visuals, no collisions


def test_mujoco_kinematics_match_arm_model(arm):
    model = DynamicArm(arm, THETA0).mj_model
    data = mujoco.MjData(model)
    worst_m = worst_rot = 0.0
    for q in random_configurations(arm, 50, seed=11):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        state = arm.compute(q)
        for link in ARM_LINKS:
            body = model.body(link).id
            worst_m = max(worst_m, np.abs(data.xpos[body] - state.position(link)).max())
            worst_rot = max(worst_rot, np.abs(data.xmat[body].reshape(3, 3)
                                              - state.rotation(link)).max())
    assert worst_m < 1e-4
    assert worst_rot < 1e-9


def test_mujoco_inertia_and_gravity_match_pinocchio(arm):
    plant = DynamicArm(arm, THETA0)
    model = plant.mj_model
    data = mujoco.MjData(model)
    pin_data = arm.model.createData()
    inertia = np.zeros((arm.n, arm.n))
    for q in random_configurations(arm, 50, seed=12):
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, inertia)
        expected = pin.crba(arm.model, pin_data, q)
        expected = np.triu(expected) + np.triu(expected, 1).T + np.diag(plant.armature)
        np.testing.assert_allclose(inertia, expected, atol=1e-10)
        np.testing.assert_allclose(data.qfrc_gravcomp,
                                   pin.computeGeneralizedGravity(arm.model, pin_data, q),
                                   atol=1e-10)


# --- part 2: behaviour of the plant ----------------------------------------------------------

def test_same_public_interface_as_mock_arm(arm):
    mock, plant = MockArm(arm, THETA0), DynamicArm(arm, THETA0)
    for name in ('q', 'velocity', 'effort', 'command_timeout_s', 'clock_s', 'clamped_speed',
                 'timeouts', 'angle_clamps', 'command', 'advance', 'integrate'):
        assert hasattr(mock, name) and hasattr(plant, name), name
    np.testing.assert_array_equal(mock.effort, np.zeros(7))
    for a in (mock, plant):
        assert a.q.shape == a.velocity.shape == a.effort.shape == (7,)
        assert a.clock_s is None


@pytest.mark.parametrize('bad', [[np.nan] + [0.0] * 6, [0.0] * 6, [0.0] * 6 + [np.inf]])
def test_command_refuses_non_finite_or_wrong_shape(arm, bad):
    plant = DynamicArm(arm, THETA0)
    with pytest.raises(InvalidInput, match='velocity command must be 7 finite numbers'):
        plant.command(bad, 0.0)


def test_step_other_than_the_timestep_is_refused(arm):
    plant = DynamicArm(arm, THETA0)
    with pytest.raises(InvalidInput, match=r'step must be the plant timestep 0.001 s, got 0.002'):
        plant.advance(0.0, 0.002)


@pytest.mark.parametrize('joint', range(7))
def test_velocity_step_response_is_first_order_with_the_documented_time_constant(arm, joint):
    command = np.zeros(7)
    command[joint] = 0.2
    plant = DynamicArm(arm, THETA0)
    _, velocity, _ = run(plant, lambda t: command, 0.6)
    response = velocity[:, joint] / 0.2
    t = (np.arange(response.size) + 1) * STEP
    rise_s = t[np.argmax(response >= 1.0 - np.exp(-1.0))]
    assert rise_s == pytest.approx(DOCUMENTED_TIME_CONSTANT_S[joint], rel=0.25)
    assert response[-1] == pytest.approx(1.0, abs=0.02)
    assert plant.angle_clamps == plant.timeouts == plant.clamped_speed == 0


@pytest.mark.parametrize('towards', ['upper', 'lower'])
def test_speed_limit_into_joint_limits_keeps_effort_and_angles_within_limits(arm, towards):
    sign = 1.0 if towards == 'upper' else -1.0
    command = sign * 1.5 * arm.speed_limits_rad_s       # beyond the speed limit: clamped
    plant = DynamicArm(arm, THETA0)
    q, velocity, effort = run(plant, lambda t: command, 3.5)
    assert np.all(np.abs(effort) <= np.array(EFFORT_LIMITS))
    assert np.all((q >= arm.lower_limits_rad) & (q <= arm.upper_limits_rad))
    limit = arm.upper_limits_rad if towards == 'upper' else arm.lower_limits_rad
    np.testing.assert_allclose(q[-1], limit, atol=0.01)   # every joint ended at its limit
    assert plant.clamped_speed == 350
    assert plant.angle_clamps > 0


def test_effort_at_rest_is_the_gravity_torque(arm):
    data = arm.model.createData()
    poses = [THETA0] + list(random_configurations(arm, 40, seed=13, margin=0.1))
    checked = 0
    for q0 in poses:
        gravity = pin.computeGeneralizedGravity(arm.model, data, q0)
        if np.any(np.abs(gravity) > 0.8 * np.array(EFFORT_LIMITS)):
            continue                   # Baxter cannot hold every pose (s1 beyond 50 N m)
        plant = DynamicArm(arm, q0)
        run(plant, lambda t: None, 0.3)
        np.testing.assert_allclose(plant.q, q0, atol=1e-12)
        np.testing.assert_allclose(plant.effort, gravity, atol=1e-9)
        checked += 1
    assert checked >= 20


def test_after_the_timeout_the_arm_holds_where_it_was(arm):
    plant = DynamicArm(arm, THETA0, command_timeout_s=0.2)
    move = np.array([0.3, -0.3, 0.3, 0.3, -0.3, 0.3, 0.3])
    q, velocity, effort = run(plant, lambda t: move if t < 0.5 else None, 2.5)
    # the last command came at 0.49 s; the arm holds from the first step after 0.69 s
    assert plant.timeouts == 1
    assert np.abs(q[-1] - q[int(round(1.5 / STEP))]).max() < 1e-4     # 1 s of drift
    window = q[int(round(0.685 / STEP)):int(round(0.695 / STEP))]
    assert np.abs(window - q[-1]).max(axis=1).min() < 1e-6   # back at the timeout angles
    np.testing.assert_allclose(velocity[-1], 0.0, atol=1e-6)
    gravity = pin.computeGeneralizedGravity(arm.model, arm.model.createData(), q[-1])
    np.testing.assert_allclose(effort[-1], gravity, atol=1e-4)


def test_same_inputs_give_bit_identical_outputs(arm):
    def commands(t):
        return 0.5 * np.sin(2.0 * np.pi * t / 4.0 + np.arange(7))

    first = run(DynamicArm(arm, THETA0), commands, 2.0)
    second = run(DynamicArm(arm, THETA0), commands, 2.0)
    for a, b in zip(first, second):
        np.testing.assert_array_equal(a, b)


def test_the_clock_runs_without_commands_and_a_command_only_changes_the_input(arm):
    one_call, many_calls = DynamicArm(arm, THETA0), DynamicArm(arm, THETA0)
    for plant in (one_call, many_calls):
        plant.advance(10.0, STEP)                          # starts the clock
        q_before, clock_before = plant.q.copy(), plant.clock_s
        plant.command(np.full(7, 0.2), 10.0)
        np.testing.assert_array_equal(plant.q, q_before)  # a command integrates nothing
        assert plant.clock_s == clock_before
    one_call.advance(10.1005, STEP)                        # 100 whole steps, 0.5 left over
    for k in range(1, 101):
        many_calls.advance(10.0 + k * STEP, STEP)
    assert one_call.clock_s == pytest.approx(10.1)
    np.testing.assert_array_equal(one_call.q, many_calls.q)
    np.testing.assert_array_equal(one_call.velocity, many_calls.velocity)
    assert np.abs(one_call.q - THETA0).max() > 0.01       # it moved with no new command
    assert np.abs(one_call.velocity).max() > 0.1
    one_call.advance(10.1012, STEP)                        # the leftover and one more step
    assert one_call.clock_s == pytest.approx(10.101)


def test_a_40_s_run_takes_under_5_s_of_cpu(arm):
    plant = DynamicArm(arm, THETA0)
    plant.advance(0.0, STEP)
    start = time.process_time()
    for k in range(40_000):
        now = k * STEP
        if k % COMMAND_PERIOD_STEPS == 0:
            plant.command(0.3 * np.sin(2.0 * np.pi * now / 40.0 + np.arange(7)), now)
        plant.advance(now + STEP, STEP)
    cpu_s = time.process_time() - start
    print(f'40 s run: {cpu_s:.2f} s of CPU')
    assert cpu_s < 5.0
