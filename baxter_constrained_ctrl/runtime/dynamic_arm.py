"""
A dynamic stand-in for Baxter's right arm: velocity servos on a MuJoCo arm (FORMULATION §12).

The arm is the package's URDF (Baxter's link masses, centres of mass and inertias, no
meshes, no gripper) simulated by MuJoCo with gravity on, contacts off, the URDF's joint
limits active and a fixed step ``timestep_s`` (1 ms). Every step, at the state
``(theta, theta_dot)`` it starts from, each joint applies

    tau = clip(k_v (theta_dot_ref - theta_dot) + g(theta), -tau_max, tau_max)

[N m], each (7,): a velocity servo plus gravity compensation ``g`` (MuJoCo's
``qfrc_gravcomp`` with ``body_gravcomp = 1``: gravity only, no Coriolis), limited to the
URDF's effort limits (s0..e1 50 N m, w0..w2 15 N m). ``tau`` is what `effort` reports, as
Baxter does; at rest it equals the arm's gravity torque. Joint damping ``b`` [N m s/rad]
acts besides it (passive, not reported), so a held speed settles at ``k_v / (k_v + b)`` of
the command.

- Velocity mode: ``theta_dot_ref`` = the last command, clamped to the speed limits (and
  near a joint limit as below).
- Hold mode, once no command came for ``command_timeout_s`` (and before the first one):
  Baxter falls back to holding its angles. Here a stiffer servo on the angles
  ``theta_hold`` at the timeout instant, ``tau_servo = 4 k_v ((theta_hold - theta) /
  (2 tau_c) - theta_dot)`` (a PD, ``K_d = 4 k_v``, ``K_p = 2 k_v / tau_c``, reference
  speed clamped to the speed limits): at ``theta(0)`` its slowest mode decays at
  15.7 1/s, and the angles return to ``theta_hold`` (gravity being compensated exactly).

Reflected rotor inertia (``armature``, default 0.5 kg m^2 on s0..e1, 0.05 on w0..w2):
each joint's motor turns through a gearbox, and its rotor's inertia times the ratio
squared adds to the joint's own diagonal inertia. Baxter's description does not publish
it; the defaults are the order of magnitude of a flat brushless motor's rotor (2e-5 to
5e-5 kg m^2) through a 100:1 to 160:1 reduction. They matter: without them the bare
links' inertia is strongly coupled (a step on s0 alone moves w0 at up to 0.22 rad/s, and
the QP's self-motion leaked into the tool's path until it oscillated, 34 mm in the
robustness matrix); with them each joint answers its own command like a first-order lag,
as Baxter's velocity mode does. ``armature=[0] * 7`` gives the bare rigid bodies.

Gains (``velocity_gains=None``): ``k_v`` is chosen so that the arm linearised at the
initial angles (inertia ``M``, all joints servoed, damping included) answers a velocity
step on joint ``i`` alone with ``theta_dot_i(tau_c) = (1 - 1/e)`` of its final value:
``[exp(-M^-1 (K + B) tau_c)]_ii = 1/e``, ``K = diag(k_v)``, solved by a fixed-point
iteration from ``k_v = M_ii / tau_c``. (``M_ii / tau_c`` alone ignores the coupling and
gives 12-29 ms.) Default damping: ``b = 0.005 k_v`` (speeds settle 0.5 % short).

Measured at ``theta(0) = [0, -pi/6, pi/2, pi/4, -pi/3, pi/4, 0]`` with the defaults
(``tau_c = 0.03`` s, 1 ms step), a 0.2 rad/s step on one joint (others commanded 0)
reaches 63 % of the command after, s0..w2: 30.8, 31.0, 31.4, 31.0, 30.8, 30.8, 30.8 ms
(31, 31, 32, 31, 31, 31, 31 steps); it is within 1.2 % of the command after 0.5 s and
settles at 99.5 %. The response is first-order only up to about 63 %: the servos are per
joint and the arm's inertia is strongly coupled (the linearised velocity loop's modes
decay at 7.9 to 165 1/s), so the tail is slow and the other joints swing meanwhile (a
step on s0 moves w0 at up to 0.22 rad/s).

Joint limits: near a limit the velocity reference is bounded so that the joint comes to it
like a first-order system, ``theta_dot_ref`` within ``[lower - theta, upper - theta] /
(4 tau_c)`` (a choice of this stand-in: hitting the stiff limit at full speed kicked the
neighbouring joints to up to 5.7 times their speed limit). Behind that, MuJoCo's limit
constraints act at the URDF limits, stiff (``solref = (2 timestep, 1)``), and an angle that
would still leave the range is clipped (its speed zeroed). `angle_clamps` counts the steps
in which any of these acted. A 40 s run (1 ms steps, a command every 10 ms) takes about
1.5 s of CPU.
"""

