"""CoM/ZMP stabilizer of Choi et al. 2007 (velocity level).

Per horizontal axis (eq. 155)::

    u = c'_d + k_c (c_d - c) - k_p (p_d - p)

is the commanded CoM velocity fed to the kinematic resolution. On the simplified
model, where the CoM follows its velocity command up to a disturbance d and the
ZMP follows the linear inverted pendulum (eq. 156)::

    c' = u + d,      p = c - c'' / omega_n^2,      omega_n = sqrt(g / z_c)

the errors e_c = c_d - c, e_p = p_d - p obey (with d = 0 and a consistent
reference p_d = c_d - c''_d / omega_n^2)::

    e_c' = -k_c e_c + k_p e_p
    e_p' = omega_n^2 / k_p (e_c - e_p) + k_c / k_p e_c'

The closed loop is input-to-state stable with respect to d when
``k_c > omega_n`` and ``0 < k_p < omega_n`` (eq. 163-165); these are the bounds
checked here. ``lyapunov_matrix`` gives the P of a quadratic Lyapunov function
V = x'Px of this error system (x = [e_c, e_p]), which decreases along it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_continuous_lyapunov
from scipy.optimize import brentq

from zmpwalk.config import Config, param
from zmpwalk.constants import GRAVITY
from zmpwalk.exceptions import InvalidParameter


@dataclass(frozen=True)
class StabilizerGains(Config):
    """Gains k_c (CoM) and k_p (ZMP) [1/s]; ISS needs k_c > omega_n > k_p > 0 (:meth:`check_iss`)."""

    k_c: float = param(5.0, "stabilizer CoM gain k_c (> omega_n)", "1/s")
    k_p: float = param(1.0, "stabilizer ZMP gain k_p (0 < k_p < omega_n)", "1/s")

    def check_iss(self, com_height: float, gravity: float = GRAVITY) -> None:
        """Raise :class:`InvalidParameter` unless k_c > omega_n and 0 < k_p < omega_n."""
        omega = math.sqrt(gravity / com_height)
        if not self.k_c > omega:
            raise InvalidParameter(
                "k_c",
                f"must be > omega_n = sqrt(g/z_c) = {omega:.3f} 1/s for input-to-state "
                f"stability (z_c = {com_height:g} m), got {self.k_c:g}",
            )
        if not 0.0 < self.k_p < omega:
            raise InvalidParameter(
                "k_p",
                f"must be in (0, omega_n) = (0, {omega:.3f}) 1/s for input-to-state "
                f"stability (z_c = {com_height:g} m), got {self.k_p:g}",
            )


class CoMZmpStabilizer:
    """u = c'_d + k_c (c_d - c) - k_p (p_d - p) on both horizontal axes (world frame)."""

    def __init__(self, gains: StabilizerGains, com_height: float, gravity: float = GRAVITY) -> None:
        gains.check_iss(com_height, gravity)
        self.gains = gains
        self.omega = math.sqrt(gravity / com_height)

    def update(
        self,
        com_ref: np.ndarray,
        com_vel_ref: np.ndarray,
        zmp_ref: np.ndarray,
        com: np.ndarray,
        zmp: np.ndarray,
    ) -> np.ndarray:
        """Commanded CoM velocity (x, y) in world [m/s]."""
        g = self.gains
        return com_vel_ref + g.k_c * (com_ref - com) - g.k_p * (zmp_ref - zmp)

    def __repr__(self) -> str:
        return f"CoMZmpStabilizer(k_c={self.gains.k_c}, k_p={self.gains.k_p}, omega_n={self.omega:.3f})"


