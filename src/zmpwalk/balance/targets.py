"""Where the balance controller takes each tick's targets from.

A :class:`TargetSource` gives, tick by tick, the reference the stabilizer tracks
(CoM, its velocity, the ZMP) and the whole-body targets of the next tick (CoM,
soles, body). :class:`PatternTargets` reads them from a precomputed walking
pattern (the offline path); :class:`zmpwalk.online.live.WalkerTargets` asks the
online walker for them, one tick at a time, and feeds it the estimated CoM state,
so that a push moves the next footstep.

Frames: world; positions [m], velocities [m/s].
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np

from zmpwalk.footsteps.footstep import SoleShape
from zmpwalk.kinematics.joint_trajectory import base_limb_sides, targets_at
from zmpwalk.kinematics.whole_body import WholeBodyTargets
from zmpwalk.pattern import WalkingPattern


class Anchor(NamedTuple):
    """The base limb of a tick and where its sole stands (the estimator's anchor)."""

    support: str
    """'left' or 'right'"""
    stance_sole: np.ndarray
    """planned world position of that sole (x, y, 0) [m], (3,)"""
    stance_yaw: float | None = None
    """planned world yaw of that sole [rad] (None: the estimate takes the IMU's heading)"""


class TickTargets(NamedTuple):
    """What the controller tracks at tick k and the kinematic targets of tick k + 1."""

    com: np.ndarray
    """reference CoM (x, y) at tick k [m], (2,)"""
    com_vel: np.ndarray
    """reference CoM velocity (x, y) at tick k [m/s], (2,)"""
    zmp: np.ndarray
    """reference ZMP of the stabilizer at tick k [m], (2,)"""
    zmp_ref: np.ndarray
    """ZMP reference recorded and tracked by the foot damping at tick k [m], (2,)"""
    phase: str
    """'double', 'left' or 'right' at tick k"""
    next: WholeBodyTargets
    """whole-body targets at tick k + 1, at rest (the tick reaches them in one step)"""


class CoMFeedback(NamedTuple):
    """The estimated CoM state a source may replan from (world, at tick k)."""

    position: np.ndarray
    """(x, y) [m]"""
    velocity: np.ndarray
    """(x, y) [m/s]"""


class TargetSource(Protocol):
    """Targets of a run, tick by tick, at period ``dt``."""

    dt: float
    com_height: float
    gravity: float
    sole: SoleShape
    t: np.ndarray
    """tick times [s], (K,)"""

    def initial(self) -> WholeBodyTargets:
        """Targets of tick 0 (the initial posture is solved to them)."""
        ...

    def anchor(self, k: int) -> Anchor:
        """Base limb and stance sole of tick ``k``, before the tick's estimate."""
        ...

    def step(self, k: int, feedback: CoMFeedback | None) -> TickTargets:
        """Tick ``k``'s reference and tick ``k + 1``'s targets; ``feedback`` the estimate."""
        ...


class PatternTargets:
    """A precomputed :class:`WalkingPattern` as a target source (feedback ignored)."""

    def __init__(self, pattern: WalkingPattern) -> None:
        self.pattern = pattern
        self.dt = pattern.dt
        self.com_height = pattern.config.com_height
        self.gravity = pattern.config.gravity
        self.sole = pattern.config.sole
        self.t = pattern.t
        self.sides = base_limb_sides(pattern.phase)
        self._n = pattern.t.shape[0]
        stance = np.array(
            [
                pattern.left_foot[k] if side == "left" else pattern.right_foot[k]
                for k, side in enumerate(self.sides)
            ]
        )  # (x, y, z, yaw) of each tick's base limb
        self._stance = np.column_stack([stance[:, :2], np.zeros(len(stance))])
        self._stance_yaw = stance[:, 3].tolist()
        z_c = self.com_height
        # every sample's targets at rest, built once (the tick only adjusts them)
        self._targets = [
            targets_at(pattern, k, self.sides[k], z_c).at_rest() for k in range(self._n)
        ]
        self._first = targets_at(pattern, 0, self.sides[0], z_c)

    def initial(self) -> WholeBodyTargets:
        return self._first

    def anchor(self, k: int) -> Anchor:
        k = min(k, self._n - 1)
        return Anchor(str(self.sides[k]), self._stance[k], self._stance_yaw[k])

    def step(self, k: int, feedback: CoMFeedback | None) -> TickTargets:
        p = self.pattern
        k = min(k, self._n - 1)
        return TickTargets(
            p.com[k, :2],
            p.com_vel[k, :2],
            p.zmp[k],
            p.zmp_ref[k],
            str(p.phase[k]),
            self._targets[min(k + 1, self._n - 1)],
        )
