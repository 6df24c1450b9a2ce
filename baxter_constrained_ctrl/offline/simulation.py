"""
The paper's kinematic simulation: ``theta <- theta + theta_dot T`` over the trajectory.

`simulate` runs one controller on one configuration and returns a `RunReport` with the
figures of FORMULATION.md section 4 (``W_M``, ``W_C``, errors, constraint velocity,
limit violations, fallbacks, step times), those of section 9 computed from the states
reached (`PlantMetrics`) and, if asked, the per-step samples. This is the synchronous
plant: the arm moves exactly by the command, in step with the controller. For an arm
with its own clock, latency and dynamics see `closed_loop.simulate_plant`.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from .plant_metrics import PlantMetrics
from ..controllers.base import Status
from ..errors import InvalidParameter, SingularConfiguration
from ..factory import (build_constrained_arm, build_controller, build_trajectory,
                       constraint_plane, off_plane_refusal, run_duration_s)
from ..model.constrained_jacobian import ConstrainedArm
from ..params import ControllerConfig
from ..report import fallback_switches, LIMIT_TOL, RunReport, step_time_summary, StepRecord
from ..runtime.period import compute_period
from ..runtime.prediction import CommandHistory

__all__ = ['control_steps', 'RunReport', 'simulate', 'StepRecord']


def control_steps(config: ControllerConfig, duration_s: float | None = None) -> int:
    """
    Return the number of control periods of a run, round(duration / T); at least one.

    ``duration_s`` [s] is the trajectory's (`run_duration_s`, read from ``config`` if
    not given): the ``duration`` parameter, or a waypoints file's last time.
    """
    if duration_s is None:
        duration_s = run_duration_s(config)
    steps = int(round(duration_s / config.dt_s))
    if steps < 1:
        what = ('the waypoints file lasts' if config.trajectory == 'waypoints'
                else 'duration =')
        raise InvalidParameter(
            f'{what} {duration_s:g} s is shorter than one control period '
            f'(T = 1 / rate_hz = {config.dt_s:g} s): nothing to simulate; give a duration '
            f'of at least {config.dt_s:g} s')
    return steps


def simulate(config: ControllerConfig, controller_name: str | None = None,
             system: ConstrainedArm | None = None, keep_records: bool = False,
             progress: Callable[[int, int], None] | None = None) -> RunReport:
    """
    Integrate the chosen controller over the configured trajectory from theta(0).

    A theta(0) outside the joint limits is refused (`InvalidInput`). A run whose
    controller halted (a singular pose: the arm stands still from there) says why in
    ``tracking_lost``.
    """
    system = system or build_constrained_arm(config)
    controller = build_controller(config, system, controller_name)
    arm = system.arm
    T = config.dt_s
    q = arm.check_within_limits(config.initial_joint_positions, 'initial_joint_positions').copy()
    start = system.evaluate(q)
    trajectory = build_trajectory(config, start.tool_position_m)
    steps = control_steps(config, trajectory.duration_s)    # the live loop's DONE
    plane = constraint_plane(config, system, start)
    refusal = off_plane_refusal(config, plane, start)
    if refusal:
        raise InvalidParameter(f'cannot start from initial_joint_positions: {refusal}')
    anchor = plane if config.constraint_anchor == 'world' else None
    controller.start(start if anchor is None else system.evaluate(q, True, anchor), trajectory)
    # the arm moves by exactly the command, in step: nothing to predict (lag 0)
    history = CommandHistory.for_config(config)
    plant = PlantMetrics(T, config.qp_speed_limit)
    plant.anchor(plane)
    max_cv = 0.0
    joint_violations = speed_violations = singular = scaled = 0
    step_times = np.empty(steps)
    records: list[StepRecord] = []
    done, lost = 0, ''
    fell_back: list[bool] = []
    for i in range(steps):
        t = i * T
        p_d = trajectory.sample(t).position_m
        started = time.perf_counter()
        try:
            outcome = compute_period(system, controller, history, anchor, q, clock_s=t, t_s=t,
                                     lag_s=0.0, latency_s=0.0)
        except SingularConfiguration as exc:
            lost = f'at t = {t:.2f} s, {exc}; the run stopped after {i} of {steps} periods'
            break
        step_times[i] = time.perf_counter() - started
        evaluation, command = outcome.evaluation, outcome.command
        # the arm moves by exactly the command: actual velocity = command
        plant.add(t, evaluation, command.theta_dot, command.theta_dot, p_d)
        cv = float(np.abs(evaluation.constraint_velocity(command.theta_dot)).max())
        max_cv = max(max_cv, cv)
        speed_violations += int(np.any(np.abs(command.theta_dot)
                                       > arm.speed_limits_rad_s + LIMIT_TOL))
        singular += command.status is Status.SINGULAR
        if command.status is Status.SINGULAR and not lost:
            lost = f'the controller halted at t = {t:.2f} s: {command.detail}'
        scaled += command.status in (Status.SPEED_SCALED, Status.LIMIT_SCALED)
        fell_back.append(command.status is Status.FALLBACK)
        if keep_records:
            records.append(StepRecord(t, q.copy(), command.theta_dot.copy(), p_d.copy(),
                                      evaluation.tool_position_m.copy(), evaluation.w_M,
                                      evaluation.w_C, cv, command.status.value,
                                      step_times[i], command.detail))
        history.record(t, command.theta_dot)
        q = q + command.theta_dot * T
        done = i + 1
        joint_violations += int(np.any((q < arm.lower_limits_rad - LIMIT_TOL)
                                       | (q > arm.upper_limits_rad + LIMIT_TOL)))
        if progress is not None:
            progress(done, steps)
    return RunReport(
        controller=controller.name, alpha=config.alpha, scaling=config.scaling,
        constrained_jacobian=config.constrained_jacobian, dt_s=T, steps=done,
        max_constraint_velocity_mm_s=max_cv * 1e3,
        joint_limit_violations=joint_violations, speed_limit_violations=speed_violations,
        fallbacks=getattr(controller, 'fallbacks', 0), singular_steps=singular,
        fallback_switches=fallback_switches(fell_back),
        scaled_steps=scaled, step_time_ms=step_time_summary(step_times[:done]),
        tracking_lost=lost + (f' ({singular} periods halted)' if singular else ''),
        records=records, **plant.summary())
