"""Robot descriptions: a YAML file beside each URDF naming limbs, soles and posture.

Schema (see ``robots/bundled/humanoid.yaml``)::

    name: my_robot
    urdf: my_robot.urdf          # relative to this file, absolute, or
                                 # "example-robot-data:<path under robots/>"
    base_frame: pelvis           # body frame of the kinematic resolution (root link)
    imu_frame: imu               # optional
    package_dirs: [../meshes]    # optional: folders holding the URDF's package:// packages
    com_height: 0.68             # optional: default walking CoM height [m]
    soles:
      left:  {frame: l_sole, length: 0.22, width: 0.12, ankle_ft_frame: l_ankle_ft}
      # or a frame zmpwalk creates (named right_sole) on a link of the URDF:
      right: {parent: r_foot, offset: [0.02, 0, -0.05], rpy: [0, 0, 0],  # name: right_sole
              length: 0.22, width: 0.12, ankle_ft_frame: r_foot}
    step_width: 0.2              # optional: lateral distance of the sole centres [m]
    step_length: 0.2             # optional: default step length [m]
    max_step_length: 0.3         # optional: largest step the legs reach at com_height [m]
    max_step_width: 0.4          # optional: widest stance a sidestep reaches [m]
    servo: {kp: 30000, kd: 400}  # optional: MuJoCo joint servo gains [N m/rad], [N m s/rad]
    limbs:                       # each an independent chain from the body
      - {name: left_leg, end_frame: l_sole, task: pose, joints: [...]}
      - {name: left_arm, end_frame: l_hand, task: position, joints: [...]}
    nominal_posture: {joint_name: angle_rad, ...}

Both legs must be limbs with a ``pose`` task ending at their sole frames.
Joints of no limb are held at the nominal posture.

Settings marked optional are derived from the robot when absent
(:mod:`zmpwalk.robots.derive`; :attr:`RobotDescription.derived` names them):
the CoM height of the nominal posture, the sole distance of the nominal posture,
the step and the sidestep stance the legs reach at that CoM height, servo gains scaled with mass and leg
length, and without ``nominal_posture`` a bent-knee posture inside the joint limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any, Literal

import yaml

from zmpwalk.config import load_yaml, yaml_number, yaml_problem
from zmpwalk.exceptions import InvalidParameter, RobotDescriptionError
from zmpwalk.footsteps.footstep import SoleShape, StepLimits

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
    """A rectangular sole centred on ``frame`` (x forward, z up out of the ground).

    With ``parent``, the frame is not in the URDF: zmpwalk creates ``frame``
    (``<side>_sole``, or ``name``) on link ``parent`` at ``offset`` [m] and ``rpy`` [rad]
    (roll, pitch, yaw; fixed axes x, y, z as in URDF) in that link's frame.
    """

    frame: str
    shape: SoleShape
    ankle_ft_frame: str | None = None
    parent: str | None = None
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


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
    package_dirs: tuple[Path, ...] = ()
    """folders searched first for the URDF's ``package://`` packages"""
    step_width: float = 0.2
    """lateral distance between the sole centres of a walk [m]"""
    step_length: float = 0.2
    """default step length of a walk [m]"""
    max_step_length: float = 0.4
    """largest step length the legs reach at ``com_height`` [m] (the plan's limit)"""
    max_step_width: float = 0.45
    """widest lateral distance between the sole centres a sidestep reaches at
    ``com_height`` [m] (the plan's limit: sideways walking, recovery steps)"""
    servo_kp: float = 3.0e4
    """MuJoCo joint servo stiffness [N m/rad]"""
    servo_kd: float = 400.0
    """MuJoCo joint servo damping [N m s/rad]"""
    derived: frozenset[str] = frozenset()
    """the settings not in the file, derived from the robot (:mod:`zmpwalk.robots.derive`)"""

    def step_limits(self) -> StepLimits:
        """The plan's step limits of this robot (``max_step_length``, ``max_step_width``)."""
        return StepLimits(max_step_length=self.max_step_length, max_step_width=self.max_step_width)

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
        where = f"{self.source.name}: " if self.source is not None else ""
        key = f"soles.{side}." + ("name" if self.soles[side].parent is not None else "frame")
        raise RobotDescriptionError(
            f"{where}limbs: no limb's end_frame is the {side} sole {frame!r} ({key}); the "
            f"limbs end at {ends}"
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


SETTINGS = (
    "com_height", "step_width", "step_length", "max_step_length", "max_step_width", "servo_kp",
    "servo_kd",
)  # fmt: skip
"""the per-robot settings a description may give and zmpwalk otherwise derives"""


def _resolve_urdf(value: str, base: Path) -> Path:
    prefix = "example-robot-data:"
    if value.startswith(prefix):
        return example_robot_data_dir() / value[len(prefix) :]
    p = Path(value)
    return p if p.is_absolute() else (base / p)


_LENGTHS = tuple(k for k in SETTINGS if not k.startswith("servo_"))
"""the settings given as top-level lengths (the servo gains are under ``servo``)"""
KEYS = (
    "name", "urdf", "base_frame", "imu_frame", "package_dirs", *_LENGTHS, "servo", "soles",
    "limbs", "nominal_posture",
)  # fmt: skip
"""the keys of a description file (``servo`` holds ``kp``, ``kd``)"""
SOLE_KEYS = ("frame", "parent", "offset", "rpy", "name", "length", "width", "ankle_ft_frame")
LIMB_KEYS = ("name", "end_frame", "task", "joints")


def _known(data: dict[str, Any], keys: tuple[str, ...], where: str) -> None:
    """Refuse a key not in ``keys`` (a typo would silently fall back to a default)."""
    import difflib

    for key in data:
        if key not in keys:
            near = difflib.get_close_matches(str(key), keys, n=1, cutoff=0.6)
            hint = f"did you mean {near[0]!r}? " if near else ""
            raise RobotDescriptionError(
                f"{where}: unknown key {key!r}; {hint}the keys are {', '.join(keys)}"
            )


def _require(data: dict[str, Any], key: str, kind: type, where: str) -> Any:
    if key not in data:
        raise RobotDescriptionError(f"{where}: missing key {key!r}")
    value = data[key]
    if kind is float:
        value = yaml_number(value)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
        raise RobotDescriptionError(f"{where}.{key}: expected {kind.__name__}, got {value!r}")
    return value


def load_description(path: str | Path) -> RobotDescription:
    """Load a description file, or a named robot ('bundled', 'talos')."""
    if not str(path).strip():
        raise RobotDescriptionError(
            f"robot: empty; give a description YAML or one of {sorted(NAMED)}"
        )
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
        data = load_yaml(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError as err:
        raise RobotDescriptionError(
            f"robot: {p} is not a UTF-8 text file (byte {err.start}); give a description YAML"
        ) from err
    except yaml.YAMLError as err:
        raise RobotDescriptionError(f"robot: {p} is not valid YAML ({yaml_problem(err)})") from err
    if not isinstance(data, dict):
        raise RobotDescriptionError(f"robot: {p} must hold a mapping")
    try:
        return _parse(p, data)
    except RobotDescriptionError as err:  # 'humanoid.yaml.urdf: ...' -> 'humanoid.yaml: urdf: ...'
        text = str(err)
        if text.startswith(f"{p.name}."):
            text = f"{p.name}: {text[len(p.name) + 1 :]}"
        raise RobotDescriptionError(text) from None


def _parse(p: Path, data: dict[str, Any]) -> RobotDescription:
    """The description ``data`` read from ``p``; errors name the key as ``p.name.key``."""
    where = p.name
    _known(data, KEYS, where)
    urdf = _resolve_urdf(_require(data, "urdf", str, where), p.parent)
    if not urdf.is_file():
        raise RobotDescriptionError(f"{where}.urdf: {urdf} does not exist")
    soles_data = _require(data, "soles", dict, where)
    soles = {
        side: _sole(_require(soles_data, side, dict, f"{where}.soles"), side, where)
        for side in ("left", "right")
    }
    if soles["left"].frame == soles["right"].frame:
        raise RobotDescriptionError(
            f"{where}.soles.right.frame: the same frame as the left sole "
            f"({soles['left'].frame!r}); each foot needs its own"
        )
    limbs = []
    for i, item in enumerate(_require(data, "limbs", list, where)):
        w = f"{where}.limbs[{i}]"
        if not isinstance(item, dict):
            raise RobotDescriptionError(f"{w}: expected a mapping")
        _known(item, LIMB_KEYS, w)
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
    for k, v in posture.items():
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise RobotDescriptionError(
                f"{where}.nominal_posture.{k}: expected an angle [rad], got {v!r}"
            )
    dirs = data.get("package_dirs") or []
    if not isinstance(dirs, list) or not all(isinstance(d, str) for d in dirs):
        raise RobotDescriptionError(f"{where}.package_dirs: expected a list of folders")
    given = _settings(data, where)
    desc = RobotDescription(
        name=_require(data, "name", str, where),
        urdf=urdf.resolve(),
        base_frame=_require(data, "base_frame", str, where),
        com_height=given.get("com_height", math.nan),
        soles=soles,
        limbs=tuple(limbs),
        nominal_posture={str(k): float(v) for k, v in posture.items()},
        imu_frame=data.get("imu_frame"),
        source=p.resolve(),
        package_dirs=tuple(_resolve_urdf(d, p.parent).resolve() for d in dirs),
        **{k: v for k, v in given.items() if k != "com_height"},  # type: ignore[arg-type]
    )
    missing = [k for k in SETTINGS if k not in given]
    if not posture:
        missing.append("nominal_posture")
    if missing:
        from zmpwalk.robots.derive import derive_missing

        desc = derive_missing(desc, tuple(missing))
    _check_width(desc, where)
    return desc


def _sole(s: dict[str, Any], side: str, where: str) -> Sole:
    """One side of ``soles``: a URDF frame, or a parent link with an offset."""
    w = f"{where}.soles.{side}"
    _known(s, SOLE_KEYS, w)
    try:
        shape = SoleShape(_require(s, "length", float, w), _require(s, "width", float, w))
    except InvalidParameter as err:
        raise RobotDescriptionError(f"{w}.{err.field}: {err.message}") from None
    if not (0 < shape.length < 1.0 and 0 < shape.width < 1.0):
        raise RobotDescriptionError(f"{w}: length and width must be in (0, 1) m")
    ft = s.get("ankle_ft_frame")
    if ft is not None and not isinstance(ft, str):
        raise RobotDescriptionError(f"{w}.ankle_ft_frame: expected a frame name, got {ft!r}")
    if "parent" in s:
        if "frame" in s:
            raise RobotDescriptionError(f"{w}: give either frame or parent (with offset), not both")
        parent = _require(s, "parent", str, w)
        offset = _vector3(s.get("offset", [0.0, 0.0, 0.0]), f"{w}.offset", 1.0)
        rpy = _vector3(s.get("rpy", [0.0, 0.0, 0.0]), f"{w}.rpy", 2 * math.pi)
        frame = s.get("name", f"{side}_sole")
        if not isinstance(frame, str) or not frame:
            raise RobotDescriptionError(f"{w}.name: expected a frame name, got {frame!r}")
        return Sole(frame, shape, ft or parent, parent, offset, rpy)
    if "frame" not in s:
        raise RobotDescriptionError(f"{w}: missing key 'frame' (or 'parent' with 'offset')")
    return Sole(_require(s, "frame", str, w), shape, ft)


def _vector3(value: Any, where: str, bound: float) -> tuple[float, float, float]:
    ok = isinstance(value, list) and len(value) == 3
    ok = ok and all(isinstance(x, int | float) and not isinstance(x, bool) for x in value)
    if not ok:
        raise RobotDescriptionError(f"{where}: expected three numbers [x, y, z], got {value!r}")
    if not all(math.isfinite(x) and abs(x) <= bound for x in value):
        raise RobotDescriptionError(f"{where}: each value must be finite and within +-{bound:g}")
    return (float(value[0]), float(value[1]), float(value[2]))


_BOUNDS = {
    "com_height": (0.1, 3.0),
    "step_width": (0.02, 1.5),
    "step_length": (0.0, 1.5),
    "max_step_length": (0.01, 1.5),
    "max_step_width": (0.02, 1.5),
    "servo_kp": (1.0, 1e7),
    "servo_kd": (0.0, 1e6),
}


def _settings(data: dict[str, Any], where: str) -> dict[str, float]:
    """The per-robot settings the file gives, checked against their bounds."""
    out: dict[str, float] = {}
    for key in _LENGTHS:
        if key in data:
            out[key] = _require(data, key, float, where)
    servo = data.get("servo")
    if servo is not None:
        if not isinstance(servo, dict):
            raise RobotDescriptionError(f"{where}.servo: expected a mapping {{kp: ..., kd: ...}}")
        _known(servo, ("kp", "kd"), f"{where}.servo")
        for key in ("kp", "kd"):
            if key in servo:
                out[f"servo_{key}"] = _require(servo, key, float, f"{where}.servo")
    for key, value in out.items():
        lo, hi = _BOUNDS[key]
        field_name = f"servo.{key[6:]}" if key.startswith("servo_") else key
        if not (math.isfinite(value) and lo <= value <= hi):
            raise RobotDescriptionError(
                f"{where}.{field_name}: must be in [{lo:g}, {hi:g}], got {value:g}"
            )
    if out.get("step_length", 0.0) > out.get("max_step_length", math.inf):
        raise RobotDescriptionError(
            f"{where}.step_length: must be <= max_step_length = {out['max_step_length']:g} m, "
            f"got {out['step_length']:g}"
        )
    return out


def _check_width(desc: RobotDescription, where: str) -> None:
    """The widest stance holds the robot's own and two soles side by side (after derivation)."""
    sole = max(desc.soles[s].shape.width for s in ("left", "right"))
    apart = StepLimits().min_step_width
    least = max(desc.step_width, apart, sole)
    if desc.max_step_width < least:
        given = "derived" if "max_step_width" in desc.derived else "given"
        raise RobotDescriptionError(
            f"{where}.max_step_width: must be >= {least:g} m (step_width, min_step_width "
            f"{apart:g} m and the sole width), got {desc.max_step_width:g} ({given})"
        )
