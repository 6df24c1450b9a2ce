"""Build the core objects from a `ControllerConfig` (the one place that maps parameters)."""

from __future__ import annotations

import numpy as np

from .controllers.base import Controller, Gains
from .controllers.closed_form import ClosedFormController
from .controllers.limits import JointLimits
from .controllers.qp import QPController, QPSettings
from .errors import InvalidParameter, shown, SingularConfiguration
from .model.chain_constraint import ChainConstraint, ConstraintAnchor, plane_rows
from .model.constrained_jacobian import ConstrainedArm, Evaluation
from .model.kinematics import ArmModel, PointFrame
from .params import ControllerConfig, read_waypoints
from .trajectory import Figure8, Hold, Trajectory, Waypoints


def build_constrained_arm(config: ControllerConfig) -> ConstrainedArm:
    """Build the arm model, tool ``E`` and chain constraint ``C`` the config describes."""
    arm = ArmModel(joint_names=tuple(config.joints))
    constraint = ChainConstraint.create(arm, config.constraint_link, config.constraint_offset,
                                        config.constraint_k, config.constraint_normals)
    tool = PointFrame(config.tool_link, tuple(config.tool_offset))
    return ConstrainedArm(arm, tool, constraint, config.constrained_jacobian,
                          config.wc_damping)


def gains_of(config: ControllerConfig) -> Gains:
    """Return the run-time-changeable gains of ``config``."""
    return Gains(kp=config.kp, alpha=config.alpha, delta_m=config.delta)


def build_controller(config: ControllerConfig, system: ConstrainedArm,
                     name: str | None = None, *, live: bool = False) -> Controller:
    """
    Build the controller named by ``name`` (default ``config.controller``).

    ``live``: for a loop on the wall clock; the QP's solves are then limited to
    ``qp_time_limit`` T each (offline runs are not, so that they are reproducible).
    """
    name = name or config.controller
    limits = JointLimits.of_arm(system.arm, config.max_joint_acceleration)
    if name == 'closed_form':
        return ClosedFormController(
            gains_of(config), config.dt_s, limits.within_box(config.qp_speed_limit),
            singular_sigma_min_m=config.singular_sigma_min, constraint_kp=config.constraint_kp)
    if name == 'qp':
        return QPController(
            gains_of(config), config.dt_s, limits, qp_settings(config, live),
            k=system.constraint.k, m=system.constraint.m,
            singular_sigma_min_m=config.singular_sigma_min, constraint_kp=config.constraint_kp)
    if name == 'sqp':
        from .controllers.sqp import SQPController
        return SQPController(
            gains_of(config), config.dt_s, system, speed_box=config.qp_speed_limit,
            qp_lambda=config.qp_lambda, qp_rho=config.qp_rho, scaling=config.scaling,
            singular_sigma_min_m=config.singular_sigma_min)
    raise InvalidParameter(f'controller must be closed_form, qp or sqp, got {shown(name)}')


def qp_settings(config: ControllerConfig, live: bool = False) -> QPSettings:
    """Return the QP's settings of ``config``; ``live`` limits each solve (``qp_time_limit``)."""
    return QPSettings(
        speed_box=config.qp_speed_limit, qp_lambda=config.qp_lambda, qp_rho=config.qp_rho,
        scaling=config.scaling, max_iter=config.qp_max_iter,
        self_motion_speed=config.self_motion_speed, self_motion_ramp_s=config.self_motion_ramp,
        time_limit_s=config.qp_time_limit * config.dt_s if live else 0.0,
        error_time_constant_s=config.error_time_constant,
        goal_tolerance_m=config.goal_tolerance, rest_speed_m_s=config.rest_speed,
        rest_lookahead_s=config.rest_lookahead,
        fallback_hold_s=config.qp_fallback_hold)


def constraint_plane(config: ControllerConfig, system: ConstrainedArm,
                     start: Evaluation) -> ConstraintAnchor:
    """
    Return the run's plane (line, point) in the base frame, in both anchor modes.

    ``constraint_plane_point`` and ``constraint_plane_normals`` if given, else the plane
    through ``C`` at the start pose ``start`` (section 9).
    """
    if not config.constraint_plane_point:
        return system.anchor_at(start)
    H = system.constraint.H
    return ConstraintAnchor.placed(
        H, config.constraint_plane_point,
        plane_rows(config.constraint_plane_normals, H.shape[0], 'constraint_plane_normals'))


def constraint_anchor(config: ControllerConfig, system: ConstrainedArm,
                      start: Evaluation) -> ConstraintAnchor | None:
    """Return the plane the controller holds ``C`` to (`constraint_plane`; None in body mode)."""
    if config.constraint_anchor != 'world':
        return None
    return constraint_plane(config, system, start)


def off_plane_refusal(config: ControllerConfig, plane: ConstraintAnchor,
                      start: Evaluation) -> str:
    """
    Return why a run may not start at ``start`` on ``plane``, or '' if it may.

    A given plane (``constraint_plane_point``) must pass within ``constraint_tolerance``
    of ``C``; the plane through ``C`` always does.
    """
    if not config.constraint_plane_point:
        return ''
    distance_m = plane.distance_m(start.constraint_position_m)
    if distance_m <= config.constraint_tolerance:
        return ''
    return (f'C is {distance_m * 1e3:.1f} mm from constraint_plane (constraint_tolerance '
            f'{config.constraint_tolerance * 1e3:g} mm)')


def build_trajectory(config: ControllerConfig, p0: np.ndarray) -> Trajectory:
    """
    Build the trajectory of ``config``, relative to the tool position ``p0`` [m].

    A waypoints file is read here: build it once and move it (`Trajectory.moved_to`) to
    each start pose.
    """
    p0 = np.array(p0, dtype=float)
    if config.trajectory == 'figure8':
        return Figure8(p0, tuple(config.figure8_amplitude), config.figure8_period,
                       config.duration)
    if config.trajectory == 'hold':
        return Hold(p0, config.duration)
    if not config.waypoints_file:
        raise InvalidParameter('trajectory is waypoints but waypoints_file is empty')
    table = read_waypoints(config.waypoints_file)
    return Waypoints(p0, table.times_s, table.offsets_m, config.waypoints_interpolation)


def run_duration_s(config: ControllerConfig) -> float:
    """
    Return how long a run of ``config`` tracks its trajectory [s], live and offline alike.

    ``duration`` for figure8 and hold; a waypoints file's last time (the file is read).
    """
    return build_trajectory(config, np.zeros(3)).duration_s


def warm_up(config: ControllerConfig, system: ConstrainedArm) -> None:
    """
    Run every compiled kernel once, with the argument types of a live run.

    Numba compiles (or loads from its cache) each kernel for each set of argument types
    on first use, 0.1 s to 15 s: this moves that before the first control period. It
    evaluates at ``initial_joint_positions`` with and without gradients, and near it with
    a world anchor, and computes commands of each online controller at both.
    """
    q = np.array(config.initial_joint_positions, dtype=float)
    try:
        evaluation = system.evaluate(q)
        system.evaluate(q, False)
        # the world anchor's paths (section 9): off the start pose, g != 0
        anchor = system.anchor_at(evaluation)
        moved = [system.evaluate(q + 1e-3, gradients, anchor) for gradients in (True, False)]
    except SingularConfiguration:
        return
    for name in ('closed_form', 'qp'):
        controller = build_controller(config, system, name)
        controller.start(evaluation, Hold(evaluation.tool_position_m, 1.0))
        controller.compute(evaluation, 0.0)
        controller.compute(moved[0], config.dt_s)     # feedback and the QP's P update
