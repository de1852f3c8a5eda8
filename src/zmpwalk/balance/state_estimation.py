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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg import solve_discrete_are

from zmpwalk.config import Config, param
from zmpwalk.constants import GRAVITY


@dataclass(frozen=True)
class EstimatorConfig(Config):
    """Settings of the orientation filter and the CoM Kalman filter."""

    orientation_crossover: float = param(
        2.0, "crossover of the gyro/orientation complementary filter (0: the IMU reading as is)",
        "Hz", ge=0.0, cli=False,
    )  # fmt: skip
    com_filter: bool = param(
        True, "estimate the CoM (position, velocity) with the pendulum Kalman filter", cli=False
    )
    kinematic_noise: float = param(
        0.003, "standard deviation of the kinematic CoM measurement", "m", gt=0.0, cli=False
    )
    force_noise: float = param(
        20.0, "standard deviation of the unmodelled horizontal acceleration (pushes, model error)",
        "m/s^2", gt=0.0, cli=False,
    )  # fmt: skip


class OrientationFilter:
    """Complementary filter of the IMU orientation (world <- IMU) from gyro and attitude."""

    def __init__(self, crossover: float, dt: float) -> None:
        self.k = 2.0 * math.pi * crossover
        self.dt = dt
        self.R: np.ndarray | None = None

    def update(self, R_meas: np.ndarray, gyro: np.ndarray | None) -> np.ndarray:
        """Advance one tick with the reading ``R_meas`` (3, 3) and the IMU-frame rate [rad/s]."""
        if self.k <= 0.0 or gyro is None:
            self.R = R_meas
            return R_meas
        if self.R is None:
            self.R = R_meas.copy()
            return self.R
        w = gyro + self.k * pin.log3(self.R.T @ R_meas)
        self.R = self.R @ pin.exp3(w * self.dt)
        return self.R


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

    def bandwidth(self) -> float:
        """Bandwidth [Hz] of the position estimate: the closed-loop pole of (I - K C) A."""
        F = (np.eye(2) - np.outer(self.gain, [1.0, 0.0])) @ self.A
        lam = np.abs(np.linalg.eigvals(F)).max()
        return float(-math.log(lam) / (2.0 * math.pi * self.dt))

    def update(self, com_measured: np.ndarray, zmp: np.ndarray | None) -> np.ndarray:
        """Predict with the last ZMP, correct with the kinematic CoM (x, y); returns (2, 2)."""
        y = np.asarray(com_measured, dtype=float)[:2]
        if self.x is None:
            self.x = np.vstack([y, np.zeros(2)])
            self._p = y.copy()
            return self.x.copy()
        x = self.A @ self.x + np.outer(self.B, self._p)
        x += np.outer(self.gain, y - x[0])
        if zmp is not None and np.all(np.isfinite(zmp)):
            self._p = np.asarray(zmp, dtype=float)[:2].copy()
        self.x = x
        return x.copy()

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
            x = self.A @ x + np.outer(self.B, p)
        return x
