"""
The parameters of ``controller_node``: `CONTROLLER_PARAMETERS` and the frozen `ControllerConfig`.

The ROS node declares exactly these; the offline tools read the same YAML files
(``controller_node: ros__parameters:``) into a `ControllerConfig`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import math
from types import MappingProxyType
from typing import Any, Mapping

from .schema import ParameterSpec, validate
from .task import TASK_PARAMETERS
from ..errors import InvalidConstraint, InvalidParameter
from ..interface import (BAXTER_COMMAND_TOPIC, COMMAND_TIMEOUT_TOPIC, command_topic_for,
                         COMMAND_TYPES, JOINT_STATE_RATE_TOPIC, JOINT_STATE_TOPIC,
                         ROBOT_STATE_TOPIC, VELOCITY_COMMAND_TOPIC)
from ..model.chain_constraint import plane_rows
from ..model.kinematics import ARM_JOINTS

EXECUTORS = ('events', 'single_threaded')
"""The nodes' rclpy executors (parameter ``executor``)."""
PAPER_THETA0 = (0.0, -math.pi / 6, math.pi / 2, math.pi / 4, -math.pi / 3, math.pi / 4, 0.0)
"""The paper's initial configuration theta(0) [rad]."""


_S = ParameterSpec
CONTROLLER_PARAMETERS: tuple[ParameterSpec, ...] = (
    _S('controller', 'qp', 'closed_form (paper eqs. 1-8) | qp (linearised eqs. 16-20, '
       'OSQP) | sqp (nonlinear SLSQP reference, offline only)',
       choices=('closed_form', 'qp', 'sqp'), dynamic=True),
    _S('rate_hz', 100.0, 'control rate 1/T [Hz]; T is also the QP prediction step',
       lo=0.0, hi=2000.0, positive=True),
    _S('alpha', 0.5, 'QP weight: 1 maximises w_M only, 0 w_C only', lo=0.0, hi=1.0,
       dynamic=True),
    _S('kp', 10.0, 'closed-form proportional gain K_p [1/s]', lo=0.0, hi=1000.0,
       positive=True, dynamic=True),
    _S('delta', 1e-3, 'QP bound on the predicted tracking error per axis [m]', lo=0.0, hi=0.1,
       positive=True, dynamic=True),
    _S('qp_lambda', 1e-2, 'QP regularisation lambda on |theta_dot|^2', lo=0.0, hi=1e3,
       positive=True),
    _S('qp_rho', 1e12, 'QP weight rho on the error-bound slack |s|^2', lo=0.0, hi=1e15,
       positive=True),
    _S('qp_speed_limit', 1.0, 'speed box on every joint [rad/s]: the QP searches within it '
       'and every command (closed form, fallback) is scaled into it', lo=0.0, hi=4.0,
       positive=True),
    _S('max_joint_acceleration', 10.0, 'a command changes by at most this times T from the '
       'one before, on every joint (at a start, a resume, a switch or a run-time change); '
       "halts still stop at once [rad/s^2]; 0 = no limit (the paper's)", lo=0.0, hi=1000.0),
    _S('qp_max_iter', 4000, 'OSQP iteration limit per period', lo=1, hi=1_000_000),
    _S('error_time_constant', 0.05, 'QP: the error bound (17) as a contraction: an error '
       'beyond delta must shrink by exp(-T / this) a period instead of vanishing in one, so '
       "a misprediction (latency, servo lag) is not corrected deadbeat [s]; 0 = the paper's "
       'one-period bound', lo=0.0, hi=10.0),
    _S('goal_tolerance', 1e-4, 'distance of the tool from a desired point at rest within '
       'which it settles (the end of a path, a hold, a reached target) [m]', lo=0.0, hi=0.1,
       positive=True),
    _S('rest_speed', 0.002, 'QP: below this desired tool speed the error bound (17) narrows '
       'linearly from delta to goal_tolerance / (2 sqrt 3) per axis, reached at rest, and '
       'the self-motion bound winds down with it to none at rest [m/s]; 0 = never, the '
       "paper's band and self-motion (doc/converge_at_rest.md)", lo=0.0, hi=1.0),
    _S('rest_lookahead', 0.2, 'QP: the band narrows already when the desired point will be '
       'at rest this much later (a stop, a path end), so the tool comes to rest with it, '
       'not an error time constant after it [s]; 0 = the speed now only', lo=0.0, hi=5.0),
    _S('qp_time_limit', 0.25, 'OSQP run-time limit of one solve in the live node, as a '
       'share of the period T (at most two solves a period); 0 = none. Offline runs have '
       'none: they stay reproducible', lo=0.0, hi=1.0),
    _S('qp_fallback_hold', 0.2, 'QP: the longest the fallback is held after a recurring '
       'failure or time-out (a back-off from 2 periods, doubled each recurrence), so that the '
       'command does not alternate between the two period by period; an isolated failure '
       "costs its own period [s]; 0 = the failed period only (the paper's, FORMULATION "
       'section 6)', lo=0.0, hi=10.0),
    _S('scaling', 'normalized', 'raw: s_M = s_C = 1 (paper); normalized: s_M, s_C = w_M, '
       'w_C^mu at the start of the run', choices=('normalized', 'raw')),
    _S('wc_damping', 0.01, 'damping mu of w_C^mu in the QP objective only [m]', lo=0.0, hi=1.0),
    _S('constrained_jacobian', 'paper', 'paper: M = J_C^+ Lambda# ; nullspace: orthonormal '
       'basis of null(H J_C)', choices=('paper', 'nullspace')),
    _S('singular_sigma_min', 1e-3, 'smallest singular value of J_C or J_er [m] below which '
       'the controller halts (reports near_singularity)', lo=0.0, hi=1.0, positive=True),
    _S('trajectory', 'figure8', 'figure8 (paper eq. 22) | hold | waypoints',
       choices=('figure8', 'hold', 'waypoints')),
    _S('figure8_amplitude', [0.015, 0.066, 0.030], 'figure-8 amplitudes a_x, a_y, a_z [m]',
       lo=-1.0, hi=1.0, length=3),
    _S('figure8_period', 40.0, 'figure-8 period 2 pi / omega [s]', lo=0.0, hi=1e4,
       positive=True),
    _S('duration', 40.0, 'how long a figure8 or hold run tracks [s]; a waypoints run lasts '
       "its file's last time instead, live (done there) and offline alike", lo=0.0, hi=1e6,
       positive=True),
    _S('waypoints_file', '', 'CSV or YAML of timed waypoints (t, x, y, z) relative to the '
       "start [s, m]; the run ends at the last one's time (duration does not apply)"),
    _S('waypoints_interpolation', 'linear', 'linear | cubic', choices=('linear', 'cubic')),
    _S('initial_joint_positions', list(PAPER_THETA0), 'theta(0) of offline runs [rad]',
       lo=-math.pi * 2, hi=math.pi * 2, length=7),
    _S('joints', list(ARM_JOINTS), 'arm joint names in command order', length=7),
    _S('tool_link', 'right_hand', 'link carrying the tool frame E'),
    _S('tool_offset', [0.0, 0.0, 0.051675], 'E = tool_link translated by this [m]',
       lo=-2.0, hi=2.0, length=3),
    _S('constraint_link', 'right_lower_elbow', 'link carrying the constraint point C'),
    _S('constraint_offset', [0.05, 0.0, 0.0], 'C = constraint_link translated by this [m]',
       lo=-2.0, hi=2.0, length=3),
    _S('constraint_k', 4, 'joints 1..k move C', lo=1, hi=6),
    _S('constraint_normals', [0.0, 1.0, 0.0], 'rows of H in C, 3m numbers (m = 1 plane, '
       '2 line, 3 point), orthonormal'),
    _S('constraint_anchor', 'world', "body: the paper's velocity constraint in the moving "
       'frame C; world: the plane (line, point) of the start pose held in the base frame, '
       'with position feedback (FORMULATION section 9); changes only between runs',
       choices=('world', 'body'), dynamic=True),
    _S('constraint_plane_point', [], 'a point of the plane (line, point) of the constraint, '
       'in the base frame right_arm_mount [m]; with constraint_plane_normals, the run starts '
       'only with C on it (within constraint_tolerance), reports its distance from it, and '
       'with constraint_anchor world holds C to it. [] (both empty) = the plane through C '
       'at the start of the run', lo=-10.0, hi=10.0),
    _S('constraint_plane_normals', [], 'the constraint rows H_B of that plane in the base '
       'frame, 3m numbers as constraint_normals (m = 1 plane: its normal; 2 line; 3 point), '
       'each scaled to unit length, orthogonal; [] = H R_C^T at the start of the run'),
    _S('constraint_tolerance', 1e-3, 'a run starts only with C within this distance of '
       'the plane given by constraint_plane_point and constraint_plane_normals [m]',
       lo=0.0, hi=1.0, positive=True),
    _S('constraint_kp', 10.0, 'world anchor: gain k_c of b = -k_c g [1/s]; k_c T < 1',
       lo=0.0, hi=1000.0),
    _S('self_motion_speed', 0.5, 'QP: bound v_sm on the self-motion the objective asks '
       "for [rad/s], lambda_eff = max(lambda, |g_z| / v_sm); 0 = unbounded, the paper's "
       '(section 10)', lo=0.0, hi=4.0),
    _S('self_motion_ramp', 2.0, 'QP: the self-motion bound ramps from 0 to self_motion_speed '
       'over this long from the start of a run [s]; 0 = no ramp', lo=0.0, hi=60.0),
    # ROS interface (ignored offline)
    _S('joint_state_topic', JOINT_STATE_TOPIC, 'sensor_msgs/JointState input'),
    _S('command_topic', '', "velocity command output; '' = the command type's default "
       f'({BAXTER_COMMAND_TOPIC} for baxter_joint_command, {VELOCITY_COMMAND_TOPIC} '
       'otherwise)'),
    _S('command_type', 'float64_array', 'float64_array (std_msgs/Float64MultiArray) | '
       'joint_state (sensor_msgs/JointState, names + velocities) | baxter_joint_command '
       "(baxter_core_msgs/JointCommand in VELOCITY_MODE: a real Baxter's own interface, with "
       'its command timeout, joint-state rate and enable state)',
       choices=COMMAND_TYPES),
    _S('baxter_command_timeout', 0.2, 'baxter_joint_command: the command timeout published '
       'to the robot; it holds its angles once no command came for this long [s]',
       lo=0.001, hi=10.0),
    _S('command_timeout_topic', COMMAND_TIMEOUT_TOPIC,
       'baxter_joint_command: std_msgs/Float64 output (transient local, also every 1 s)'),
    _S('joint_state_rate_topic', JOINT_STATE_RATE_TOPIC,
       'baxter_joint_command: std_msgs/UInt16 output; raised to rate_hz above 100 Hz, '
       '100 restored on exit'),
    _S('robot_state_topic', ROBOT_STATE_TOPIC, 'baxter_joint_command: baxter_core_msgs/'
       'AssemblyState input; no tracking unless enabled, not stopped, no error'),
    _S('robot_state_timeout', 1.0, 'baxter_joint_command: a robot state older than this '
       'does not count: zero command [s]', lo=0.0, hi=60.0, positive=True),
    _S('executor', 'events', "events (rclpy's C++ EventsExecutor, experimental in Jazzy: "
       'needed for 500 Hz here) | single_threaded (the stable Python executor)',
       choices=EXECUTORS),
    _S('thread_priority', 40, 'SCHED_FIFO priority of the control thread, 1-99 (MoveIt '
       "Servo's 40, below ros2_control's 50); 0 = the normal scheduler. Refused without "
       'permission: one warning, and the node runs on (README, real-time scheduling)',
       lo=0, hi=99),
    _S('lock_memory', False, 'mlockall(MCL_CURRENT | MCL_FUTURE): no page of the process is '
       'paged out or faulted in during a period (as ros2_control lock_memory); refused '
       'without permission: one warning'),
    _S('poll_idle', False, 'hold /dev/cpu_dma_latency at 0 while the node runs (as '
       'cyclictest does): idle CPUs poll instead of halting, so that on a virtual machine '
       'a period does not begin on a core the host gave to other work (doc/performance.md); '
       'every CPU of the machine polls when idle; refused without permission: one warning'),
    _S('cpu_affinity', '', "CPUs the control thread may run on, e.g. '1' or '0,2-3' "
       "(sched_setaffinity); '' = any",
       pattern=r'\s*(\d+\s*(-\s*\d+\s*)?)?(,\s*(\d+\s*(-\s*\d+\s*)?)?)*',
       form="a list of CPUs such as '1' or '0,2-3' ('' = any)"),
    _S('step_budget', 0.5, "the control step's p99, timed at start-up, must fit this share "
       'of T, or the node refuses to start (naming the rate it would hold)', lo=0.0, hi=1.0,
       positive=True),
    _S('allow_overload', False, 'start even where the step does not fit step_budget T '
       '(warned; /diagnostics reports overloaded while over 1 % of periods overrun)'),
    _S('joint_state_timeout', 0.1, 'joint states older than this are stale: zero command [s]',
       lo=0.0, hi=10.0, positive=True),
    _S('max_clock_offset', 0.1, "a joint state stamped further than this from the node's "
       'clock, in the past (an old state, a robot clock behind) or the future, is refused '
       'with fault clock_offset, never predicted over [s]', lo=0.0, hi=10.0, positive=True),
    _S('autostart', True, 'start the first run as soon as the first valid joint state '
       'arrives (only the first: a task never restarts from its beginning by itself)'),
    _S('resume_timeout', 1.0, 'a run paused by a halt (stale or invalid input, a singular '
       'pose) resumes by itself on its path if the halt clears within this long; later, '
       'only ~/start begins again [s]', lo=0.0, hi=60.0),
    _S('path_tolerance', 0.005, 'a paused run resumes only with the tool within this '
       'distance of where its path stood [m]', lo=0.0, hi=1.0, positive=True),
    _S('delay_compensation', True, 'compute for where the arm will be: evaluate at '
       'theta_m + theta_dot_last (t_now - t_m + command_latency), clamped to the limits, '
       'and sample the trajectory at that instant (FORMULATION section 11; live loop and '
       'replay)'),
    _S('command_latency', 0.0, 'time from the start of a period until its command acts on '
       'the arm [s] (section 11)', lo=0.0, hi=1.0),
) + TASK_PARAMETERS
SPECS: dict[str, ParameterSpec] = {spec.name: spec for spec in CONTROLLER_PARAMETERS}


