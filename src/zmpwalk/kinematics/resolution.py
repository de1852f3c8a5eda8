"""Kinematic resolution of the CoM Jacobian with embedded motion (Choi et al. 2007).

Every limb i is an independent chain from the body frame {B}. With the body
twist ``x_o = [v_b; omega_b]`` (world axes) and the limb Jacobian expressed in
world axes ``J_i = Rbar J_i^B`` (``J_i^B`` in the body frame, Rbar = diag(R_b, R_b)),
the end of limb i moves with (Choi 2007, eq. 166-168)::

    x_i' = X_i x_o + J_i q_i',     X_i = [[I, -[r_i]x], [0, I]],   r_i = p_i - p_b

and the CoM with (eq. 169-171; J_ci the mass-weighted CoM Jacobian of limb i)::

    c' = X_c x_o + sum_i J_ci q_i',  X_c = [I, -[r_c]x],   r_c = c - p_b

The base limb 1 (the support leg) gives the body twist (eq. 172)::

    x_o = X_1^-1 (x_1' - J_1 q_1')

and every other limb must agree with it: the compatibility condition
``x_i' = X_i x_o + J_i q_i'`` for all i (eq. 173). Substituting it, the CoM motion
is a function of the base limb's joints alone, with the other limbs' motions
embedded (eq. 174-176, "fixed support with embedded motion")::

    c' - c'_fsem = J_fsem q_1'
    J_fsem  = J_c1 - X_c G + sum_{i world} J_ci J_i^# S_i X_i G,      G = X_1^-1 J_1
    c'_fsem = X_c x_o1 + sum_{i world} J_ci J_i^# (x_i' - S_i X_i x_o1) + sum_{j body} J_cj q_j'
    x_o1    = X_1^-1 x_1'

The body's angular velocity adds three rows (eq. 178): ``omega_b = omega_1 - G_w q_1'``
(G_w the angular rows of G), so that with a 6-DoF leg::

    [c'_d - c'_fsem; omega_1 - omega_d] = [J_fsem; G_w] q_1'

is square. Its (damped) solution gives q_1', then x_o, then the other limbs
(eq. 180): ``q_i' = J_i^# (x_i' - S_i X_i x_o)``. ``S_i`` keeps the task rows
(all six for a pose task, the first three for a position task).

Limbs whose motion is given relative to the body (hands held in the body frame,
an arm rhythm) have ``q_j' = J_j^# u_j`` with ``u_j`` their relative velocity in
world axes; they enter c'_fsem only.

The algebra is :func:`resolve_kernel`, compiled with numba: a tick is some sixty
products of 3x6 and 6x6 blocks, where numpy's per-call overhead would cost ten
times the arithmetic. :func:`resolve` is its entry point on plain dataclasses;
:class:`~zmpwalk.kinematics.whole_body.KinematicResolver` calls the kernel on
arrays it gathers from pinocchio.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from zmpwalk.kinematics.pseudo_inverse import Damping, SolveInfo, damped_solve_kernel


def skew(r: np.ndarray) -> np.ndarray:
    """[r]x such that [r]x w = r x w."""
    x, y, z = r.tolist()  # python floats: cheaper than indexing numpy scalars
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def transfer(r: np.ndarray) -> np.ndarray:
    """X(r) = [[I, -[r]x], [0, I]] (6, 6): body twist -> twist of a point at offset r."""
    X = np.eye(6)
    X[:3, 3:] = -skew(r)
    return X


def transfer_inverse(r: np.ndarray) -> np.ndarray:
    """X(r)^-1 = [[I, [r]x], [0, I]]."""
    X = np.eye(6)
    X[:3, 3:] = skew(r)
    return X


@dataclass(frozen=True)
class WorldLimbTask:
    """A non-base limb whose end velocity is commanded in world (swing foot, stance foot)."""

    jacobian: np.ndarray
    """J_i, end-frame Jacobian in world axes restricted to the task rows, (m_i, n_i)"""
    com_jacobian: np.ndarray
    """J_ci, mass-weighted CoM Jacobian of the limb's joints in world axes, (3, n_i)"""
    offset: np.ndarray
    """r_i = p_i - p_b in world [m], (3,)"""
    velocity: np.ndarray
    """commanded x_i' in world, (m_i,): [v; omega] (pose) or v (position)"""


@dataclass(frozen=True)
class BodyLimbTask:
    """A non-base limb whose motion is commanded relative to the body."""

    jacobian: np.ndarray
    """J_j in world axes, task rows, (m_j, n_j)"""
    com_jacobian: np.ndarray
    """(3, n_j)"""
    relative_velocity: np.ndarray
    """u_j: end velocity relative to the body frame, in world axes, (m_j,)"""


