"""Stage 1 of the walk: footstep plans (data, generators, files, validation)."""

from zmpwalk.footsteps.footstep import (
    Footstep,
    FootstepPlan,
    Side,
    SoleShape,
    StepLimits,
    StepTiming,
    validate_plan,
)
from zmpwalk.footsteps.generators import (
    StandardWalk,
    arc,
    sideways,
    standing,
    straight,
    turn_in_place,
)
from zmpwalk.footsteps.plan_file import load_plan, plan_from_dict, plan_to_dict

__all__ = [
    "Footstep",
    "FootstepPlan",
    "Side",
    "SoleShape",
    "StandardWalk",
    "StepLimits",
    "StepTiming",
    "arc",
    "load_plan",
    "plan_from_dict",
    "plan_to_dict",
    "sideways",
    "standing",
    "straight",
    "turn_in_place",
    "validate_plan",
]
