"""Support polygon of the feet in contact, and point-in-polygon distances."""

from __future__ import annotations

import numpy as np

from zmpwalk.footsteps.footstep import SoleShape
from zmpwalk.planar import yaw_rotation


def sole_corners_in_world(pose: np.ndarray, sole: SoleShape) -> np.ndarray:
    """Corners of a sole at planar pose ``(x, y, [z,] yaw)`` in world, shape (4, 2) [m]."""
    x, y, yaw = float(pose[0]), float(pose[1]), float(pose[-1])
    return sole.corners_in_sole() @ yaw_rotation(yaw).T + np.array([x, y])


def support_polygon(
    left_pose: np.ndarray, right_pose: np.ndarray, phase: str, sole: SoleShape
) -> np.ndarray:
    """Vertices (counter-clockwise) of the support polygon in world, shape (m, 2) [m].

    ``phase`` is 'double' (convex hull of both soles), 'left' or 'right'.
    """
    if phase == "left":
        return sole_corners_in_world(left_pose, sole)
    if phase == "right":
        return sole_corners_in_world(right_pose, sole)
    pts = np.vstack(
        [sole_corners_in_world(left_pose, sole), sole_corners_in_world(right_pose, sole)]
    )
    return convex_hull(pts)


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of a few planar points (Andrew's monotone chain)."""
    pts = sorted(map(tuple, points))

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while (
                len(out) >= 2
                and (
                    (out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                    - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])
                )
                <= 0.0
            ):
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def signed_distance_inside(point: np.ndarray, polygon: np.ndarray) -> float:
    """Distance [m] from ``point`` to the edge of a convex CCW ``polygon``: > 0 inside, < 0 outside."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    normals_in = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
    normals_in /= np.linalg.norm(normals_in, axis=1, keepdims=True)
    d = np.einsum("ij,ij->i", normals_in, np.asarray(point) - polygon)
    return float(d.min())
