"""Load footstep plans from YAML or JSON files.

Schema (YAML shown; JSON has the same structure)::

    timing:                  # optional; defaults of StepTiming
      single_support: 0.7    # [s]
      double_support: 0.1    # [s]
      initial_standing: 1.0  # [s]
      final_standing: 1.0    # [s]
    footsteps:               # first two: initial stance, one left and one right
      - {side: left,  x: 0.0, y:  0.1, yaw: 0.0}   # x, y [m] world; yaw [rad]
      - {side: right, x: 0.0, y: -0.1, yaw_deg: 0} # or yaw_deg [deg]
      - {side: left,  x: 0.2, y:  0.1}             # yaw defaults to 0
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import yaml

from zmpwalk.config import load_yaml, unique_pairs, yaml_number, yaml_problem
from zmpwalk.exceptions import InvalidParameter, PlanFileError
from zmpwalk.footsteps.footstep import Footstep, FootstepPlan, StepTiming

_TIMING_KEYS = ("single_support", "double_support", "initial_standing", "final_standing")
_STEP_KEYS = {"side", "x", "y", "yaw", "yaw_deg"}


def load_plan(path: str | Path) -> FootstepPlan:
    """Read a plan file (``.yaml``, ``.yml`` or ``.json``); raise :class:`PlanFileError`."""
    p = Path(path)
    if not p.is_file():
        raise PlanFileError(f"footsteps file: {p} does not exist or is not a file")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise PlanFileError(
            f"footsteps file: {p} is not a UTF-8 text file (byte {err.start}); "
            "give a YAML or JSON plan"
        ) from err
    except OSError as err:
        raise PlanFileError(f"footsteps file: cannot read {p} ({err.strerror})") from err
    try:
        data = (
            json.loads(text, object_pairs_hook=unique_pairs)
            if p.suffix.lower() == ".json"
            else load_yaml(text)
        )
    except (ValueError, yaml.YAMLError) as err:  # ValueError: JSON, or a 5000-digit integer
        raise PlanFileError(
            f"footsteps file: {p} is not valid YAML/JSON ({yaml_problem(err)})"
        ) from err
    return plan_from_dict(data, source=str(p))


def _number(value: Any, field: str, source: str) -> float:
    value = yaml_number(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PlanFileError(f"{source}: {field} must be a number, got {value!r}")
    return float(value)


def plan_from_dict(data: Any, source: str = "plan") -> FootstepPlan:
    """Build a :class:`FootstepPlan` from parsed YAML/JSON data (see module docstring)."""
    if not isinstance(data, dict):
        raise PlanFileError(f"{source}: top level must be a mapping with a 'footsteps' list")
    unknown = set(data) - {"timing", "footsteps"}
    if unknown:
        raise PlanFileError(
            f"{source}: unknown keys {sorted(unknown)}; expected 'timing' and 'footsteps'"
        )
    timing_data = data.get("timing") or {}
    if not isinstance(timing_data, dict):
        raise PlanFileError(f"{source}: timing must be a mapping with keys {list(_TIMING_KEYS)}")
    bad = set(timing_data) - set(_TIMING_KEYS)
    if bad:
        raise PlanFileError(
            f"{source}: unknown timing keys {sorted(bad)}; valid: {list(_TIMING_KEYS)}"
        )
    values = {k: _number(v, f"timing.{k}", source) for k, v in timing_data.items()}
    try:
        timing = StepTiming(**values)
    except InvalidParameter as err:  # the file's field, not a --single-support flag
        raise PlanFileError(f"{source}: timing.{err.field}: {err.message}") from None
    raw = data.get("footsteps")
    if not isinstance(raw, list):
        raise PlanFileError(f"{source}: 'footsteps' must be a list of footprints")
    steps = []
    for i, item in enumerate(raw):
        field = f"footsteps[{i}]"
        if not isinstance(item, dict):
            raise PlanFileError(f"{source}: {field} must be a mapping with side, x, y")
        extra = set(item) - _STEP_KEYS
        if extra:
            raise PlanFileError(f"{source}: {field} has unknown keys {sorted(extra)}")
        for key in ("side", "x", "y"):
            if key not in item:
                raise PlanFileError(f"{source}: {field} is missing '{key}'")
        side = item["side"]
        if side not in ("left", "right"):
            raise PlanFileError(f"{source}: {field}.side must be 'left' or 'right', got {side!r}")
        if "yaw" in item and "yaw_deg" in item:
            raise PlanFileError(f"{source}: {field} gives both yaw and yaw_deg; give one")
        yaw = (
            math.radians(_number(item["yaw_deg"], f"{field}.yaw_deg", source))
            if "yaw_deg" in item
            else _number(item.get("yaw", 0.0), f"{field}.yaw", source)
        )
        steps.append(
            Footstep(
                _number(item["x"], f"{field}.x", source),
                _number(item["y"], f"{field}.y", source),
                yaw,
                side,
            )
        )
    return FootstepPlan(tuple(steps), timing)


def plan_to_dict(plan: FootstepPlan) -> dict[str, Any]:
    """Inverse of :func:`plan_from_dict` (yaw in rad)."""
    t = plan.timing
    return {
        "timing": {k: getattr(t, k) for k in _TIMING_KEYS},
        "footsteps": [{"side": s.side, "x": s.x, "y": s.y, "yaw": s.yaw} for s in plan.footsteps],
    }
