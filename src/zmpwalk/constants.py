"""Physical constants and names shared by every stage (SI units)."""

from __future__ import annotations

from typing import Literal

GRAVITY = 9.81
"""standard gravity used by default [m/s^2]"""

Side = Literal["left", "right"]
SIDES: tuple[Side, Side] = ("left", "right")
"""the two feet, in the order every (2, ...) array of zmpwalk stores them"""

CONTACT_FORCE = 10.0
"""a foot carrying more than this normal force [N] is in contact"""
