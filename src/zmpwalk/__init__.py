"""zmpwalk: humanoid walking with ZMP preview control, MPC and a CoM/ZMP stabilizer.

The walk, stage by stage (each stage a subpackage):

1. :mod:`zmpwalk.footsteps` - footstep plans
2. :mod:`zmpwalk.reference` - ZMP reference, swing feet, support polygon
3. :mod:`zmpwalk.tracking` - cart-table model, preview control, MPC
4. :mod:`zmpwalk.pattern` - the walking pattern (stages 1 to 3 wired)
"""

from zmpwalk import kernel_cache
from zmpwalk.exceptions import ZmpwalkError
from zmpwalk.footsteps import Footstep, FootstepPlan, StepTiming
from zmpwalk.pattern import PatternConfig, WalkingPattern, generate_pattern

__version__ = "0.1.0"

kernel_cache.refresh()  # before any compiled kernel loads its cache

__all__ = [
    "Footstep",
    "FootstepPlan",
    "PatternConfig",
    "StepTiming",
    "WalkingPattern",
    "ZmpwalkError",
    "__version__",
    "generate_pattern",
]
