"""
Kinematics of Baxter's right arm with Pinocchio (FORMULATION.md section 1).

`ArmModel` loads the URDF once and registers the two points the method needs, the tool
``E`` and the constraint point ``C``, as Pinocchio operational frames defined by a link
name and an offset in that link's frame. `ArmModel.compute` runs Pinocchio's forward
kinematics and joint Jacobians once for a configuration and returns a `KinematicState`
that every consumer of that configuration reads.

Conventions: positions [m], angles [rad], twists ordered ``(v, omega)`` as in Pinocchio.
``local`` means expressed in the frame itself (Pinocchio ``LOCAL``, the paper's body
frame); ``base`` means expressed in the base frame ``B`` = ``right_arm_mount`` at the
point itself (Pinocchio ``LOCAL_WORLD_ALIGNED``).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Literal

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ..errors import InvalidInput, ModelError, shown, StaleStateError
from ..interface import BASE_FRAME
from ..resources import urdf_path

ARM_JOINTS: tuple[str, ...] = (
    'right_s0', 'right_s1', 'right_e0', 'right_e1', 'right_w0', 'right_w1', 'right_w2')
"""Baxter's right-arm joints in the paper's order 1..7."""

ARM_LINKS: tuple[str, ...] = (
    BASE_FRAME, 'right_upper_shoulder', 'right_lower_shoulder', 'right_upper_elbow',
    'right_lower_elbow', 'right_upper_forearm', 'right_lower_forearm', 'right_wrist',
    'right_hand')
"""Link frames from the mount to the hand, named as Baxter names them."""

Reference = Literal['local', 'base']
_PIN_REFERENCE = {'local': pin.LOCAL, 'base': pin.LOCAL_WORLD_ALIGNED}


@dataclass(frozen=True)
class PointFrame:
    """A point fixed on a link: the link's frame translated by ``offset_m`` (its own axes)."""

    link: str
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)


