"""The walking QP: linear MPC of the cart-table model with the footsteps as variables.

Per horizontal axis the state is ``x = [c, c', c'']`` (world) and the input the jerk
``u`` held over each sampling period T. Over a horizon of N samples (Wieber 2006,
eq. 7-8; Herdt et al. 2010, eq. 5-6)::

    C = P_ps x + P_pu U,   V = P_vs x + P_vu U,   Z = P_zs x + P_zu U,   U = (u_0..u_{N-1})

with ``Z = C - (z_c/g) A`` the ZMP. The variables of one axis are ``y = (U, F)``: the
N jerks and the M footstep positions landing inside the horizon (Herdt 2010, eq. 9).
The cost (Herdt 2010, eq. 11, with a footstep regulariser and an optional capture
point term)::

    alpha/2 |Vbar - V_ref|^2 + beta/2 |Z - W_k P_k - W_v F|^2 + gamma/2 |U|^2
      + delta/2 |F_m - F_{m-1} - R(theta_{m-1}) d_m|^2 + eps/2 (xi_N - target_N)^2

where ``Vbar`` are the mean CoM velocities over ``velocity_window`` steps (the whole
horizon when shorter) ending at each sample from the window's end to N (the CoM sways
within a stride; its mean velocity is what a command asks for), or the sample
velocities themselves for a window of 0.
The cost is the same for both axes, so the Hessian is ``blkdiag(H, H)``, built once per
horizon *structure* (which sample lies in which phase, on which foot) and cached.
The constraints, linear because every sole's yaw is planned beforehand (Herdt 2010,
sec. IV-B), are per sample ``n . (z_j - sum_i w_i P_i) <= b`` with ``n`` the edge
normals of a rotated sole, and per step ``n . (P_m - P_{m-1}) <= b`` (step length,
width, no crossing, in the previous sole's frame).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
import qpsolvers
from scipy.optimize import linprog

from zmpwalk.exceptions import InvalidParameter
from zmpwalk.footsteps.footstep import SoleShape, StepLimits
from zmpwalk.online.errors import QpInfeasible, QpSolveError
from zmpwalk.reference.support_polygon import convex_hull

LOCAL_NORMALS = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
"""outward edge normals of a sole rectangle in its own frame (front, back, left, right)"""

Weights = tuple[tuple[int, float], ...]
"""a point as a weighted sum of print centres: ((print index, weight), ...)"""

SS = "ss"
DS = "ds"


class QpWeights(NamedTuple):
    """Weights of the walking QP cost (see the module docstring)."""

    velocity: float
    zmp: float
    jerk: float
    footstep: float
    terminal: float


def ss(m: int) -> tuple[Any, ...]:
    """Interval in single support on print ``m``."""
    return (SS, m)


def ds(a: int, b: int, w_from: Weights, w_to: Weights, f0: float, f1: float) -> tuple[Any, ...]:
    """Interval in double support on prints ``a``, ``b``; the ZMP target moves from
    ``w_from`` to ``w_to``, at fraction ``f0`` at the interval's start and ``f1`` at its end."""
    return (DS, a, b, w_from, w_to, f0, f1)


