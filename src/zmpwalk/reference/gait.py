"""Gait timeline: ZMP reference, foot poses and contact phase sampled at dt.

The walk, phase by phase (each DS lasts ``double_support``, each SS ``single_support``):

1. standing for ``initial_standing``: ZMP reference at the midpoint of the feet;
2. per step: a double-support transfer (ZMP moves linearly to the stance
   sole's ZMP point), then single support on the stance foot while the swing
   foot travels from its previous footprint to the new one;
3. a final transfer to the midpoint of the feet, then ``final_standing``.

The ZMP point of a sole is its centre plus ``zmp_offset_in_sole`` (sole frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from zmpwalk.config import Config, param
from zmpwalk.constants import Side
from zmpwalk.exceptions import InvalidFootstepPlan, InvalidParameter, check_positive
from zmpwalk.footsteps.footstep import Footstep, FootstepPlan, StepTiming
from zmpwalk.reference.swing_foot import SwingSegment

PHASES = ("double", "left", "right")
"""Contact phase names: both feet, or the name of the single support foot."""


@dataclass(frozen=True)
class GaitConfig(Config):
    """Settings of the gait sampling (the sample period belongs to the pattern)."""

    step_height: float = param(0.05, "swing-foot apex height above the ground", "m", ge=0.0)
    zmp_offset_in_sole: tuple[float, float] = param(
        (0.0, 0.0),
        "ZMP reference point in the sole frame (x forward, y left); y is mirrored for the right foot",
        "m",
    )

    def check(self) -> None:
        off = self.zmp_offset_in_sole
        if not isinstance(off, (tuple, list)) or len(off) != 2:
            raise InvalidParameter("zmp_offset_in_sole", f"must be a pair (x, y), got {off!r}")
        for v in off:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InvalidParameter("zmp_offset_in_sole", f"must be finite numbers, got {off!r}")


@dataclass(frozen=True)
class GaitSamples:
    """Gait references sampled at ``t[k] = k dt``; poses in world."""

    t: np.ndarray
    """time [s], shape (N,)"""
    zmp_ref: np.ndarray
    """ZMP reference in world [m], shape (N, 2)"""
    left_foot: np.ndarray
    """left sole pose (x, y, z, yaw) in world [m, rad], shape (N, 4)"""
    right_foot: np.ndarray
    """right sole pose (x, y, z, yaw) in world [m, rad], shape (N, 4)"""
    left_foot_vel: np.ndarray
    """left sole velocity (vx, vy, vz, yaw rate) in world, shape (N, 4)"""
    right_foot_vel: np.ndarray
    """right sole velocity in world, shape (N, 4)"""
    phase: np.ndarray
    """contact phase per sample: 'double', 'left' or 'right' (support foot), shape (N,)"""

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0]) if len(self.t) > 1 else 0.0


def zmp_point(step: Footstep, config: GaitConfig) -> np.ndarray:
    """ZMP reference point of a sole in world [m]."""
    ox, oy = config.zmp_offset_in_sole
    if step.side == "right":
        oy = -oy
    return step.point_in_world(np.array([ox, oy]))


def _check_phases_sampled(timing: StepTiming, dt: float) -> None:
    """Refuse a single or double support shorter than a sample period (it would pass
    between two samples, the swing foot arriving unseen)."""
    for name in ("single_support", "double_support"):
        value = getattr(timing, name)
        if value < dt * (1.0 - 1e-9):
            raise InvalidFootstepPlan(
                name, f"must be >= dt = {dt:g} s (one sample), got {value:g} s", owner=StepTiming
            )


def sample_gait(plan: FootstepPlan, dt: float, config: GaitConfig | None = None) -> GaitSamples:
    """Sample the ZMP reference, feet and phases of ``plan`` at period ``dt`` [s].

    Each phase fills its own index range of the time axis (``t[k] >= t_0`` from the
    first k found by bisection), so the cost is linear in the number of samples.
    """
    dt = check_positive("dt", dt)
    cfg = config or GaitConfig()
    timing = plan.timing
    _check_phases_sampled(timing, dt)
    steps = plan.footsteps
    t_ss, t_ds = timing.single_support, timing.double_support
    total = timing.initial_standing + plan.n_steps * (t_ds + t_ss) + t_ds + timing.final_standing
    n = round(total / dt) + 1
    t = np.arange(n) * dt

    def first(t_start: float) -> int:
        """First sample index k with t[k] >= t_start."""
        return int(np.searchsorted(t, t_start, side="left"))

    feet = {steps[0].side: steps[0], steps[1].side: steps[1]}
    pose = {s: np.empty((n, 4)) for s in feet}
    vel = {s: np.zeros((n, 4)) for s in feet}
    held_from = dict.fromkeys(feet, 0)  # a foot rests at feet[side] from this index on
    phase = np.full(n, "double", dtype="<U6")
    zmp_ref = np.empty((n, 2))

    def hold(side: Side, until: int) -> None:
        f = feet[side]
        pose[side][held_from[side] : until] = (f.x, f.y, 0.0, f.yaw)

    def transfer(lo: int, hi: int, t0: float, start: np.ndarray, target: np.ndarray) -> None:
        a = ((t[lo:hi] - t0) / t_ds)[:, None]
        zmp_ref[lo:hi] = (1.0 - a) * start + a * target

    def midpoint() -> np.ndarray:
        return 0.5 * (zmp_point(feet["left"], cfg) + zmp_point(feet["right"], cfg))

    zmp_now = midpoint()
    t0 = timing.initial_standing
    lo = first(t0)
    zmp_ref[:lo] = zmp_now
    for i in range(2, len(steps)):
        new = steps[i]
        stance = feet["left" if new.side == "right" else "right"]
        target = zmp_point(stance, cfg)
        # double-support transfer on [t0, t0 + t_ds)
        hi = first(t0 + t_ds)
        transfer(lo, hi, t0, zmp_now, target)
        t0 += t_ds
        # single support on `stance` over [t0, t0 + t_ss), swing `new.side`
        lo, hi = hi, first(t0 + t_ss)
        zmp_ref[lo:hi] = target
        phase[lo:hi] = stance.side
        old = feet[new.side]
        hold(new.side, lo)
        seg = SwingSegment((old.x, old.y, old.yaw), (new.x, new.y, new.yaw), t_ss, cfg.step_height)
        pose[new.side][lo:hi], vel[new.side][lo:hi] = seg.sample(t[lo:hi] - t0)
        feet[new.side] = new
        held_from[new.side] = hi
        zmp_now = target
        t0 += t_ss
        lo = hi
    target = midpoint()
    hi = first(t0 + t_ds)
    transfer(lo, hi, t0, zmp_now, target)
    zmp_ref[hi:] = target
    for side in feet:
        hold(side, n)
    return GaitSamples(
        t=t,
        zmp_ref=zmp_ref,
        left_foot=pose["left"],
        right_foot=pose["right"],
        left_foot_vel=vel["left"],
        right_foot_vel=vel["right"],
        phase=phase,
    )
