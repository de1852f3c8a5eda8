"""The URDF's collision geometry: vertices per link, and a URDF text MuJoCo can import.

MuJoCo reads STL, OBJ and MSH meshes only. :func:`mujoco_urdf_text` returns the
URDF's text without its visual elements (the simulation does not draw them), its
``package://`` paths resolved, and every other collision mesh (Collada ``.dae``:
iCub, Romeo) converted once to binary STL with trimesh and pycollada, cached in
``$ZMPWALK_CACHE`` or ``~/.cache/zmpwalk/meshes`` under a name made of the source
path, size and modification time. Without trimesh, or for a mesh it cannot read,
the collision element becomes the box of the link's mass and inertia (no
inertia: it is dropped); :attr:`MujocoUrdf.notes` says which.

:func:`link_collision_points` gives the collision geometry of each link as points
in the link frame (mesh vertices, box corners, cylinder and sphere extremes), the
input of the footprint search of ``robot init``.
"""

from __future__ import annotations

import hashlib
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from zmpwalk.exceptions import RobotDescriptionError
from zmpwalk.robots.packages import resolve_uri

MUJOCO_MESHES = (".stl", ".obj", ".msh")


@dataclass(frozen=True)
class MujocoUrdf:
    text: str
    notes: tuple[str, ...] = ()
    """one line per mesh converted from cache misses, boxed or dropped"""


