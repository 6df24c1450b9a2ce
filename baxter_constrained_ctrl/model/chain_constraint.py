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


class ConstraintAnchor(NamedTuple):
    r"""
    Where the constraint was placed in the base frame when tracking started (section 9).

    ``p_C0`` (3,) [m] and ``R_C0`` (3, 3) are the position and orientation of ``C`` in
    ``B`` at the start pose. The plane (line, point) is fixed in ``B``:
    ``H_B = H R_{C0}^T`` (m, 3); at a pose with orientation ``R_C`` the rows acting on
    ``C``'s body-frame velocity are :math:`H_{eff} = H_B R_C = H R_{C0}^T R_C`.
    """

    p_C0: np.ndarray
    R_C0: np.ndarray
    H_B: np.ndarray

    def deviation_m(self, p_C: np.ndarray) -> np.ndarray:
        """``g = H_B (p_C - p_C0)`` [m], shape (m,): how far ``C`` is off the start plane."""
        return self.H_B @ (p_C - self.p_C0)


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
