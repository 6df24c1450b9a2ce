"""
The dense algebra of `ConstrainedArm.evaluate` (paper's ``M``), compiled with Numba.

The same formulas as doc/gradients.md, for the undamped (s = 0) and the damped (s = 1)
pseudo-inverse in one pass. Called with Pinocchio's LOCAL Jacobians of ``E`` and ``C`` and
their kinematic Hessians laid out as ``D[i, 6 j + a] = dJ[a, j] / dtheta_i``. At 3 x 4
sizes NumPy's per-call overhead (2-16 us a call here) is the whole cost, and so is LAPACK's
(5 us an SVD): products are plain loops and the SVD a 3-row Jacobi, so the whole pass takes
about 10 us. Also here: the closed-form command (eq. 8) and the limit scaling factor. Compiled
on first use and cached in ``__pycache__`` beside this file, or elsewhere where that is not
writable (`kernel_cache`); an install compiles them (setup.py), `factory.warm_up` loads them.
"""

from __future__ import annotations

import math

import numpy as np

from . import kernel_cache

RANK_TOL_M2 = 1e-18
"""Squared smallest singular value of ``J_er`` [m^2] below which it counts as rank deficient."""
JACOBI_TOL = 1e-15
"""Rows whose cosine is below this count as orthogonal in `row_svd`."""
JACOBI_MAX_SWEEPS = 30
"""`row_svd` converges quadratically: 4 to 6 sweeps for 3 rows."""
KERNELS: list = []
"""Every compiled function of this module, in the order of definition."""


def _compiled(**options):
    """``numba.njit`` with its on-disk cache, or without one where none can be written."""
    def compile_later(function):
        kernel = kernel_cache.njit_cached(function, **options)
        KERNELS.append(kernel)
        return kernel
    return compile_later


@_compiled()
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


@_compiled(inline='always')
def _mm(A, B):
    """Return ``A @ B`` by plain loops: at these sizes (3 x 7 at most) a BLAS call costs more."""
    n, m = A.shape[0], B.shape[1]
    out = np.zeros((n, m))
    for i in range(n):
        for p in range(A.shape[1]):
            a = A[i, p]
            for j in range(m):
                out[i, j] += a * B[p, j]
    return out


@_compiled(inline='always')
def _mv(A, x):
    """Return ``A @ x`` by plain loops (see `_mm`)."""
    out = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            out[i] += A[i, j] * x[j]
    return out


@_compiled()
def row_svd(A):
    """
    Return the singular values (descending) and left singular vectors of a 3-row ``A``.

    One-sided Jacobi (Hestenes) on the rows: plane rotations ``Q^T`` make the rows of
    ``X = Q^T A`` mutually orthogonal, then ``A = Q diag(|X_i|) V^T`` and ``U = Q``. Like
    LAPACK's SVD it keeps the singular values accurate to rounding relative to each one
    (not only to ``sigma_max``); for a 3 x 7 matrix it takes well under a microsecond,
    where a LAPACK call costs 5 us of overhead. Checked against LAPACK in the tests.
    """
    X = A.copy()
    rows, cols = X.shape
    Q = np.eye(rows)
    for _ in range(JACOBI_MAX_SWEEPS):
        rotated = False
        for i in range(rows - 1):
            for j in range(i + 1, rows):
                a = b = g = 0.0
                for c in range(cols):
                    a += X[i, c] * X[i, c]
                    b += X[j, c] * X[j, c]
                    g += X[i, c] * X[j, c]
                if abs(g) <= JACOBI_TOL * math.sqrt(a * b):
                    continue
                rotated = True
                zeta = (a - b) / (2.0 * g)
                t = -math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                cs = 1.0 / math.sqrt(1.0 + t * t)
                sn = cs * t
                for c in range(cols):
                    xi, xj = X[i, c], X[j, c]
                    X[i, c], X[j, c] = cs * xi - sn * xj, sn * xi + cs * xj
                for c in range(rows):
                    qi, qj = Q[c, i], Q[c, j]
                    Q[c, i], Q[c, j] = cs * qi - sn * qj, sn * qi + cs * qj
        if not rotated:
            break
    norms = np.sqrt((X * X).sum(axis=1))
    order = np.argsort(-norms)
    return norms[order], np.ascontiguousarray(Q[:, order])


