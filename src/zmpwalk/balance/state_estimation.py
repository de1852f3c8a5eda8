"""A state estimator a robot could run: IMU orientation filter and a CoM Kalman filter.

Two stages, both linear and cheap (constant gains):

1. **Orientation, complementary filter** (Mahony et al. 2008, eq. 13 with the
   attitude measurement in place of the vector ones): the gyro rate is integrated,
   and the estimate is pulled towards the IMU's orientation reading with the gain
   ``k = 2 pi f_c``::

       R' = R [omega_gyro + k log(R^T R_imu)]x

   Below the crossover ``f_c`` [Hz] the estimate follows the orientation reading,
   above it the gyro: white orientation noise of standard deviation s is attenuated
   to about s sqrt(k dt / 2).

2. **CoM, Kalman filter on the linear inverted pendulum** (Kajita 2003 eq. 1; the
   CoM/ZMP filter of Stephens 2011 "State estimation for force-controlled humanoid
   balance", sec. III): per horizontal axis the state is (c, c'), the input the
   measured ZMP p, the measurement the CoM from leg kinematics (encoders, filtered
   orientation, stance sole)::

       c'' = omega^2 (c - p),      y = c + v

   with the steady-state (constant) Kalman gain of the discretised model.

A known measurement delay of d ticks is crossed by prediction: the estimate of the
state d ticks ago is propagated through the pendulum with the ZMP references the
controller commanded since (``predict``).

Both filters' ticks are numba kernels (small fixed-size loops; numpy's per-call cost
on 2- and 3-vectors is larger than their arithmetic). The orientation kernel's exp and
log follow pinocchio's ``exp3`` and ``log3`` operation by operation (a renormalised
rotation, theta from the trace's acos), so it computes what ``pin.exp3``/``pin.log3``
do to the last bits on the filter's small angles (tests/test_estimator.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.linalg import solve_discrete_are

from zmpwalk.config import Config, param
from zmpwalk.constants import GRAVITY
from zmpwalk.exceptions import InvalidParameter
from zmpwalk.kinematics.whole_body import log3 as _log3_near_pi

_EPS = float(np.finfo(np.float64).eps)
_PREC2 = _EPS ** (1.0 / 3.0)
"""pinocchio's Taylor-expansion thresholds, eps^(1 / (degree + 1)): degree 2 (log3)"""
_PREC3 = _EPS**0.25
"""and degree 3 (exp3)"""


@njit(cache=True)
def exp3(v: np.ndarray) -> np.ndarray:
    """exp([v]x), the rotation of the rotation vector ``v`` (3,): pinocchio's ``exp3``."""
    v0, v1, v2 = v[0], v[1], v[2]
    t2 = v0 * v0 + v1 * v1 + v2 * v2 + _EPS * _EPS
    t = math.sqrt(t2)
    st, ct = math.sin(t), math.cos(t)
    if t > _PREC3:
        a_vxvx, a_vx = (1.0 - ct) / t2, st / t
    else:
        a_vxvx, a_vx, ct = 0.5 - t2 / 24.0, 1.0 - t2 / 6.0, 1.0 - t2 / 2.0
    R = np.empty((3, 3))
    for i in range(3):
        a = a_vxvx * v[i]
        for j in range(3):
            R[i, j] = a * v[j]
    R[0, 1] -= a_vx * v2
    R[1, 0] += a_vx * v2
    R[0, 2] += a_vx * v1
    R[2, 0] -= a_vx * v1
    R[1, 2] -= a_vx * v0
    R[2, 1] += a_vx * v0
    for i in range(3):
        R[i, i] += ct
    return R


@njit(cache=True)
def _cross_columns(R: np.ndarray, i: int, j: int, k: int) -> None:
    """Column k of R (3, 3) = column i x column j."""
    R[0, k] = R[1, i] * R[2, j] - R[2, i] * R[1, j]
    R[1, k] = R[2, i] * R[0, j] - R[0, i] * R[2, j]
    R[2, k] = R[0, i] * R[1, j] - R[1, i] * R[0, j]


@njit(cache=True)
def log3(R: np.ndarray) -> np.ndarray:
    """Rotation vector of a rotation matrix R (3, 3): pinocchio's ``log3`` (R renormalised,
    theta = acos((tr - 1) / 2)); within about 3.5e-3 rad of pi (cos theta < -1 + eps^(1/3))
    the axis from the symmetric part."""
    Rn = np.empty((3, 3))
    for c in range(2):
        n = math.sqrt(R[0, c] * R[0, c] + R[1, c] * R[1, c] + R[2, c] * R[2, c])
        for i in range(3):
            Rn[i, c] = R[i, c] / n
    _cross_columns(Rn, 0, 1, 2)
    _cross_columns(Rn, 1, 2, 0)
    tr = Rn[0, 0] + Rn[1, 1] + Rn[2, 2]
    cos_value = (tr - 1.0) / 2.0
    if cos_value < -1.0 + _PREC2:
        return _log3_near_pi(Rn)
    if tr <= 3.0 - _PREC2:
        theta = math.acos(cos_value)
    else:
        theta = math.sqrt(2.0 * (1.0 - cos_value) + _EPS * _EPS)
    a0 = 0.5 * (Rn[2, 1] - Rn[1, 2])
    a1 = 0.5 * (Rn[0, 2] - Rn[2, 0])
    a2 = 0.5 * (Rn[1, 0] - Rn[0, 1])
    if theta >= _PREC2:
        t = theta / math.sin(theta)
    else:
        n2 = a0 * a0 + a1 * a1 + a2 * a2
        t = 1.0 + n2 / 6.0 + n2 * n2 * 3.0 / 40.0
    out = np.empty(3)
    out[0], out[1], out[2] = t * a0, t * a1, t * a2
    return out


