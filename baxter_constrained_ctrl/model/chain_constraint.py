"""
The chain constraint ``H v_C = 0`` on a point of the arm (FORMULATION.md section 2).

The constraint point ``C`` is a link frame translated by an offset in that link's axes;
``H`` holds ``m`` orthonormal rows expressed in ``C`` (m = 1 plane, 2 line, 3 point);
``k`` is the number of joints before the constraint (the paper's frame ``F_k``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from .kinematics import ArmModel, PointFrame
from ..errors import InvalidConstraint, ModelError, shown

ORTHONORMAL_TOL = 1e-9
PLANE_ORTHOGONAL_TOL = 1e-6
"""A given plane's rows, each scaled to unit length, are orthogonal to this (`plane_rows`)."""


class ConstraintAnchor(NamedTuple):
    r"""
    Where the constraint is placed in the base frame ``B`` (section 9).

    ``p_C0`` (3,) [m] is a point of the plane (line, point) and ``H_B`` (m, 3) its
    orthonormal rows, both in ``B``; ``R_C0`` (3, 3) is a rotation with
    ``H_B = H R_{C0}^T``. Placed at the start pose (`ConstrainedArm.anchor_at`) these are
    ``C``'s position and orientation there; given in ``B`` (`ConstraintAnchor.placed`),
    ``R_C0`` is made to fit. At a pose with orientation ``R_C`` the rows acting on
    ``C``'s body-frame velocity are :math:`H_{eff} = H_B R_C = H R_{C0}^T R_C`.
    """

    p_C0: np.ndarray
    R_C0: np.ndarray
    H_B: np.ndarray

    @classmethod
    def placed(cls, H: npt.ArrayLike, point_m: npt.ArrayLike,
               normals_base: npt.ArrayLike) -> 'ConstraintAnchor':
        """
        Return the anchor of the plane (line, point) through ``point_m`` (3,) [m] in ``B``.

        ``normals_base`` is ``H_B`` as `plane_rows` returns it (m, 3), ``H`` (m, 3) the
        constraint's rows in ``C``. ``R_C0`` maps each row of ``H`` onto the same row of
        ``H_B``: both completed to right-handed orthonormal bases, ``R_C0 = B^T F``. For
        a point (m = 3) of the other handedness the last row of ``H_B`` changes sign (a
        row's sign does not change the constraint).
        """
        H = np.asarray(H, dtype=float)
        H_B = np.array(normals_base, dtype=float)
        frame_C, frame_B = _right_handed(H), _right_handed(H_B)
        if H.shape[0] == 3 and np.linalg.det(frame_C) * np.linalg.det(frame_B) < 0:
            H_B[2] *= -1.0
            frame_B = H_B
        return cls(np.array(point_m, dtype=float), frame_B.T @ frame_C, H_B)

    def deviation_m(self, p_C: np.ndarray) -> np.ndarray:
        """``g = H_B (p_C - p_C0)`` [m], shape (m,): how far ``C`` is off the plane."""
        return self.H_B @ (p_C - self.p_C0)

    def distance_m(self, p_C: np.ndarray) -> float:
        """``|g|`` [m]: the distance of ``C`` from the plane (line, point)."""
        return float(np.linalg.norm(self.deviation_m(p_C)))


@dataclass(frozen=True)
class ChainConstraint:
    """
    A validated constraint description; build it with `ChainConstraint.create`.

    ``point`` is the constraint point ``C`` (link + offset [m]); joints 1..``k`` move
    ``C``, joints k+1..n do not; ``H`` (m, 3) has orthonormal rows in frame ``C``;
    ``H_null`` (3, 3 - m) is an orthonormal basis of null(H), the paper's ``Λ#``.
    """

    point: PointFrame
    k: int
    H: np.ndarray = field(repr=False)
    H_null: np.ndarray = field(repr=False)

    @property
    def m(self) -> int:
        """Dimension of the constraint (rows of ``H``)."""
        return self.H.shape[0]

    @classmethod
    def create(cls, arm: ArmModel, link: str, offset_m: npt.ArrayLike, k: int,
               normals: npt.ArrayLike) -> 'ChainConstraint':
        """
        Check a description against ``arm`` and return the constraint.

        ``normals`` is ``H``: a flat list of 3m numbers or an (m, 3) array, rows in ``C``.
        Raises `InvalidConstraint` saying what is wrong.
        """
        try:
            joints_moving_link = arm.link_joint_index(link)
        except ModelError as exc:
            raise InvalidConstraint(f'constraint link: {exc}') from None
        offset = np.asarray(offset_m, dtype=float)
        if offset.shape != (3,) or not np.all(np.isfinite(offset)):
            raise InvalidConstraint(
                f'constraint offset must be 3 finite numbers [m], got {shown(offset_m)}')
        if isinstance(k, bool) or int(k) != k:
            raise InvalidConstraint(f'constraint k must be an integer, got {shown(k)}')
        k = int(k)
        if not 1 <= k <= arm.n - 1:
            raise InvalidConstraint(f'constraint k must be in 1..{arm.n - 1}, got {k}')
        if k != joints_moving_link:
            raise InvalidConstraint(
                f'constraint k = {k} is inconsistent with link {shown(link)}, which is moved '
                f'by joints 1..{joints_moving_link} (k must be {joints_moving_link})')
        H = _normal_rows(normals)
        _, _, vt = np.linalg.svd(H)
        H_null = np.ascontiguousarray(vt[H.shape[0]:].T)
        H.setflags(write=False)
        H_null.setflags(write=False)
        return cls(PointFrame(link, tuple(float(x) for x in offset)), k, H, H_null)


