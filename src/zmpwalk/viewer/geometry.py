"""The robot's link geometry as simple shapes, placed in world by pinocchio's kinematics.

Shapes come from the URDF's visual geometry (``pinocchio.buildGeomFromUrdf``):
boxes, spheres, cylinders and capsules as they are; a mesh becomes the box of
its bounding box (the drawings need the volume, not the surface). When the
URDF's meshes cannot be found, the collision geometry is tried, then a sphere at
every joint.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class Shape:
    """A solid attached to a joint of the model.

    ``kind`` is 'box' (``size`` = full extents x y z), 'sphere' (``size[0]`` =
    radius), 'cylinder' or 'capsule' (``size`` = radius, length, along local z).
    ``placement`` is the shape's pose in its parent joint's frame (4x4).
    """

    name: str
    kind: str
    size: tuple[float, float, float]
    rgba: tuple[float, float, float, float]
    parent_joint: int
    placement: np.ndarray


def _package_dirs(urdf: str) -> list[str]:
    from pathlib import Path

    return [str(p) for p in Path(urdf).resolve().parents]


def _shape_of(obj: pin.GeometryObject) -> Shape | None:
    g = obj.geometry
    kind = type(g).__name__
    placement = np.asarray(obj.placement.homogeneous, dtype=float)
    rgba = tuple(float(c) for c in obj.meshColor)
    if rgba[3] <= 0.0:
        rgba = (0.7, 0.7, 0.7, 1.0)
    common = {"name": obj.name, "rgba": rgba, "parent_joint": int(obj.parentJoint)}
    if kind == "Box":
        h = 2.0 * np.asarray(g.halfSide, dtype=float)
        return Shape(kind="box", size=(h[0], h[1], h[2]), placement=placement, **common)
    if kind == "Sphere":
        r = float(g.radius)
        return Shape(kind="sphere", size=(r, r, r), placement=placement, **common)
    if kind in ("Cylinder", "Capsule"):
        r, length = float(g.radius), 2.0 * float(g.halfLength)
        return Shape(kind=kind.lower(), size=(r, length, 0.0), placement=placement, **common)
    try:  # a mesh (BVHModel) or convex: its bounding box
        g.computeLocalAABB()
        lo, hi = np.asarray(g.aabb_local.min_), np.asarray(g.aabb_local.max_)
    except (AttributeError, RuntimeError):
        return None
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return None
    offset = np.eye(4)
    offset[:3, 3] = 0.5 * (lo + hi)
    ext = hi - lo
    return Shape(
        kind="box",
        size=(float(ext[0]), float(ext[1]), float(ext[2])),
        placement=placement @ offset,
        **common,
    )


def robot_shapes(model: pin.Model, urdf: str) -> list[Shape]:
    """The drawable shapes of ``model`` built from ``urdf`` (see the module's docstring)."""
    for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                gmodel = pin.buildGeomFromUrdf(model, urdf, kind, package_dirs=_package_dirs(urdf))
        except (ValueError, RuntimeError):
            continue
        shapes = [s for s in (_shape_of(o) for o in gmodel.geometryObjects) if s is not None]
        if shapes:
            return shapes
    grey = (0.7, 0.7, 0.7, 1.0)
    return [
        Shape(f"joint_{j}", "sphere", (0.03, 0.03, 0.03), grey, j, np.eye(4))
        for j in range(1, model.njoints)
    ]


class ShapePoser:
    """World poses of a list of shapes for a configuration ``q``."""

    def __init__(self, model: pin.Model, shapes: list[Shape]) -> None:
        self.model = model
        self.data = model.createData()
        self.shapes = shapes

    def poses(self, q: np.ndarray) -> np.ndarray:
        """(n, 4, 4) world transforms of the shapes at configuration ``q``."""
        pin.forwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        out = np.empty((len(self.shapes), 4, 4))
        for i, s in enumerate(self.shapes):
            out[i] = self.data.oMi[s.parent_joint].homogeneous @ s.placement
        return out


def matrix_to_wxyz(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    q = pin.Quaternion(np.asarray(R, dtype=float))
    return np.array([q.w, q.x, q.y, q.z])
