"""Infinite-horizon ZMP preview control (Katayama et al. 1985; Kajita et al. 2003).

Minimises ``sum_k Q_e e(k)^2 + R du(k)^2`` over the augmented incremental model.
With P the solution of the DARE of (A, B, C' Q_e C, R)::

    K   = (R + B'PB)^-1 B'P A                        (feedback, Katayama eq. 15)
    G_j = (R + B'PB)^-1 B' (A - BK)'^(j-1) P B_p      (preview gain on dp_r(k+j))

and ``du(k) = -K x(k) - sum_j G_j dp_r(k+j)``. Written on increments this is the
Kajita 2003 law (eq. 12) with integral action on the ZMP error.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy.linalg import solve_discrete_are

from zmpwalk.config import Config, param
from zmpwalk.tracking.cart_table import AugmentedModel, CartTable
from zmpwalk.tracking.tracker import LinearZmpTracker, TrackingGains


@dataclass(frozen=True)
class PreviewConfig(Config):
    """Weights and window of the preview controller (defaults: Kajita 2003)."""

    name: ClassVar[str] = "preview"

    Q_e: float = param(1.0, "weight on the ZMP error", "1/m^2", gt=0.0, cli=False)
    R: float = param(1e-6, "weight on the jerk increment", gt=0.0, cli=False)
    Q_x: float = param(
        0.0, "weight on the state increment dx_m (0 in Kajita 2003)", ge=0.0, cli=False
    )
    preview_time: float = param(
        1.6, "preview window of the preview controller", "s", gt=0.0, le=20.0
    )

    def preview_length(self, dt: float) -> int:
        """N_l: the number of previewed samples at period ``dt`` [s]."""
        return max(1, round(self.preview_time / dt))

    def build(self, cart: CartTable, dt: float) -> PreviewController:
        """The preview controller of ``cart`` sampled at ``dt`` [s]."""
        return PreviewController(self, cart, dt)


@dataclass(frozen=True)
class PreviewSolution:
    """DARE solution and gains of the preview controller."""

    P: np.ndarray  # (4, 4)
    gains: TrackingGains


def solve_preview(
    model: AugmentedModel, Q_e: float, R: float, n_preview: int, Q_x: float = 0.0
) -> PreviewSolution:
    """Solve the DARE and compute feedback and ``n_preview`` preview gains."""
    A, B, C, B_p = model.A, model.B, model.C, model.B_p
    Q = Q_e * C.T @ C  # (4, 4)
    Q[:3, :3] += Q_x * np.eye(3)
    R_m = np.array([[R]])
    P = solve_discrete_are(A, B, Q, R_m)
    S = R_m + B.T @ P @ B  # (1, 1)
    K = np.linalg.solve(S, B.T @ P @ A)[0]  # (4,)
    A_cl = A - B @ K[None, :]
    G = np.empty(n_preview)
    v = P @ B_p  # (4, 1)
    for j in range(n_preview):
        G[j] = np.linalg.solve(S, B.T @ v)[0, 0]
        v = A_cl.T @ v
    rho = float(np.max(np.abs(np.linalg.eigvals(A_cl))))
    return PreviewSolution(P=P, gains=TrackingGains(K=K, G=G, spectral_radius=rho))


class PreviewController(LinearZmpTracker):
    """Kajita/Katayama preview controller on both horizontal axes."""

    def __init__(
        self,
        config: PreviewConfig | None = None,
        cart: CartTable | None = None,
        dt: float = 0.005,
    ) -> None:
        self.config = config or PreviewConfig()
        model = AugmentedModel.from_plant((cart or CartTable()).discretize(dt))
        c = self.config
        self.solution = solve_preview(model, c.Q_e, c.R, c.preview_length(dt), c.Q_x)
        super().__init__(model, self.solution.gains)
