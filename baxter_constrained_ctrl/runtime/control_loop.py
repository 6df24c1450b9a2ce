"""
The controller node's logic without ROS: the input gate, the supervisor, one period.

`ControlLoop` receives joint states (names, positions, velocities, stamp), is started and
stopped, and at every period returns a `LoopOutput`: the 7 joint velocities to publish
(zeros unless tracking with good, fresh input), the mode, the active faults by name, and
the metrics. Which joint state a period may use is the `InputGate`'s; the mode and the
faults that hold it the `Supervisor`'s; the command `compute_period`'s, as in replay and
the offline simulation. The ROS node only converts messages to these calls and back.
"""

from __future__ import annotations

from dataclasses import dataclass
import time
from typing import NamedTuple, Sequence

import numpy as np

from .faults import command_faults, ERROR_FAULTS, Fault, FaultName, Mode, NEAR_LIMIT_RAD
from .input_gate import ANGLE_INPUT_TOL_RAD, InputGate
from .metrics import period_metrics
from .period import acting_latency_s, compute_period, prediction_lag_s
from .prediction import CommandHistory
from .supervisor import Supervisor
from .tasks import Source, Tasks
from ..controllers.base import Controller, singular_halt, Status
from ..errors import BaxterCtrlError, SingularConfiguration
from ..factory import (build_constrained_arm, build_controller, build_trajectory,
                       constraint_plane, gains_of, off_plane_refusal, warm_up)
from ..model.chain_constraint import ConstraintAnchor
from ..params import ControllerConfig
from ..task import (check_goal_form, check_goal_speed, GoalCode, GoalResult, GoalStatistics,
                    TaskPath, ToolPathGoal)
from ..trajectory import Hold, Sample, Trajectory

IDLE, TRACKING, PAUSED, DONE = Mode.IDLE, Mode.TRACKING, Mode.PAUSED, Mode.DONE


class LoopOutput(NamedTuple):
    """What one period produces (SI units)."""

    theta_dot: np.ndarray              # (7,) [rad/s], in the `joints` order
    mode: str                          # idle | tracking | done
    faults: tuple[Fault, ...]
    metrics: dict[str, float]          # empty unless tracking
    desired_position_m: np.ndarray | None
    tool_position_m: np.ndarray | None
    input_age_s: float                 # age of the joint state used [s] (inf if none)
    input_stamp_ns: int                # header stamp of the joint state used [ns] (-1 if none)
    constraint_position_m: np.ndarray | None = None   # (3,) C at the measured pose, in B


@dataclass(frozen=True)
class Run:
    """Where a run started: its time, pose, trajectory and constraint (plane, line, point)."""

    start_s: float                     # on the loop's clock [s]
    start_q: np.ndarray                # [rad]
    start_stamp_ns: int
    trajectory: TaskPath               # the run's pieces (`Tasks` switches them)
    anchor: ConstraintAnchor | None    # what the controller holds (None: body mode)
    start_anchor: ConstraintAnchor     # the run's plane (`constraint_plane`), in both modes