@_compiled()
def null_basis(B):
    """
    Return an orthonormal basis of null(B), shape (k, k - m), for ``B`` (m, k) of rank m.

    The last k - m columns of the complete QR factor of ``B^T`` (Householder).
    """
    m, k = B.shape
    R = np.ascontiguousarray(B.T).copy()                        # (k, m)
    Q = np.eye(k)
    for j in range(m):
        v = R[j:, j].copy()
        v[0] += math.copysign(math.sqrt((v * v).sum()), v[0])
        v_norm2 = (v * v).sum()
        if v_norm2 == 0.0:
            continue
        for c in range(m):                                      # R <- (I - 2 v v^T / |v|^2) R
            f = 2.0 * (v * R[j:, c]).sum() / v_norm2
            R[j:, c] -= f * v
        for r in range(k):                                      # Q <- Q (I - 2 v v^T / |v|^2)
            f = 2.0 * (Q[r, j:] * v).sum() / v_norm2
            Q[r, j:] -= f * v
    return np.ascontiguousarray(Q[:, m:])


@_compiled()
def paper_evaluation(J_E6, J_C6, D_E, D_C, H, H_null, K, T_E, T_C, mu2, k, singular_sigma,
                     gradients, out):
    """
    Evaluate the paper's constrained Jacobian, both indices and their gradients into ``out``.

    ``T_E``, ``T_C``: the poses of ``E`` and ``C`` in ``B`` (4 x 4). ``out`` receives, flat
    and in this order, (p_E, R_E, p_C, normals_base, J_C, J_E, J_p, M, N, J_er, [H J_C, 0],
    sigma, sigma_er, (w_M, w_C, w_C^mu), grad_w_M, grad (2, n)): one buffer instead of 15 returned
    arrays, which cost Numba ~1 us each to hand to Python. Returns False (with
    ``sigma`` written) where the smallest singular value of ``J_C`` is below
    ``singular_sigma`` [m]. The (damped) pseudo-inverse is
    ``P = J_C^T (J_C J_C^T + mu^2 I)^-1``, with the inverse from `row_svd`.
    """
    n = J_E6.shape[1]
    r = H_null.shape[1]
    R_E = np.ascontiguousarray(T_E[:3, :3])
    p_E, p_C = T_E[:3, 3].copy(), T_C[:3, 3].copy()
    J_E = np.ascontiguousarray(J_E6[:3, :])
    J_C = np.ascontiguousarray(J_C6[:3, :k])
    sigma, U = row_svd(J_C)
    HJC_full = np.zeros((H.shape[0], n))
    HJC_full[:, :k] = _mm(H, J_C)                                # [H J_C, 0]
    J_p = _mm(R_E, J_E)                                          # tool Jacobian in B
    normals_base = _mm(H, T_C[:3, :3].T)                         # rows of H in B
    ok = sigma[2] >= singular_sigma
    if ok:
        M, N, J_er, w, sigma_er, grad_w_M, grad = _indices(
            J_E, J_C, sigma, U, HJC_full[:, :k], H_null, K, D_E, D_C, mu2, gradients)
    else:                                                        # only sigma is of use
        M, N = np.zeros((k, r)), np.zeros((k, k - H.shape[0]))
        J_er, w, sigma_er = np.zeros((3, r + n - k)), np.zeros(3), np.zeros(3)
        grad_w_M, grad = np.zeros(n), np.zeros((2, n))
    pack(out, (p_E, R_E.ravel(), p_C, normals_base.ravel(), J_C.ravel(), J_E.ravel(),
               J_p.ravel(), M.ravel(), N.ravel(), J_er.ravel(), HJC_full.ravel(), sigma,
               sigma_er, w, grad_w_M, grad.ravel()))
    return ok