@dataclass(frozen=True)
class ResolutionProblem:
    """Inputs of one resolution tick (all world axes)."""

    base_jacobian: np.ndarray  # J_1, (6, n_1)
    base_com_jacobian: np.ndarray  # J_c1, (3, n_1)
    base_offset: np.ndarray  # r_1 = p_1 - p_b, (3,)
    base_velocity: np.ndarray  # x_1' of the support sole (zero when it stands), (6,)
    com_offset: np.ndarray  # r_c = c - p_b, (3,)
    com_velocity: np.ndarray  # commanded c', (3,)
    body_angular_velocity: np.ndarray  # commanded omega_b, (3,)
    world_limbs: tuple[WorldLimbTask, ...] = ()
    body_limbs: tuple[BodyLimbTask, ...] = ()


@dataclass(frozen=True)
class Resolution:
    """Result of one tick."""

    base_qdot: np.ndarray  # q_1', (n_1,)
    world_qdots: tuple[np.ndarray, ...]
    body_qdots: tuple[np.ndarray, ...]
    body_twist: np.ndarray  # x_o = [v_b; omega_b] in world, (6,)
    J_fsem: np.ndarray  # (3, n_1)
    cdot_fsem: np.ndarray  # (3,)
    info: SolveInfo  # conditioning of the augmented base-limb solve


@njit(cache=True)
def _shift(M: np.ndarray, r: np.ndarray, sign: float) -> np.ndarray:
    """M (6, k) with sign * r x (angular rows) added to the linear rows.

    sign = -1: X(r) M; sign = +1: X(r)^-1 M (X as in :func:`transfer`).
    """
    out = M.copy()
    for j in range(M.shape[1]):
        w0, w1, w2 = M[3, j], M[4, j], M[5, j]
        out[0, j] += sign * (r[1] * w2 - r[2] * w1)
        out[1, j] += sign * (r[2] * w0 - r[0] * w2)
        out[2, j] += sign * (r[0] * w1 - r[1] * w0)
    return out


@njit(cache=True)
def _block(A: np.ndarray, i: int, m: int, n: int) -> np.ndarray:
    """A[i, :m, :n] as a new C-contiguous array."""
    out = np.empty((m, n))
    for a in range(m):
        for b in range(n):
            out[a, b] = A[i, a, b]
    return out


@njit(cache=True)
def resolve_kernel(
    J1: np.ndarray,
    Jc1: np.ndarray,
    r1: np.ndarray,
    x1: np.ndarray,
    rc: np.ndarray,
    cdot_d: np.ndarray,
    omega_d: np.ndarray,
    Jw: np.ndarray,
    Jcw: np.ndarray,
    mw: np.ndarray,
    nw: np.ndarray,
    rw: np.ndarray,
    xw: np.ndarray,
    Jb: np.ndarray,
    Jcb: np.ndarray,
    mb: np.ndarray,
    nb: np.ndarray,
    ub: np.ndarray,
    threshold: float,
    max_damping: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, float]:
    """The resolution on arrays (world axes; names as in the module docstring).

    Base limb: J1 (6, n1), Jc1 (3, n1), r1, x1 = x_1' (6,). CoM: rc = r_c,
    cdot_d = c'_d, omega_d = omega_b desired. World limbs i < W, padded to N
    columns: Jw (W, 6, N) with m_i = mw[i] task rows and n_i = nw[i] joints, Jcw
    (W, 3, N), rw (W, 3), xw (W, 6). Body limbs j < B: Jb (B, 6, N), Jcb, mb, nb,
    ub (B, 6) = u_j. Returns q_1', q_i' (W, N), q_j' (B, N), x_o, J_fsem,
    c'_fsem, and sigma_min and lambda of the augmented base-limb solve.
    (Written as loops: numba compiles them fast and runs them without temporaries.)
    """
    n1 = J1.shape[1]
    # G = X_1^-1 J_1 and x_o1 = X_1^-1 x_1'
    G = _shift(J1, r1, 1.0)
    xo1 = _shift(x1.reshape(6, 1), r1, 1.0)[:, 0].copy()
    # J_fsem = J_c1 - X_c G and c'_fsem = X_c x_o1, X_c the first rows of X(r_c)
    XcG = _shift(G, rc, -1.0)
    Xcx = _shift(xo1.reshape(6, 1), rc, -1.0)[:, 0]
    J_fsem = np.empty((3, n1))
    cdot_fsem = np.empty(3)
    for a in range(3):
        for b in range(n1):
            J_fsem[a, b] = Jc1[a, b] - XcG[a, b]
        cdot_fsem[a] = Xcx[a]
    # World limbs: one solve J_i^# [S_i X_i G, x_i' - S_i X_i x_o1] gives the J_fsem
    # term and, once q_1' is known, q_i' = sol[:, n1] + sol[:, :n1] q_1' (eq. 180).
    W = Jw.shape[0]
    N = Jw.shape[2]
    sols = np.zeros((W, N, n1 + 1))
    for i in range(W):
        m, n = mw[i], nw[i]
        XiG = _shift(G, rw[i], -1.0)
        Xix = _shift(xo1.reshape(6, 1), rw[i], -1.0)
        rhs = np.empty((m, n1 + 1))
        for a in range(m):
            for b in range(n1):
                rhs[a, b] = XiG[a, b]
            rhs[a, n1] = xw[i, a] - Xix[a, 0]
        sol, _, _ = damped_solve_kernel(_block(Jw, i, m, n), rhs, threshold, max_damping)
        for a in range(3):
            for b in range(n1 + 1):
                acc = 0.0
                for p in range(n):
                    acc += Jcw[i, a, p] * sol[p, b]
                if b < n1:
                    J_fsem[a, b] += acc
                else:
                    cdot_fsem[a] += acc
        for p in range(n):
            for b in range(n1 + 1):
                sols[i, p, b] = sol[p, b]
    # Body limbs: q_j' = J_j^# u_j, embedded in c'_fsem.
    B = Jb.shape[0]
    qb = np.zeros((B, N))
    for j in range(B):
        m, n = mb[j], nb[j]
        rhs_b = np.empty((m, 1))
        for a in range(m):
            rhs_b[a, 0] = ub[j, a]
        qd, _, _ = damped_solve_kernel(_block(Jb, j, m, n), rhs_b, threshold, max_damping)
        for p in range(n):
            qb[j, p] = qd[p, 0]
            for a in range(3):
                cdot_fsem[a] += Jcb[j, a, p] * qd[p, 0]
    # The base limb from the augmented CoM / body-orientation system (eq. 178).
    M = np.empty((6, n1))
    rhs1 = np.empty((6, 1))
    for a in range(3):
        for b in range(n1):
            M[a, b] = J_fsem[a, b]
            M[3 + a, b] = G[3 + a, b]
        rhs1[a, 0] = cdot_d[a] - cdot_fsem[a]
        rhs1[3 + a, 0] = x1[3 + a] - omega_d[a]
    q1m, sigma_min, lam = damped_solve_kernel(M, rhs1, threshold, max_damping)
    q1 = q1m[:, 0].copy()
    xo = xo1.copy()  # eq. 172: x_o = x_o1 - G q_1'
    for a in range(6):
        for b in range(n1):
            xo[a] -= G[a, b] * q1[b]
    qw = np.zeros((W, N))
    for i in range(W):
        for p in range(nw[i]):
            acc = sols[i, p, n1]  # eq. 180
            for b in range(n1):
                acc += sols[i, p, b] * q1[b]
            qw[i, p] = acc
    return q1, qw, qb, xo, J_fsem, cdot_fsem, sigma_min, lam


