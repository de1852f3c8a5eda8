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
def _at_b(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A' B for small blocks (A B is ``_at_b(A.T, B)``)."""
    C = np.zeros((A.shape[1], B.shape[1]))
    for p in range(A.shape[0]):
        for i in range(A.shape[1]):
            for j in range(B.shape[1]):
                C[i, j] += A[p, i] * B[p, j]
    return C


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
    lam, V = np.linalg.eigh(_at_b(J.T, J.T) if wide else _at_b(J, J))  # J J' or J'J
    sigma_min = math.sqrt(max(lam[0], 0.0))
    if sigma_min >= threshold and m == n:
        return lu_solve(J, B), sigma_min, 0.0
    lam2 = 0.0
    if sigma_min < threshold:
        lam2 = (1.0 - (sigma_min / threshold) ** 2) * max_damping * max_damping
    # X = J' V diag(1 / (lam + lam2)) V' B (wide) or V diag(...) V' J'B
    Y = _at_b(V, B if wide else _at_b(J, B))
    for i in range(r):
        den = lam[i] + lam2
        inv = 1.0 / den if den > 0.0 else 0.0
        for j in range(k):
            Y[i, j] *= inv
    Z = _at_b(V.T, Y)
    return (_at_b(J, Z) if wide else Z), sigma_min, math.sqrt(lam2)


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