from __future__ import annotations

import math
from pathlib import Path
import xml.etree.ElementTree as ElementTree

import mujoco
import numpy as np
import numpy.typing as npt
from scipy.linalg import expm

from .mock_arm import check_command, check_within_limits, FixedStepPlant
from ..errors import InvalidInput, ModelError
from ..model.kinematics import ArmModel
from ..resources import urdf_path

DEFAULT_ARMATURE = (0.5, 0.5, 0.5, 0.5, 0.05, 0.05, 0.05)
"""Reflected rotor inertia per joint [kg m^2] (see the module docstring)."""

HOLD_GAIN_FACTOR = 4.0
"""Hold mode's servo gain as a multiple of the velocity mode's, ``4 k_v``."""

DAMPING_FRACTION = 0.005
"""Default joint damping as a fraction of each joint's servo gain, ``b = 0.005 k_v``."""


class DynamicArm(FixedStepPlant):
    """
    MuJoCo arm under Baxter-like velocity servos, with `MockArm`'s interface plus `effort`.

    ``urdf`` is the file ``arm`` was built from (default: the package's); ``damping`` and
    ``velocity_gains`` [N m s/rad], a number or (7,), replace the default rules above.
    """

    arm: ArmModel
    q: np.ndarray                # joint angles [rad], (7,)
    velocity: np.ndarray         # joint speeds [rad/s], (7,)
    effort: np.ndarray           # servo + gravity compensation torque [N m], (7,)
    command_timeout_s: float
    servo_time_constant_s: float
    timestep_s: float
    velocity_gains: np.ndarray   # k_v [N m s/rad], (7,)
    armature: np.ndarray         # reflected rotor inertia [kg m^2], (7,)
    damping: np.ndarray          # b [N m s/rad], (7,)
    effort_limits: np.ndarray    # tau_max [N m], (7,)
    clamped_speed: int
    timeouts: int
    angle_clamps: int            # steps in which a joint limit acted
    clock_s: float | None        # time integrated up to

    def __init__(self, arm: ArmModel, q: npt.ArrayLike, command_timeout_s: float = 0.2, *,
                 servo_time_constant_s: float = 0.03, timestep_s: float = 0.001,
                 damping: npt.ArrayLike | None = None,
                 velocity_gains: npt.ArrayLike | None = None,
                 armature: npt.ArrayLike | None = None,
                 urdf: str | Path | None = None) -> None:
        for name, value in (('servo_time_constant_s', servo_time_constant_s),
                            ('timestep_s', timestep_s)):
            if not (math.isfinite(value) and value > 0.0):
                raise InvalidInput(f'{name} must be a positive number [s], got {value!r}')
        self.arm = arm
        self.command_timeout_s = command_timeout_s
        self.servo_time_constant_s = float(servo_time_constant_s)
        self._limit_time_constant_s = 4.0 * self.servo_time_constant_s
        self.timestep_s = float(timestep_s)
        self._model = build_mujoco_model(urdf, arm.joint_names, self.timestep_s)
        self.armature = _vector(DEFAULT_ARMATURE if armature is None else armature,
                                'armature', arm.n)
        self._model.dof_armature[:] = self.armature
        self._data = mujoco.MjData(self._model)
        self._lower = arm.lower_limits_rad
        self._upper = arm.upper_limits_rad
        self._speed = arm.speed_limits_rad_s
        self.effort_limits = self._model.jnt_actfrcrange[:, 1].copy()
        q = check_within_limits(arm, q)
        self._data.qpos[:] = q
        mujoco.mj_forward(self._model, self._data)
        inertia = np.zeros((arm.n, arm.n))
        mujoco.mj_fullM(self._model, self._data, inertia)
        self.velocity_gains, self.damping = servo_gains(
            inertia, self.servo_time_constant_s, velocity_gains, damping)
        self._model.dof_damping[:] = self.damping
        self.q = q.copy()
        self.velocity = np.zeros(arm.n)
        self.effort = np.clip(self._data.qfrc_gravcomp, -self.effort_limits, self.effort_limits)
        self._command = np.zeros(arm.n)
        self._hold: np.ndarray | None = None
        self._last_command_s = -np.inf
        self.clamped_speed = self.timeouts = self.angle_clamps = 0
        self.clock_s = None

    @property
    def mj_model(self) -> mujoco.MjModel:
        """Return the MuJoCo model (read it, do not modify it)."""
        return self._model

    def command(self, theta_dot: npt.ArrayLike, now_s: float) -> None:
        """Take a velocity command [rad/s], (7,) (arm joint order); non-finite ones are refused."""
        theta_dot = check_command(self.arm, theta_dot)
        if np.any(np.abs(theta_dot) > self._speed):
            self.clamped_speed += 1
        self._command = np.clip(theta_dot, -self._speed, self._speed)
        self._last_command_s = now_s
        self._hold = None

    def advance(self, now_s: float, step_s: float) -> None:
        """
        Integrate in whole steps of ``step_s`` [s] up to ``now_s`` (the first call starts).

        As `MockArm.advance`: the fixed-step integration a timer at ``1 / step_s`` would
        run, so a command takes effect at the next step boundary. ``step_s`` must equal
        ``timestep_s`` (MuJoCo's step, fixed at construction); `InvalidInput` otherwise.
        """
        self._check_step(step_s)
        super().advance(now_s, step_s)

    def integrate(self, now_s: float, dt_s: float) -> None:
        """Advance one MuJoCo step of ``dt_s`` (= ``timestep_s``) [s]; hold if timed out."""
        self._check_step(dt_s)
        model, data = self._model, self._data
        if self._hold is None and now_s - self._last_command_s > self.command_timeout_s:
            if np.any(self._command != 0.0):
                self.timeouts += 1
            self._command = np.zeros(self.arm.n)
            self._hold = self.q.copy()
        mujoco.mj_step1(model, data)
        if self._hold is None:
            approach = self._limit_time_constant_s
            reference = np.clip(self._command, (self._lower - data.qpos) / approach,
                                (self._upper - data.qpos) / approach)
            limited = bool(np.any(reference != self._command))
            servo = self.velocity_gains * (reference - data.qvel)
        else:
            limited = False
            reference = np.clip((self._hold - data.qpos) / (2.0 * self.servo_time_constant_s),
                                -self._speed, self._speed)
            servo = HOLD_GAIN_FACTOR * self.velocity_gains * (reference - data.qvel)
        gravity = data.qfrc_gravcomp
        effort = np.clip(servo + gravity, -self.effort_limits, self.effort_limits)
        data.qfrc_applied[:] = effort - gravity   # MuJoCo adds qfrc_gravcomp itself
        mujoco.mj_step2(model, data)
        limited |= bool(np.any(data.qfrc_constraint != 0.0))
        outside = (data.qpos < self._lower) | (data.qpos > self._upper)
        if np.any(outside):
            limited = True
            data.qpos[:] = np.clip(data.qpos, self._lower, self._upper)
            data.qvel[outside] = 0.0
        self.angle_clamps += limited
        self.q = data.qpos.copy()
        self.velocity = data.qvel.copy()
        self.effort = effort

    def _check_step(self, step_s: float) -> None:
        if not math.isclose(step_s, self.timestep_s, rel_tol=1e-9):
            raise InvalidInput(f'step must be the plant timestep {self.timestep_s} s, '
                               f'got {step_s!r}')