def _pad(tasks: list[tuple[np.ndarray, np.ndarray, np.ndarray]], N: int):
    """Stack (J (m, n), Jc (3, n), x (m,)) into padded (k, 6, N), (k, 3, N), (k, 6)."""
    k = len(tasks)
    J, Jc, x = np.zeros((k, 6, N)), np.zeros((k, 3, N)), np.zeros((k, 6))
    m, n = np.zeros(k, dtype=np.int64), np.zeros(k, dtype=np.int64)
    for i, (Ji, Jci, xi) in enumerate(tasks):
        m[i], n[i] = Ji.shape
        J[i, : m[i], : n[i]], Jc[i, :, : n[i]], x[i, : m[i]] = Ji, Jci, xi
    return J, Jc, m, n, x


def resolve(problem: ResolutionProblem, damping: Damping | None = None) -> Resolution:
    """Resolve commanded CoM, body and limb velocities into joint velocities."""
    damp = damping or Damping()
    p = problem
    tasks = [t.jacobian for t in p.world_limbs] + [t.jacobian for t in p.body_limbs]
    N = max([J.shape[1] for J in tasks], default=1)
    Jw, Jcw, mw, nw, xw = _pad([(t.jacobian, t.com_jacobian, t.velocity) for t in p.world_limbs], N)
    rw = np.array([t.offset for t in p.world_limbs], dtype=float).reshape(-1, 3)
    Jb, Jcb, mb, nb, ub = _pad(
        [(t.jacobian, t.com_jacobian, t.relative_velocity) for t in p.body_limbs], N
    )
    f = np.ascontiguousarray
    q1, qw, qb, xo, J_fsem, cdot_fsem, sigma_min, lam = resolve_kernel(
        f(p.base_jacobian, dtype=float),
        f(p.base_com_jacobian, dtype=float),
        f(p.base_offset, dtype=float),
        f(p.base_velocity, dtype=float),
        f(p.com_offset, dtype=float),
        f(p.com_velocity, dtype=float),
        f(p.body_angular_velocity, dtype=float),
        Jw, Jcw, mw, nw, rw, xw,
        Jb, Jcb, mb, nb, ub,
        damp.threshold,
        damp.max_damping,
    )  # fmt: skip
    return Resolution(
        base_qdot=q1,
        world_qdots=tuple(qw[i, : nw[i]] for i in range(len(p.world_limbs))),
        body_qdots=tuple(qb[j, : nb[j]] for j in range(len(p.body_limbs))),
        body_twist=xo,
        J_fsem=J_fsem,
        cdot_fsem=cdot_fsem,
        info=SolveInfo(float(sigma_min), float(lam)),
    )
