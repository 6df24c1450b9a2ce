"""The constrained Jacobian and both manipulability indices (FORMULATION.md section 3).

`ConstrainedArm.evaluate` computes, once per configuration, everything the controllers,
the analysis tools and the CLI read: ``J_C``, ``J_E``, ``M`` (or ``N``), ``J_er``,
``w_M``, ``w_C``, ``w_C^mu`` and their gradients with respect to the 7 joint angles.

Gradients use :math:`\\partial \\sqrt{\\det(A)} / \\partial \\theta_i =
\\tfrac12 \\sqrt{\\det A}\\, \\mathrm{tr}(A^{-1} \\partial A / \\partial \\theta_i)` with
the exact Jacobian derivatives of `lie.body_jacobian_derivative`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from .constraint import ChainConstraint
from .errors import InvalidParameter, SingularConfiguration
from .kinematics import ArmModel, PointFrame
from .lie import body_jacobian_derivative

ConstrainedJacobian = Literal['paper', 'nullspace']
TOOL = 'tool'
CONSTRAINT_POINT = 'constraint_point'
SINGULAR_SIGMA_M = 1e-6
"""Below this smallest singular value [m] of ``J_C`` the constrained Jacobian is undefined."""
RANK_TOL_M2 = 1e-18
"""Smallest eigenvalue of ``J_er J_er^T`` [m^2] below which ``J_er`` counts as rank deficient."""


@dataclass(frozen=True)
class Evaluation:
    """Everything of FORMULATION.md section 3 at one configuration (arrays read-only).

    Frames: ``J_C`` in ``C``, ``J_E`` and ``J_er`` in ``E`` (body frames), ``J_p`` and
    positions in the base frame ``B``. Units: m, rad, m/rad.
    """

    q: np.ndarray                      # (7,) [rad]
    tool_position_m: np.ndarray        # (3,) p(theta) in B
    tool_rotation: np.ndarray          # (3, 3) R_E, E in B
    constraint_position_m: np.ndarray  # (3,) C in B
    constraint_normals_base: np.ndarray  # (m, 3) rows of H expressed in B
    J_C: np.ndarray                    # (3, k) paper eq. 1 (translational)
    J_E: np.ndarray                    # (3, 7) tool, frame E
    J_p: np.ndarray                    # (3, 7) tool, frame B
    M: np.ndarray                      # (k, r) maps u to joints 1..k, keeps H J_C M = 0
    J_er: np.ndarray                   # (3, r + n - k) paper eq. 7
    constraint_jacobian: np.ndarray    # (m, 7) [H J_C, 0]
    w_M: float                         # paper eq. 9 [m^3]
    w_C: float                         # paper eq. 10, undamped
    w_C_damped: float                  # w_C^mu (QP objective only)
    grad_w_M: np.ndarray               # (7,)
    grad_w_C: np.ndarray               # (7,)
    grad_w_C_damped: np.ndarray        # (7,)
    sigma_J_C: np.ndarray              # (3,) singular values of J_C [m]
    sigma_J_er: np.ndarray             # singular values of J_er
    constrained_jacobian: ConstrainedJacobian = field(default='paper')

    def constraint_velocity(self, theta_dot: npt.ArrayLike) -> np.ndarray:
        """Velocity of ``C`` along the constraint normals, ``H J_C theta_dot`` [m/s], (m,)."""
        return self.constraint_jacobian @ np.asarray(theta_dot, dtype=float)

    def null_basis(self) -> np.ndarray:
        """``N``: orthonormal basis of null(H J_C), shape (k, k - m) (``M`` in nullspace mode)."""
        if self.constrained_jacobian == 'nullspace':
            return self.M
        return _null_basis(self.J_C_constraint)

    @property
    def J_C_constraint(self) -> np.ndarray:
        """``H J_C``, shape (m, k)."""
        return self.constraint_jacobian[:, :self.J_C.shape[1]]


class ConstrainedArm:
    """An arm, its tool ``E`` and its chain constraint: evaluates section 3 per configuration."""

    arm: ArmModel
    tool: PointFrame
    constraint: ChainConstraint
    constrained_jacobian: ConstrainedJacobian
    wc_damping_m: float

    def __init__(self, arm: ArmModel, tool: PointFrame, constraint: ChainConstraint,
                 constrained_jacobian: ConstrainedJacobian = 'paper',
                 wc_damping_m: float = 0.01) -> None:
        if constrained_jacobian not in ('paper', 'nullspace'):
            raise InvalidParameter(
                f"constrained_jacobian must be 'paper' or 'nullspace', "
                f'got {constrained_jacobian!r}')
        if not (np.isfinite(wc_damping_m) and wc_damping_m >= 0.0):
            raise InvalidParameter(f'wc_damping must be >= 0 [m], got {wc_damping_m!r}')
        self.arm = arm
        self.tool = tool
        self.constraint = constraint
        self.constrained_jacobian = constrained_jacobian
        self.wc_damping_m = float(wc_damping_m)
        self._tool_id = arm.add_point(TOOL, tool)
        self._point_id = arm.add_point(CONSTRAINT_POINT, constraint.point)

    def evaluate(self, q: npt.ArrayLike) -> Evaluation:
        """Evaluate section 3 at ``q`` [rad]; raise `SingularConfiguration` where undefined."""
        state = self.arm.compute(q)
        k, H, n = self.constraint.k, self.constraint.H, self.arm.n
        J6 = np.stack((state.jacobian(TOOL, 'local'), state.jacobian(CONSTRAINT_POINT, 'local')))
        tool = state.placement(TOOL)
        point = state.placement(CONSTRAINT_POINT)
        dJE, dJC = body_jacobian_derivative(J6)              # (n, 3, n) each
        dJC = dJC[:, :, :k]
        J_E, J_C = J6[0, :3], J6[1, :3, :k]
        J_E1, J_E2, dJE1, dJE2 = J_E[:, :k], J_E[:, k:], dJE[:, :, :k], dJE[:, :, k:]

        lam, V = np.linalg.eigh(J_C @ J_C.T)                 # sigma_i^2, ascending
        if lam[0] < SINGULAR_SIGMA_M ** 2:
            raise SingularConfiguration(
                f'J_C is singular at q = {np.round(state.q, 4).tolist()} (smallest singular '
                f'value {np.sqrt(max(lam[0], 0.0)):.3g} m < {SINGULAR_SIGMA_M} m)')
        w_M = float(np.sqrt(np.prod(lam)))
        HJC = H @ J_C
        if self.constrained_jacobian == 'paper':
            # s = 0: exact pseudo-inverse (w_C); s = 1: damped, mu = wc_damping (w_C^mu).
            mu2 = np.array([[0.0], [self.wc_damping_m ** 2]])
            B = (V / (lam + mu2)[:, None, :]) @ V.T           # (2, 3, 3) (J_C J_C^T + mu^2)^-1
            P = J_C.T @ B                                       # (2, k, 3)
            J_C_pinv = P[0]
            G, dG = _paper_projector(J_C, dJC, self.constraint.H_null, P, B)
            M = J_C_pinv @ self.constraint.H_null
        else:
            J_C_pinv = J_C.T @ ((V / lam) @ V.T)
            G, dG = _nullspace_projector(HJC, H @ dJC)
            M = _null_basis(HJC)
            G, dG = G[None], dG[None]
        grad_w_M = w_M * np.einsum('ja,iaj->i', J_C_pinv, dJC)
        w, grad, lam_er = _constrained_index(J_E1, J_E2, dJE1, dJE2, G, dG)
        J_er = np.hstack((J_E1 @ M, J_E2))

        constraint_jacobian = np.zeros((H.shape[0], n))
        constraint_jacobian[:, :k] = HJC
        return Evaluation(
            q=state.q,
            tool_position_m=_ro(tool.translation.copy()),
            tool_rotation=_ro(tool.rotation.copy()),
            constraint_position_m=_ro(point.translation.copy()),
            constraint_normals_base=_ro(H @ point.rotation.T),
            J_C=_ro(J_C), J_E=_ro(J_E), J_p=_ro(tool.rotation @ J_E),
            M=_ro(M), J_er=_ro(J_er),
            constraint_jacobian=_ro(constraint_jacobian),
            w_M=w_M, w_C=float(w[0]), w_C_damped=float(w[-1]),
            grad_w_M=_ro(grad_w_M), grad_w_C=_ro(grad[0]), grad_w_C_damped=_ro(grad[-1]),
            sigma_J_C=_ro(np.sqrt(lam[::-1])),
            sigma_J_er=_ro(np.sqrt(np.maximum(lam_er[0, ::-1], 0.0))),
            constrained_jacobian=self.constrained_jacobian)


def _paper_projector(J_C: np.ndarray, dJC: np.ndarray, H_null: np.ndarray, P: np.ndarray,
                     B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return ``G = M M^T`` (s, k, k) and ``dG/dtheta_i`` (s, n, k, k) for ``M = P Λ#``.

    ``P`` (s, k, 3) stacks :math:`P = J_C^T (J_C J_C^T + \mu^2 I)^{-1}` for ``s`` dampings
    and ``B`` (s, 3, 3) the inverses in it; :math:`\mu = 0` gives :math:`J_C^+`.

    .. math:: dP = dJ_C^T B - P (dJ_C J_C^T + J_C dJ_C^T) B
    """
    dA = dJC @ J_C.T
    dA = dA + dA.transpose(0, 2, 1)                            # (n, 3, 3)
    dP = dJC.transpose(0, 2, 1) @ B[:, None] - P[:, None] @ dA @ B[:, None]   # (s, n, k, 3)
    KPt = (H_null @ H_null.T) @ P.transpose(0, 2, 1)           # Λ# Λ#^T P^T, (s, 3, k)
    G = P @ KPt
    dPKPt = dP @ KPt[:, None]
    return G, dPKPt + np.swapaxes(dPKPt, -1, -2)