def plane_rows(normals_base: npt.ArrayLike, m: int, what: str) -> np.ndarray:
    """
    Return the rows ``H_B`` (m, 3) of a plane (line, point) given in the base frame.

    ``normals_base`` is a flat list of 3m numbers; each row is scaled to unit length, and
    the rows must then be orthogonal (to 1e-6). ``what`` names them in the message of
    the `InvalidConstraint` raised otherwise.
    """
    rows = np.array(normals_base, dtype=float).reshape(-1)
    if rows.size != 3 * m:
        raise InvalidConstraint(
            f'{what} must be 3m = {3 * m} numbers ({m} row{"s" if m > 1 else ""} of 3, as '
            f'constraint_normals), got {rows.size}')
    if not np.all(np.isfinite(rows)):
        raise InvalidConstraint(f'{what} has a non-finite entry')
    rows = rows.reshape(m, 3)
    norms = np.linalg.norm(rows, axis=1)
    for i, norm in enumerate(norms):
        if norm < ORTHONORMAL_TOL:
            raise InvalidConstraint(f'{what}: row {i} has zero length')
    rows = rows / norms[:, None]
    gram = np.abs(rows @ rows.T - np.eye(m)).max()
    if gram > PLANE_ORTHOGONAL_TOL:
        raise InvalidConstraint(
            f'{what}: the rows, each of unit length, must be orthogonal, but |H_B H_B^T - I| '
            f'= {gram:.3g} (at most {PLANE_ORTHOGONAL_TOL:g})')
    return rows


def _right_handed(rows: np.ndarray) -> np.ndarray:
    """Return ``rows`` (m, 3), orthonormal, completed to a right-handed basis (3, 3)."""
    _, _, vt = np.linalg.svd(rows)
    frame = np.vstack((rows, vt[rows.shape[0]:]))
    if rows.shape[0] < 3 and np.linalg.det(frame) < 0:
        frame[2] *= -1.0
    return frame


def _normal_rows(normals: npt.ArrayLike) -> np.ndarray:
    """Return ``H`` (m, 3) from a flat or 2-D list, checking 1 <= m <= 3 and orthonormality."""
    H = np.array(normals, dtype=float)
    if H.ndim == 1:
        if H.size == 0 or H.size % 3:
            raise InvalidConstraint(
                f'constraint normals must be 3m numbers (m = 1..3), got {H.size}')
        H = H.reshape(-1, 3)
    if H.ndim != 2 or H.shape[1] != 3:
        raise InvalidConstraint(f'constraint H must have shape (m, 3), got {H.shape}')
    m = H.shape[0]
    if not 1 <= m <= 3:
        raise InvalidConstraint(f'constraint dimension m must be 1, 2 or 3, got {m}')
    if not np.all(np.isfinite(H)):
        raise InvalidConstraint('constraint H has a non-finite entry')
    norms = np.linalg.norm(H, axis=1)
    if np.any(norms < ORTHONORMAL_TOL):
        raise InvalidConstraint(
            f'constraint normal {int(np.argmin(norms))} has zero length')
    gram_error = np.abs(H @ H.T - np.eye(m)).max()
    if gram_error > ORTHONORMAL_TOL:
        raise InvalidConstraint(
            f'constraint rows must be orthonormal (H H^T = I), but |H H^T - I| = '
            f'{gram_error:.3g}')
    return H
