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
from zmpwalk.exceptions import InvalidParameter
from zmpwalk.footsteps.footstep import FootstepPlan, StepTiming
from zmpwalk.online.commands import Command, CommandSchedule
from zmpwalk.online.config import FixedPlanConfig, QpMpcConfig, RecoveryConfig, check_horizon
from zmpwalk.online.rollout import OnlineRollout, roll_out
from zmpwalk.pattern import PatternConfig, WalkingPattern

if TYPE_CHECKING:
    from zmpwalk.online.live import WalkerTargets


STOP_STEPS = 3
"""step periods an online walk is given to stop in after its command (the walker stands
within two: measured from vx 0.4 m/s, vy 0.2 m/s, wz 0.6 rad/s and their mixes)"""


@dataclass(frozen=True)
class OnlineWalk(Config):
    """A walk whose footsteps the walking QP chooses online, under ``commands``.

    With ``stop``, a command still nonzero at ``duration`` is followed by a zero one:
    the walker closes its stance (feet side by side) and the run rests to its end,
    :attr:`stopping` after ``duration``.
    """

    commands: CommandSchedule
    duration: float = param(10.0, "length of the walk under the command", "s", gt=0.0)
    qp: QpMpcConfig = field(default_factory=QpMpcConfig)
    timing: StepTiming = field(default_factory=StepTiming)
    stop: bool = param(
        True,
        "online walk: after the command, stop: feet side by side, then rest (off: end mid-stride)",
    )

    @property
    def stopping(self) -> float:
        """Time after ``duration`` given to stop and rest [s]: :data:`STOP_STEPS` step
        periods and ``timing.final_standing``; 0 without ``stop`` or when already at rest."""
        if not self.stop or self.commands.at(self.duration) == (0.0, 0.0, 0.0):
            return 0.0
        return STOP_STEPS * self.timing.step_period + self.timing.final_standing

    @property
    def total_duration(self) -> float:
        """Length of the run [s]: ``duration`` and :attr:`stopping`."""
        return self.duration + self.stopping

    def schedule(self) -> CommandSchedule:
        """The commands of the whole run: ``commands``, zero from ``duration`` when stopping."""
        if not self.stopping:
            return self.commands
        rows = [r for r in self.commands.rows if r.t < self.duration - 1e-9]
        rows = rows or [Command(0.0, *self.commands.at(0.0))]
        return CommandSchedule(
            [*rows, Command(self.duration, 0.0, 0.0, 0.0)], source=self.commands.source
        )

    def check(self) -> None:
        check_horizon(
            self.qp.horizon, self.qp.sampling_period, self.timing.step_period, QpMpcConfig
        )
        first = self.commands.rows[0].t
        if first >= self.duration:
            raise InvalidParameter(
                "commands",
                f"the first command starts at t = {first:g} s, not before the walk's "
                f"duration = {self.duration:g} s: the walk would only stand",
            )

    def n_samples(self, dt: float) -> int:
        """Samples of the walk at period ``dt`` [s]."""
        return round(self.total_duration / dt) + 1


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
        walk.schedule(), walk.total_duration, _qp(walk, config), walk.timing, config.sole,
        config.limits, recovery,
    )  # fmt: skip


def standing_walk(plan: FootstepPlan, config: PatternConfig) -> OnlineWalk:
    """A stand (two footprints side by side) as an online walk under a zero command.

    The walker's feet stand ``step_width`` apart about the origin: the plan's first two
    footprints must be side by side about it (as :func:`zmpwalk.footsteps.standing` puts them).
    It lasts as long as the plan (:attr:`FootstepPlan.duration`), as the stand without
    recovery steps does.
    """
    a, b = plan.footsteps[:2]
    width = abs(a.y - b.y)
    return OnlineWalk(
        CommandSchedule.constant(0.0, 0.0, 0.0), plan.duration, QpMpcConfig(step_width=width)
    )


def online_pattern(walk: OnlineWalk, config: PatternConfig) -> tuple[WalkingPattern, OnlineRollout]:
    """Roll ``walk`` out with the pattern's model, soles and limits; the pattern and the roll-out."""
    qp = walk.qp.replace(
        dt=config.dt,
        com_height=config.com_height,
        gravity=config.gravity,
        step_height=config.gait.step_height,
    )
    r = roll_out(walk.schedule(), walk.total_duration, qp, walk.timing, config.sole, config.limits)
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
