r"""
The constrained Jacobian and both manipulability indices (FORMULATION.md section 3).

`ConstrainedArm.evaluate` computes, once per configuration, everything the controllers,
the analysis tools and the CLI read: ``J_C``, ``J_E``, ``M`` (or ``N``), ``J_er``,
``w_M``, ``w_C``, ``w_C^mu`` and their gradients with respect to the 7 joint angles.

Gradients are exact: :math:`\partial w / \partial \theta_i = w\,
\mathrm{tr}(J^+ \partial J / \partial \theta_i)` for :math:`w = \sqrt{\det(J J^T)}`,
with the Jacobian derivatives from Pinocchio's kinematic Hessians (doc/gradients.md).
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin
from scipy.linalg import lapack

from ._kernels import anchor_gradient_paper, null_basis, paper_evaluation, RANK_TOL_M2
from .chain_constraint import ChainConstraint, ConstraintAnchor
from .kinematics import ArmModel, PointFrame
from ..errors import InvalidParameter, shown, SingularConfiguration

ConstrainedJacobian = Literal['paper', 'nullspace']
TOOL = 'tool'
CONSTRAINT_POINT = 'constraint_point'
SINGULAR_SIGMA_M = 1e-6
"""Below this smallest singular value [m] of ``J_C`` the constrained Jacobian is undefined."""


class Evaluation(NamedTuple):
    r"""
    Everything of FORMULATION.md section 3 at one configuration (arrays read-only).

    Frames: ``J_C`` in ``C``, ``J_E`` and ``J_er`` in ``E`` (body frames), ``J_p`` and
    positions in the base frame ``B``. Units: m, rad, m/rad. The paper's equations:

    .. math::
        \dot\theta_{1..k} = M u,\ M = J_C^+ \Lambda^\# \quad (5) \qquad
        J_{er} = [J_{E1} M,\ J_{E2}] \quad (7)

        w_M = \sqrt{\det(J_C J_C^T)} \quad (9) \qquad
        w_C = \sqrt{\det(J_{er} J_{er}^T)} \quad (10)

    ``Lambda#`` is the null basis of ``H`` (of ``H_eff`` with a world anchor, section 9).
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
    N: np.ndarray                      # (k, k - m) orthonormal basis of null(H J_C)
    J_er: np.ndarray                   # (3, r + n - k) paper eq. 7
    constraint_jacobian: np.ndarray    # (m, 7) [H J_C, 0]
    w_M: float                         # paper eq. 9 [m^3]
    w_C: float                         # paper eq. 10, undamped
    w_C_damped: float                  # w_C^mu (QP objective only)
    grad_w_M: np.ndarray | None        # (7,), None if evaluated without gradients
    grad_w_C: np.ndarray | None        # (7,)
    grad_w_C_damped: np.ndarray | None  # (7,)
    sigma_J_C: np.ndarray              # (3,) singular values of J_C [m]
    sigma_J_er: np.ndarray             # singular values of J_er
    constrained_jacobian: ConstrainedJacobian = 'paper'
    constraint_rows: np.ndarray | None = None   # (m, 3) H_eff in C (H in body mode)
    constraint_error_m: np.ndarray | None = None  # (m,) g = H_B (p_C - p_C0), 0 in body mode
    constraint_rotation: np.ndarray | None = None  # (3, 3) R_C, C in B

    def constraint_velocity(self, theta_dot: npt.ArrayLike) -> np.ndarray:
        """Velocity of ``C`` along the constraint normals, ``H J_C theta_dot`` [m/s], (m,)."""
        return self.constraint_jacobian @ np.asarray(theta_dot, dtype=float)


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
                f'got {shown(constrained_jacobian)}')
        if not (np.isfinite(wc_damping_m) and wc_damping_m >= 0.0):
            raise InvalidParameter(f'wc_damping must be >= 0 [m], got {shown(wc_damping_m)}')
        self.arm = arm.copy()              # the tool and C become frames of our own copy
        self.tool = tool
        self.constraint = constraint
        self.constrained_jacobian = constrained_jacobian
        self.wc_damping_m = float(wc_damping_m)
        self._tool_id = self.arm.add_point(TOOL, tool)
        self._point_id = self.arm.add_point(CONSTRAINT_POINT, constraint.point)
        self._K = constraint.H_null @ constraint.H_null.T      # Λ# Λ#^T = I - H^T H
        self._no_hessian = np.zeros((arm.n, 6 * arm.n))
        self._mu2 = self.wc_damping_m ** 2
        self._layout, self._size = _layout(constraint.m, constraint.k, arm.n,
                                           constraint.H_null.shape[1]
                                           if constrained_jacobian == 'paper'
                                           else constraint.k - constraint.m)

    def _refuse_singular(self, q: np.ndarray, sigma: np.ndarray) -> None:
        raise SingularConfiguration(
            f'J_C is singular at q = {np.round(q, 4).tolist()} (smallest singular '
            f'value {sigma[-1]:.3g} m < {SINGULAR_SIGMA_M} m)')

    def _nullspace(self, state, J_E, J_C, HJC, gradients, H):
        """Section 3 with N, an orthonormal basis of null(H J_C), in place of M (NumPy)."""
        k, n = self.constraint.k, self.arm.n
        J_E1, J_E2 = J_E[:, :k], J_E[:, k:]
        U, sigma, Vt = _svd(J_C)
        if sigma[-1] < SINGULAR_SIGMA_M:
            self._refuse_singular(state.q, sigma)
        J_C_pinv = (Vt[:3].T / sigma) @ U.T
        HJC_pinv = np.linalg.pinv(HJC)
        G = np.eye(k) - HJC_pinv @ HJC                           # N N^T
        N = null_basis(np.ascontiguousarray(HJC))
        J_er = np.hstack((J_E1 @ N, J_E2))
        U_er, sigma_er, _ = _svd(J_er)
        # Where J_er has lost rank, w_C = 0 and its gradient is not defined (reported as 0).
        full_rank = sigma_er[-1] ** 2 > RANK_TOL_M2
        w = float(np.prod(sigma_er)) if full_rank else 0.0
        if not gradients:
            return sigma, N, J_er, w, sigma_er, None, None
        D_C = state.frame_hessian_matrix(CONSTRAINT_POINT)
        grad_w_M = float(np.prod(sigma)) * (D_C @ _pad_linear(J_C_pinv.T[None], n))[:, 0]
        grad = np.zeros(n)
        if full_rank:
            A_inv = (U_er / sigma_er ** 2) @ U_er.T
            # dw/dtheta_i = w (<Y, dJ_E/dtheta_i> + <Q, dJ_C/dtheta_i>), doc/gradients.md;
            # tr(S dG) / 2 with dG = -(G dB^T B^+T + B^+ dB G), dB = H dJ_C
            Y = A_inv @ np.hstack((J_E1 @ G, J_E2))
            S = J_E1.T @ A_inv @ J_E1
            Q = -(H.T @ HJC_pinv.T) @ S @ G
            D_E = state.frame_hessian_matrix(TOOL)
            grad = w * (D_E @ _pad_linear(Y[None], n) + D_C @ _pad_linear(Q[None], n))[:, 0]
        return sigma, N, J_er, w, sigma_er, grad_w_M, grad

    def anchor_at(self, evaluation: Evaluation) -> ConstraintAnchor:
        """Return the world anchor of section 9 at ``evaluation``'s pose (``p_C0``, ``R_C0``)."""
        R_C0 = np.array(evaluation.constraint_rotation)
        return ConstraintAnchor(np.array(evaluation.constraint_position_m), R_C0,
                                self.constraint.H @ R_C0.T)

    def tool_jacobian(self, q: npt.ArrayLike) -> np.ndarray:
        """Return ``J_p(q)``: the tool point's translational Jacobian in ``B``, (3, n) [m/rad]."""
        return self.arm.compute(q).jacobian(TOOL, 'base', translational=True)

    def evaluate(self, q: npt.ArrayLike, gradients: bool = True,
                 anchor: ConstraintAnchor | None = None) -> Evaluation:
        r"""
        Evaluate section 3 at ``q`` [rad]; raise `SingularConfiguration` where undefined.

        With ``gradients=False`` (all the closed-form scheme needs) the three gradient
        fields are None and the kinematic Hessians are not computed. With an ``anchor``
        (``constraint_anchor: world``, section 9) the constraint rows are
        :math:`H_{eff} = H R_{C0}^T R_C(\theta)`, ``M``, ``N``, ``J_er`` and ``w_C`` use
        them, the gradients include their dependence on ``theta``, and
        ``constraint_error_m`` is :math:`g = H R_{C0}^T (p_C - p_{C0})`.
        """
        state = self.arm.compute(q, hessians=gradients)
        k, n = self.constraint.k, self.arm.n
        H, H_null, K = self.constraint.H, self.constraint.H_null, self._K
        model, data = self.arm.model, state.data
        J_E6 = pin.getFrameJacobian(model, data, self._tool_id, pin.LOCAL)
        J_C6 = pin.getFrameJacobian(model, data, self._point_id, pin.LOCAL)
        T_E, T_C = data.oMf[self._tool_id].homogeneous, data.oMf[self._point_id].homogeneous
        R_C = T_C[:3, :3]
        if anchor is None:
            error = np.zeros(self.constraint.m)
        else:
            R_rel = anchor.R_C0.T @ R_C                 # C now, in C at the start
            # H_eff; read-only as the body rows are: the kernels then take one set of
            # argument types, compiled once (the world anchor's own doubled compile time)
            H = _read_only(H @ R_rel)
            H_null = _read_only(R_rel.T @ H_null)
            K = np.ascontiguousarray(R_rel.T @ K @ R_rel)
            error = anchor.deviation_m(T_C[:3, 3])
        out = np.empty(self._size)
        if self.constrained_jacobian == 'paper':
            D_E, D_C = self._no_hessian, self._no_hessian
            if gradients:
                D_E = state.frame_hessian_matrix(TOOL)
                D_C = state.frame_hessian_matrix(CONSTRAINT_POINT)
            ok = paper_evaluation(J_E6, J_C6, D_E, D_C, H, H_null, K,
                                  T_E, T_C, self._mu2, k, SINGULAR_SIGMA_M, gradients, out)
        else:
            J_C, J_E = J_C6[:3, :k], J_E6[:3]
            HJC = H @ J_C
            sigma, N, J_er, w, sigma_er, grad_w_M, grad = self._nullspace(
                state, J_E, J_C, HJC, gradients, H)
            constraint_jacobian = np.zeros((H.shape[0], n))
            constraint_jacobian[:, :k] = HJC
            R_E = T_E[:3, :3]
            parts = _views(out, self._layout)
            for name, value in (
                    ('p_E', T_E[:3, 3]), ('R_E', R_E), ('p_C', T_C[:3, 3]),
                    ('normals_base', H @ T_C[:3, :3].T), ('J_C', J_C), ('J_E', J_E),
                    ('J_p', R_E @ J_E), ('M', N), ('N', N), ('J_er', J_er),
                    ('constraint_jacobian', constraint_jacobian), ('sigma', sigma),
                    ('sigma_er', sigma_er), ('w', (np.prod(sigma), w, w)),
                    ('grad_w_M', 0.0 if grad_w_M is None else grad_w_M),
                    ('grad', 0.0 if grad is None else (grad, grad))):
                parts[name][...] = value
            ok = True
        if anchor is not None and gradients and ok:
            self._add_anchor_gradient(out, J_C6, H, H_null)
        # one read-only buffer: every field below is a view of it
        out.setflags(write=False)
        v = _views(out, self._layout)
        w, grad = v['w'], v['grad']
        if not ok:
            self._refuse_singular(state.q, v['sigma'])
        return Evaluation(
            q=state.q, tool_position_m=v['p_E'], tool_rotation=v['R_E'],
            constraint_position_m=v['p_C'], constraint_normals_base=v['normals_base'],
            J_C=v['J_C'], J_E=v['J_E'], J_p=v['J_p'], M=v['M'], N=v['N'], J_er=v['J_er'],
            constraint_jacobian=v['constraint_jacobian'],
            w_M=float(w[0]), w_C=float(w[1]), w_C_damped=float(w[2]),
            grad_w_M=v['grad_w_M'] if gradients else None,
            grad_w_C=grad[0] if gradients else None,
            grad_w_C_damped=grad[1] if gradients else None,
            sigma_J_C=v['sigma'], sigma_J_er=v['sigma_er'],
            constrained_jacobian=self.constrained_jacobian, constraint_rows=H,
            constraint_error_m=_read_only(error), constraint_rotation=_read_only(R_C))

    def _add_anchor_gradient(self, out: np.ndarray, J_C6: np.ndarray, H_eff: np.ndarray,
                             H_null: np.ndarray) -> None:
        r"""
        Add to ``out``'s gradients of ``w_C``, ``w_C^mu`` their part through ``H_eff(theta)``.

        With :math:`\partial R_C / \partial\theta_i = R_C [\omega_i]_\times` (``omega_i``
        the body angular Jacobian column of ``C``), :math:`\partial H_{eff} = H_{eff}
        [\omega_i]_\times`, and for :math:`w = \sqrt{\det A}`:
        :math:`\partial w / \partial\theta_i \mathrel{+}= -w\, \omega_i \cdot
        \mathrm{vex}(X)`, :math:`\mathrm{vex}(X) = (X_{23} - X_{32}, X_{31} - X_{13},
        X_{12} - X_{21})`, with ``X = S H_eff^T H_eff``, ``S = P^T J_E1^T A^-1 J_E1 P``,
        ``P`` the (damped) pseudo-inverse of ``J_C`` (paper); in nullspace mode
        ``X = J_C G S B^+ H_eff``, ``B = H_eff J_C``, ``G = N N^T``,
        ``S = J_E1^T A^-1 J_E1`` (doc/gradients.md).
        """
        parts = _views(out, self._layout)
        k = self.constraint.k
        J_C, J_E, w, grad = parts['J_C'], parts['J_E'], parts['w'], parts['grad']
        J_E1, J_E2 = J_E[:, :k], J_E[:, k:]
        omega = np.ascontiguousarray(J_C6[3:6])
        if self.constrained_jacobian == 'paper':           # compiled: 0.18 ms in NumPy
            anchor_gradient_paper(J_C, J_E, H_eff, H_null, omega, w, grad, self._mu2, k)
            return
        for row, index in enumerate((1, 2)):
            if w[index] == 0.0:
                continue
            B = H_eff @ J_C
            N = parts['N']
            G = N @ N.T
            J_er = np.hstack((J_E1 @ N, J_E2))
            S = J_E1.T @ np.linalg.solve(J_er @ J_er.T, J_E1)
            X = J_C @ G @ S @ np.linalg.pinv(B) @ H_eff
            vex = np.array([X[1, 2] - X[2, 1], X[2, 0] - X[0, 2], X[0, 1] - X[1, 0]])
            grad[row] -= w[index] * (vex @ omega)


