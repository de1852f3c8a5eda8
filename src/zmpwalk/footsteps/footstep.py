"""Footsteps, step timing and footstep plans.

Conventions
-----------
A plan lists footprints in the order the feet land. ``footsteps[0]`` and
``footsteps[1]`` are the initial stance of the left and right foot (in either
order); each later footprint is where the foot of its ``side`` lands next, the
other foot being the stance foot during that step. Sides alternate.

Positions are the sole-frame origin (centre of the sole) in the world frame [m];
``yaw`` is the sole frame's heading about the world z axis [rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from zmpwalk.config import Config, param
from zmpwalk.constants import SIDES, Side
from zmpwalk.exceptions import InvalidFootstepPlan, InvalidParameter, check_finite
from zmpwalk.planar import wrap_angle, yaw_rotation

__all__ = [
    "SIDES",
    "Footstep",
    "FootstepPlan",
    "Side",
    "SoleShape",
    "StepLimits",
    "StepTiming",
    "convex_polygons_overlap",
    "validate_plan",
]


@dataclass(frozen=True)
class Footstep:
    """A footprint: sole centre ``(x, y)`` in world [m], ``yaw`` in world [rad]."""

    x: float
    y: float
    yaw: float
    side: Side

    @property
    def position_in_world(self) -> np.ndarray:
        """Sole centre in world, shape (2,) [m]."""
        return np.array([self.x, self.y])

    def rotation_sole_to_world(self) -> np.ndarray:
        """Planar rotation from the sole frame to world, shape (2, 2)."""
        return yaw_rotation(self.yaw)

    def point_in_world(self, point_in_sole: np.ndarray) -> np.ndarray:
        """Map a planar point from this sole's frame to world [m]."""
        return self.position_in_world + self.rotation_sole_to_world() @ np.asarray(point_in_sole)


@dataclass(frozen=True)
class StepTiming(Config):
    """Durations of the phases of a walk [s]."""

    error: ClassVar[type[InvalidParameter]] = InvalidFootstepPlan

    single_support: float = param(0.7, "single-support duration", "s", gt=0.0)
    double_support: float = param(0.1, "double-support duration", "s", gt=0.0)
    initial_standing: float = param(1.0, "standing time before the first step", "s", ge=0.0)
    final_standing: float = param(1.0, "standing time after the last step", "s", ge=0.0)

    @property
    def step_period(self) -> float:
        """Time from one landing to the next [s]."""
        return self.single_support + self.double_support


@dataclass(frozen=True)
class SoleShape(Config):
    """Rectangular sole centred on the sole frame: ``length`` along x, ``width`` along y [m]."""

    length: float = param(0.22, "sole length (along the sole's x)", "m", gt=0.0)
    width: float = param(0.12, "sole width (along the sole's y)", "m", gt=0.0)

    def corners_in_sole(self) -> np.ndarray:
        """Corners of the sole rectangle in the sole frame, counter-clockwise, shape (4, 2)."""
        hl, hw = 0.5 * self.length, 0.5 * self.width
        return np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])


@dataclass(frozen=True)
class StepLimits(Config):
    """Feasibility limits of a step, measured in the stance sole's frame (bounds inclusive).

    Lateral displacement is positive outward for the swing side.
    """

    max_step_length: float = param(0.40, "largest forward or backward step", "m", gt=0.0)
    min_step_width: float = param(0.12, "smallest lateral distance between the soles", "m")
    max_step_width: float = param(0.45, "largest lateral distance between the soles", "m", gt=0.0)
    max_yaw_change: float = param(
        math.radians(30.0), "largest heading change per step", "rad", ge=0.0
    )
    sole_clearance: float = param(
        0.0, "least gap kept between the two sole rectangles", "m", ge=0.0
    )

    def check(self) -> None:
        if self.min_step_width > self.max_step_width:
            raise InvalidParameter(
                "min_step_width",
                f"must be <= max_step_width = {self.max_step_width:g} m, got {self.min_step_width:g}",
            )


def walk_duration(n_steps: int, timing: StepTiming) -> float:
    """Length [s] of a walk of ``n_steps`` steps: standing, each step (DS then SS), a last
    DS, standing."""
    return (
        timing.initial_standing
        + max(n_steps, 0) * timing.step_period
        + timing.double_support
        + timing.final_standing
    )