@_compiled()
def _indices(J_E, J_C, sigma, U, HJC, H_null, K, D_E, D_C, mu2, gradients):
    """Return M, N, J_er, (w_M, w_C, w_C^mu), sigma_er, grad_w_M, grad (2, n) of a regular J_C."""
    k, n, r = J_C.shape[1], J_E.shape[1], H_null.shape[1]
    J_E1 = np.ascontiguousarray(J_E[:, :k])
    J_E2 = np.ascontiguousarray(J_E[:, k:])
    J_Ct = np.ascontiguousarray(J_C.T)
    J_C_pinv = _mm(J_Ct, _mm(U / (sigma * sigma), U.T))          # (k, 3)
    M = _mm(J_C_pinv, H_null)
    N = null_basis(HJC)
    w = np.zeros(3)                                              # w_M, w_C, w_C^mu
    w[0] = sigma[0] * sigma[1] * sigma[2]
    J_er, sigma_er = np.zeros((3, r + n - k)), np.zeros(3)
    grad_w_M, grad = np.zeros(n), np.zeros((2, n))
    for s in range(2):
        B = _mm(U / (sigma * sigma + (mu2 if s == 1 else 0.0)), U.T)  # (J_C J_C^T + mu^2)^-1
        P = _mm(J_Ct, B)                                         # (k, 3)
        KPt = _mm(K, P.T)                                        # (3, k)
        G = _mm(P, KPt)                                          # (k, k)
        Jer = np.zeros((3, r + n - k))
        Jer[:, :r] = _mm(J_E1, _mm(P, H_null))
        Jer[:, r:] = J_E2
        se, Ue = row_svd(Jer)
        if s == 0:
            J_er, sigma_er = Jer, se
        if se[2] * se[2] <= RANK_TOL_M2:
            continue                                             # rank lost: w = 0, grad 0
        w[1 + s] = se[0] * se[1] * se[2]
        if not gradients:
            continue
        A_inv = _mm(Ue / (se * se), Ue.T)                        # (J_er J_er^T)^-1
        JG = np.zeros((3, n))
        JG[:, :k] = _mm(J_E1, G)
        JG[:, k:] = J_E2
        Y = _mm(A_inv, JG)                                       # (3, n)
        S = _mm(_mm(J_E1.T, A_inv), J_E1)                        # (k, k)
        BZ = _mm(_mm(B, KPt), S)                                 # (3, k)
        W = _mm(BZ, P)                                           # (3, 3)
        Q = BZ - _mm(W.T + W, J_C)                               # (3, k)
        grad[s] = w[1 + s] * (_weighted_hessian(D_E, Y, n) + _weighted_hessian(D_C, Q, k))
    if gradients:
        grad_w_M = w[0] * _weighted_hessian(D_C, np.ascontiguousarray(J_C_pinv.T), k)
    return M, N, J_er, w, sigma_er, grad_w_M, grad


@_compiled()
def pack(out, arrays):
    """Copy the 1-D arrays of the tuple ``arrays`` one after the other into ``out``."""
    offset = 0
    for a in arrays:
        out[offset:offset + a.size] = a
        offset += a.size


@_compiled()
def closed_form_velocity(p_d, p_d_dot, p, R_E, J_er, M, kp):
    r"""
    Return paper eq. 8's joint velocities [rad/s], shape (n,), before any limit scaling.

    ``u_c = R_E^T (K_p e + p_d')``, ``[u; theta_dot_2] = J_er^+ u_c``, ``theta_dot_1 = M u``
    with ``J_er^+ = J_er^T (J_er J_er^T)^{-1}`` (full row rank, checked by the caller) from
    `row_svd`.
    """
    k, r = M.shape
    u_c = _mv(R_E.T, kp * (p_d - p) + p_d_dot)
    sigma, U = row_svd(J_er)                     # J_er J_er^T = U diag(sigma^2) U^T
    y = _mv(J_er.T, _mv(U, _mv(U.T, u_c) / (sigma * sigma)))
    n = k + J_er.shape[1] - r
    theta_dot = np.empty(n)
    theta_dot[:k] = _mv(M, y[:r])
    theta_dot[k:] = y[r:]
    return theta_dot


@_compiled()
def qp_period(J_p, N, g, q, lower, upper, speed_box, T, d, delta, A, A_rows, A_cols,
              q_vec, l_vec, u_vec):
    r"""
    Fill one period's QP (controllers/qp.py) in place; return (the values of A, feasible).

    ``A[0:3] = A[3:6] = J_p T Z`` (17), ``A[6:6 + k, :k - m] = N`` (the joint box on
    ``Z z``), ``q_vec = -T Z^T g``, in ``l_vec`` / ``u_vec`` the error bounds ``d -+ delta``
    and the box
    ``max((theta^- - theta)/T, -v) <= Z z <= min((theta^+ - theta)/T, v)`` (19, 20), with
    ``lower`` / ``upper`` already moved inside the limits by the caller's margin. Returns
    A's values in CSC order (``A[A_rows, A_cols]``) and False where a joint's box is empty.
    """
    n, k, c = q.size, N.shape[0], N.shape[1]                     # c = k - m
    feasible = True
    for i in range(n):
        lo = max((lower[i] - q[i]) / T, -speed_box[i])
        hi = min((upper[i] - q[i]) / T, speed_box[i])
        feasible = feasible and lo <= hi
        l_vec[6 + i], u_vec[6 + i] = lo, hi
    for a in range(3):
        for j in range(c):
            acc = 0.0
            for i in range(k):
                acc += J_p[a, i] * N[i, j]
            A[a, j] = A[3 + a, j] = acc * T
        for j in range(n - k):
            A[a, c + j] = A[3 + a, c + j] = J_p[a, k + j] * T
        l_vec[a], u_vec[3 + a] = d[a] - delta, d[a] + delta
    for j in range(c):
        acc = 0.0
        for i in range(k):
            A[6 + i, j] = N[i, j]
            acc += N[i, j] * g[i]
        q_vec[j] = -T * acc
    for j in range(n - k):
        q_vec[c + j] = -T * g[k + j]
    values = np.empty(A_rows.size)
    for i in range(A_rows.size):
        values[i] = A[A_rows[i], A_cols[i]]
    return values, feasible


