r"""
The live loop offline: `ControlLoop` against a plant with a clock of its own.

``baxter_ctrl simulate --plant kinematic|dynamic``. The plant (`MockArm`, or MuJoCo's
`DynamicArm`) is stepped at ``1 / step_s`` (1 kHz). It samples its joint states on its own
clock, at ``publish_rate_hz`` from a random phase, and each sample reaches the controller
``latency_s`` (+ up to ``jitter_s``, uniform) later, in order; the controller runs every
``T`` from t = 0 on the latest sample that has arrived, exactly as `controller_node`
does (the same `ControlLoop`: input checks, watchdog, compensation, start on the first
state), and its command reaches the plant ``command_latency_s`` (+ up to
``command_jitter_s``, uniform) later, in order: the arm executes the previous command
until then. (The controller's own ``command_latency`` parameter is its estimate of that
delay, FORMULATION §11; the plant's is set here.) Every random draw comes from one seeded
generator: a run is reproducible.

The report's figures are `PlantMetrics`' from the plant's state at each period (the
states the arm reached), never from the commands.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import time
from typing import Callable

import numpy as np

from .plant_metrics import PlantMetrics
from ..errors import InvalidParameter, shown
from ..interface import PLANTS
from ..params import ControllerConfig
from ..report import (fallback_switches, LIMIT_TOL, RunReport, step_time_summary,
                      StepRecord)
from ..runtime.control_loop import ControlLoop, DONE, TRACKING
from ..runtime.delivery import Delivery
from ..runtime.plants import build_plant


@dataclass(frozen=True)
class PlantTiming:
    """How the plant's joint states and the commands travel (s, Hz)."""

    publish_rate_hz: float = 100.0
    latency_s: float = 0.002
    jitter_s: float = 0.0
    command_latency_s: float = 0.0
    command_jitter_s: float = 0.0
    step_s: float = 0.001
    seed: int = 0

    def __post_init__(self) -> None:
        checks = {'publish_rate_hz': self.publish_rate_hz > 0, 'latency_s': self.latency_s >= 0,
                  'jitter_s': self.jitter_s >= 0,
                  'command_latency_s': self.command_latency_s >= 0,
                  'command_jitter_s': self.command_jitter_s >= 0,
                  'step_s': 0 < self.step_s <= 0.01}
        for name, ok in checks.items():
            value = getattr(self, name)
            if not (ok and math.isfinite(value)):
                raise InvalidParameter(f'plant timing {name} out of range, got {shown(value)}')


class _Events:
    """Time-ordered deliveries: joint-state samples to the controller, commands to the plant."""

    def __init__(self, plant, timing: PlantTiming, rng: np.random.Generator) -> None:
        self.plant, self.timing = plant, timing
        self.sample_period_s = 1.0 / timing.publish_rate_hz
        self.next_sample_s = rng.uniform(0.0, self.sample_period_s)
        self.states = Delivery(timing.latency_s, timing.jitter_s, rng)   # (stamp_s, q)
        self.commands = Delivery(timing.command_latency_s, timing.command_jitter_s, rng)

    def run_until(self, t_s: float) -> None:
        """Advance the plant to ``t_s``, applying commands and taking samples on the way."""
        step = self.timing.step_s
        while True:
            next_command = self.commands.next_arrival_s
            when = min(self.next_sample_s, next_command)
            if when > t_s:
                break
            self.plant.advance(when, step)
            if next_command <= self.next_sample_s:
                self.plant.command(self.commands.pop()[1], when)
                continue
            self.states.send((when, self.plant.q.copy()), when)
            self.next_sample_s += self.sample_period_s
        self.plant.advance(t_s, step)


