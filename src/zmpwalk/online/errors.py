"""Errors of the online walking stage: QP failures and malformed command files."""

from __future__ import annotations

from typing import Any

import numpy as np

from zmpwalk.exceptions import PlanFileError, ZmpwalkError


class QpSolveError(ZmpwalkError, RuntimeError):
    """The walking QP could not be solved; carries the problem that failed.

    ``problem`` is the :class:`qpsolvers.Problem` (cost ``1/2 x'Px + q'x``,
    constraints ``Gx <= h``), ``constraint_set`` names the constraints at fault
    (or ``'solver'`` when the backend failed on a feasible problem), ``t`` is the
    walk time [s] and ``state`` the CoM state ``[c, c', c'']`` per axis (3, 2) in
    world [m, m/s, m/s^2].
    """

    def __init__(
        self,
        message: str,
        *,
        problem: Any,
        constraint_set: str,
        t: float,
        state: np.ndarray,
        backend: str,
    ) -> None:
        self.problem = problem
        self.constraint_set = constraint_set
        self.t = t
        self.state = np.array(state, dtype=float)
        self.backend = backend
        s = self.state
        super().__init__(
            f"{message} (constraint set {constraint_set!r}, t = {t:.3f} s, backend {backend}; "
            f"CoM c = ({s[0, 0]:.4f}, {s[0, 1]:.4f}) m, c' = ({s[1, 0]:.4f}, {s[1, 1]:.4f}) m/s, "
            f"c'' = ({s[2, 0]:.4f}, {s[2, 1]:.4f}) m/s^2 in world)"
        )


class QpInfeasible(QpSolveError):
    """No jerk and footsteps keep the ZMP in its polygons and the steps in their limits."""


class CommandFileError(PlanFileError):
    """A velocity-command CSV file is missing, unreadable or malformed (names row and column)."""