def cache_dir() -> Path:
    root = os.environ.get("ZMPWALK_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "zmpwalk"
    return base / "meshes"


def _origin(elem: ET.Element | None) -> np.ndarray:
    """4x4 transform of a URDF ``<origin xyz rpy>`` (identity when absent)."""
    T = np.eye(4)
    if elem is None:
        return T
    xyz = [float(x) for x in (elem.get("xyz") or "0 0 0").split()]
    r, p, y = (float(x) for x in (elem.get("rpy") or "0 0 0").split())
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    T[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    T[:3, 3] = xyz
    return T


def _load_mesh(path: Path) -> object:
    import trimesh

    mesh = trimesh.load(str(path), force="mesh", process=False)
    if not hasattr(mesh, "vertices") or len(mesh.vertices) < 4:
        raise ValueError(f"{path.name}: no triangles")
    return mesh


def mesh_vertices(path: Path, scale: Sequence[float] = (1.0, 1.0, 1.0)) -> np.ndarray:
    """(n, 3) vertices of a mesh file in its own frame, scaled [m]."""
    mesh: Any = _load_mesh(path)
    return np.array(mesh.vertices, dtype=np.float64) * np.array(scale, dtype=np.float64)


def _geometry_points(
    geom: ET.Element, urdf: Path, package_dirs: Sequence[Path]
) -> np.ndarray | None:
    """Points of one ``<geometry>`` in its own frame, None when unreadable."""
    box, cyl, sph, mesh = (geom.find(k) for k in ("box", "cylinder", "sphere", "mesh"))
    if box is not None:
        sx, sy, sz = (0.5 * float(x) for x in (box.get("size") or "0 0 0").split())
        return np.array(
            [[a * sx, b * sy, c * sz] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]
        )
    if cyl is not None:
        r, h = float(cyl.get("radius") or 0), 0.5 * float(cyl.get("length") or 0)
        ang = np.linspace(0, 2 * np.pi, 24, endpoint=False)
        ring = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
        return np.vstack([np.hstack([ring, np.full((24, 1), z)]) for z in (-h, h)])
    if sph is not None:
        r = float(sph.get("radius") or 0)
        return np.vstack([np.eye(3) * r, -np.eye(3) * r])
    if mesh is not None:
        scale = [float(x) for x in (mesh.get("scale") or "1 1 1").split()]
        try:
            return mesh_vertices(resolve_uri(mesh.get("filename") or "", urdf, package_dirs), scale)
        except (ImportError, ValueError, OSError, RobotDescriptionError):
            return None
    return None


class MissingMesh(NamedTuple):
    """A mesh the URDF names that is not there: its link, 'visual' or 'collision', its
    filename as written, why, and whether MuJoCo is handed it as it is (a collision mesh
    in a format MuJoCo reads, or one whose package is not found): then the simulation
    cannot load the robot; otherwise the viewer or the import puts a stand-in."""

    link: str
    kind: str
    filename: str
    why: str
    fatal: bool

    def __str__(self) -> str:
        return f"link {self.link!r} {self.kind} mesh {self.filename}: {self.why}"


def missing_meshes(urdf: Path, package_dirs: Sequence[Path] = ()) -> list[MissingMesh]:
    """Each mesh the URDF names (visual and collision) that does not resolve to a file."""
    out = []
    for link in ET.parse(urdf).getroot().iter("link"):
        for kind in ("visual", "collision"):
            for mesh in link.findall(f"{kind}/geometry/mesh"):
                uri = mesh.get("filename") or ""
                try:
                    path = resolve_uri(uri, urdf, package_dirs)
                except RobotDescriptionError as err:  # no package: mujoco_urdf_text raises
                    why, fatal = str(err).removeprefix("urdf: "), kind == "collision"
                else:
                    if path.is_file():
                        continue
                    why = f"{path} is not a file"
                    fatal = kind == "collision" and path.suffix.lower() in MUJOCO_MESHES
                out.append(MissingMesh(str(link.get("name")), kind, uri, why, fatal))
    return out


def links_with_collision(urdf: Path) -> set[str]:
    """The names of the URDF's links that have a ``<collision>`` element."""
    root = ET.parse(urdf).getroot()
    return {
        str(link.get("name")) for link in root.iter("link") if link.find("collision") is not None
    }


def link_collision_points(urdf: Path, package_dirs: Sequence[Path] = ()) -> dict[str, np.ndarray]:
    """Collision geometry of each link as points (n, 3) in the link's frame [m]."""
    root = ET.parse(urdf).getroot()
    out: dict[str, np.ndarray] = {}
    for link in root.iter("link"):
        pts = []
        for col in link.findall("collision"):
            geom = col.find("geometry")
            if geom is None:
                continue
            p = _geometry_points(geom, urdf, package_dirs)
            if p is None or len(p) == 0:
                continue
            T = _origin(col.find("origin"))
            pts.append(p @ T[:3, :3].T + T[:3, 3])
        if pts:
            out[str(link.get("name"))] = np.vstack(pts)
    return out


def _converted(path: Path) -> Path:
    """A cached binary STL of a mesh MuJoCo cannot read."""
    st = path.stat()
    key = hashlib.sha1(f"{path.resolve()}|{st.st_size}|{st.st_mtime_ns}".encode()).hexdigest()[:16]
    out = cache_dir() / f"{path.stem}-{key}.stl"
    if not out.is_file():
        mesh = _load_mesh(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_suffix(f".{os.getpid()}.tmp")
        mesh.export(str(tmp), file_type="stl")  # type: ignore[attr-defined]
        tmp.replace(out)
    return out


def mujoco_urdf_text(urdf: Path, package_dirs: Sequence[Path] = ()) -> MujocoUrdf:
    """The URDF as MuJoCo can import it (see the module docstring)."""
    tree = ET.parse(urdf)
    root = tree.getroot()
    notes: list[str] = []
    for link in root.iter("link"):
        for vis in link.findall("visual"):
            link.remove(vis)
        for col in link.findall("collision"):
            mesh = col.find("geometry/mesh")
            if mesh is None:
                continue
            uri = mesh.get("filename") or ""
            path = resolve_uri(uri, urdf, package_dirs)
            if path.suffix.lower() in MUJOCO_MESHES:
                mesh.set("filename", str(path))
                continue
            try:
                mesh.set("filename", str(_converted(path)))
                continue
            except (ImportError, ValueError, OSError) as err:
                why = f"{type(err).__name__}: {err}"
            box = _inertia_box(link)
            geom = col.find("geometry")
            if box is None or geom is None:
                link.remove(col)
                notes.append(
                    f"{link.get('name')}: {path.name} unreadable ({why}); no collision geometry"
                )
                continue
            centre, size = box
            geom.remove(mesh)
            ET.SubElement(geom, "box", size=" ".join(f"{x:.6g}" for x in size))
            origin = col.find("origin")
            if origin is not None:
                col.remove(origin)
            ET.SubElement(col, "origin", xyz=" ".join(f"{c:.6g}" for c in centre), rpy="0 0 0")
            notes.append(
                f"{link.get('name')}: {path.name} unreadable ({why}); a box of its inertia instead"
            )
    return MujocoUrdf(ET.tostring(root, encoding="unicode"), tuple(notes))


def _inertia_box(link: ET.Element) -> tuple[np.ndarray, np.ndarray] | None:
    """Centre and sides [m] of the uniform box with the link's mass and (diagonal) inertia."""
    inertial = link.find("inertial")
    if inertial is None or inertial.find("mass") is None or inertial.find("inertia") is None:
        return None
    mass = float(inertial.find("mass").get("value") or 0)  # type: ignore[union-attr]
    inertia = inertial.find("inertia")
    assert inertia is not None
    ixx, iyy, izz = (float(inertia.get(k) or 0) for k in ("ixx", "iyy", "izz"))
    if mass <= 0:
        return None
    sq = 6.0 / mass * np.array([iyy + izz - ixx, ixx + izz - iyy, ixx + iyy - izz])
    size = np.sqrt(np.clip(sq, 1e-4, None))
    centre = _origin(inertial.find("origin"))[:3, 3]
    return centre, size