@dataclass(frozen=True)
class FootstepPlan:
    """Footprints in landing order and the timing of the walk."""

    footsteps: tuple[Footstep, ...]
    timing: StepTiming = field(default_factory=StepTiming)

    @property
    def n_steps(self) -> int:
        """Number of steps taken (footprints after the initial stance)."""
        return len(self.footsteps) - 2

    @property
    def duration(self) -> float:
        """Length of the walk [s]: standing, each step (DS then SS), a last DS, standing."""
        return walk_duration(self.n_steps, self.timing)

    def validate(
        self, limits: StepLimits | None = None, sole: SoleShape | None = None
    ) -> FootstepPlan:
        """Check the plan against ``limits``; return ``self`` or raise :class:`InvalidFootstepPlan`."""
        validate_plan(self, limits or StepLimits(), sole or SoleShape())
        return self

    def __repr__(self) -> str:
        return (
            f"FootstepPlan({self.n_steps} steps, single_support={self.timing.single_support} s, "
            f"double_support={self.timing.double_support} s)"
        )


_TOL = 1e-9
"""round-off allowance of the (inclusive) step limits [m, rad]"""


def _sole_polygon(step: Footstep, sole: SoleShape, margin: float) -> np.ndarray:
    grown = SoleShape(sole.length + 2 * margin, sole.width + 2 * margin)
    return np.array([step.point_in_world(p) for p in grown.corners_in_sole()])


def convex_polygons_overlap(a: np.ndarray, b: np.ndarray, tolerance: float = 0.0) -> bool:
    """Separating-axis test for two convex polygons given as (n, 2) vertex arrays [m].

    Polygons that touch, or overlap by at most ``tolerance`` [m] along an edge normal,
    do not overlap.
    """
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        for n in normals:
            pa, pb = a @ n, b @ n
            if pa.max() <= pb.min() + tolerance or pb.max() <= pa.min() + tolerance:
                return False
    return True


def validate_plan(plan: FootstepPlan, limits: StepLimits, sole: SoleShape) -> None:
    """Raise :class:`InvalidFootstepPlan` naming the first field that breaks a limit."""
    steps = plan.footsteps
    if len(steps) < 2:
        raise InvalidFootstepPlan(
            "footsteps", f"need at least the two initial footprints, got {len(steps)}"
        )
    for i, s in enumerate(steps):
        if s.side not in SIDES:
            raise InvalidFootstepPlan(
                f"footsteps[{i}].side", f"must be 'left' or 'right', got {s.side!r}"
            )
        for name in ("x", "y", "yaw"):
            check_finite(f"footsteps[{i}].{name}", getattr(s, name), InvalidFootstepPlan)
    if steps[0].side == steps[1].side:
        raise InvalidFootstepPlan(
            "footsteps[1].side", "the two initial footprints must be one left and one right"
        )
    for i in range(1, len(steps)):
        step = steps[i]
        if i >= 2 and step.side == steps[i - 1].side:
            raise InvalidFootstepPlan(
                f"footsteps[{i}].side", f"sides must alternate, got {step.side!r} twice in a row"
            )
        stance = steps[i - 1] if i >= 2 else steps[0]
        _check_step(i, stance, step, limits, sole)


def _check_step(
    i: int, stance: Footstep, step: Footstep, limits: StepLimits, sole: SoleShape
) -> None:
    rel = stance.rotation_sole_to_world().T @ (step.position_in_world - stance.position_in_world)
    outward = 1.0 if step.side == "left" else -1.0
    forward, lateral = float(rel[0]), float(rel[1] * outward)
    if abs(forward) > limits.max_step_length + _TOL:
        raise InvalidFootstepPlan(
            f"footsteps[{i}]",
            f"step length {forward:.3f} m exceeds max_step_length {limits.max_step_length:g} m",
        )
    if lateral < limits.min_step_width - _TOL:
        raise InvalidFootstepPlan(
            f"footsteps[{i}]",
            f"step width {lateral:.3f} m is below min_step_width {limits.min_step_width:g} m "
            "(the feet would overlap or cross)",
        )
    if lateral > limits.max_step_width + _TOL:
        raise InvalidFootstepPlan(
            f"footsteps[{i}]",
            f"step width {lateral:.3f} m exceeds max_step_width {limits.max_step_width:g} m",
        )
    dyaw = wrap_angle(step.yaw - stance.yaw)
    if abs(dyaw) > limits.max_yaw_change + _TOL:
        raise InvalidFootstepPlan(
            f"footsteps[{i}]",
            f"yaw change {math.degrees(dyaw):.1f} deg exceeds max_yaw_change "
            f"{math.degrees(limits.max_yaw_change):.1f} deg",
        )
    if convex_polygons_overlap(
        _sole_polygon(stance, sole, 0.5 * limits.sole_clearance),
        _sole_polygon(step, sole, 0.5 * limits.sole_clearance),
        _TOL,
    ):
        raise InvalidFootstepPlan(f"footsteps[{i}]", "the soles of the two feet overlap")
