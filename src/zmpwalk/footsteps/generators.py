"""Footstep generators for standard walks.

Every generator starts with the feet side by side about the world origin,
heading along world +x, and ends with the feet side by side again (a closing
step brings the trailing foot alongside).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from zmpwalk.config import Config, param
from zmpwalk.exceptions import InvalidParameter, check_finite, check_positive
from zmpwalk.footsteps.footstep import Footstep, FootstepPlan, Side, StepTiming


def _check_count(n_steps: int) -> int:
    if isinstance(n_steps, bool) or int(n_steps) != n_steps or n_steps < 1:
        raise InvalidParameter("steps", f"must be an integer >= 1, got {n_steps!r}")
    return int(n_steps)


def _initial(width: float, first: Side) -> list[Footstep]:
    left = Footstep(0.0, 0.5 * width, 0.0, "left")
    right = Footstep(0.0, -0.5 * width, 0.0, "right")
    # The foot that does NOT step first is listed second so that the stance
    # foot of the first step is footsteps[1].
    return [right, left] if first == "right" else [left, right]


def _other(side: Side) -> Side:
    return "right" if side == "left" else "left"


def straight(
    n_steps: int,
    step_length: float,
    step_width: float,
    timing: StepTiming | None = None,
    first: Side = "right",
) -> FootstepPlan:
    """Walk straight along +x (``step_length`` < 0 walks backward).

    ``n_steps`` footprints each land ``step_length`` [m] ahead of the other foot;
    a closing step then brings the trailing foot alongside, so the walk covers
    ``n_steps * step_length`` [m]. ``step_width`` is the lateral distance
    between the sole centres [m].
    """
    n = _check_count(n_steps)
    length = check_finite("step_length", step_length)
    width = check_positive("step_width", step_width)
    steps = _initial(width, first)
    side = first
    for i in range(1, n + 1):
        y = 0.5 * width if side == "left" else -0.5 * width
        steps.append(Footstep(i * length, y, 0.0, side))
        side = _other(side)
    y = 0.5 * width if side == "left" else -0.5 * width
    steps.append(Footstep(n * length, y, 0.0, side))
    return FootstepPlan(tuple(steps), timing or StepTiming())


def sideways(
    n_steps: int,
    step_length: float,
    step_width: float,
    timing: StepTiming | None = None,
) -> FootstepPlan:
    """Walk sideways along +y (``step_length`` > 0, to the left) or -y.

    Each of ``n_steps`` strides moves the body ``|step_length|`` [m]: the
    leading foot steps out, then the trailing foot closes to ``step_width``.
    """
    n = _check_count(n_steps)
    shift = check_finite("step_length", step_length)
    width = check_positive("step_width", step_width)
    lead: Side = "left" if shift >= 0 else "right"
    steps = _initial(width, lead)
    trail = _other(lead)
    sign = 1.0 if lead == "left" else -1.0
    for i in range(1, n + 1):
        centre = i * shift
        steps.append(Footstep(0.0, centre + sign * 0.5 * width, 0.0, lead))
        steps.append(Footstep(0.0, centre - sign * 0.5 * width, 0.0, trail))
    return FootstepPlan(tuple(steps), timing or StepTiming())


def arc(
    n_steps: int,
    step_length: float,
    step_width: float,
    turn: float,
    timing: StepTiming | None = None,
) -> FootstepPlan:
    """Walk on a circular arc, turning ``turn`` [rad] per step (> 0 turns left).

    The path of the feet midpoint advances ``step_length`` [m] per step along an
    arc of radius ``step_length / turn``. With ``turn == 0`` this is :func:`straight`.
    """
    n = _check_count(n_steps)
    length = check_finite("step_length", step_length)
    width = check_positive("step_width", step_width)
    dtheta = check_finite("turn", turn)
    if dtheta == 0.0:
        return straight(n, length, width, timing)
    return _arc_steps(n, length / dtheta, width, dtheta, timing)


def turn_in_place(
    n_steps: int,
    step_width: float,
    turn: float,
    timing: StepTiming | None = None,
) -> FootstepPlan:
    """Turn about the feet midpoint by ``turn`` [rad] per step, feet ``step_width`` apart."""
    n = _check_count(n_steps)
    width = check_positive("step_width", step_width)
    dtheta = check_finite("turn", turn)
    if dtheta == 0.0:
        raise InvalidParameter("turn", "must be non-zero to turn in place")
    return _arc_steps(n, 0.0, width, dtheta, timing)


def _arc_steps(
    n: int, radius: float, width: float, dtheta: float, timing: StepTiming | None
) -> FootstepPlan:
    """Footprints about a circle of ``radius`` [m] centred left of the start (right if < 0)."""
    first: Side = "left" if dtheta > 0 else "right"
    steps = _initial(width, first)
    side = first
    for i in range(1, n + 2):
        theta = min(i, n) * dtheta
        centre = np.array([radius * math.sin(theta), radius * (1.0 - math.cos(theta))])
        lateral = np.array([-math.sin(theta), math.cos(theta)])
        offset = 0.5 * width if side == "left" else -0.5 * width
        p = centre + offset * lateral
        steps.append(Footstep(float(p[0]), float(p[1]), theta, side))
        side = _other(side)
    return FootstepPlan(tuple(steps), timing or StepTiming())


@dataclass(frozen=True)
class StandardWalk(Config):
    """A straight, backward, turning or sideways walk described by a few numbers.

    :meth:`plan` picks the generator: ``sideways`` -> :func:`sideways`; a turn
    with no length -> :func:`turn_in_place`; a turn -> :func:`arc`; else
    :func:`straight`.
    """

    steps: int = param(
        10, "number of steps (a closing step is added); with sideways, strides of two steps",
        integer=True, ge=1,
    )  # fmt: skip
    step_length: float = param(
        0.2, "step length; < 0 walks backward; with sideways, the lateral shift per stride", "m"
    )
    step_width: float = param(0.2, "lateral distance between the sole centres", "m", gt=0.0)
    turn: float = param(0.0, "heading change per step; with step_length 0, turn in place", "rad")
    sideways: bool = param(False, "walk sideways (left if step_length > 0)")

    def check(self) -> None:
        if self.sideways and self.turn != 0.0:
            raise InvalidParameter(
                "turn",
                f"a sideways walk keeps its heading: must be 0 with sideways, got {self.turn:g}",
            )

    @property
    def n_steps(self) -> int:
        """Steps of :meth:`plan`: two per stride sideways, else ``steps`` and the closing one."""
        return 2 * self.steps if self.sideways else self.steps + 1

    def plan(self, timing: StepTiming | None = None) -> FootstepPlan:
        """The footstep plan of this walk with ``timing``."""
        if self.sideways:
            return sideways(self.steps, self.step_length, self.step_width, timing)
        if self.turn != 0.0 and self.step_length == 0.0:
            return turn_in_place(self.steps, self.step_width, self.turn, timing)
        return arc(self.steps, self.step_length, self.step_width, self.turn, timing)


def standing(step_width: float, duration: float) -> FootstepPlan:
    """Feet side by side ``step_width`` [m] apart, standing for ``duration`` [s]."""
    feet = straight(1, 0.0, step_width).footsteps[:2]
    return FootstepPlan(feet, StepTiming(initial_standing=duration, final_standing=0.0))