def error_dynamics(k_c: float, k_p: float, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of x' = A x + B d for x = [e_c, e_p] on the simplified model.

    d is the CoM velocity disturbance of eq. 156 (c' = u + d), entering e_c' = ... - d
    and, through c'' = u' + d', e_p; for the ISS bound we take d constant, so
    only its direct term remains.
    """
    A = np.array(
        [
            [-k_c, k_p],
            [(omega**2 - k_c**2) / k_p, k_c - omega**2 / k_p],
        ]
    )
    B = np.array([-1.0, -k_c / k_p])
    return A, B


def lyapunov_matrix(k_c: float, k_p: float, omega: float) -> np.ndarray:
    """P > 0 with A'P + PA = -I for the error dynamics (exists iff A is Hurwitz)."""
    A, _ = error_dynamics(k_c, k_p, omega)
    return solve_continuous_lyapunov(A.T, -np.eye(2))


def delayed_zmp_loop(
    w: np.ndarray, k_c: float, omega: float, delay: float, servo_lag: float, zmp_filter: float
) -> np.ndarray:
    """L(jw) of the delayed ZMP feedback loop, k_p factored out (:func:`critical_zmp_gain`).

    ``w`` angular frequencies [rad/s]; ``delay`` [s] (the measurement's age plus the tick a
    command takes to reach the servos), ``servo_lag`` and ``zmp_filter`` time constants [s].
    """
    s = 1j * np.asarray(w, dtype=float)
    num = -np.exp(-s * delay) * (1.0 - s * s / omega**2)
    return num / ((1.0 + zmp_filter * s) * (s * (1.0 + servo_lag * s) + k_c))


def critical_zmp_gain(
    k_c: float, omega: float, delay: float, servo_lag: float, zmp_filter: float
) -> float:
    """The smallest k_p > 0 at which the delayed ZMP loop loses stability [1/s].

    Model (per axis): the CoM velocity follows the command u through the lag tau_s
    (``servo_lag``), the ZMP the linear inverted pendulum, the measured ZMP arrives
    ``delay`` late through the first-order ``zmp_filter``; the CoM feedback k_c is
    undelayed (the estimate is predicted across the delay). The error e_c then obeys::

        (1 + tau_f s)(tau_s s^2 + s + k_c) - k_p e^{-s tau} (1 - s^2 / omega^2) = 0

    i.e. 1 + k_p L(s) = 0 with L from :func:`delayed_zmp_loop`. The open loop is stable,
    so the closed loop first loses stability where k_p L(jw) passes through -1 (Nyquist):
    at the crossings of the negative real axis (w = 0 included), k_p = 1 / |L(jw)|.
    """

    def loop(x: float) -> complex:
        return complex(delayed_zmp_loop(np.array([x]), k_c, omega, delay, servo_lag, zmp_filter)[0])

    w = np.logspace(-2.0, 4.0, 20000)
    L = delayed_zmp_loop(w, k_c, omega, delay, servo_lag, zmp_filter)
    best = 1.0 / abs(loop(0.0).real)  # w = 0: L(0) = -1 / k_c
    im = L.imag
    for i in np.flatnonzero((np.sign(im[:-1]) != np.sign(im[1:])) & (L.real[:-1] < 0.0)):
        x = brentq(lambda v: loop(v).imag, w[i], w[i + 1], xtol=1e-12)
        re = loop(x).real
        if re < 0.0:
            best = min(best, -1.0 / re)
    return best


def delay_scaled_gains(
    gains: StabilizerGains,
    omega: float,
    delay: float,
    dt: float,
    servo_lag: float,
    zmp_filter: float,
) -> StabilizerGains:
    """``gains`` with k_p scaled to keep the gain margin it has without a ``delay`` [s].

    k_p' = k_p k*(delay + dt) / k*(dt), k* from :func:`critical_zmp_gain` (the tick dt is
    the delay every command has: it reaches the servos at the next tick); k_p is never
    raised, k_c is kept.
    """
    k_c = gains.k_c
    ratio = critical_zmp_gain(k_c, omega, delay + dt, servo_lag, zmp_filter) / (
        critical_zmp_gain(k_c, omega, dt, servo_lag, zmp_filter)
    )
    return StabilizerGains(k_c, gains.k_p * min(1.0, ratio))