class ArmModel:
    """
    Pinocchio model of the 7-joint arm plus named point frames.

    The model's joints must be exactly `joint_names`, in that order, so that ``q[i]`` is
    paper joint ``i + 1``.
    """

    joint_names: tuple[str, ...]
    lower_limits_rad: np.ndarray
    upper_limits_rad: np.ndarray
    speed_limits_rad_s: np.ndarray
    model: pin.Model

    def __init__(self, urdf: str | Path | None = None,
                 joint_names: tuple[str, ...] = ARM_JOINTS) -> None:
        path = Path(urdf) if urdf is not None else urdf_path()
        if not path.is_file():
            raise ModelError(f'URDF not found: {path}')
        try:
            self.model = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f'cannot load URDF {path}: {exc}') from exc
        names = tuple(self.model.names[1:])
        if names != tuple(joint_names):
            raise ModelError(
                f'URDF {path} has joints {names}, expected {tuple(joint_names)} in that order')
        self.joint_names = tuple(joint_names)
        self.lower_limits_rad = _read_only(self.model.lowerPositionLimit)
        self.upper_limits_rad = _read_only(self.model.upperPositionLimit)
        self.speed_limits_rad_s = _read_only(self.model.velocityLimit)
        self._n = int(self.model.nq)
        self._data = self.model.createData()
        self._generation = 0
        self._points: dict[str, int] = {}

    @property
    def n(self) -> int:
        """Return the number of joints (7)."""
        return self._n

    def link_frame_id(self, link: str) -> int:
        """Return the Pinocchio frame id of a link (BODY frame) or raise `ModelError`."""
        if not self.model.existFrame(link, pin.BODY):
            links = [f.name for f in self.model.frames if f.type == pin.FrameType.BODY]
            raise ModelError(f'unknown link {shown(link)}; links are {links}')
        return self.model.getFrameId(link, pin.BODY)

    def link_joint_index(self, link: str) -> int:
        """Return how many arm joints move ``link`` (0 for the mount, 4 for the forearm)."""
        return int(self.model.frames[self.link_frame_id(link)].parentJoint)

    def add_point(self, name: str, point: PointFrame) -> int:
        """Register ``point`` as an operational frame called ``name``; return its frame id."""
        offset = np.asarray(point.offset_m, dtype=float)
        if offset.shape != (3,) or not np.all(np.isfinite(offset)):
            raise ModelError(f'offset of point {shown(name)} must be 3 finite numbers [m], '
                             f'got {shown(point.offset_m)}')
        if name in self._points:
            raise ModelError(f'point {shown(name)} is already defined')
        parent = self.link_frame_id(point.link)
        link_frame = self.model.frames[parent]
        placement = link_frame.placement * pin.SE3(np.eye(3), offset)
        frame = pin.Frame(name, link_frame.parentJoint, parent, placement,
                          pin.FrameType.OP_FRAME)
        frame_id = self.model.addFrame(frame, False)
        self._data = self.model.createData()
        self._generation += 1              # states computed before hold the old data
        self._points[name] = frame_id
        return frame_id

    def copy(self) -> 'ArmModel':
        """Return an independent copy: its own Pinocchio model, data and points."""
        other = object.__new__(ArmModel)
        other.model = pin.Model(self.model)
        other.joint_names = self.joint_names
        other.lower_limits_rad = self.lower_limits_rad      # read-only arrays
        other.upper_limits_rad = self.upper_limits_rad
        other.speed_limits_rad_s = self.speed_limits_rad_s
        other._n = self._n
        other._data = other.model.createData()
        other._generation = 0
        other._points = dict(self._points)
        return other

    def frame_id(self, name: str) -> int:
        """Return the id of a registered point or of a link frame."""
        if name in self._points:
            return self._points[name]
        return self.link_frame_id(name)

    def check_configuration(self, q: npt.ArrayLike) -> np.ndarray:
        """Return ``q`` as a read-only float array of shape (n,), or raise `InvalidInput`."""
        q = np.array(q, dtype=float)
        if q.shape != (self._n,):
            raise InvalidInput(f'joint configuration must have shape ({self._n},), '
                               f'got {q.shape}')
        if not math.isfinite(sum(q.tolist())):  # a NaN or an inf makes the sum so (and fast)
            raise InvalidInput(f'joint configuration has a non-finite value: {q.tolist()}')
        q.setflags(write=False)
        return q

    def check_within_limits(self, q: npt.ArrayLike, what: str) -> np.ndarray:
        """
        Return ``q`` checked (`check_configuration`) and within the angle limits [rad].

        Raises `InvalidInput` naming ``what`` and every joint outside, with its value and
        limits: a run must not start where the arm cannot be.
        """
        q = self.check_configuration(q)
        outside = [f'{name} = {value:g} not in [{lo:.4f}, {hi:.4f}]'
                   for name, value, lo, hi in zip(self.joint_names, q.tolist(),
                                                  self.lower_limits_rad, self.upper_limits_rad)
                   if not lo <= value <= hi]
        if outside:
            raise InvalidInput(f'{what} is outside the joint limits [rad]: {"; ".join(outside)}')
        return q

    def compute(self, q: npt.ArrayLike, hessians: bool = False) -> 'KinematicState':
        """Run forward kinematics and joint Jacobians (and kinematic Hessians) once at ``q``."""
        q = self.check_configuration(q)
        pin.computeJointJacobians(self.model, self._data, q)
        pin.updateFramePlacements(self.model, self._data)
        if hessians:
            pin.computeJointKinematicHessians(self.model, self._data)
        self._generation += 1
        return KinematicState(self, q, self._generation)

    def _live_data(self, generation: int) -> pin.Data:
        if generation != self._generation:
            raise StaleStateError(
                'this KinematicState belongs to an earlier configuration; the model has '
                'evaluated another one since (copy what you need before the next compute)')
        return self._data