def simulate_plant(config: ControllerConfig, controller_name: str | None = None,
                   plant: str = 'kinematic', timing: PlantTiming = PlantTiming(),
                   keep_records: bool = False,
                   progress: Callable[[int, int], None] | None = None,
                   script: Callable[[ControlLoop, float], bool] | None = None) -> RunReport:
    """
    Run the live loop on ``config`` against ``plant`` from theta(0); return the report.

    A theta(0) outside the joint limits is refused (`InvalidInput`). A run that the loop
    halted and did not finish says why in ``tracking_lost`` (the first halt's faults).
    ``script(loop, t)``, if given, runs before every period (goals, streamed inputs, as
    the node's callbacks would) and ends the run by returning False; ``duration`` then
    bounds it.
    """
    if plant not in PLANTS:
        raise InvalidParameter(f'plant must be one of {", ".join(PLANTS)}, got {shown(plant)}')
    config = config.with_values(controller=controller_name or config.controller,
                                autostart=True)
    loop = ControlLoop(config)
    arm = loop.system.arm
    q0 = arm.check_within_limits(config.initial_joint_positions, 'initial_joint_positions')
    arm_plant = build_plant(plant, arm, np.array(q0))
    rng = np.random.default_rng(timing.seed)
    events = _Events(arm_plant, timing, rng)
    T = config.dt_s
    metrics = PlantMetrics(T, config.qp_speed_limit)
    planned = int(math.ceil(loop.duration_s / T))          # the trajectory's, as live
    limit_periods = planned + int(math.ceil(1.0 / T)) + 10   # start-up margin
    step_times, records = [], []
    joint_violations = speed_violations = 0
    first_halt = ''                     # the faults of the first halt after tracking began
    fell_back: list[bool] = []          # per tracked period: its command a QP fallback
    for k in range(limit_periods):
        t = k * T
        events.run_until(t)
        for arrival, (stamp, q) in events.states.arrived(t):
            loop.on_joint_state(loop.joints, q, int(round(stamp * 1e9)), arrival, stamp)
        if script is not None and not script(loop, t):
            break
        started = time.perf_counter()
        fallbacks_before = loop.fallbacks
        output = loop.step(t)
        if loop.supervisor.mode == DONE:       # the built-in path's end (a task holds on)
            break
        theta_dot = output.theta_dot
        if step_times and output.mode != TRACKING and output.faults and not first_halt:
            first_halt = f'halted at t = {t:.2f} s: ' + '; '.join(
                f'{f.name}: {f.message}' for f in output.faults)
        if output.metrics:
            step_times.append(time.perf_counter() - started)
            fell_back.append(loop.fallbacks > fallbacks_before)
            t_traj = loop.task_time_s(t)
            actual = loop.system.evaluate(arm_plant.q, False, loop.anchor)
            if metrics.samples == 0:
                metrics.anchor(loop.start_anchor)
            p_d = loop.trajectory.sample(t_traj).position_m
            metrics.add(t_traj, actual, arm_plant.velocity, theta_dot, p_d)
            speed_violations += int(np.any(np.abs(theta_dot)
                                           > arm.speed_limits_rad_s + LIMIT_TOL))
            joint_violations += int(np.any((arm_plant.q < arm.lower_limits_rad - LIMIT_TOL)
                                           | (arm_plant.q > arm.upper_limits_rad + LIMIT_TOL)))
            if keep_records:
                records.append(StepRecord(
                    t_traj, arm_plant.q.copy(), theta_dot.copy(), p_d.copy(),
                    actual.tool_position_m.copy(), actual.w_M, actual.w_C,
                    float(np.abs(actual.constraint_velocity(arm_plant.velocity)).max()),
                    ','.join(f.name for f in output.faults) or 'solved', step_times[-1]))
        events.commands.send(theta_dot.copy(), t)
        if progress is not None:
            progress(min(k + 1, planned), planned)
    if not step_times:
        why = ''.join(f'; {f.name}: {f.message}' for f in output.faults)
        raise InvalidParameter(f'the controller never tracked against the {plant} plant '
                               f'(last mode {loop.mode}{why}); check the configuration')
    summary = metrics.summary()
    ended = loop.mode == DONE or script is not None
    lost = '' if ended else (first_halt or f'the run did not reach its end (mode {loop.mode})')
    return RunReport(
        controller=loop.controller_name, alpha=config.alpha, scaling=config.scaling,
        constrained_jacobian=config.constrained_jacobian, dt_s=T, steps=metrics.samples,
        max_constraint_velocity_mm_s=summary['max_actual_constraint_velocity_mm_s'],
        joint_limit_violations=joint_violations, speed_limit_violations=speed_violations,
        fallbacks=loop.fallbacks, fallback_switches=fallback_switches(fell_back),
        singular_steps=0, scaled_steps=0,
        step_time_ms=step_time_summary(np.array(step_times)), plant=plant,
        tracking_lost=lost, records=records, **summary)
