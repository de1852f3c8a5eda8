"""ZMP tracking as finite-horizon MPC (Katayama 1985 preview control in MPC form).

Predictions over ``N_p`` samples of the augmented model, with ``N_c`` free input
increments (``du = 0`` beyond) and ``N_l`` previewed reference increments
(``dp_r = 0`` beyond)::

    E = F x(k) + Phi dU + Psi dPr,     E = [e(k+1) .. e(k+N_p)]
    J = 1/2 E'QE + 1/2 dU'R dU  [+ 1/2 x(k+N_p)' P_f x(k+N_p)]

with ``Q = diag(q_1..q_Np)`` (default ``q_i = 1/ln(i+1)``) and ``R = r_w I``. The
unconstrained minimiser is ``dU = -K_mpc x(k) - K_preview dPr`` with::

    H = Phi'Q Phi + R (+ Phi_x' P_f Phi_x)                     (N_c, N_c)
    K_mpc     = H^-1 (Phi'Q F   (+ Phi_x' P_f A^Np))          (N_c, 4)
    K_preview = H^-1 (Phi'Q Psi (+ Phi_x' P_f Psi_x))         (N_c, N_l)

Only the first row is applied (receding horizon): ``u(k) = u(k-1) + du(k)``.

Terminal cost: ``P_f = P - q_Np C'C`` with P the DARE solution for weight
``q_Np`` on e and ``r_w`` on du, i.e. the exact infinite-horizon cost-to-go
after the horizon (the ``q_Np e(k+N_p)^2`` term is already in E'QE).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from zmpwalk.config import Config, default_of, param
from zmpwalk.exceptions import InvalidParameter, UnstableDesign
from zmpwalk.tracking.cart_table import AugmentedModel, CartTable
from zmpwalk.tracking.preview import solve_preview
from zmpwalk.tracking.tracker import LinearZmpTracker, TrackingGains

MAX_HORIZON = 4000
"""[samples] longest MPC horizon: 20 s at 5 ms; its dense Np x Nc matrices stay under
1 GB (60000 asked for 27 GiB)"""


@dataclass(frozen=True)
class MpcConfig(Config):
    """Horizons and weights of the ZMP MPC (Katayama 1985 in MPC form)."""

    name: ClassVar[str] = "mpc"

    Np: int = param(
        320, "MPC prediction horizon Np", "samples", ge=1, le=MAX_HORIZON, integer=True, flag="np"
    )
    Nc: int = param(
        320,
        "MPC control horizon Nc (<= Np)",
        "samples",
        ge=1,
        le=MAX_HORIZON,
        integer=True,
        flag="nc",
    )
    Nl: int = param(
        320,
        "MPC preview horizon Nl (<= Np)",
        "samples",
        ge=1,
        le=MAX_HORIZON,
        integer=True,
        flag="nl",
    )
    r_w: float = param(1e-3, "MPC weight r_w on the jerk increments (R = r_w I)", gt=0.0, flag="rw")
    q: tuple[float, ...] | None = param(
        None, "diagonal of Q (length Np, all > 0); default 1/ln(i+1), i = 1..Np", cli=False
    )
    terminal_cost: bool = param(False, "MPC: add the DARE cost-to-go at the horizon end")

    def check(self) -> None:
        for name in ("Nc", "Nl"):
            value = getattr(self, name)
            if value > self.Np:
                # the default exceeds a shorter Np: say so, the user did not give it
                hint = (
                    " (its default: lower it too)" if value == default_of(MpcConfig, name) else ""
                )
                raise InvalidParameter(name, f"must be <= Np = {self.Np}, got {value}{hint}")
        if self.q is not None:
            q = np.asarray(self.q, dtype=float)
            if q.shape != (self.Np,):
                raise InvalidParameter("q", f"must have length Np = {self.Np}, got shape {q.shape}")
            if not np.all(np.isfinite(q)) or np.any(q <= 0):
                raise InvalidParameter("q", "every weight must be finite and > 0")

    def weights(self) -> np.ndarray:
        """Diagonal of Q, shape (Np,)."""
        if self.q is not None:
            return np.asarray(self.q, dtype=float)
        i = np.arange(1, self.Np + 1)
        return 1.0 / np.log(i + 1.0)

    def build(self, cart: CartTable, dt: float) -> ZmpMpc:
        """The MPC of ``cart`` sampled at ``dt`` [s] (raises :class:`UnstableDesign`)."""
        return ZmpMpc(self, cart, dt)


@dataclass(frozen=True)
class PredictionMatrices:
    """E = F x + Phi dU + Psi dPr and x(k+Np) = A^Np x + Phi_x dU + Psi_x dPr."""

    F: np.ndarray  # (Np, 4)
    Phi: np.ndarray  # (Np, Nc)
    Psi: np.ndarray  # (Np, Nl)
    A_N: np.ndarray  # (4, 4)
    Phi_x: np.ndarray  # (4, Nc)
    Psi_x: np.ndarray  # (4, Nl)


def prediction_matrices(model: AugmentedModel, Np: int, Nc: int, Nl: int) -> PredictionMatrices:
    """Build the prediction matrices by stacking powers of A (Katayama 1985 in MPC form)."""
    A, B, B_p, C = model.A, model.B[:, 0], model.B_p[:, 0], model.C[0]
    n = A.shape[0]
    powers = np.empty((Np + 1, n, n))
    powers[0] = np.eye(n)
    for i in range(1, Np + 1):
        powers[i] = A @ powers[i - 1]
    F = np.einsum("j,ijk->ik", C, powers[1:])  # row i-1: C A^i
    CAB = np.einsum("j,ijk,k->i", C, powers[:Np], B)  # C A^m B, m = 0..Np-1
    CABp = np.einsum("j,ijk,k->i", C, powers[:Np], B_p)
    rows = np.arange(Np)[:, None]
    Phi = np.where(rows >= np.arange(Nc)[None, :], CAB[np.clip(rows - np.arange(Nc), 0, None)], 0.0)
    Psi = np.where(
        rows >= np.arange(Nl)[None, :], CABp[np.clip(rows - np.arange(Nl), 0, None)], 0.0
    )
    AB = powers[:Np] @ B  # (Np, n): A^m B
    ABp = powers[:Np] @ B_p
    Phi_x = AB[Np - 1 - np.arange(Nc)].T
    Psi_x = ABp[Np - 1 - np.arange(Nl)].T
    return PredictionMatrices(F=F, Phi=Phi, Psi=Psi, A_N=powers[Np], Phi_x=Phi_x, Psi_x=Psi_x)


@dataclass(frozen=True)
class MpcSolution:
    """Prediction matrices and the full-horizon gains."""

    prediction: PredictionMatrices
    K_mpc: np.ndarray  # (Nc, 4)
    K_preview: np.ndarray  # (Nc, Nl)
    gains: TrackingGains


def solve_mpc(model: AugmentedModel, config: MpcConfig) -> MpcSolution:
    """Compute K_mpc and K_preview of the unconstrained MPC."""
    pm = prediction_matrices(model, config.Np, config.Nc, config.Nl)
    q = config.weights()
    PhiQ = pm.Phi.T * q[None, :]  # (Nc, Np)
    H = PhiQ @ pm.Phi + config.r_w * np.eye(config.Nc)  # (Nc, Nc)
    rhs_x = PhiQ @ pm.F  # (Nc, 4)
    rhs_p = PhiQ @ pm.Psi  # (Nc, Nl)
    if config.terminal_cost:
        P = solve_preview(model, float(q[-1]), config.r_w, 1).P
        P_f = P - q[-1] * model.C.T @ model.C
        H = H + pm.Phi_x.T @ P_f @ pm.Phi_x
        rhs_x = rhs_x + pm.Phi_x.T @ P_f @ pm.A_N
        rhs_p = rhs_p + pm.Phi_x.T @ P_f @ pm.Psi_x
    sol = np.linalg.solve(H, np.hstack([rhs_x, rhs_p]))
    K_mpc, K_preview = sol[:, :4], sol[:, 4:]
    K1 = K_mpc[0]
    A_cl = model.A - model.B @ K1[None, :]
    rho = float(np.max(np.abs(np.linalg.eigvals(A_cl))))
    gains = TrackingGains(K=K1.copy(), G=K_preview[0].copy(), spectral_radius=rho)
    return MpcSolution(prediction=pm, K_mpc=K_mpc, K_preview=K_preview, gains=gains)


class ZmpMpc(LinearZmpTracker):
    """Receding-horizon ZMP MPC on both horizontal axes; refuses unstable designs."""

    def __init__(
        self, config: MpcConfig | None = None, cart: CartTable | None = None, dt: float = 0.005
    ) -> None:
        self.config = config or MpcConfig()
        model = AugmentedModel.from_plant((cart or CartTable()).discretize(dt))
        self.solution = solve_mpc(model, self.config)
        rho = self.solution.gains.spectral_radius
        if not rho < 1.0 - 1e-9:
            c = self.config
            hint = (
                "with the terminal cost a slow pole stays unstable at small r_w under the "
                "log weights: increase r_w (3e-5 is stable at Np = Nc = Nl = 320)"
                if c.terminal_cost
                else "the CoM's divergent mode is invisible to a ZMP-only cost: increase r_w "
                "(1e-3 is stable at Np = Nc = Nl = 320) and/or add the DARE terminal cost "
                "(terminal_cost)"
            )
            raise UnstableDesign(
                f"mpc: closed-loop spectral radius {rho:.6f} >= 1 (Np={c.Np}, Nc={c.Nc}, "
                f"Nl={c.Nl}, r_w={c.r_w:g}); {hint}",
                rho,
                fields=("Np", "Nc", "Nl", "r_w", "terminal_cost"),
                owner=MpcConfig,
            )
        super().__init__(model, self.solution.gains)