class KinematicState:
    """Read-only view of one configuration's kinematics (valid until the next `compute`)."""

    q: np.ndarray

    def __init__(self, arm: ArmModel, q: np.ndarray, generation: int) -> None:
        self._arm = arm
        self._generation = generation
        self.q = q

    @property
    def data(self) -> pin.Data:
        """Pinocchio data of this configuration (read it, do not modify it)."""
        return self._arm._live_data(self._generation)

    def placement(self, frame: str) -> pin.SE3:
        """Pose of ``frame`` in the base frame ``B`` (a copy)."""
        data = self._arm._live_data(self._generation)
        return pin.SE3(data.oMf[self._arm.frame_id(frame)])

    def position(self, frame: str) -> np.ndarray:
        """Origin of ``frame`` in ``B`` [m], shape (3,)."""
        return self.placement(frame).translation.copy()

    def rotation(self, frame: str) -> np.ndarray:
        """Orientation of ``frame`` in ``B``, shape (3, 3)."""
        return self.placement(frame).rotation.copy()

    def jacobian(self, frame: str, reference: Reference = 'local',
                 translational: bool = False) -> np.ndarray:
        r"""
        Geometric Jacobian of ``frame``: shape (6, n) ``(v, omega)`` or (3, n) if translational.

        .. math:: V = J(\theta) \dot\theta
        """
        data = self._arm._live_data(self._generation)
        J = pin.getFrameJacobian(self._arm.model, data, self._arm.frame_id(frame),
                                 _PIN_REFERENCE[reference])
        return J[:3] if translational else J

    def frame_hessian(self, frame: str) -> np.ndarray:
        """
        Return the derivative of the LOCAL Jacobian of ``frame``, shape (6, n, n).

        ``dJ[a, j, i] = dJ[a, j] / dtheta_i``. Needs ``compute(q, hessians=True)``.
        Pinocchio 4.1's Python binding returns the column-major tensor with row-major
        strides; it is re-read here in Fortran order (checked against central differences
        in test/test_kinematics.py).
        """
        data = self._arm._live_data(self._generation)
        n = self._arm.n
        raw = pin.getFrameKinematicHessian(self._arm.model, data, self._arm.frame_id(frame),
                                           pin.LOCAL)
        return np.reshape(raw.ravel(order='K'), (6, n, n), order='F')

    def frame_hessian_matrix(self, frame: str) -> np.ndarray:
        """
        Return the same derivatives as `frame_hessian`, laid out as a matrix ``D`` (n, 6 n).

        ``D[i, 6 j + a] = dJ[a, j] / dtheta_i``: Pinocchio's own memory order, no copy, so a
        weighted sum over ``(a, j)`` for every ``i`` is one matrix product ``D @ w``.
        """
        data = self._arm._live_data(self._generation)
        n = self._arm.n
        raw = pin.getFrameKinematicHessian(self._arm.model, data, self._arm.frame_id(frame),
                                           pin.LOCAL)
        return raw.reshape(n, 6 * n)

    def point_position(self, point: PointFrame) -> np.ndarray:
        """Position in ``B`` [m] of a point fixed on a link, shape (3,)."""
        return self.placement(point.link).act(np.asarray(point.offset_m, dtype=float))

    def point_jacobian(self, point: PointFrame, reference: Reference = 'local',
                       translational: bool = False) -> np.ndarray:
        """Jacobian of a point fixed on a link (axes of that link), shape (6, n) or (3, n)."""
        data = self._arm._live_data(self._generation)
        link = self._arm.model.frames[self._arm.link_frame_id(point.link)]
        placement = link.placement * pin.SE3(np.eye(3), np.asarray(point.offset_m, float))
        J = pin.getFrameJacobian(self._arm.model, data, link.parentJoint, placement,
                                 _PIN_REFERENCE[reference])
        return J[:3] if translational else J


def _read_only(values: npt.ArrayLike) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array