LIMITED_BY = ('', 'speed', 'angle', 'non-finite')
"""What `limit_factor`'s code means."""


@_compiled()
def limit_factor(theta_dot, q, dt_s, speed_limit, lower, upper):
    r"""
    Return the largest ``f`` in [0, 1] with every joint in its limits, and which limit set it.

    .. math:: |f \dot\theta_i| \le \dot\theta^{max}_i,\quad
              \theta^-_i \le \theta_i + f \dot\theta_i T \le \theta^+_i

    Returns ``(f, code)``, code an index into `LIMITED_BY`. A joint already outside its
    range may only move back towards it (``f = 0`` otherwise); a non-finite command
    gives ``(0, 3)``.
    """
    n = theta_dot.size
    inside = True
    for i in range(n):
        if not np.isfinite(theta_dot[i]):
            return 0.0, 3
        reached = q[i] + theta_dot[i] * dt_s
        if abs(theta_dot[i]) > speed_limit[i] or reached < lower[i] or reached > upper[i]:
            inside = False
    if inside:
        return 1.0, 0
    f_speed = 1.0
    f_angle = np.inf
    for i in range(n):
        speed = abs(theta_dot[i])
        if speed > speed_limit[i]:
            f_speed = min(f_speed, speed_limit[i] / speed)
        step = theta_dot[i] * dt_s
        if step != 0.0:
            room = upper[i] - q[i] if step > 0.0 else lower[i] - q[i]   # signed room left
            f_angle = min(f_angle, room / step)
    f_angle = 1.0 if f_angle == np.inf else max(f_angle, 0.0)
    factor = min(f_speed, f_angle, 1.0)
    if factor >= 1.0:
        return 1.0, 0
    return factor, (1 if f_speed <= f_angle else 2)


@_compiled()
def anchor_gradient_paper(J_C, J_E, H_eff, H_null, omega, w, grad, mu2, k):
    r"""
    Add to ``grad`` (rows: ``w_C``, ``w_C^mu``) their part through ``H_eff(theta)``.

    `ConstrainedArm._add_anchor_gradient`'s paper-mode formula, in place:
    :math:`\partial w / \partial\theta_i \mathrel{+}= -w\, \omega_i \cdot \mathrm{vex}(X)`,
    ``X = S H_eff^T H_eff``, ``S = B^T (J_er J_er^T)^{-1} B``, ``B = J_E1 P``,
    ``J_er = [J_E1 P H_null, J_E2]``, ``P = J_C^T (J_C J_C^T + mu^2 I)^{-1}`` with
    ``mu^2 = 0`` for ``w_C`` (row 0, index 1 of ``w``) and ``mu2`` for ``w_C^mu`` (row 1).
    """
    J_E1 = np.ascontiguousarray(J_E[:, :k])
    J_E2 = np.ascontiguousarray(J_E[:, k:])
    J_C = np.ascontiguousarray(J_C)
    for row in range(2):
        index = row + 1
        if w[index] == 0.0:
            continue
        damping = 0.0 if row == 0 else mu2
        P = J_C.T @ np.linalg.inv(J_C @ J_C.T + damping * np.eye(3))
        M = P @ H_null
        J_er = np.hstack((J_E1 @ M, J_E2))
        B = J_E1 @ P
        S = B.T @ np.linalg.solve(J_er @ J_er.T, B)
        X = S @ (H_eff.T @ H_eff)
        vex_omega = np.zeros(omega.shape[1])
        for i in range(omega.shape[1]):
            vex_omega[i] = ((X[1, 2] - X[2, 1]) * omega[0, i] + (X[2, 0] - X[0, 2]) * omega[1, i]
                            + (X[0, 1] - X[1, 0]) * omega[2, i])
        for i in range(omega.shape[1]):
            grad[row, i] -= w[index] * vex_omega[i]


kernel_cache.adopt_installed_cache(KERNELS)