def build_mujoco_model(urdf: str | Path | None, joint_names: tuple[str, ...],
                       timestep_s: float) -> mujoco.MjModel:
    """
    Compile the URDF for MuJoCo: no visuals or collisions, contacts off, gravity compensated.

    Every body gets ``gravcomp = 1`` (its weight is cancelled through ``qfrc_gravcomp``),
    every joint limit ``solref = (2 timestep_s, 1)``; the step is ``timestep_s`` [s]. The
    joints must be ``joint_names`` in that order (else `ModelError`).
    """
    path = Path(urdf) if urdf is not None else urdf_path()
    try:
        root = ElementTree.parse(path).getroot()
    except (OSError, ElementTree.ParseError) as exc:
        raise ModelError(f'cannot read URDF {path}: {exc}') from exc
    for link in root.iter('link'):
        for element in link.findall('visual') + link.findall('collision'):
            link.remove(element)
    extension = ElementTree.Element('mujoco')
    ElementTree.SubElement(extension, 'compiler', discardvisual='true', fusestatic='false')
    root.insert(0, extension)
    try:
        spec = mujoco.MjSpec.from_string(ElementTree.tostring(root, encoding='unicode'))
        for body in spec.bodies[1:]:
            body.gravcomp = 1.0
        spec.option.timestep = timestep_s
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        for joint in spec.joints:
            joint.solref_limit = (2.0 * timestep_s, 1.0)
        model = spec.compile()
    except ValueError as exc:
        raise ModelError(f'MuJoCo cannot compile URDF {path}: {exc}') from exc
    names = tuple(model.joint(i).name for i in range(model.njnt))
    if names != tuple(joint_names) or model.nv != len(joint_names):
        raise ModelError(f'URDF {path} has joints {names} for MuJoCo, expected '
                         f'{tuple(joint_names)} in that order')
    return model