def _nullspace_projector(HJC: np.ndarray, dHJC: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return ``G = N N^T = I - B^+ B`` and its derivatives (n, k, k), ``B = H J_C``."""
    Ginv = np.linalg.inv(HJC @ HJC.T)
    B_pinv = HJC.T @ Ginv
    G = np.eye(HJC.shape[1]) - B_pinv @ HJC
    dBBt = dHJC @ HJC.T
    dBBt = dBBt + dBBt.transpose(0, 2, 1)
    dB_pinv = dHJC.transpose(0, 2, 1) @ Ginv - B_pinv @ dBBt @ Ginv
    return G, -(dB_pinv @ HJC + B_pinv @ dHJC)


def _null_basis(B: np.ndarray) -> np.ndarray:
    """Orthonormal basis of null(B), shape (cols, cols - rank), B of full row rank."""
    _, _, Vt = np.linalg.svd(B)
    return Vt[B.shape[0]:].T


def _constrained_index(J_E1, J_E2, dJE1, dJE2, G, dG):
    """Return ``w_C`` (s,), its gradients (s, n) and the eigenvalues of ``J_er J_er^T`` (s, 3).

    ``J_er J_er^T = J_E1 G J_E1^T + J_E2 J_E2^T`` for each of the ``s`` projectors ``G``.

    .. math:: \partial w / \partial \theta_i = \tfrac12 w \, \mathrm{tr}(A^{-1} \partial A_i)
    """
    A = J_E1 @ G @ J_E1.T + J_E2 @ J_E2.T                      # (s, 3, 3)
    lam, V = np.linalg.eigh(A)
    dE = dJE1 @ G[:, None] @ J_E1.T + dJE2 @ J_E2.T            # (s, n, 3, 3)
    dA = dE + np.swapaxes(dE, -1, -2) + J_E1 @ dG @ J_E1.T
    full_rank = lam[:, 0] > RANK_TOL_M2
    # Where J_er has lost rank, w_C = 0 and its gradient is not defined (reported as 0).
    safe = np.where(full_rank[:, None], lam, 1.0)
    w = np.where(full_rank, np.sqrt(np.prod(safe, axis=1)), 0.0)
    A_inv = (V / safe[:, None, :]) @ np.swapaxes(V, -1, -2)
    grad = 0.5 * w[:, None] * np.einsum('sab,siba->si', A_inv, dA)
    return w, grad, lam


def _ro(array: np.ndarray) -> np.ndarray:
    """Mark a freshly computed array read-only (no copy)."""
    array.setflags(write=False)
    return array
