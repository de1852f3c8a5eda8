"""The online walker as the closed loop's target source: one walker tick per controller tick.

:class:`WalkerTargets` implements :class:`zmpwalk.balance.targets.TargetSource`: at
every controller tick it passes the walker the estimated CoM state
(:meth:`OnlineWalker.observe`), advances it by one tick and hands the controller
the walker's state at this tick (the stabilizer's reference) and its CoM, body and
soles at the next (the kinematic targets). With a :class:`RecoveryConfig` the
walker replans from the estimate when it strays, and steps to recover (Pratt
2006; Koolen 2012). Frames: world.
"""

from __future__ import annotations

import math

import numpy as np

from zmpwalk.balance.targets import Anchor, CoMFeedback, TickTargets
from zmpwalk.footsteps.footstep import SoleShape, StepLimits, StepTiming
from zmpwalk.kinematics.whole_body import SoleTarget, WholeBodyTargets
from zmpwalk.online.commands import CommandSchedule
from zmpwalk.online.config import QpMpcConfig, RecoveryConfig, check_duration
from zmpwalk.online.walker import CoMState, OnlineWalker, WalkerTick
from zmpwalk.planar import yaw_rotation_3d

__all__ = ["WalkerTargets"]


def _targets(tick: WalkerTick, support: str) -> WholeBodyTargets:
    """Whole-body targets at rest of a walker tick (the convention of ``targets_at``)."""
    soles = {
        side: SoleTarget(position=pose[:3].copy(), rotation=yaw_rotation_3d(float(pose[3])))
        for side, pose in (("left", tick.left_foot), ("right", tick.right_foot))
    }
    yl, yr = float(tick.left_foot[3]), float(tick.right_foot[3])
    yaw = yr + 0.5 * ((yl - yr + math.pi) % (2 * math.pi) - math.pi)
    return WholeBodyTargets(
        com=tick.com.copy(),
        com_velocity=np.zeros(3),
        body_rotation=yaw_rotation_3d(yaw),
        body_angular_velocity=np.zeros(3),
        soles=soles,
        support=support,
    )


class WalkerTargets:
    """An :class:`OnlineWalker` under ``commands`` for ``duration`` [s], ticked by the controller."""

    def __init__(
        self,
        commands: CommandSchedule,
        duration: float,
        config: QpMpcConfig,
        timing: StepTiming | None = None,
        sole: SoleShape | None = None,
        limits: StepLimits | None = None,
        recovery: RecoveryConfig | None = None,
    ) -> None:
        duration = check_duration(duration, config.dt)
        self.walker = OnlineWalker(config, timing, sole, limits, recovery=recovery)
        self.commands = commands
        for row in commands.rows:  # refuse a command beyond the limits before the run
            self.walker.set_command(row.vx, row.vy, row.wz)
        self.walker.set_command(0.0, 0.0, 0.0)
        self.dt = config.dt
        self.com_height = config.com_height
        self.gravity = config.gravity
        self.sole = self.walker.sole
        n = round(duration / self.dt) + 1
        self.t = np.arange(n) * self.dt
        self._current = self.walker._tick(False)
        self.capture_point = np.full((n, 2), np.nan)
        """estimated capture point per tick, world [m], (K, 2)"""
        self.capture_margin = np.full(n, np.nan)
        """its signed distance inside the support polygon per tick [m], (K,)"""

    def _support(self) -> str:
        return self.walker._stance.side

    def initial(self) -> WholeBodyTargets:
        return _targets(self._current, self._support())

    def anchor(self, k: int) -> Anchor:
        side = self._support()
        f = self.walker.feet()[side]
        return Anchor(side, np.array([f.x, f.y, 0.0]), f.yaw)

    def step(self, k: int, feedback: CoMFeedback | None) -> TickTargets:
        from zmpwalk.reference.support_polygon import signed_distance_inside

        w = self.walker
        if feedback is not None:
            est = CoMState(feedback.position, feedback.velocity)
            w.observe(est)
            if k < self.t.shape[0]:
                xi = w.capture_point(est)
                self.capture_point[k] = xi
                self.capture_margin[k] = signed_distance_inside(xi, w.support_polygon())
        w.set_command(*self.commands.at(w.t))
        tick = w.update()
        x = w.tick_start_state  # after a reset to the estimate, if any
        cur = self._current
        ref = TickTargets(
            x[0].copy(),
            x[1].copy(),
            x[0] - w._eta * x[2],
            x[0] - w._eta * x[2],
            cur.phase,
            _targets(tick, self._support()),
        )
        self._current = tick
        return ref
