"""Cart-table model (linear inverted pendulum with jerk input), Kajita et al. 2003.

Per horizontal axis the state is ``x_m = [c, c', c'']`` (CoM position [m],
velocity [m/s], acceleration [m/s^2], world frame), the input is the jerk
``u = c'''`` [m/s^3] and the output is the ZMP ``p = c - (z_c / g) c''`` [m]
(Kajita 2003, eq. 6-7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from zmpwalk.config import Config, param
from zmpwalk.constants import GRAVITY
from zmpwalk.exceptions import check_positive

__all__ = ["GRAVITY", "AugmentedModel", "CartTable", "DiscreteModel"]


@dataclass(frozen=True)
class DiscreteModel:
    """Discrete linear model x(k+1) = A x(k) + B u(k), y(k) = C x(k)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    dt: float


@dataclass(frozen=True)
class CartTable(Config):
    """Cart-table model of one horizontal axis."""

    com_height: float = param(0.8, "constant CoM height z_c above the ground", "m", gt=0.0)
    gravity: float = param(GRAVITY, "gravity g", "m/s^2", gt=0.0, cli=False)

    @property
    def omega(self) -> float:
        """Natural frequency omega_n = sqrt(g / z_c) [1/s]."""
        return float(np.sqrt(self.gravity / self.com_height))

    def continuous(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Continuous matrices ``A_c (3,3), B_c (3,1), C_c (1,3)``."""
        A_c = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
        B_c = np.array([[0.0], [0.0], [1.0]])
        C_c = np.array([[1.0, 0.0, -self.com_height / self.gravity]])
        return A_c, B_c, C_c

    def discretize(self, dt: float) -> DiscreteModel:
        """Exact zero-order-hold discretisation at sample period ``dt`` [s].

        A_c is nilpotent, so exp(A_c dt) is the truncated series (Kajita 2003, eq. 9).
        """
        dt = check_positive("dt", dt)
        A = np.array([[1.0, dt, dt**2 / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        B = np.array([[dt**3 / 6.0], [dt**2 / 2.0], [dt]])
        _, _, C = self.continuous()
        return DiscreteModel(A=A, B=B, C=C, dt=dt)


@dataclass(frozen=True)
class AugmentedModel:
    """Integrator-augmented incremental model (Katayama et al. 1985).

    State ``x(k) = [dx_m(k); e(k)]`` with ``dx_m(k) = x_m(k) - x_m(k-1)`` and
    ``e(k) = C_m x_m(k) - p_r(k)``; input ``du(k) = u(k) - u(k-1)``; the reference
    increment ``dp_r(k+1) = p_r(k+1) - p_r(k)`` enters as a known disturbance::

        x(k+1) = A x(k) + B du(k) + B_p dp_r(k+1),   e(k) = C x(k)

        A = [[A_m, 0], [C_m A_m, 1]],  B = [B_m; C_m B_m],  B_p = [0; -1],  C = [0, 1]
    """

    A: np.ndarray  # (4, 4)
    B: np.ndarray  # (4, 1)
    B_p: np.ndarray  # (4, 1)
    C: np.ndarray  # (1, 4)
    plant: DiscreteModel

    @classmethod
    def from_plant(cls, plant: DiscreteModel) -> AugmentedModel:
        n = plant.A.shape[0]
        A = np.zeros((n + 1, n + 1))
        A[:n, :n] = plant.A
        A[n:, :n] = plant.C @ plant.A
        A[n, n] = 1.0
        B = np.vstack([plant.B, plant.C @ plant.B])
        B_p = np.zeros((n + 1, 1))
        B_p[n, 0] = -1.0
        C = np.zeros((1, n + 1))
        C[0, n] = 1.0
        return cls(A=A, B=B, B_p=B_p, C=C, plant=plant)