def servo_gains(inertia: np.ndarray, time_constant_s: float,
                gains: npt.ArrayLike | None = None,
                damping: npt.ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """
    Return velocity gains ``k_v`` [N m s/rad] and damping ``b`` [N m s/rad], each (n,).

    Unless ``gains`` are given, ``k_v`` solves, for every joint ``i``,
    ``[exp(-M^-1 (K + B) tau_c)]_ii = 1/e`` (``M`` = ``inertia`` [kg m^2], (n, n),
    ``K = diag(k_v)``, ``B = diag(b)``, ``tau_c`` = ``time_constant_s``): a velocity step
    on joint ``i`` alone reaches 63 % of its final value after ``tau_c``. Iterated as
    ``k_v <- k_v / -ln([exp(-M^-1 (K + B) tau_c)]_ii)`` from ``k_v = M_ii / tau_c``.
    ``damping`` None means ``b = DAMPING_FRACTION k_v``.
    """
    n = inertia.shape[0]
    fixed_damping = None if damping is None else _vector(damping, 'damping', n)

    def damping_of(k: np.ndarray) -> np.ndarray:
        return DAMPING_FRACTION * k if fixed_damping is None else fixed_damping

    if gains is not None:
        k = _vector(gains, 'velocity_gains', n)
        return k, damping_of(k)
    k = np.diag(inertia) / time_constant_s
    inverse = np.linalg.inv(inertia)
    for _ in range(100):
        decay = np.diag(expm(-inverse * (k + damping_of(k)) * time_constant_s))
        if not np.all((decay > 0.0) & (decay < 1.0)):
            break
        k_next = k / -np.log(decay)
        if np.max(np.abs(k_next / k - 1.0)) < 1e-10:
            return k_next, damping_of(k_next)
        k = k_next
    raise ModelError(f'servo gains for tau_c = {time_constant_s} s did not converge')


def _vector(values: npt.ArrayLike, name: str, n: int) -> np.ndarray:
    """Return ``values`` (one number or n) as (n,) finite floats >= 0; raise `InvalidInput`."""
    try:
        array = np.broadcast_to(np.asarray(values, dtype=float), (n,)).copy()
    except ValueError:
        raise InvalidInput(f'{name} must be {n} finite non-negative numbers, got '
                           f'{values!r}') from None
    if not np.all(np.isfinite(array)) or np.any(array < 0.0):
        raise InvalidInput(f'{name} must be {n} finite non-negative numbers, got '
                           f'{array.tolist()}')
    return array
