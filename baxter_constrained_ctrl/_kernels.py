"""
The dense algebra of `ConstrainedArm.evaluate` (paper's ``M``), compiled with Numba.

The same formulas as doc/gradients.md, for the undamped (s = 0) and the damped (s = 1)
pseudo-inverse in one pass. Called with Pinocchio's LOCAL Jacobians of ``E`` and ``C`` and
their kinematic Hessians laid out as ``D[i, 6 j + a] = dJ[a, j] / dtheta_i``. At 3 x 4
sizes NumPy's per-call overhead (2-16 us a call here) is the whole cost; compiled, the
pass takes a few microseconds. Compiled on first use and cached next to this file.
"""

from __future__ import annotations

import numba
import numpy as np

RANK_TOL_M2 = 1e-18
"""Squared smallest singular value of ``J_er`` [m^2] below which it counts as rank deficient."""


@numba.njit(cache=True)
def _weighted_hessian(D: np.ndarray, W: np.ndarray, cols: int) -> np.ndarray:
    """``out[i] = sum_{a < 3, j < cols} D[i, 6 j + a] W[a, j]``."""
    n = D.shape[0]
    out = np.zeros(n)
    for i in range(n):
        acc = 0.0
        for j in range(cols):
            for a in range(3):
                acc += D[i, 6 * j + a] * W[a, j]
        out[i] = acc
    return out


@numba.njit(cache=True)
def paper_evaluation(J_E6, J_C6, D_E, D_C, H, H_null, K, R_E, R_C, mu2, k, singular_sigma,
                     gradients):
    """
    Evaluate the paper's constrained Jacobian, both indices and their gradients.

    Returns (ok, sigma, M, J_er, w (2,), sigma_er (3,), grad_w_M, grad (2, n), HJC_full,
    J_p, normals_base).

    ``ok`` is False (and the rest zeros) where the smallest singular value of ``J_C`` is
    below ``singular_sigma`` [m].
    """
    n = J_E6.shape[1]
    r = H_null.shape[1]
    J_E = np.ascontiguousarray(J_E6[:3, :])
    J_C = np.ascontiguousarray(J_C6[:3, :k])
    J_E1 = np.ascontiguousarray(J_E[:, :k])
    J_E2 = np.ascontiguousarray(J_E[:, k:])
    cols_er = r + n - k
    U, sigma, Vt = np.linalg.svd(J_C)
    HJC_full = np.zeros((H.shape[0], n))
    HJC_full[:, :k] = H @ J_C                                    # [H J_C, 0]
    J_p = R_E @ J_E                                              # tool Jacobian in B
    normals_base = H @ np.ascontiguousarray(R_C.T)               # rows of H in B
    M = np.zeros((k, r))
    J_er = np.zeros((3, cols_er))
    w = np.zeros(2)
    sigma_er0 = np.zeros(3)
    grad_w_M = np.zeros(n)
    grad = np.zeros((2, n))
    if sigma[2] < singular_sigma:
        return (False, sigma, M, J_er, w, sigma_er0, grad_w_M, grad, HJC_full, J_p,
                normals_base)
    Vr = np.ascontiguousarray(Vt[:3, :].T)                      # (k, 3)
    J_C_pinv = (Vr / sigma) @ U.T
    M = J_C_pinv @ H_null
    w_M = sigma[0] * sigma[1] * sigma[2]
    for s in range(2):
        s2 = sigma * sigma + (mu2 if s == 1 else 0.0)
        B = (U / s2) @ U.T                                       # (J_C J_C^T + mu^2)^-1
        P = (Vr * (sigma / s2)) @ U.T                            # (k, 3)
        KPt = K @ np.ascontiguousarray(P.T)                      # (3, k)
        G = P @ KPt                                              # (k, k)
        Ms = P @ H_null                                          # (k, r)
        Jer = np.zeros((3, cols_er))
        Jer[:, :r] = J_E1 @ Ms
        Jer[:, r:] = J_E2
        Ue, se, _ = np.linalg.svd(Jer)
        if s == 0:
            J_er = Jer
            sigma_er0 = se
        if se[2] * se[2] <= RANK_TOL_M2:
            continue                                             # rank lost: w = 0, grad 0
        w[s] = se[0] * se[1] * se[2]
        if not gradients:
            continue
        A_inv = (Ue / (se * se)) @ Ue.T                          # (J_er J_er^T)^-1
        JG = np.zeros((3, n))
        JG[:, :k] = J_E1 @ G
        JG[:, k:] = J_E2
        Y = A_inv @ JG                                           # (3, n)
        S = J_E1.T @ A_inv @ J_E1                                # (k, k)
        BZ = B @ KPt @ S                                         # (3, k)
        W = BZ @ P                                               # (3, 3)
        Q = BZ - (W.T + W) @ J_C                                 # (3, k)
        grad[s] = w[s] * (_weighted_hessian(D_E, Y, n) + _weighted_hessian(D_C, Q, k))
    if gradients:
        grad_w_M = w_M * _weighted_hessian(D_C, np.ascontiguousarray(J_C_pinv.T), k)
    return True, sigma, M, J_er, w, sigma_er0, grad_w_M, grad, HJC_full, J_p, normals_base
