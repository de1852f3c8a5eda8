"""The incremental ZMP tracking law shared by the preview controller and the MPC.

Both controllers reduce to the same receding-horizon law on the augmented state
``x(k) = [dx_m(k); e(k)]`` (see :class:`~zmpwalk.tracking.cart_table.AugmentedModel`)::

    du(k) = -K x(k) - sum_{j=1..N_l} G_j dp_r(k+j),    u(k) = u(k-1) + du(k)

They differ only in how ``K`` (4,) and ``G`` (N_l,) are computed. Both axes (x, y)
are tracked at once with the same gains: arrays carry the axis as last dimension.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.signal import fftconvolve

from zmpwalk.exceptions import InvalidParameter
from zmpwalk.tracking.cart_table import AugmentedModel


@dataclass(frozen=True)
class TrackingGains:
    """Feedback gain ``K`` (4,) on [dx_m; e] and preview gains ``G`` (N_l,) on dp_r(k+1..k+N_l)."""

    K: np.ndarray
    G: np.ndarray
    spectral_radius: float
    """spectral radius of the closed loop A - B K of the augmented model"""

    @property
    def preview_length(self) -> int:
        return int(self.G.shape[0])


@dataclass(frozen=True)
class TrackerTick:
    """Result of one online tick: the state at k+1 and the jerk applied over [k, k+1)."""

    com: np.ndarray
    """CoM position (x, y) in world at k+1 [m], shape (2,)"""
    com_vel: np.ndarray
    """CoM velocity in world at k+1 [m/s], shape (2,)"""
    com_acc: np.ndarray
    """CoM acceleration in world at k+1 [m/s^2], shape (2,)"""
    zmp: np.ndarray
    """cart-table ZMP in world at k+1 [m], shape (2,)"""
    jerk: np.ndarray
    """jerk u(k) [m/s^3], shape (2,)"""


@dataclass(frozen=True)
class TrackedTrajectory:
    """Offline result at t = k dt, k = 0..N-1 (world frame)."""

    state: np.ndarray
    """[c, c', c''] per axis, shape (N, 3, 2) [m, m/s, m/s^2]"""
    jerk: np.ndarray
    """u(k), shape (N, 2) [m/s^3]"""
    zmp: np.ndarray
    """cart-table ZMP C_m x_m(k), shape (N, 2) [m]"""


class LinearZmpTracker:
    """Online and offline evaluation of the incremental tracking law."""

    def __init__(self, model: AugmentedModel, gains: TrackingGains) -> None:
        self.model = model
        self.gains = gains
        self._Am = model.plant.A
        self._Bm = model.plant.B[:, 0]
        self._Cm = model.plant.C[0]
        self._K_dx = gains.K[:3].copy()
        self._K_e = float(gains.K[3])
        self._Bm_col = self._Bm[:, None].copy()
        # The reference terms of du as one weight per window sample p_r(k..k+N_l):
        # K_e p_r(k) - sum_j G_j (p_r(k+j) - p_r(k+j-1)).
        G = gains.G
        wg = np.zeros(G.shape[0] + 1)
        wg[0] = self._K_e
        wg[1:] -= G
        wg[:-1] += G
        self._window_gain = wg
        self.reset(np.zeros(2))

    # ------------------------------------------------------------------ online
    def reset(self, com: np.ndarray, com_vel: np.ndarray | None = None) -> None:
        """Start at CoM position ``com`` (2,) [m] with zero acceleration and jerk."""
        x = np.zeros((3, 2))
        x[0] = com
        if com_vel is not None:
            x[1] = com_vel
        self._x = x
        self._dx = np.zeros((3, 2))
        self._u = np.zeros(2)

    @property
    def state(self) -> np.ndarray:
        """Current plant state [c, c', c''] per axis, shape (3, 2)."""
        return self._x.copy()

    def update(self, zmp_ref_window: np.ndarray) -> TrackerTick:
        """Advance one sample.

        ``zmp_ref_window`` holds p_r(k), p_r(k+1), ... p_r(k+N_l) in world, shape
        (M, 2); a shorter window is padded with its last value (reference held).
        """
        w = zmp_ref_window
        if not isinstance(w, np.ndarray) or w.dtype != np.float64:
            w = np.asarray(w, dtype=float)
        nl1 = self._window_gain.shape[0]
        if w.ndim != 2 or w.shape[1] != 2 or w.shape[0] < 1:
            raise InvalidParameter("zmp_ref_window", f"expected shape (M, 2), got {w.shape}")
        if w.shape[0] < nl1:
            w = np.vstack([w, np.repeat(w[-1:], nl1 - w.shape[0], axis=0)])
        elif w.shape[0] > nl1:
            w = w[:nl1]
        x = self._x
        # du = -K_dx dx - K_e (C_m x - p_r(k)) - sum_j G_j (p_r(k+j) - p_r(k+j-1))
        du = self._window_gain @ w - self._K_dx @ self._dx - self._K_e * (self._Cm @ x)
        u = self._u + du
        x_next = self._Am @ x + self._Bm_col * u
        self._dx = x_next - x
        self._x = x_next
        self._u = u
        return TrackerTick(
            com=x_next[0],
            com_vel=x_next[1],
            com_acc=x_next[2],
            zmp=self._Cm @ x_next,
            jerk=u,
        )

    # ----------------------------------------------------------------- offline
    def track(self, zmp_ref: np.ndarray, com0: np.ndarray | None = None) -> TrackedTrajectory:
        """Track a whole reference ``zmp_ref`` (N, 2) [m] starting at rest.

        The CoM starts at ``com0`` (default ``zmp_ref[0]``) with zero velocity and
        acceleration; the reference is held at its last value beyond the end.
        The preview term ``-sum_j G_j dp_r(k+j)`` of every sample comes from one FFT
        convolution of the reference increments; the closed loop itself (feedback on
        the exact state, then the plant) runs sample by sample in compiled code, so
        round-off does not accumulate with the length of the walk: equal to
        :meth:`track_loop` up to round-off at any length.
        """
        ref = self._check_ref(zmp_ref)
        n = ref.shape[0]
        nl = self.gains.preview_length
        start = ref[0] if com0 is None else np.asarray(com0, dtype=float)
        ext = np.vstack([ref, np.repeat(ref[-1:], nl, axis=0)])
        # dp_r(i) = p_r(i) - p_r(i-1), i = 1..n+nl-1;
        # preview(k) = -sum_{j=1..nl} G_j dp_r(k+j), k = 0..n-1
        dp = ext[1:] - ext[:-1]
        preview = -fftconvolve(dp, self.gains.G[::-1, None], mode="valid", axes=0)[:n]
        state = np.empty((n, 3, 2))
        jerk = np.empty((n, 2))
        _closed_loop(
            np.ascontiguousarray(preview), ref, np.broadcast_to(start, (2,)).astype(float),
            self._Am, self._Bm, self._Cm, self._K_dx, self._K_e, state, jerk,
        )  # fmt: skip
        zmp = state[:, 0] + self._Cm[2] * state[:, 2]
        return TrackedTrajectory(state=state, jerk=jerk, zmp=zmp)

    def track_loop(self, zmp_ref: np.ndarray, com0: np.ndarray | None = None) -> TrackedTrajectory:
        """Reference implementation of :meth:`track`: one :meth:`update` per sample."""
        ref = self._check_ref(zmp_ref)
        n = ref.shape[0]
        nl = self.gains.preview_length
        ext = np.vstack([ref, np.repeat(ref[-1:], nl + 1, axis=0)])
        self.reset(ref[0] if com0 is None else com0)
        state = np.empty((n, 3, 2))
        jerk = np.empty((n, 2))
        state[0] = self._x
        for k in range(n):
            tick = self.update(ext[k : k + nl + 1])
            jerk[k] = tick.jerk
            if k + 1 < n:
                state[k + 1] = self._x
        zmp = np.einsum("j,kja->ka", self._Cm, state)
        return TrackedTrajectory(state=state, jerk=jerk, zmp=zmp)

    @staticmethod
    def _check_ref(zmp_ref: np.ndarray) -> np.ndarray:
        ref = np.asarray(zmp_ref, dtype=float)
        if ref.ndim != 2 or ref.shape[1] != 2 or ref.shape[0] < 1:
            raise InvalidParameter("zmp_ref", f"expected shape (N, 2), got {ref.shape}")
        if not np.all(np.isfinite(ref)):
            raise InvalidParameter("zmp_ref", "must be finite")
        return ref

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(dt={self.model.plant.dt}, preview={self.gains.preview_length}, "
            f"spectral_radius={self.gains.spectral_radius:.6f})"
        )


@njit(cache=True)
def _closed_loop(
    preview: np.ndarray,
    zmp_ref: np.ndarray,
    com0: np.ndarray,
    A_m: np.ndarray,
    B_m: np.ndarray,
    C_m: np.ndarray,
    K_dx: np.ndarray,
    K_e: float,
    state: np.ndarray,
    jerk: np.ndarray,
) -> None:
    """The incremental tracking law and the cart-table plant, one sample at a time.

    Per axis a (world x, y) and sample k, from rest at ``com0`` (2,) [m]::

        du(k) = preview(k) - K_dx dx_m(k) - K_e (C_m x_m(k) - p_r(k)),  u(k) = u(k-1) + du(k)
        x_m(k+1) = A_m x_m(k) + B_m u(k)

    ``preview`` (N, 2) holds -sum_j G_j dp_r(k+j) [m], ``zmp_ref`` (N, 2) p_r(k) [m].
    Fills ``state`` (N, 3, 2) with x_m(k) = [c, c', c''] and ``jerk`` (N, 2) with u(k).
    """
    n = zmp_ref.shape[0]
    for a in range(2):
        x0, x1, x2 = com0[a], 0.0, 0.0
        d0, d1, d2 = 0.0, 0.0, 0.0
        u = 0.0
        for k in range(n):
            state[k, 0, a], state[k, 1, a], state[k, 2, a] = x0, x1, x2
            e = C_m[0] * x0 + C_m[1] * x1 + C_m[2] * x2 - zmp_ref[k, a]
            u += preview[k, a] - (K_dx[0] * d0 + K_dx[1] * d1 + K_dx[2] * d2) - K_e * e
            jerk[k, a] = u
            y0 = A_m[0, 0] * x0 + A_m[0, 1] * x1 + A_m[0, 2] * x2 + B_m[0] * u
            y1 = A_m[1, 0] * x0 + A_m[1, 1] * x1 + A_m[1, 2] * x2 + B_m[1] * u
            y2 = A_m[2, 0] * x0 + A_m[2, 1] * x1 + A_m[2, 2] * x2 + B_m[2] * u
            d0, d1, d2 = y0 - x0, y1 - x1, y2 - x2
            x0, x1, x2 = y0, y1, y2