class Prediction:
    """Prediction matrices of the cart-table model at period T over N samples."""

    def __init__(
        self, T: float, N: int, com_height: float, gravity: float, dt: float, window: int = 0
    ) -> None:
        self.T, self.N, self.dt = T, N, dt
        self.eta = com_height / gravity
        A = np.array([[1.0, T, T * T / 2.0], [0.0, 1.0, T], [0.0, 0.0, 1.0]])
        B = np.array([T**3 / 6.0, T * T / 2.0, T])
        S = np.empty((N, 3, 3))
        AkB = np.empty((N, 3))
        p = np.eye(3)
        q = B.copy()
        for j in range(N):
            p = A @ p
            S[j] = p
            AkB[j] = q
            q = A @ q
        Uc = np.zeros((N, 3, N))
        for j in range(N):
            for i in range(j + 1):
                Uc[j, :, i] = AkB[j - i]
        self.A, self.B = A, B
        self.Pps, self.Pvs, self.Pas = S[:, 0, :], S[:, 1, :], S[:, 2, :]
        self.Ppu, self.Pvu, self.Pau = Uc[:, 0, :], Uc[:, 1, :], Uc[:, 2, :]
        self.Pzs = self.Pps - self.eta * self.Pas
        self.Pzu = self.Ppu - self.eta * self.Pau
        # velocity rows: the mean CoM velocity over a window of `window` samples (whole
        # steps; the whole horizon when shorter) ending at each sample from `window` to N,
        # or the sample velocity itself for window 0
        window = min(window, N)
        if window > 0:
            Ps_pad = np.vstack([np.array([[1.0, 0.0, 0.0]]), self.Pps])
            Pu_pad = np.vstack([np.zeros((1, N)), self.Ppu])
            hi = np.arange(window, N + 1)
            self.Vs = (Ps_pad[hi] - Ps_pad[hi - window]) / (window * T)
            self.Vu = (Pu_pad[hi] - Pu_pad[hi - window]) / (window * T)
            self.v_times = (hi - 0.5 * window) * T
        else:
            self.Vs, self.Vu = self.Pvs, self.Pvu
            self.v_times = T * np.arange(1, N + 1)
        omega = 1.0 / math.sqrt(self.eta)
        self.Xs = self.Pps[-1] + self.Pvs[-1] / omega  # capture point at sample N
        self.Xu = self.Ppu[-1] + self.Pvu[-1] / omega
        # ZMP inside the first interval at tau_i = i dt, i = 1..n-1 (jerk u_0 held):
        # z(tau) = [1, tau, tau^2/2 - eta] x + (tau^3/6 - eta tau) u_0
        n_sub = round(T / dt)
        tau = dt * np.arange(1, n_sub)
        self.sub_free = np.stack([np.ones_like(tau), tau, tau * tau / 2.0 - self.eta], axis=1)
        self.sub_gain = tau**3 / 6.0 - self.eta * tau
        self.sub_gain_inv = 1.0 / self.sub_gain
        if np.any(self.sub_gain >= 0.0):
            raise InvalidParameter(
                "sampling_period",
                f"T = {T:g} s is too long for z_c/g = {self.eta:.4f} s^2: the ZMP between "
                f"samples needs (T - dt)^2 < 6 z_c/g = {6 * self.eta:.4f} s^2, "
                f"T < {math.sqrt(6 * self.eta) + dt:.4g} s at dt = {dt:g} s",
            )


@dataclass
class Structure:
    """What does not change between replans of the same horizon shape."""

    K: int
    M: int
    n: int
    H: np.ndarray  # (2n, 2n)
    Qx: np.ndarray  # (n, 3)
    Qv: np.ndarray  # (n, N)
    Qk: np.ndarray  # (n, K)
    Qf: np.ndarray  # (n, M)
    Wkf: np.ndarray  # (M, K): known print each footstep's nominal is relative to
    prev: np.ndarray  # (M,): print index each footstep is relative to
    target_w: np.ndarray  # (N, K + M): ZMP target per sample
    # template rows n . (z_j - w P) <= b (ZMP) and n . (P_m - P_prev) <= b (steps)
    T: np.ndarray  # (R, n)
    Wk: np.ndarray  # (R, K)
    j: np.ndarray  # (R,) sample index, N when the row has no ZMP term
    src: np.ndarray  # (R,) print whose yaw turns the local normal
    nloc: np.ndarray  # (R, 2)
    lateral: np.ndarray  # (R,) bool: local y normal mirrored by the side of `side_of`
    side_of: np.ndarray  # (R,) print whose side mirrors the row
    b: np.ndarray  # (R,) static bound
    min_width_rows: np.ndarray  # (R,) bool: bound is -min_width(yaw change)
    n_zmp_rows: int
    hull_samples: list[tuple[int, int, int]]
    first: tuple[Any, ...]
    Qall: np.ndarray = field(init=False)  # (n, 3 + R_v + K + M): [Qx | Qv | Qk | Qf]
    side_idx: np.ndarray = field(init=False)  # (R,) index into (side..., 1.0)
    minw_idx: np.ndarray = field(init=False)  # rows whose bound is -min_width
    minw_prev: np.ndarray = field(init=False)
    minw_print: np.ndarray = field(init=False)
    Zsel: np.ndarray = field(init=False)  # (R, 3): the ZMP free-response row of each row's sample
    Zsel_pad: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.Qall = np.hstack([self.Qx, self.Qv, self.Qk, self.Qf])
        self.side_idx = np.where(self.lateral, self.side_of, self.K + self.M)
        self.minw_idx = np.flatnonzero(self.min_width_rows)
        self.minw_print = self.side_of[self.minw_idx]
        self.minw_prev = self.src[self.minw_idx]
        assert self.Zsel_pad is not None
        self.Zsel = self.Zsel_pad[self.j]
        self.Zsel_pad = None