@njit(cache=True)
def orientation_step(
    R: np.ndarray, R_meas: np.ndarray, gyro: np.ndarray, k: float, dt: float
) -> np.ndarray:
    """R exp(dt [gyro + k log(R' R_meas)]x): one tick of the complementary filter.

    The matrix products are BLAS's, as in numpy (the same rounding, FMA included)."""
    e = log3(R.T @ R_meas)
    w = np.empty(3)
    for a in range(3):
        w[a] = (gyro[a] + k * e[a]) * dt
    return R @ exp3(w)


@njit(cache=True)
def kalman_step(
    A: np.ndarray,
    B: np.ndarray,
    gain: np.ndarray,
    x: np.ndarray,
    p: np.ndarray,
    y: np.ndarray,
    zmp: np.ndarray,
) -> np.ndarray:
    """The CoM filter's tick: x (2, 2) predicted with the held ZMP p (2,), corrected with
    the kinematic CoM y (x, y); p takes the ZMP (x, y) when finite (in place)."""
    out = pendulum_step(A, B, x, p)
    for a in range(2):
        innovation = y[a] - out[0, a]
        for i in range(2):
            out[i, a] += gain[i] * innovation
    finite = True
    for a in range(zmp.shape[0]):
        finite = finite and math.isfinite(zmp[a])
    if finite:
        p[0], p[1] = zmp[0], zmp[1]
    return out


