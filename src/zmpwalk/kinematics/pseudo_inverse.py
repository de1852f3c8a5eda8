"""Damped least-squares solves for near-singular Jacobians.

Compiled with numba: a limb's Jacobians are 3x3 to 6x7, where numpy's per-call
overhead (and BLAS's) costs more than the arithmetic, so the products are plain
loops (which numba also compiles quickly). One LAPACK call remains per solve: the
symmetric eigen-decomposition that gives sigma_min. :func:`damped_solve` is the
Python entry point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from zmpwalk.exceptions import KinematicsError


@dataclass(frozen=True)
class Damping:
    """Singular-value-dependent damping (Nakamura and Hanafusa 1986; Maciejewski 1988).

    Below ``threshold`` the smallest singular value sigma_min triggers a damping
    lambda^2 = (1 - (sigma_min / threshold)^2) ``max_damping``^2 on every
    singular value (x = sum_i s_i / (s_i^2 + lambda^2) v_i u_i' b); above it the
    solve is the exact least-squares one. Near a singularity the gain of a
    direction is at most 1 / (2 lambda), so joint velocities stay bounded.
    """

    threshold: float = 0.02
    max_damping: float = 0.02


@dataclass(frozen=True)
class SolveInfo:
    """Conditioning of one solve."""

    sigma_min: float
    damping: float


@njit(cache=True)
def lu_solve(J: np.ndarray, B: np.ndarray) -> np.ndarray:
    """X of J X = B by Gaussian elimination with partial pivoting (J square, regular)."""
    n = J.shape[0]
    A = J.copy()
    X = B.copy()
    k = X.shape[1]
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(A[r, c]) > abs(A[p, c]):
                p = r
        if p != c:
            for j in range(n):
                A[c, j], A[p, j] = A[p, j], A[c, j]
            for j in range(k):
                X[c, j], X[p, j] = X[p, j], X[c, j]
        for r in range(c + 1, n):
            f = A[r, c] / A[c, c]
            for j in range(c, n):
                A[r, j] -= f * A[c, j]
            for j in range(k):
                X[r, j] -= f * X[c, j]
    for c in range(n - 1, -1, -1):
        for j in range(k):
            acc = X[c, j]
            for r in range(c + 1, n):
                acc -= A[c, r] * X[r, j]
            X[c, j] = acc / A[c, c]
    return X


@njit(cache=True)
def damped_solve_kernel(
    J: np.ndarray, B: np.ndarray, threshold: float, max_damping: float
) -> tuple[np.ndarray, float, float]:
    """Damped least-squares X of J X = B, J (m, n), B (m, k); returns (X, sigma_min, lambda).

    sigma_min is the smallest of the min(m, n) singular values (that of the task
    for a wide J), from the eigenvalues of the Gram matrix A = J J' (wide) or
    J'J. Above the threshold a square J takes an exact LU solve; otherwise
    X = J' (J J' + lambda^2 I)^-1 B (wide) or (J'J + lambda^2 I)^-1 J' B, through
    A's eigenvectors: the damped least-squares solution, equal to the SVD form of
    :class:`Damping`, and the minimum-norm / least-squares one when lambda = 0.
    """
    m, n = J.shape
    k = B.shape[1]
    wide = m < n
    r = m if wide else n
    A = np.zeros((r, r))
    for i in range(r):
        for j in range(r):
            acc = 0.0
            if wide:
                for p in range(n):
                    acc += J[i, p] * J[j, p]
            else:
                for p in range(m):
                    acc += J[p, i] * J[p, j]
            A[i, j] = acc
    lam, V = np.linalg.eigh(A)
    sigma_min = math.sqrt(max(lam[0], 0.0))
    if sigma_min >= threshold and m == n:
        return lu_solve(J, B), sigma_min, 0.0
    lam2 = 0.0
    if sigma_min < threshold:
        lam2 = (1.0 - (sigma_min / threshold) ** 2) * max_damping * max_damping
    # rhs in A's space: B (wide) or J'B
    R = np.zeros((r, k))
    for i in range(r):
        for j in range(k):
            acc = 0.0
            if wide:
                acc = B[i, j]
            else:
                for p in range(m):
                    acc += J[p, i] * B[p, j]
            R[i, j] = acc
    # Z = V diag(1 / (lam + lam2)) V' R
    Y = np.zeros((r, k))
    for i in range(r):
        den = lam[i] + lam2
        inv = 1.0 / den if den > 0.0 else 0.0
        for j in range(k):
            acc = 0.0
            for p in range(r):
                acc += V[p, i] * R[p, j]
            Y[i, j] = acc * inv
    Z = np.zeros((r, k))
    for i in range(r):
        for j in range(k):
            acc = 0.0
            for p in range(r):
                acc += V[i, p] * Y[p, j]
            Z[i, j] = acc
    if not wide:
        return Z, sigma_min, math.sqrt(lam2)
    X = np.zeros((n, k))  # J' Z
    for i in range(n):
        for j in range(k):
            acc = 0.0
            for p in range(m):
                acc += J[p, i] * Z[p, j]
            X[i, j] = acc
    return X, sigma_min, math.sqrt(lam2)


def damped_solve(J: np.ndarray, b: np.ndarray, damping: Damping) -> tuple[np.ndarray, SolveInfo]:
    """Damped least-squares ``x`` of ``J x = b``; ``b`` is (m,) or (m, k)."""
    J = np.ascontiguousarray(J, dtype=float)
    B = np.ascontiguousarray(b, dtype=float)
    vector = B.ndim == 1
    if not (np.all(np.isfinite(J)) and np.all(np.isfinite(B))):
        raise KinematicsError("jacobian: not finite; is the state finite?")
    x, sigma_min, lam = damped_solve_kernel(
        J, B[:, None] if vector else B, damping.threshold, damping.max_damping
    )
    return (x[:, 0] if vector else x), SolveInfo(float(sigma_min), float(lam))