class ControlLoop:
    """One controller, one trajectory, the latest valid joint state, and the watchdog."""

    def __init__(self, config: ControllerConfig, live: bool = False, warm: bool = True) -> None:
        """
        Check ``config`` and build the loop; ``warm``: run the compiled kernels once now.

        ``live``: on the wall clock, with time-limited solves (``qp_time_limit``). Without
        ``warm`` the caller calls `warm_up` before the first period.
        """
        self.config = config
        self.live = live
        self.fallbacks = 0
        self.system = build_constrained_arm(config)
        self.joints = tuple(config.joints)
        self._controller = build_controller(config, self.system, live=live)
        if self._controller.name == 'sqp':
            raise BaxterCtrlError('controller sqp is an offline reference; use closed_form or qp')
        # the path is built (a waypoints file read) once, here: a file that cannot give one
        # is refused now, and a start, in a period, only moves it to the tool
        self._path = build_trajectory(config, np.zeros(3))
        if warm:
            self.warm_up()
        self.gate = InputGate(self.joints, self.system.arm, config.joint_state_timeout,
                              config.max_clock_offset)
        self.supervisor = Supervisor(config.autostart, config.resume_timeout)
        self._history = CommandHistory.for_config(config)   # what the arm executes (11)
        self._run: Run | None = None
        self.tasks = Tasks()

    def warm_up(self) -> None:
        """Run every compiled kernel once: loaded from the cache, or compiled (`warm_up`)."""
        warm_up(self.config, self.system)

    # --- input -------------------------------------------------------------------------
    def on_joint_state(self, names: Sequence[str], positions: Sequence[float],
                       stamp_ns: int, now_s: float,
                       measured_s: float | None = None) -> Fault | None:
        """Check and keep a joint state (`InputGate.on_joint_state`); the fault if refused."""
        return self.gate.on_joint_state(names, positions, stamp_ns, now_s, measured_s)

    # --- commands from the services / parameters ----------------------------------------
    def start(self, now_s: float) -> str:
        """
        Begin the built-in trajectory from the latest valid pose; return why not, or ''.

        While a goal or the servo stream is followed, the desired point first comes to
        rest (``stop_time``) and the trajectory begins there (the goal ends ABORTED);
        while the trajectory itself runs or the run is paused, refused with the reason.
        """
        mode = self.supervisor.mode
        if mode == PAUSED:
            return 'cannot start: the run is paused (it resumes by itself, or call ~/stop)'
        if mode == TRACKING and self.tasks.source is Source.PATH:
            return ('cannot start: the built-in trajectory is running; call ~/stop first '
                    '(a start never restarts a path silently)')
        if mode == TRACKING:
            self.tasks.preempt_with_path(self.task_time_s(now_s), self.config,
                                         self._path.moved_to)
            return ''
        return self._begin(now_s, Source.PATH)

    def _begin(self, now_s: float, source: Source) -> str:
        """Begin a run from the latest valid pose (the built-in path, or a hold); why not."""
        latest = self.gate.latest
        if latest is None or self.gate.is_stale(now_s):
            return 'no fresh valid joint state to start from'
        refusal = self.supervisor.start_refusal()
        if refusal:
            return refusal
        try:
            evaluation = self.system.evaluate(latest.q, self._controller.needs_gradients)
        except SingularConfiguration as exc:
            return f'cannot start: {exc}'
        halt = singular_halt(evaluation, self.config.singular_sigma_min)
        if halt is not None:               # the controller could only halt from here
            return f'cannot start: {halt.detail}'
        # the plane (line, point) of the run: given, or through C here; held in B with
        # constraint_anchor world
        plane = constraint_plane(self.config, self.system, evaluation)
        refusal = off_plane_refusal(self.config, plane, evaluation)
        if refusal:
            return f'cannot start: {refusal}'
        tool = evaluation.tool_position_m
        trajectory = (TaskPath(self._path.moved_to(tool)) if source is Source.PATH
                      else TaskPath(Hold(tool, 0.0), ends_run=False))
        self._run = Run(now_s, latest.q, latest.stamp_ns, trajectory,
                        plane if self.config.constraint_anchor == 'world' else None, plane)
        self._controller.start(evaluation, trajectory)
        self.supervisor.started()          # the history stays: a command may still act
        self.tasks.begin_run(trajectory, source)
        return ''

    # --- tasks given at run time (goals, the servo stream) -----------------------------
    def follow(self, goal_id, goal: ToolPathGoal, now_s: float) -> GoalResult | None:
        """
        Begin ``goal`` now from the desired point; its result if it cannot run.

        Refused as ``ROBOT_NOT_READY`` (no fresh state, robot not enabled, a fault, the run
        paused) or ``INVALID_GOAL`` (`goal_refusal`), with the reason; nothing moves then.
        """
        def refused(code: GoalCode, why: str) -> GoalResult:
            return GoalResult(goal_id, code, why, GoalStatistics())
        refusal = self.goal_refusal(goal, now_s)
        if refusal is not None:
            return refused(*refusal)
        if self.supervisor.mode != TRACKING:
            why = self._begin(now_s, Source.HOLD)
            if why:
                return refused(GoalCode.ROBOT_NOT_READY, why)
        self.tasks.follow(goal_id, goal, self.task_time_s(now_s), self.config)
        return None

    def goal_refusal(self, goal: ToolPathGoal, now_s: float) -> tuple[GoalCode, str] | None:
        """
        Return why ``goal`` may not begin now (code, reason), or None (no side effect).

        A malformed goal is invalid whatever the robot's state; then the robot must be
        ready; then the path from the desired point now must respect ``max_tool_speed``.
        """
        why = check_goal_form(goal)
        if why:
            return GoalCode.INVALID_GOAL, why
        why = self._task_refusal(now_s)
        if why:
            return GoalCode.ROBOT_NOT_READY, why
        try:
            state = self._desired_state(now_s)
        except SingularConfiguration as exc:
            return GoalCode.ROBOT_NOT_READY, f'cannot start: {exc}'
        why = check_goal_speed(goal, state, self.config.max_tool_speed)
        return (GoalCode.INVALID_GOAL, why) if why else None

    def cancel(self, goal_id, now_s: float) -> bool:
        """Bring ``goal_id`` to rest along its path (`stop_time`); False if it is not running."""
        return self.tasks.cancel(goal_id, self.task_time_s(now_s), self.config)

    def start_servo(self, now_s: float) -> str:
        """Follow the streamed inputs from now (a goal ends ABORTED); return why not, or ''."""
        why = self._task_refusal(now_s)
        if why:
            return why
        if self.supervisor.mode != TRACKING:
            return self._begin(now_s, Source.SERVO)
        self.tasks.start_servo(self.task_time_s(now_s), self.config)
        return ''

    def servo_input(self, now_s: float, target_m: np.ndarray | None = None,
                    velocity_m_s: np.ndarray | None = None) -> str:
        """
        Follow a streamed tool target [m] or velocity [m/s] (base frame); why it is ignored.

        Outside servoing it starts servoing only with ``servo_autostart``.
        """
        if self.supervisor.mode != TRACKING or self.tasks.source is not Source.SERVO:
            if not self.config.servo_autostart:
                return 'servoing is off: call ~/start_servo first (or set servo_autostart)'
            why = self.start_servo(now_s)
            if why:
                return why
        self.tasks.servo(self.task_time_s(now_s), now_s, self.config, target_m=target_m,
                         velocity_m_s=velocity_m_s)
        return ''

    def _task_refusal(self, now_s: float) -> str:
        """Return why no task may begin now, or ''."""
        latest = self.gate.latest
        if latest is None or self.gate.is_stale(now_s):
            return 'no fresh valid joint state'
        if self.gate.fault is not None:
            return f'the joint states are refused: {self.gate.fault.message}'
        if self.supervisor.mode == PAUSED:
            return 'the run is paused (a halt that has not cleared yet)'
        return self.supervisor.start_refusal()

    def _desired_state(self, now_s: float) -> Sample:
        """Return the desired point now: on the run's path, or the tool at rest when idle."""
        if self.supervisor.mode == TRACKING:
            return self._run.trajectory.sample(self.task_time_s(now_s))
        tool = self.system.evaluate(self.gate.latest.q, False).tool_position_m
        return Sample(tool, np.zeros(3))

    def stop(self) -> None:
        """Zero velocity, idle, until `start` (autostart does not restart a stopped loop)."""
        self.supervisor.stop()
        self.tasks.halted('stopped by ~/stop')

    def set_robot_ready(self, ready: bool, reason: str = '') -> None:
        """
        Say whether the robot may be commanded (its enable state); ``reason`` why not.

        While not ready every period halts with fault ``robot_disabled``; tracking stops
        (idle), and resumes only by `start` (or autostart, before the first run).
        """
        self.supervisor.set_robot_ready(ready, reason)

    def set_other_commanders(self, nodes: Sequence[str]) -> None:
        """
        Name the nodes publishing on this loop's command topic when it is not alone.

        Two controllers on one arm fight each other: while any other is there every
        period halts with fault ``other_commander``, and tracking resumes only by `start`.
        """
        self.supervisor.set_other_commanders(nodes)

    def set_joint_state_publishers(self, publishers: Sequence[tuple[str, bytes]]) -> None:
        """
        Name the publishers of the joint-state topic: ``(node name, endpoint id)`` each.

        More than one pauses the run with fault ``multiple_joint_state_publishers`` until
        one remains; another sender than the run's halts it until `start`.
        """
        self.supervisor.set_joint_state_publishers(publishers)

    def update(self, **changes) -> None:
        """
        Apply validated run-time changes from the next period.

        ``alpha``, ``kp``, ``delta`` and ``controller`` act at once (a new controller
        continues the run); ``constraint_anchor`` at the next `start`.
        """
        self.config = self.config.with_values(**changes)
        if 'controller' in changes and changes['controller'] != self._controller.name:
            self._controller = build_controller(self.config, self.system, live=self.live)
            latest = self.gate.latest
            if self.supervisor.mode == TRACKING and latest is not None:
                evaluation = self.system.evaluate(latest.q, self._controller.needs_gradients,
                                                  self.anchor)
                self._controller.start(evaluation, self._run.trajectory)
        self._controller.gains = gains_of(self.config)

    # --- what it is doing ---------------------------------------------------------------
    @property
    def mode(self) -> Mode:
        """Return what the loop is doing (idle, tracking, paused, done: holding or ended)."""
        mode = self.supervisor.mode
        return DONE if mode == TRACKING and self.tasks.source is Source.HOLD else mode

    @property
    def controller(self) -> Controller:
        """Return the controller in use."""
        return self._controller

    @property
    def controller_name(self) -> str:
        """Return the name of the controller in use."""
        return self._controller.name

    @property
    def trajectory(self) -> Trajectory | None:
        """Return the trajectory being tracked (None before the first start)."""
        return None if self._run is None else self._run.trajectory

    @property
    def start_pose_rad(self) -> np.ndarray | None:
        """Return the joint angles [rad] tracking last started from (None before)."""
        return None if self._run is None else self._run.start_q

    @property
    def anchor(self) -> ConstraintAnchor | None:
        """Return the world anchor the controller holds the constraint to (None: body)."""
        return None if self._run is None else self._run.anchor

    @property
    def start_anchor(self) -> ConstraintAnchor | None:
        """Return the run's plane (line, point), in both modes (None before)."""
        return None if self._run is None else self._run.start_anchor

    @property
    def duration_s(self) -> float:
        """Return how long a run tracks its path [s]: the trajectory's ``duration_s``."""
        return self._path.duration_s

    @property
    def start_time_s(self) -> float:
        """Return the time [s] (the caller's clock) at which tracking last started."""
        return 0.0 if self._run is None else self._run.start_s

    def task_time_s(self, now_s: float) -> float:
        """Return the run's time on its path at ``now_s`` [s]: the clock stops while paused."""
        supervisor = self.supervisor
        if supervisor.paused_s is not None:
            now_s = supervisor.paused_s
        return now_s - self.start_time_s - supervisor.paused_total_s

    # --- one period ----------------------------------------------------------------------
    def step(self, now_s: float) -> LoopOutput:
        """Compute this period's command (zeros unless tracking on fresh, valid input)."""
        started = time.perf_counter()
        latest = self.gate.latest
        age = self.gate.age_s(now_s)
        stamp = -1 if latest is None else latest.stamp_ns
        faults = self.supervisor.review(self.gate.fault, self.gate.stale_fault(now_s), now_s)
        if self.supervisor.may_autostart(faults):
            # the one automatic start, of the first run; its failure is a fault like any
            # other
            why = self.start(now_s)
            if why:
                faults.append(Fault(FaultName.START_FAILED, why))
        if self.supervisor.mode == PAUSED and not faults:
            self._resume(now_s)
        if self.supervisor.mode == IDLE and self.tasks.source is not None:
            self.tasks.halted(faults[0].message if faults else 'halted')
        if self.supervisor.mode != TRACKING or faults:
            return self._halt(faults, age, stamp, now_s)
        run = self._run
        t = self.task_time_s(now_s)
        if t > run.trajectory.duration_s:
            self.supervisor.mode = DONE
            return self._halt(faults, age, stamp, now_s)
        lag = prediction_lag_s(self.config, now_s - latest.measured_s)
        try:
            # streamed inputs: the tool itself never faster than servo_max_speed
            cap = self.config.servo_max_speed if self.tasks.source is Source.SERVO else None
            outcome = compute_period(self.system, self._controller, self._history, run.anchor,
                                     latest.q, clock_s=now_s, t_s=t, lag_s=lag,
                                     latency_s=acting_latency_s(self.config),
                                     tool_speed_cap_m_s=cap)
            evaluation = outcome.evaluation
            measured = evaluation if outcome.q_hat is latest.q else self.system.evaluate(
                latest.q, False, run.anchor)
        except SingularConfiguration as exc:
            faults.append(Fault(FaultName.NEAR_SINGULARITY, str(exc)))
            return self._halt(faults, age, stamp, now_s, pause=True)
        command = outcome.command
        if command.status is Status.FALLBACK:
            self.fallbacks += 1
        faults.extend(command_faults(command, evaluation, self.system.arm, self.joints))
        theta_dot = command.theta_dot
        if command.status is Status.SINGULAR:         # a zero command: the task waits
            self.supervisor.pause(now_s, Fault(FaultName.NEAR_SINGULARITY, command.detail))
        if not np.all(np.isfinite(theta_dot)):        # never publish a NaN
            faults.append(Fault(FaultName.INVALID_INPUT,
                                'controller produced a non-finite command'))
            return self._halt(faults, age, stamp, now_s, pause=True)
        self._history.record(outcome.acting_s, theta_dot)
        # reported: the measured pose against the path at the instant it was measured
        t_m = latest.measured_s - run.start_s - self.supervisor.paused_total_s
        p_d = run.trajectory.sample(t_m).position_m
        error = p_d - measured.tool_position_m
        deviation = run.start_anchor.deviation_m(measured.constraint_position_m)
        constraint_error = float(np.abs(deviation).max())
        self.tasks.observe(t, now_s, float(np.linalg.norm(error)), constraint_error,
                           measured.w_M, measured.w_C, command.status is Status.FALLBACK,
                           self.config, latest.stamp_ns)
        metrics = period_metrics(
            evaluation.w_M, evaluation.w_C,
            float(np.abs(evaluation.constraint_velocity(theta_dot)).max()), error,
            time.perf_counter() - started, age, t, self.config.alpha, self.fallbacks,
            self.joints, theta_dot, constraint_error_m=constraint_error,
            prediction_lag_s=lag,
            start_state_age_s=(latest.stamp_ns - run.start_stamp_ns) * 1e-9,
            paused_s=self.supervisor.paused_total_s)
        return LoopOutput(theta_dot, self.mode, tuple(faults), metrics, p_d,
                          measured.tool_position_m, age, stamp, measured.constraint_position_m)

    def _resume(self, now_s: float) -> None:
        """
        Resume the paused task if the arm is within ``path_tolerance`` of where it stood.

        Else halt: the arm moved (or was moved) while paused, and following the path from
        there would be a jump; an explicit start begins a new run from the arm's pose.
        """
        run, latest = self._run, self.gate.latest
        where = run.trajectory.sample(self.task_time_s(now_s)).position_m
        try:
            tool = self.system.evaluate(latest.q, False, run.anchor).tool_position_m
        except SingularConfiguration as exc:
            self.supervisor.halt(Fault(FaultName.NEAR_SINGULARITY, f'cannot resume: {exc}'))
            return
        off_m = float(np.linalg.norm(tool - where))
        if off_m > self.config.path_tolerance:
            self.supervisor.halt(Fault(FaultName.START_FAILED, (
                f'cannot resume: the tool is {off_m * 1e3:.1f} mm from where the task '
                f'paused (path_tolerance {self.config.path_tolerance * 1e3:g} mm); call '
                '~/start to begin again from here')))
            return
        self.supervisor.resume(now_s)

    def _halt(self, faults: list[Fault], age: float, stamp: int, now_s: float,
              pause: bool = False) -> LoopOutput:
        """Return a zero command (the robot stops: nothing to extrapolate next period)."""
        if pause:
            self.supervisor.pause(now_s, faults[0] if faults else None)
        self._history.record(now_s + acting_latency_s(self.config), None)
        return LoopOutput(np.zeros(len(self.joints)), self.mode, tuple(faults), {}, None, None,
                          age, stamp)


__all__ = ['ANGLE_INPUT_TOL_RAD', 'ControlLoop', 'DONE', 'ERROR_FAULTS', 'Fault', 'FaultName',
           'IDLE', 'LoopOutput', 'Mode', 'NEAR_LIMIT_RAD', 'PAUSED', 'Run', 'TRACKING']