@njit(cache=True)
def pendulum_step(A: np.ndarray, B: np.ndarray, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """A x + B p' for a state x (2, 2) and a ZMP p (x, y); A x is BLAS's, as in numpy."""
    out = A @ x
    for a in range(2):
        for i in range(2):
            out[i, a] += B[i] * p[a]
    return out


@dataclass(frozen=True)
class EstimatorConfig(Config):
    """Settings of the orientation filter and the CoM Kalman filter."""

    orientation_crossover: float = param(
        2.0, "crossover of the gyro/orientation complementary filter (0: the IMU reading as is)",
        "Hz", ge=0.0, cli=False,
    )  # fmt: skip
    stance_heading: bool = param(
        True, "the estimate's heading from the stance sole's planned yaw, as its position "
        "from the planned print (the stance foot assumed not to turn; off: the IMU's yaw)",
        cli=False,
    )  # fmt: skip
    com_filter: bool = param(
        True, "estimate the CoM (position, velocity) with the pendulum Kalman filter", cli=False
    )
    kinematic_noise: float = param(
        0.003, "standard deviation of the kinematic CoM measurement (with an IMU's noise "
        "known, more: kinematic_noise())", "m", gt=0.0, cli=False,
    )  # fmt: skip
    force_noise: float = param(
        20.0, "standard deviation of the unmodelled horizontal acceleration (pushes, model error)",
        "m/s^2", gt=0.0, cli=False,
    )  # fmt: skip


START_TIME = 0.1
"""[s] the longest the orientation filter's start runs as a mean of its readings"""

IMU_TILT_FACTOR = 2.0
"""the kinematic CoM's noise from the IMU: this many times z_c by its orientation noise
(the filtered orientation's error is slow, not the white noise the CoM filter models;
measured on the bundled robot standing, see docs/simulation.md)"""


def kinematic_noise(base: float, imu_noise: float, com_height: float) -> float:
    """The kinematic CoM's standard deviation [m]: ``base`` [m] and the CoM displacement
    of the IMU's orientation noise ``imu_noise`` [deg per axis] at ``com_height`` [m],
    IMU_TILT_FACTOR z_c theta, added in quadrature."""
    tilt = IMU_TILT_FACTOR * com_height * math.radians(imu_noise)
    return math.hypot(base, tilt)


class OrientationFilter:
    """Complementary filter of the IMU orientation (world <- IMU) from gyro and attitude."""

    def __init__(self, crossover: float, dt: float) -> None:
        # the error obeys e <- (1 - k dt) e per tick: k dt > 1 overshoots, > 2 diverges
        if 2.0 * math.pi * crossover * dt > 1.0:
            raise InvalidParameter(
                "orientation_crossover",
                f"must be <= 1 / (2 pi dt) = {1.0 / (2.0 * math.pi * dt):.3g} Hz at the "
                f"controller period dt = {dt:g} s (above, each tick's correction overshoots "
                f"the reading), got {crossover:g}",
                owner=EstimatorConfig,
            )
        self.k = 2.0 * math.pi * crossover
        self.dt = dt
        self.R: np.ndarray | None = None
        self.n = 0
        """readings filtered since the first"""
        self._filtering = False

    def update(self, R_meas: np.ndarray, gyro: np.ndarray | None) -> np.ndarray:
        """Advance one tick with the reading ``R_meas`` (3, 3) and the IMU-frame rate [rad/s].

        The gain starts at 1 / (n + 1) for the n-th reading after the first, the running
        mean of the readings carried by the gyro, until it falls to k dt or
        ``START_TIME`` has passed: the start rests on all the readings so far, not on
        the first one alone. Without a gyro (or crossover 0) the reading passes as is.
        """
        if self.k <= 0.0 or gyro is None:
            self.R, self._filtering = R_meas, False
            return R_meas
        if self.R is None or not self._filtering:
            self.R, self.n, self._filtering = R_meas.copy(), 0, True
            return self.R
        self.n += 1
        k = 1.0 / ((self.n + 1) * self.dt) if self.settling else self.k
        self.R = orientation_step(self.R, R_meas, gyro, k, self.dt)
        return self.R

    @property
    def settling(self) -> bool:
        """Whether the start's running mean is under way (its gain still above k, for at
        most ``START_TIME``); never when the readings pass unfiltered."""
        t = (self.n + 1) * self.dt
        return self._filtering and t * self.k < 1.0 and t < START_TIME


class CoMKalman:
    """Per-axis (c, c') Kalman filter of the linear inverted pendulum, ZMP input, kinematic CoM."""

    def __init__(
        self,
        dt: float,
        com_height: float,
        gravity: float = GRAVITY,
        kinematic_noise: float = 0.003,
        force_noise: float = 20.0,
    ) -> None:
        w2 = gravity / com_height
        self.omega = math.sqrt(w2)
        self.dt = dt
        # exact discretisation of x' = [[0, 1], [w2, 0]] x + [0, -w2] p over dt
        w = self.omega
        ch, sh = math.cosh(w * dt), math.sinh(w * dt)
        self.A = np.array([[ch, sh / w], [w * sh, ch]])
        self.B = np.array([1.0 - ch, -w * sh])
        G = np.array([[0.5 * dt * dt], [dt]])  # acceleration disturbance
        Q = (force_noise**2) * (G @ G.T)
        C = np.array([[1.0, 0.0]])
        R = np.array([[kinematic_noise**2]])
        P = solve_discrete_are(self.A.T, C.T, Q, R)
        S = C @ P @ C.T + R
        self.gain = (P @ C.T / S).ravel()  # steady-state Kalman gain (2,)
        self.x: np.ndarray | None = None  # (2 [c, c'], 2 axes)
        self._p = np.zeros(2)  # the ZMP held since the last finite one (x, y)
        self._no_zmp = np.full(2, np.nan)

    def bandwidth(self) -> float:
        """Bandwidth [Hz] of the position estimate: the closed-loop pole of (I - K C) A."""
        F = (np.eye(2) - np.outer(self.gain, [1.0, 0.0])) @ self.A
        lam = np.abs(np.linalg.eigvals(F)).max()
        return float(-math.log(lam) / (2.0 * math.pi * self.dt))

    def update(self, com_measured: np.ndarray, zmp: np.ndarray | None) -> np.ndarray:
        """Predict with the last ZMP, correct with the kinematic CoM (x, y); returns (2, 2)."""
        y = np.asarray(com_measured, dtype=float)
        if self.x is None:
            self.x = np.vstack([y[:2], np.zeros(2)])
            self._p = y[:2].copy()
            return self.x.copy()
        z = self._no_zmp if zmp is None else np.asarray(zmp, dtype=float)
        self.x = kalman_step(self.A, self.B, self.gain, self.x, self._p, y, z)
        return self.x.copy()

    def restart(self) -> None:
        """Start again at the next measurement, at rest there."""
        self.x = None

    def shift(self, delta: np.ndarray) -> None:
        """Move the state's position (and the held ZMP) by ``delta`` (x, y) [m]: a change
        of the estimator's anchor moves the measured CoM without the CoM moving."""
        if self.x is None:
            return
        d = np.asarray(delta, dtype=float)[:2]
        self.x[0] += d
        self._p = self._p + d

    def predict(self, x: np.ndarray, zmps: list[np.ndarray]) -> np.ndarray:
        """Propagate a state (2, 2) through the pendulum, one tick per ZMP in ``zmps``."""
        for p in zmps:
            x = pendulum_step(self.A, self.B, x, np.asarray(p, dtype=float))
        return x