def _read_only(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


def _layout(m: int, k: int, n: int, r: int) -> tuple[dict[str, tuple[slice, tuple]], int]:
    """
    Return the (slice, shape) of every part of an evaluation's flat buffer, and its size.

    The one description of the buffer that `paper_evaluation` fills (in this order) and
    that every reader takes its views from, by name. 1-D parts need no reshape (None).
    """
    shapes = {'p_E': (3,), 'R_E': (3, 3), 'p_C': (3,), 'normals_base': (m, 3),
              'J_C': (3, k), 'J_E': (3, n), 'J_p': (3, n), 'M': (k, r), 'N': (k, k - m),
              'J_er': (3, r + n - k), 'constraint_jacobian': (m, n), 'sigma': (3,),
              'sigma_er': (3,), 'w': (3,), 'grad_w_M': (n,), 'grad': (2, n)}
    layout, offset = {}, 0
    for name, shape in shapes.items():
        size = int(np.prod(shape))
        layout[name] = (slice(offset, offset + size), shape if len(shape) > 1 else None)
        offset += size
    return layout, offset


def _views(out: np.ndarray, layout: dict[str, tuple[slice, tuple]]) -> dict[str, np.ndarray]:
    """Return every part of ``out`` by name, as views shaped by ``layout``."""
    return {name: out[part] if shape is None else out[part].reshape(shape)
            for name, (part, shape) in layout.items()}


def _pad_linear(X: np.ndarray, n: int) -> np.ndarray:
    """
    Lay weights ``X`` (s, 3, c), c <= n, out as (6 n, s) columns.

    They pair with `KinematicState.frame_hessian_matrix` (index ``6 j + a``; the angular
    rows a = 3..5 are zero).
    """
    out = np.zeros((n, 6, X.shape[0]))
    out[:X.shape[2], :3, :] = X.transpose(2, 1, 0)
    return out.reshape(6 * n, X.shape[0])


def _svd(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Full SVD of a small matrix with LAPACK's dgesdd called directly.

    The same routine as ``numpy.linalg.svd`` without its per-call overhead, which
    dominates at 3 x 4.
    """
    U, sigma, Vt, info = lapack.dgesdd(A)
    if info != 0:
        raise SingularConfiguration(f'SVD failed (LAPACK dgesdd info {info})')
    return U, sigma, Vt