@dataclass(frozen=True)
class ControllerConfig:
    """Validated values of every `CONTROLLER_PARAMETERS` entry (see their descriptions)."""

    values: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        merged = {spec.name: spec.default for spec in CONTROLLER_PARAMETERS}
        for name, value in self.values.items():
            merged[name] = validate(name, value, SPECS)
        if merged['kp'] / merged['rate_hz'] >= 1.0:
            # e(k+1) = (1 - K_p T) e(k): beyond 1 the error overshoots every period, beyond 2
            # it grows (the closed form's stability bound at this rate)
            raise InvalidParameter(
                f"kp T must be < 1 (the closed form's error e(k+1) = (1 - kp T) e(k) "
                f"overshoots beyond it, diverges beyond 2), got kp {merged['kp']:g} 1/s at "
                f"rate_hz {merged['rate_hz']:g}: at most {merged['rate_hz']:g} 1/s here")
        if merged['constraint_kp'] / merged['rate_hz'] >= 1.0:
            raise InvalidParameter(
                'constraint_kp T must be < 1 (section 9), got constraint_kp '
                f"{merged['constraint_kp']:g} 1/s at rate_hz {merged['rate_hz']:g}")
        _check_constraint_plane(merged)
        # read-only: a value changes only through with_values, which validates it
        object.__setattr__(self, 'values', MappingProxyType(merged))

    def __reduce__(self):
        return (ControllerConfig, (dict(self.values),))

    def __getattr__(self, name: str) -> Any:
        try:
            return self.__dict__['values'][name]
        except KeyError:
            raise AttributeError(name) from None

    def with_values(self, **changes: Any) -> 'ControllerConfig':
        """Return a copy with ``changes`` applied (validated)."""
        return replace(self, values={**self.values, **changes})

    @property
    def dt_s(self) -> float:
        """Control period T = 1 / rate_hz [s]."""
        return 1.0 / self.rate_hz

    @property
    def resolved_command_topic(self) -> str:
        """Return the topic commands go to: ``command_topic``, or the command type's default."""
        return command_topic_for(self.command_type, self.command_topic)

    def as_dict(self) -> dict[str, Any]:
        """Return a plain dict copy of the values (lists copied)."""
        return {k: (list(v) if isinstance(v, (list, tuple)) else v)
                for k, v in self.values.items()}


def _check_constraint_plane(values: Mapping[str, Any]) -> None:
    """Refuse a constraint plane of the wrong shape, or rows that are not orthonormalisable."""
    point, normals = values['constraint_plane_point'], values['constraint_plane_normals']
    if not point and not normals:
        return
    if not point or not normals:
        given, empty = (('constraint_plane_point', 'constraint_plane_normals') if point
                        else ('constraint_plane_normals', 'constraint_plane_point'))
        raise InvalidParameter(f'{given} is given but {empty} is empty: give both (the plane '
                               'in the base frame) or neither (the plane through C at the '
                               'start)')
    if len(point) != 3:
        raise InvalidParameter(
            f'constraint_plane_point must have 3 entries (x, y, z [m]), got {len(point)}')
    m = len(values['constraint_normals']) // 3
    try:
        plane_rows(normals, m, 'constraint_plane_normals')
    except InvalidConstraint as exc:
        raise InvalidParameter(str(exc)) from None


__all__ = ['CONTROLLER_PARAMETERS', 'ControllerConfig', 'EXECUTORS', 'PAPER_THETA0', 'SPECS']
