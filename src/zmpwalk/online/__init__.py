"""Online walking: a ZMP-constrained QP MPC that places the footsteps (Herdt et al. 2010)."""

from zmpwalk.online.config import BACKENDS, FixedPlanConfig, QpMpcConfig
from zmpwalk.online.errors import CommandFileError, QpInfeasible, QpSolveError
from zmpwalk.online.walker import CoMState, Landing, OnlineWalker, RecoveryStand, WalkerTick

__all__ = [
    "BACKENDS",
    "CoMState",
    "CommandFileError",
    "FixedPlanConfig",
    "Landing",
    "OnlineWalker",
    "QpInfeasible",
    "QpMpcConfig",
    "QpSolveError",
    "RecoveryStand",
    "WalkerTick",
]
