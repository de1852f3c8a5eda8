"""Sole rectangles and convex-hull margins computed independently of zmpwalk (scipy)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull


def sole_corners(pose: np.ndarray, length: float = 0.22, width: float = 0.12) -> np.ndarray:
    """Corners (4, 2) [m] in world of a sole of ``length`` x ``width`` at ``pose``
    (x, y, ..., yaw)."""
    c, s = np.cos(pose[-1]), np.sin(pose[-1])
    local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [length / 2, width / 2]
    return local @ np.array([[c, s], [-s, c]]) + pose[:2]


def margin_inside(point: np.ndarray, corners: np.ndarray) -> float:
    """Signed distance [m] of ``point`` inside the convex hull of ``corners`` (scipy's hull)."""
    hull = ConvexHull(corners)
    # hull.equations: n . x + d <= 0 inside, n unit
    return float(np.min(-(hull.equations[:, :2] @ point + hull.equations[:, 2])))
