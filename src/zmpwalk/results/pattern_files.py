"""trajectory.csv: the pattern, one row per sample."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from zmpwalk.pattern import WalkingPattern
from zmpwalk.results.files import write_csv

TRAJECTORY_COLUMNS = (
    "t",
    "com_x", "com_y", "com_z",
    "com_vx", "com_vy", "com_vz",
    "com_ax", "com_ay", "com_az",
    "zmp_x", "zmp_y", "zmp_ref_x", "zmp_ref_y",
    "left_x", "left_y", "left_z", "left_yaw",
    "right_x", "right_y", "right_z", "right_yaw",
)  # fmt: skip
"""Numeric columns of trajectory.csv (SI units, world frame); a text column ``phase`` follows."""


def write_trajectory_csv(
    path: Path, pattern: WalkingPattern, uncorrected_multibody_zmp: np.ndarray | None = None
) -> None:
    """Write the pattern, one row per sample, to ``path``.

    With the multibody correction, ``uncorrected_multibody_zmp`` (N, 2) [m] adds the
    columns ``multibody_zmp_uncorrected_x/y`` (the corrected one is ``zmp_x/y``).
    """
    columns = [
        pattern.t, pattern.com, pattern.com_vel, pattern.com_acc, pattern.zmp, pattern.zmp_ref,
        pattern.left_foot, pattern.right_foot,
    ]  # fmt: skip
    names: tuple[str, ...] = TRAJECTORY_COLUMNS
    if uncorrected_multibody_zmp is not None:
        columns.append(uncorrected_multibody_zmp)
        names = (*names, "multibody_zmp_uncorrected_x", "multibody_zmp_uncorrected_y")
    write_csv(path, names, np.column_stack(columns), text={"phase": list(pattern.phase)})
