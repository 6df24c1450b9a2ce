"""Derivatives of body (LOCAL) Jacobians, from the Lie bracket of their columns.

For a serial chain, the body Jacobian ``J`` of a frame (columns ``J_j``, twists ordered
``(v, omega)``) satisfies

.. math:: \\partial J_j / \\partial \\theta_i = \\mathrm{ad}_{J_j} J_i  (i > j),\\quad 0  (i \\le j)

with :math:`\\mathrm{ad}_{(v_a, \\omega_a)} (v_b, \\omega_b) =
(\\omega_a \\times v_b - \\omega_b \\times v_a, \\omega_a \\times \\omega_b)`.
(Pinocchio 4.1's ``getFrameKinematicHessian(..., LOCAL)`` does not return this derivative
for an operational frame, measured against finite differences, so the identity is used
directly; it is checked against central differences in ``test/test_lie.py``.)
"""

from __future__ import annotations

import numpy as np


_LEVI_CIVITA = np.zeros((3, 3, 3))
_LEVI_CIVITA[0, 1, 2] = _LEVI_CIVITA[1, 2, 0] = _LEVI_CIVITA[2, 0, 1] = 1.0
_LEVI_CIVITA[0, 2, 1] = _LEVI_CIVITA[2, 1, 0] = _LEVI_CIVITA[1, 0, 2] = -1.0
_EPS_FLAT = _LEVI_CIVITA.reshape(3, 9)


def body_jacobian_derivative(J: np.ndarray) -> np.ndarray:
    """Return the translational rows of ``dJ/dtheta``: ``dJ[..., i, :, j] = dJ[:3, j]/dtheta_i``.

    ``J``: body Jacobian(s), shape (6, n) or (b, 6, n) for a batch of frames on the same
    chain, joints in chain order. Returns shape (n, 3, n), or (b, n, 3, n).

    .. math:: \partial v_j / \partial \theta_i = \omega_j \times v_i - \omega_i \times v_j
              \quad (i > j)
    """
    n = J.shape[-1]
    v, w = J[..., :3, :], J[..., 3:, :]
    # outer[..., a*3 + b, j, i] = w[a, j] v[b, i]; Wv[..., c, j, i] = (w_j x v_i)_c
    outer = w[..., :, None, :, None] * v[..., None, :, None, :]
    Wv = _EPS_FLAT @ outer.reshape(J.shape[:-2] + (9, n * n))
    Wv = Wv.reshape(J.shape[:-2] + (3, n, n))
    bracket = Wv - np.swapaxes(Wv, -1, -2)         # [..., c, j, i]
    return np.moveaxis(bracket, -1, -3) * _lower(n)


def _lower(n: int) -> np.ndarray:
    """Mask (n, 1, n): 1 where the differentiating joint i comes after column j."""
    if n not in _LOWER:
        _LOWER[n] = np.tril(np.ones((n, n)), -1)[:, None, :]
    return _LOWER[n]


_LOWER: dict[int, np.ndarray] = {}
