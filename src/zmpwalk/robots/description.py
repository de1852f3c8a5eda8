"""Robot descriptions: a YAML file beside each URDF naming limbs, soles and posture.

Schema (see ``robots/bundled/humanoid.yaml``)::

    name: my_robot
    urdf: my_robot.urdf          # relative to this file, absolute, or
                                 # "example-robot-data:<path under robots/>"
    base_frame: pelvis           # body frame of the kinematic resolution (root link)
    imu_frame: imu               # optional
    com_height: 0.68             # default walking CoM height [m]
    soles:
      left:  {frame: l_sole, length: 0.22, width: 0.12, ankle_ft_frame: l_ankle_ft}
      right: {frame: r_sole, length: 0.22, width: 0.12, ankle_ft_frame: r_ankle_ft}
    limbs:                       # each an independent chain from the body
      - {name: left_leg, end_frame: l_sole, task: pose, joints: [...]}
      - {name: left_arm, end_frame: l_hand, task: position, joints: [...]}
    nominal_posture: {joint_name: angle_rad, ...}

Both legs must be limbs with a ``pose`` task ending at their sole frames.
Joints of no limb are held at the nominal posture.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any, Literal

import yaml

from zmpwalk.exceptions import RobotDescriptionError
from zmpwalk.footsteps.footstep import SoleShape

TaskKind = Literal["pose", "position"]
ROBOTS_DIR = Path(__file__).parent
BUNDLED = ROBOTS_DIR / "bundled" / "humanoid.yaml"
TALOS = ROBOTS_DIR / "talos" / "talos.yaml"
NAMED = {"bundled": BUNDLED, "talos": TALOS}


@dataclass(frozen=True)
class Limb:
    """An independent chain from the body frame to ``end_frame``."""

    name: str
    end_frame: str
    joints: tuple[str, ...]
    task: TaskKind = "pose"

    @property
    def task_dim(self) -> int:
        return 6 if self.task == "pose" else 3


@dataclass(frozen=True)
class Sole:
    """A rectangular sole centred on ``frame`` (x forward, z up out of the ground)."""

    frame: str
    shape: SoleShape
    ankle_ft_frame: str | None = None


@dataclass(frozen=True)
class RobotDescription:
    """What zmpwalk needs to know of a robot beside its URDF."""

    name: str
    urdf: Path
    base_frame: str
    com_height: float
    soles: dict[str, Sole]
    limbs: tuple[Limb, ...]
    nominal_posture: dict[str, float] = field(default_factory=dict)
    imu_frame: str | None = None
    source: Path | None = None

    def limb(self, name: str) -> Limb:
        for limb in self.limbs:
            if limb.name == name:
                return limb
        raise RobotDescriptionError(
            f"limbs: no limb {name!r}; limbs are {[limb.name for limb in self.limbs]}"
        )

    def leg(self, side: str) -> Limb:
        """The limb ending at the sole of ``side`` ('left' or 'right')."""
        frame = self.soles[side].frame
        for limb in self.limbs:
            if limb.end_frame == frame:
                return limb
        ends = [limb.end_frame for limb in self.limbs]
        raise RobotDescriptionError(
            f"soles.{side}.frame: no limb ends at {frame!r}; the limbs end at {ends}"
        )

    def __repr__(self) -> str:
        return f"RobotDescription({self.name!r}, urdf={str(self.urdf)!r}, limbs={[x.name for x in self.limbs]})"


def example_robot_data_dir() -> Path:
    """The ``robots`` folder of the installed ``example-robot-data`` package."""
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError as err:
        raise RobotDescriptionError(
            "urdf: this robot needs the example-robot-data package: pip install 'zmpwalk[robots]'"
        ) from err
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not path.is_dir():
        raise RobotDescriptionError(f"urdf: example-robot-data is installed but {path} is missing")
    return path


def _resolve_urdf(value: str, base: Path) -> Path:
    prefix = "example-robot-data:"
    if value.startswith(prefix):
        return example_robot_data_dir() / value[len(prefix) :]
    p = Path(value)
    return p if p.is_absolute() else (base / p)


def _require(data: dict[str, Any], key: str, kind: type, where: str) -> Any:
    if key not in data:
        raise RobotDescriptionError(f"{where}: missing key {key!r}")
    value = data[key]
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
        raise RobotDescriptionError(f"{where}.{key}: expected {kind.__name__}, got {value!r}")
    return value


def load_description(path: str | Path) -> RobotDescription:
    """Load a description file, or a named robot ('bundled', 'talos')."""
    p = NAMED.get(str(path), Path(path))
    if p.suffix.lower() == ".urdf":
        raise RobotDescriptionError(
            f"robot: {p} is a URDF; zmpwalk needs a robot description YAML that names the "
            "URDF, its soles and its limbs (schema in docs/kinematics.md; start from a copy of "
            "zmpwalk/robots/bundled/humanoid.yaml)"
        )
    if not p.is_file():
        raise RobotDescriptionError(
            f"robot: {p} is not a file; give a description YAML or one of {sorted(NAMED)}"
        )
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except yaml.YAMLError as err:
        raise RobotDescriptionError(f"robot: {p} is not valid YAML ({err})") from err
    if not isinstance(data, dict):
        raise RobotDescriptionError(f"robot: {p} must hold a mapping")
    where = p.name
    urdf = _resolve_urdf(_require(data, "urdf", str, where), p.parent)
    if not urdf.is_file():
        raise RobotDescriptionError(f"{where}.urdf: {urdf} does not exist")
    soles_data = _require(data, "soles", dict, where)
    soles = {}
    for side in ("left", "right"):
        s = _require(soles_data, side, dict, f"{where}.soles")
        w = f"{where}.soles.{side}"
        shape = SoleShape(_require(s, "length", float, w), _require(s, "width", float, w))
        if shape.length <= 0 or shape.width <= 0:
            raise RobotDescriptionError(f"{w}: length and width must be > 0")
        soles[side] = Sole(_require(s, "frame", str, w), shape, s.get("ankle_ft_frame"))
    limbs = []
    for i, item in enumerate(_require(data, "limbs", list, where)):
        w = f"{where}.limbs[{i}]"
        if not isinstance(item, dict):
            raise RobotDescriptionError(f"{w}: expected a mapping")
        task = item.get("task", "pose")
        if task not in ("pose", "position"):
            raise RobotDescriptionError(f"{w}.task: must be 'pose' or 'position', got {task!r}")
        joints = _require(item, "joints", list, w)
        limbs.append(
            Limb(
                name=_require(item, "name", str, w),
                end_frame=_require(item, "end_frame", str, w),
                joints=tuple(str(j) for j in joints),
                task=task,
            )
        )
    posture = data.get("nominal_posture") or {}
    if not isinstance(posture, dict):
        raise RobotDescriptionError(f"{where}.nominal_posture: expected a mapping joint: angle")
    desc = RobotDescription(
        name=_require(data, "name", str, where),
        urdf=urdf.resolve(),
        base_frame=_require(data, "base_frame", str, where),
        com_height=_require(data, "com_height", float, where),
        soles=soles,
        limbs=tuple(limbs),
        nominal_posture={str(k): float(v) for k, v in posture.items()},
        imu_frame=data.get("imu_frame"),
        source=p.resolve(),
    )
    return desc