@dataclass
class QpResult:
    """One solve: the jerks, the footsteps and the time spent [s]."""

    jerk: np.ndarray  # (N, 2) [m/s^3]
    footsteps: np.ndarray  # (M, 2) world [m]
    x: np.ndarray
    build_time: float
    solve_time: float
    first_interval_constrained: bool
    problem: Any = field(repr=False, default=None)


class WalkingQp:
    """Builds and solves the walking QP for a horizon given as intervals."""

    def __init__(
        self,
        prediction: Prediction,
        weights: QpWeights,
        sole: SoleShape,
        limits: StepLimits,
        margin: float,
        backend: str,
    ) -> None:
        self.pred = prediction
        self.w = weights
        self.sole = sole
        self.limits = limits
        self.margin = margin
        self.backend = backend
        hl, hw = 0.5 * sole.length - margin, 0.5 * sole.width - margin
        if hl <= 0.0 or hw <= 0.0:
            raise InvalidParameter("zmp_margin", f"leaves no sole area ({margin:g} m)")
        self._sole_b = np.array([hl, hl, hw, hw])
        self._hl, self._hw = hl, hw
        self._cache: dict[tuple[Any, ...], Structure] = {}
        self._hulls: dict[tuple[float, ...], tuple[np.ndarray, np.ndarray]] = {}
        Zs_pad = np.zeros((prediction.N + 1, 3))
        Zs_pad[:-1] = prediction.Pzs
        self._Pzs_pad = Zs_pad

    # ---------------------------------------------------------------- structure
    def structure(self, intervals: Sequence[tuple[Any, ...]], K: int, M: int) -> Structure:
        """The cached structure of a horizon (N intervals, K known prints, M footsteps)."""
        key = (tuple(intervals), K, M)
        st = self._cache.get(key)
        if st is None:
            st = self._build_structure(key[0], K, M)
            if len(self._cache) > 512:
                self._cache.clear()
            self._cache[key] = st
        return st

    def _build_structure(self, intervals: tuple[tuple[Any, ...], ...], K: int, M: int) -> Structure:
        P = self.pred
        N = P.N
        if len(intervals) != N:
            raise ValueError(f"need {N} intervals, got {len(intervals)}")
        n = N + M
        nP = K + M

        def vec(w: Weights) -> np.ndarray:
            v = np.zeros(nP)
            for i, x in w:
                v[i] += x
            return v

        target = np.zeros((N, nP))
        for j, iv in enumerate(intervals):
            if iv[0] == SS:
                target[j, iv[1]] = 1.0
            else:
                f1 = iv[6]
                target[j] = (1.0 - f1) * vec(iv[3]) + f1 * vec(iv[4])
        Wk, Wv = target[:, :K], target[:, K:]

        # cost
        a, bz, g, d, e = self.w
        Av = np.hstack([P.Vu, np.zeros((P.Vu.shape[0], M))])
        Az = np.hstack([P.Pzu, -Wv])
        Ax = np.concatenate([P.Xu, -Wv[-1]])[None, :]
        D = np.zeros((M, n))
        Wkf = np.zeros((M, K))
        prev = np.arange(K - 1, K + M - 1)
        for m in range(M):
            D[m, N + m] = 1.0
            if m == 0:
                Wkf[m, K - 1] = 1.0
            else:
                D[m, N + m - 1] = -1.0
        Hax = a * Av.T @ Av + bz * Az.T @ Az + d * D.T @ D + e * Ax.T @ Ax
        Hax[:N, :N] += g * np.eye(N)
        H = np.zeros((2 * n, 2 * n))
        H[:n, :n] = Hax
        H[n:, n:] = Hax
        Qx = a * Av.T @ P.Vs + bz * Az.T @ P.Pzs + e * Ax.T @ P.Xs[None, :]
        Qv = -a * Av.T
        Qk = -bz * Az.T @ Wk - e * Ax.T @ Wk[-1][None, :]
        Qf = d * D.T

        rows_T: list[np.ndarray] = []
        rows_Wk: list[np.ndarray] = []
        rows_j: list[int] = []
        rows_src: list[int] = []
        rows_nloc: list[np.ndarray] = []
        rows_lat: list[bool] = []
        rows_side: list[int] = []
        rows_b: list[float] = []
        rows_minw: list[bool] = []
        hull_samples: list[tuple[int, int, int]] = []

        def zmp_rows(j: int, omega: np.ndarray, src: int) -> None:
            t_row = np.concatenate([P.Pzu[j], -omega[K:]])
            for r in range(4):
                rows_T.append(t_row)
                rows_Wk.append(omega[:K])
                rows_j.append(j)
                rows_src.append(src)
                rows_nloc.append(LOCAL_NORMALS[r])
                rows_lat.append(False)
                rows_side.append(0)
                rows_b.append(float(self._sole_b[r]))
                rows_minw.append(False)

        for j, iv in enumerate(intervals):
            nxt = intervals[j + 1] if j + 1 < N else None
            if iv[0] == SS:
                m = iv[1]
                zmp_rows(j, np.eye(nP)[m], m)
            elif nxt is not None and nxt[0] == SS:
                m = nxt[1]
                zmp_rows(j, np.eye(nP)[m], m)
            else:
                _, pa, pb, w_from, w_to, _, f1 = iv
                if pa < K and pb < K:
                    hull_samples.append((j, pa, pb))
                else:  # inner approximation: centre on the transfer line, both soles' shape
                    omega = (1.0 - f1) * vec(w_from) + f1 * vec(w_to)
                    zmp_rows(j, omega, pa)
                    zmp_rows(j, omega, pb)
        n_zmp = len(rows_b)
        L = self.limits
        for m in range(M):
            p, q = K + m, K + m - 1
            t_row = np.zeros(n)
            t_row[N + m] = 1.0
            wk = np.zeros(K)
            if q >= K:
                t_row[N + m - 1] = -1.0
            else:
                wk[q] = 1.0
            for nloc, lat, bnd, minw in (
                ((1.0, 0.0), False, L.max_step_length, False),
                ((-1.0, 0.0), False, L.max_step_length, False),
                ((0.0, 1.0), True, L.max_step_width, False),
                ((0.0, -1.0), True, 0.0, True),
            ):
                rows_T.append(t_row)
                rows_Wk.append(wk)
                rows_j.append(N)
                rows_src.append(q)
                rows_nloc.append(np.array(nloc))
                rows_lat.append(lat)
                rows_side.append(p)
                rows_b.append(bnd)
                rows_minw.append(minw)
        first = intervals[0]
        if first[0] == SS:
            if first[1] >= K:
                raise ValueError("the first interval's support foot must be known")
        elif first[1] >= K or first[2] >= K:
            raise ValueError("the first interval's feet must be known")
        R = len(rows_b)
        return Structure(
            K=K, M=M, n=n, H=H, Qx=Qx, Qv=Qv, Qk=Qk, Qf=Qf, Wkf=Wkf, prev=prev,
            target_w=target,
            T=np.array(rows_T).reshape(R, n), Wk=np.array(rows_Wk).reshape(R, K),
            j=np.array(rows_j, dtype=int), src=np.array(rows_src, dtype=int),
            nloc=np.array(rows_nloc).reshape(R, 2), lateral=np.array(rows_lat, dtype=bool),
            side_of=np.array(rows_side, dtype=int), b=np.array(rows_b),
            min_width_rows=np.array(rows_minw, dtype=bool), n_zmp_rows=n_zmp,
            hull_samples=hull_samples, first=first, Zsel_pad=self._Pzs_pad,
        )  # fmt: skip

    # -------------------------------------------------------------- polygons
    def min_step_width(self, yaw_change: np.ndarray) -> np.ndarray:
        """Least outward lateral distance [m] so that soles turned by ``yaw_change`` don't overlap."""
        s, L = self.sole, self.limits
        c, si = np.abs(np.cos(yaw_change)), np.abs(np.sin(yaw_change))
        apart = 0.5 * s.width + 0.5 * s.width * c + 0.5 * s.length * si + L.sole_clearance
        return np.maximum(L.min_step_width, apart)

    def sole_halfplanes(self, xy: np.ndarray, yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """World half-planes ``n . z <= d`` of a sole shrunk by the margin."""
        c, s = math.cos(yaw), math.sin(yaw)
        nrm = np.array([[c, s], [-c, -s], [-s, c], [s, -c]])
        x, y = float(xy[0]), float(xy[1])
        hl, hw = self._hl, self._hw
        u, v = c * x + s * y, -s * x + c * y
        return nrm, np.array([u + hl, hl - u, v + hw, hw - v])

    def hull_halfplanes(
        self, xy_a: np.ndarray, yaw_a: float, xy_b: np.ndarray, yaw_b: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """World half-planes ``n . z <= d`` of the convex hull of two soles (margin kept)."""
        key = (float(xy_a[0]), float(xy_a[1]), yaw_a, float(xy_b[0]), float(xy_b[1]), yaw_b)
        hp = self._hulls.get(key)
        if hp is None:
            hl, hw = self._sole_b[0], self._sole_b[2]
            corners = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
            pts = []
            for xy, yaw in ((xy_a, yaw_a), (xy_b, yaw_b)):
                c, s = math.cos(yaw), math.sin(yaw)
                pts.append(corners @ np.array([[c, s], [-s, c]]) + xy)
            hull = convex_hull(np.vstack(pts))
            edges = np.roll(hull, -1, axis=0) - hull
            nrm = np.stack([edges[:, 1], -edges[:, 0]], axis=1)  # outward for CCW
            nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
            hp = (nrm, np.einsum("ij,ij->i", nrm, hull))
            if len(self._hulls) > 64:
                self._hulls.clear()
            self._hulls[key] = hp
        return hp

    # ----------------------------------------------------------------- build
    def build(
        self,
        st: Structure,
        x0: np.ndarray,
        known_xy: np.ndarray,
        yaw: np.ndarray,
        side: np.ndarray,
        v_ref: np.ndarray,
        nominal: np.ndarray,
    ) -> tuple[qpsolvers.Problem, bool, tuple[int, int, int, int]]:
        """The QP of one replan.

        ``x0`` (3, 2) CoM state per axis (world), ``known_xy`` (K, 2) known print
        centres (world), ``yaw`` (K+M,) every print's yaw [rad], ``side`` (K+M,) +1
        left / -1 right, ``v_ref`` (R_v, 2) CoM velocity reference at
        ``prediction.v_times`` (world) [m/s], ``nominal`` (M, 2) nominal step of each footstep in its
        previous print's frame [m]. Returns the problem, whether the first interval's
        intra-sample constraints are in it, and the row counts in the order of G:
        ZMP at the samples on soles, step limits, ZMP at the samples on exact hulls,
        ZMP inside the first interval.
        """
        P = self.pred
        n, M, N = st.n, st.M, P.N
        cyaw, syaw = np.cos(yaw), np.sin(yaw)
        # cost: q = Qx x0 + Qv v_ref + Qk P_k + Qf B_f, one product
        if M:
            pc, ps = cyaw[st.prev][:, None], syaw[st.prev][:, None]
            rot = np.empty((M, 2))
            rot[:, 0] = pc[:, 0] * nominal[:, 0] - ps[:, 0] * nominal[:, 1]
            rot[:, 1] = ps[:, 0] * nominal[:, 0] + pc[:, 0] * nominal[:, 1]
            Bf = -(st.Wkf @ known_xy + rot)
            q = st.Qall @ np.concatenate([x0, v_ref, known_xy, Bf])
        else:
            q = st.Qall @ np.concatenate([x0, v_ref, known_xy])
        # template rows: n . (z_j - w P) <= b, n the local normal turned by the print's yaw
        c, si = cyaw[st.src], syaw[st.src]
        lx = st.nloc[:, 0]
        ly = st.nloc[:, 1] * np.append(side, 1.0)[st.side_idx]
        nx = c * lx - si * ly
        ny = si * lx + c * ly
        D = st.Wk @ known_xy - st.Zsel @ x0  # (R, 2)
        b = st.b
        if M:
            b = b.copy()
            b[st.minw_idx] = -self.min_step_width(yaw[st.minw_print] - yaw[st.minw_prev])
        h_t = b + nx * D[:, 0] + ny * D[:, 1]
        R = h_t.shape[0]
        # exact hulls of known feet at samples, and the current polygon
        extra: list[tuple[int, np.ndarray, np.ndarray]] = []
        for j, pa, pb in st.hull_samples:
            nrm, d = self.hull_halfplanes(known_xy[pa], yaw[pa], known_xy[pb], yaw[pb])
            extra.append((j, nrm, d))
        f = st.first
        if f[0] == SS:
            nrm1, d1 = self.sole_halfplanes(known_xy[f[1]], float(yaw[f[1]]))
        else:
            nrm1, d1 = self.hull_halfplanes(
                known_xy[f[1]], float(yaw[f[1]]), known_xy[f[2]], float(yaw[f[2]])
            )
        z0 = x0[0] - P.eta * x0[2]
        # (no tick inside the first period when it is one tick long: T = dt)
        inside = bool(np.all(nrm1 @ z0 <= d1 + 1e-9)) and P.sub_gain.size > 0
        n_hull = sum(e[1].shape[0] for e in extra)
        n_first = nrm1.shape[0] if inside else 0
        G = np.empty((R + n_hull + n_first, 2 * n))
        h = np.empty(R + n_hull + n_first)
        np.multiply(st.T, nx[:, None], out=G[:R, :n])
        np.multiply(st.T, ny[:, None], out=G[:R, n:])
        h[:R] = h_t
        r = R
        if extra:
            Zs = P.Pzs @ x0
            for j, nrm, d in extra:
                e = nrm.shape[0]
                G[r : r + e] = 0.0
                G[r : r + e, :N] = nrm[:, :1] * P.Pzu[j]
                G[r : r + e, n : n + N] = nrm[:, 1:] * P.Pzu[j]
                h[r : r + e] = d - nrm @ Zs[j]
                r += e
        if inside:
            # the ZMP inside the current polygon at every tick of the first period:
            # n . u0 >= slack / gain (gain < 0) for every tick, i.e. -n . u0 <= -max(...)
            slack = d1[:, None] - nrm1 @ (P.sub_free @ x0).T  # (E, n_sub)
            G[r:] = 0.0
            G[r:, 0] = -nrm1[:, 0]
            G[r:, n] = -nrm1[:, 1]
            h[r:] = -np.max(slack * P.sub_gain_inv, axis=1)
        problem = qpsolvers.Problem(st.H, np.concatenate([q[:, 0], q[:, 1]]), G, h)
        n_steps = R - st.n_zmp_rows
        return problem, inside, (st.n_zmp_rows, n_steps, n_hull, n_first)

    # ----------------------------------------------------------------- solve
    def solve(
        self,
        st: Structure,
        x0: np.ndarray,
        known_xy: np.ndarray,
        yaw: np.ndarray,
        side: np.ndarray,
        v_ref: np.ndarray,
        nominal: np.ndarray,
        *,
        t: float = 0.0,
        initvals: np.ndarray | None = None,
    ) -> QpResult:
        """Build and solve; raise :class:`QpInfeasible` / :class:`QpSolveError` on failure."""
        t0 = time.perf_counter()
        problem, inside, counts = self.build(st, x0, known_xy, yaw, side, v_ref, nominal)
        t1 = time.perf_counter()
        if initvals is not None and initvals.shape[0] != 2 * st.n:
            initvals = None
        sol = qpsolvers.solve_problem(problem, solver=self.backend, initvals=initvals)
        t2 = time.perf_counter()
        x = sol.x if sol.found else None
        if x is None or not np.all(np.isfinite(x)):
            raise_failure(problem, counts, self.backend, t, x0)
        assert x is not None
        n, N = st.n, self.pred.N
        jerk = np.stack([x[:N], x[n : n + N]], axis=1)
        feet = np.stack([x[N:n], x[n + N :]], axis=1)
        return QpResult(jerk, feet, x, t1 - t0, t2 - t1, inside, problem)


SET_NAMES = ("zmp_horizon", "step_limits", "zmp_first_interval")
"""constraint sets: the ZMP in the support polygon at the horizon samples; the footsteps
in their kinematic polygons (previous sole's frame); the ZMP in the current polygon at
every control tick of the first sampling period"""


def set_masks(n_rows: int, counts: tuple[int, int, int, int]) -> dict[str, np.ndarray]:
    """Row masks of the constraint sets for the row layout of :meth:`WalkingQp.build`."""
    edges = np.cumsum((0, *counts))
    idx = np.arange(n_rows)

    def rows(k: int) -> np.ndarray:
        return (idx >= edges[k]) & (idx < edges[k + 1])

    return {
        "zmp_horizon": rows(0) | rows(2),
        "step_limits": rows(1),
        "zmp_first_interval": rows(3),
    }


def raise_failure(
    problem: qpsolvers.Problem,
    counts: tuple[int, int, int, int],
    backend: str,
    t: float,
    x0: np.ndarray,
) -> None:
    """Name the constraint set that makes ``problem`` infeasible (LP checks) and raise."""
    G, h = problem.G, problem.h
    assert G is not None and h is not None
    masks = set_masks(G.shape[0], counts)

    def feasible(mask: np.ndarray) -> bool:
        if not mask.any():
            return True
        res = linprog(
            np.zeros(G.shape[1]), A_ub=G[mask], b_ub=h[mask], bounds=(None, None), method="highs"
        )
        return bool(res.status == 0)

    culprit = None
    for name in SET_NAMES:
        if not feasible(masks[name]):
            culprit = name
            break
    if culprit is None:
        for i, a in enumerate(SET_NAMES):
            for b in SET_NAMES[i + 1 :]:
                if culprit is None and not feasible(masks[a] | masks[b]):
                    culprit = f"{a}+{b}"
    if culprit is None and not feasible(np.ones(G.shape[0], dtype=bool)):
        culprit = "+".join(SET_NAMES)
    if culprit is not None:
        raise QpInfeasible(
            "walking QP infeasible", problem=problem, constraint_set=culprit, t=t, state=x0,
            backend=backend,
        )  # fmt: skip
    raise QpSolveError(
        "walking QP: the solver found no solution of a feasible problem",
        problem=problem, constraint_set="solver", t=t, state=x0, backend=backend,
    )  # fmt: skip
