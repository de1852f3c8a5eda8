"""A recorded run directory as a sequence of scene frames.

``RecordedRun`` reads what ``zmpwalk plan`` / ``walk`` / ``stand`` wrote
(trajectory.csv, joints.csv, sim.csv, sim_joints.csv, summary.json) and answers
:meth:`RecordedRun.frame_at` with a :class:`SceneFrame`: everything a drawing
of the instant ``t`` needs, in world coordinates and SI units. A simulated run
shows the robot and its soles as MuJoCo moved them (sim_joints.csv, sim.csv); a plan,
or a folder written before sim_joints.csv, shows the planned robot. A live loop can
build the same :class:`SceneFrame` from its own state and feed a scene with it.

The files are data: CSV is parsed as numbers and text, summary.json as JSON.
The robot is rebuilt from the description YAML named in summary.json
(``robot.description``), a file path, not code.
"""

from __future__ import annotations

import csv
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from zmpwalk.constants import SIDES
from zmpwalk.exceptions import ZmpwalkWarning
from zmpwalk.footsteps.footstep import SoleShape
from zmpwalk.reference.support_polygon import sole_corners_in_world, support_polygon
from zmpwalk.results.files import read_columns

CONTACT_FORCE = 10.0
"""a foot carrying more than this normal force [N] is in contact (as in the simulation)"""
PUSH_DIRECTIONS = {"x": (1.0, 0.0), "-x": (-1.0, 0.0), "y": (0.0, 1.0), "-y": (0.0, -1.0)}


@dataclass(frozen=True)
class Footstep:
    """A planned footstep: sole centre (x, y) [m] and yaw [rad] on the ground."""

    side: str
    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class Push:
    """An external push on the base: from ``time`` for ``duration`` [s], ``impulse`` [N s]."""

    time: float
    impulse: float
    direction: str
    duration: float

    @property
    def unit(self) -> np.ndarray:
        return np.array(PUSH_DIRECTIONS.get(self.direction, (0.0, 0.0)), dtype=float)

    def active(self, t: float) -> bool:
        return self.time <= t < self.time + self.duration


@dataclass
class SceneFrame:
    """What the scene shows at one instant (world frame, SI units).

    ``q`` is pinocchio's configuration (base position, quaternion x y z w, joint
    angles); None draws no robot. Vectors that a run does not have are None;
    ``zmp`` is NaN while no foot is loaded.
    """

    t: float
    q: np.ndarray | None = None
    com: np.ndarray | None = None  # (3,) measured (simulation) or planned CoM
    com_ref: np.ndarray | None = None  # (3,) planned CoM
    zmp_ref: np.ndarray | None = None  # (2,)
    zmp: np.ndarray | None = None  # (2,) measured ZMP (ankle F/T sensors)
    # side -> (x, y, z, yaw): MuJoCo's sole on the ground (z 0) when simulated, else planned
    feet: dict[str, np.ndarray] = field(default_factory=dict)
    support: np.ndarray | None = None  # (m, 2) CCW support polygon of the moment
    contact: tuple[str, ...] = ()  # sides in contact (loaded, else planned phase)
    forces: dict[str, float] = field(default_factory=dict)  # side -> normal force [N]
    pushes: list[tuple[np.ndarray, float]] = field(default_factory=list)  # (unit xy, impulse)
    base_sim: np.ndarray | None = None  # (7,) simulated base pose (x y z qx qy qz qw)
    margin: float | None = None  # signed ZMP margin to the support polygon [m]


