"""An online walk as a pattern source: the walking QP places the footsteps under a command.

:func:`online_pattern` rolls the walker out from standing, replanning from the
planned state at every MPC sample, and returns the per-tick targets as a
:class:`~zmpwalk.pattern.WalkingPattern` that the rest of the walk (kinematic
resolution, closed loop, results) takes like any other. The pattern's ZMP
reference is the walker's planned ZMP: the point the closed loop should track.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from zmpwalk.config import Config, param
from zmpwalk.footsteps.footstep import FootstepPlan, StepTiming
from zmpwalk.online.commands import CommandSchedule
from zmpwalk.online.config import FixedPlanConfig, QpMpcConfig, RecoveryConfig
from zmpwalk.online.rollout import OnlineRollout, roll_out
from zmpwalk.pattern import PatternConfig, WalkingPattern

if TYPE_CHECKING:
    from zmpwalk.online.live import WalkerTargets


@dataclass(frozen=True)
class OnlineWalk(Config):
    """A walk whose footsteps the walking QP chooses online, under ``commands``."""

    commands: CommandSchedule
    duration: float = param(10.0, "length of the walk under the command", "s", gt=0.0)
    qp: QpMpcConfig = field(default_factory=QpMpcConfig)
    timing: StepTiming = field(default_factory=StepTiming)

    def n_samples(self, dt: float) -> int:
        """Samples of the walk at period ``dt`` [s]."""
        return round(self.duration / dt) + 1


def _qp(walk: OnlineWalk, config: PatternConfig) -> QpMpcConfig:
    return walk.qp.replace(
        dt=config.dt,
        com_height=config.com_height,
        gravity=config.gravity,
        step_height=config.gait.step_height,
    )


def walker_targets(
    walk: OnlineWalk, config: PatternConfig, recovery: RecoveryConfig | None
) -> WalkerTargets:
    """The live walker of ``walk`` (the pattern's model, soles and limits) as a target source."""
    from zmpwalk.online.live import WalkerTargets

    return WalkerTargets(
        walk.commands, walk.duration, _qp(walk, config), walk.timing, config.sole,
        config.limits, recovery,
    )  # fmt: skip


def standing_walk(plan: FootstepPlan, config: PatternConfig) -> OnlineWalk:
    """A stand (two footprints side by side) as an online walk under a zero command.

    The walker's feet stand ``step_width`` apart about the origin: the plan's first two
    footprints must be side by side about it (as :func:`zmpwalk.footsteps.standing` puts them).
    """
    a, b = plan.footsteps[:2]
    width = abs(a.y - b.y)
    duration = plan.timing.initial_standing + plan.timing.final_standing
    return OnlineWalk(
        CommandSchedule.constant(0.0, 0.0, 0.0), duration, QpMpcConfig(step_width=width)
    )


def online_pattern(walk: OnlineWalk, config: PatternConfig) -> tuple[WalkingPattern, OnlineRollout]:
    """Roll ``walk`` out with the pattern's model, soles and limits; the pattern and the roll-out."""
    qp = walk.qp.replace(
        dt=config.dt,
        com_height=config.com_height,
        gravity=config.gravity,
        step_height=config.gait.step_height,
    )
    r = roll_out(walk.commands, walk.duration, qp, walk.timing, config.sole, config.limits)
    cfg = config.replace(
        tracker=FixedPlanConfig(
            sampling_period=qp.sampling_period, horizon=qp.horizon, backend=qp.backend
        )
    )
    pattern = WalkingPattern(
        t=r.t, com=r.com, com_vel=r.com_vel, com_acc=r.com_acc, zmp=r.zmp, zmp_ref=r.zmp,
        gait=r.gait, plan=r.plan, config=cfg, spectral_radius=float("nan"),
    )  # fmt: skip
    return pattern, r