def _text_column(path: Path, name: str) -> list[str] | None:
    with open(path, encoding="utf-8", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        if name not in header:
            return None
        j = header.index(name)
        return [row[j] for row in reader if row]


def _footsteps(summary: dict[str, Any]) -> list[Footstep]:
    inputs = summary.get("pattern", {}).get("inputs") or summary.get("inputs") or {}
    steps = inputs.get("plan", {}).get("footsteps", [])
    out = []
    for s in steps:
        try:
            out.append(Footstep(str(s["side"]), float(s["x"]), float(s["y"]), float(s["yaw"])))
        except (KeyError, TypeError, ValueError):
            continue
    return out


def _sole(summary: dict[str, Any], robot: Any) -> SoleShape:
    inputs = summary.get("pattern", {}).get("inputs") or summary.get("inputs") or {}
    sole = inputs.get("sole")
    if isinstance(sole, dict) and "length" in sole and "width" in sole:
        return SoleShape(length=float(sole["length"]), width=float(sole["width"]))
    if robot is not None:
        return robot.description.soles["left"].shape
    return SoleShape(length=0.22, width=0.12)


def _pushes(summary: dict[str, Any]) -> list[Push]:
    raw = (summary.get("simulation") or {}).get("pushes") or summary.get("pushes") or []
    out = []
    for p in raw:
        try:
            out.append(
                Push(
                    float(p["time"]),
                    float(p["impulse"]),
                    str(p["direction"]),
                    float(p.get("duration", 0.1)),
                )
            )
        except (KeyError, TypeError, ValueError):
            continue
    return out


def _load_robot(summary: dict[str, Any]) -> Any:
    from zmpwalk.robots import load_robot

    info = summary.get("robot") or {}
    ref = info.get("description")
    if not ref:
        return None
    from zmpwalk.robots.description import NAMED

    if not Path(ref).is_file():  # the run moved machines: a named robot of the same file name
        for named, path in NAMED.items():
            if path.name == Path(ref).name:
                ref = named
    try:
        return load_robot(ref)
    except Exception as err:  # a missing or moved robot: replay without it
        warnings.warn(
            f"robot {ref}: {err}; replaying without the robot", ZmpwalkWarning, stacklevel=3
        )
        return None


def _simulated_joints(path: Path, sim: dict[str, np.ndarray] | None) -> Any:
    """sim_joints.csv's columns when it records the run of sim.csv (the same ticks), else
    None (no simulation, or a file a later run without it left beside a new sim.csv)."""
    if sim is None or not path.is_file():
        return None
    table = read_columns(path)
    same = table["t"].shape == sim["t"].shape and np.array_equal(table["t"], sim["t"])
    return table if same else None


class RecordedRun:
    """A run directory, read once; :meth:`frame_at` gives the scene at any time."""

    def __init__(self, run_dir: str | Path, robot: Any = None) -> None:
        self.dir = Path(run_dir)
        traj_path = self.dir / "trajectory.csv"
        if not traj_path.is_file():
            raise FileNotFoundError(f"{traj_path}: not a run directory (no trajectory.csv)")
        summary_path = self.dir / "summary.json"
        self.summary: dict[str, Any] = (
            json.loads(summary_path.read_text(encoding="utf-8")) if summary_path.is_file() else {}
        )
        self.traj = read_columns(traj_path)
        self.phase = _text_column(traj_path, "phase")
        joints_path, sim_path = self.dir / "joints.csv", self.dir / "sim.csv"
        self.sim = read_columns(sim_path) if sim_path.is_file() else None
        joints = _simulated_joints(self.dir / "sim_joints.csv", self.sim)
        self.simulated_pose = joints is not None
        """the robot and its soles are MuJoCo's (sim_joints.csv, sim.csv), not the plan's"""
        if joints is None and joints_path.is_file():
            joints = read_columns(joints_path)  # (the plan's robot)
        self.joints = joints
        self.robot = (
            robot if robot is not None else (_load_robot(self.summary) if self.joints else None)
        )
        self.sole = _sole(self.summary, self.robot)
        self.footsteps = _footsteps(self.summary)
        self.pushes = _pushes(self.summary)
        self.q = self._configurations() if self.robot is not None and self.joints else None
        ends = [self.traj["t"][-1]]
        if self.sim is not None:
            ends.append(self.sim["t"][-1])
        self.t0 = float(self.traj["t"][0])
        self.duration = float(min(ends))
        """the time span that every file covers [s] (a fall ends sim.csv early)"""
        self.dt = float(self.traj["t"][1] - self.traj["t"][0]) if self.traj["t"].size > 1 else 0.0

    @property
    def has_sim(self) -> bool:
        return self.sim is not None

    def _configurations(self) -> np.ndarray:
        """joints.csv (sim_joints.csv) as pinocchio configurations, shape (N, nq)."""
        assert self.joints is not None and self.robot is not None
        m = self.robot.model
        n = self.joints["t"].size
        q = np.tile(np.asarray(self.robot.q_nominal, dtype=float), (n, 1))
        base = ("base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw")
        for j, name in enumerate(base):
            q[:, j] = self.joints[name]
        for name in self.robot.joint_names:
            if name in self.joints:
                q[:, m.joints[m.getJointId(name)].idx_q] = self.joints[name]
        return q

    @staticmethod
    def _index(t_col: np.ndarray, t: float) -> int:
        """The sample at or just before ``t`` (clamped to the record)."""
        k = int(np.searchsorted(t_col, t + 1e-9, side="right")) - 1
        return min(max(k, 0), t_col.size - 1)

    def joint_row(self, t: float) -> int:
        assert self.joints is not None
        return self._index(self.joints["t"], t)

    def frame_at(self, t: float) -> SceneFrame:
        """The scene at time ``t`` [s]: each quantity from its own file's sample at or before t."""
        t = float(min(max(t, self.t0), self.duration))
        tr, k = self.traj, self._index(self.traj["t"], t)
        feet: dict[str, np.ndarray] = {
            s: np.array([tr[f"{s}_x"][k], tr[f"{s}_y"][k], tr[f"{s}_z"][k], tr[f"{s}_yaw"][k]])
            for s in SIDES
        }
        com_ref = np.array([tr["com_x"][k], tr["com_y"][k], tr["com_z"][k]])
        frame = SceneFrame(
            t=t,
            com=com_ref,
            com_ref=com_ref,
            zmp_ref=np.array([tr["zmp_ref_x"][k], tr["zmp_ref_y"][k]]),
            feet=feet,
        )
        planned_phase = self.phase[k] if self.phase else "double"
        contact: tuple[str, ...] = SIDES if planned_phase == "double" else (planned_phase,)
        if self.q is not None:
            frame.q = self.q[self.joint_row(t)].copy()
        if self.sim is not None:
            sm, i = self.sim, self._index(self.sim["t"], t)
            frame.com = np.array([sm["com_x"][i], sm["com_y"][i], sm["com_z"][i]])
            frame.zmp = np.array([sm["zmp_x"][i], sm["zmp_y"][i]])
            frame.zmp_ref = np.array([sm["zmp_ref_x"][i], sm["zmp_ref_y"][i]])
            frame.forces = {s: float(sm[f"fz_{s}"][i]) for s in SIDES}
            frame.base_sim = np.array(
                [
                    sm[c][i]
                    for c in (
                        "base_x",
                        "base_y",
                        "base_z",
                        "base_qx",
                        "base_qy",
                        "base_qz",
                        "base_qw",
                    )
                ]
            )
            if self.simulated_pose:  # MuJoCo's soles, on the ground (where forces act)
                feet = {
                    s: np.array([sm[f"sole_{s}_x"][i], sm[f"sole_{s}_y"][i], 0.0,
                                 sm[f"sole_{s}_yaw"][i]])
                    for s in SIDES
                }  # fmt: skip
                frame.feet = feet
            m = float(sm["zmp_margin"][i])
            frame.margin = m if math.isfinite(m) else None
            loaded = tuple(s for s in SIDES if frame.forces[s] > CONTACT_FORCE)
            contact = loaded
        else:
            frame.zmp = np.array([tr["zmp_x"][k], tr["zmp_y"][k]])
        frame.contact = contact
        if contact:
            phase = contact[0] if len(contact) == 1 else "double"
            frame.support = support_polygon(feet["left"], feet["right"], phase, self.sole)
        frame.pushes = [(p.unit, p.impulse) for p in self.pushes if p.active(t)]
        return frame

    def sole_corners(self, pose: np.ndarray) -> np.ndarray:
        """Corners (4, 2) of a sole at ``(x, y, [z,] yaw)``."""
        return sole_corners_in_world(pose, self.sole)


def load_run(run_dir: str | Path) -> RecordedRun:
    """Read a run directory written by ``zmpwalk plan`` / ``walk`` / ``stand``."""
    return RecordedRun(run_dir)
