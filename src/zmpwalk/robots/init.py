"""``robot init``: a commented robot description from a URDF alone.

:func:`init_description` reads the URDF (pinocchio, the base on a free flyer, every
joint at 0, the legs straight) and decides:

- **legs**: the chains from the root link to the two lowest links of different
  branches (lowest collision point; the link origin where a link has no
  collision geometry), six 1-DoF joints each (a longer chain keeps its first six);
  *left* is the one on the root link's +y side;
- **soles**: frames ``left_sole`` / ``right_sole`` on the foot link
  (``parent`` + ``offset`` + ``rpy``) at the centre of the foot's footprint
  rectangle (collision points within :data:`FOOTPRINT_DEPTH` of the lowest one, in
  the root link's x, y axes), on that bottom plane, axes those of the root link;
- **arms**: position tasks on the two leaf chains reaching furthest to each side,
  their first four joints after the branch (shoulder, elbow), ending at the leaf link;
- **base**: the root link; **IMU**: a frame whose name holds "imu", if any (one on
  the root link first; one behind joints, a chest IMU, is mounted through the
  measured joint angles);
  **ankle F/T frame**: a frame of the foot named with "ft", else the foot link;
- **nominal posture, com_height, step width and lengths, servo gains**:
  :func:`zmpwalk.robots.derive.derive_missing` (bent-knee posture inside the
  joint limits, the legs' reach by bisection).

What it cannot decide (a leg without six joints, a foot without collision
geometry, no bent-knee posture inside the limits) is written as an ``ASK``
comment in the file and listed in :attr:`InitResult.notes`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from zmpwalk import __version__
from zmpwalk.constants import SIDES
from zmpwalk.exceptions import InvalidParameter, RobotDescriptionError
from zmpwalk.footsteps.footstep import SoleShape
from zmpwalk.robots.description import (
    SETTINGS,
    Limb,
    RobotDescription,
    Sole,
    example_robot_data_dir,
)
from zmpwalk.robots.meshes import link_collision_points
from zmpwalk.robots.model import ROOT_JOINT
from zmpwalk.robots.urdf_file import check_urdf_file

FOOTPRINT_DEPTH = 0.005
"""[m] collision points this close above a foot's lowest one form its footprint"""
ARM_JOINTS = 4
"""joints of an arm's position task: the shoulder's and the elbow"""


@dataclass(frozen=True)
class InitResult:
    """What ``robot init`` wrote: the YAML text, the description it loads as, and notes."""

    text: str
    description: RobotDescription | None
    """None when the file asks for something before it can load"""
    notes: tuple[str, ...]


@dataclass
class _Foot:
    side: str
    joint: int
    link: str
    chain: list[str]
    sole_offset: np.ndarray
    sole_rpy: np.ndarray
    shape: SoleShape
    measured: bool


def _urdf_value(urdf: Path) -> str:
    """How the description names the URDF: example-robot-data:<path> when it is there."""
    try:
        erd = example_robot_data_dir()
        rel = urdf.resolve().relative_to(erd.resolve())
        return f"example-robot-data:{rel.as_posix()}"
    except (RobotDescriptionError, ValueError):
        return str(urdf.resolve())


def _body_frames(m: pin.Model) -> dict[str, int]:
    return {f.name: i for i, f in enumerate(m.frames) if f.type == pin.FrameType.BODY}


def _lowest_points(
    m: pin.Model, d: pin.Data, points: dict[str, np.ndarray]
) -> dict[int, tuple[float, str]]:
    """Per moving joint: the lowest world z of its links' geometry (or origins), and that link."""
    out: dict[int, tuple[float, str]] = {}
    for name, fid in _body_frames(m).items():
        f = m.frames[fid]
        if f.parentJoint <= 1:
            continue
        M = d.oMf[fid]
        if name in points:
            z = float((points[name] @ M.rotation.T + M.translation)[:, 2].min())
        else:
            z = float(M.translation[2])
        if f.parentJoint not in out or z < out[f.parentJoint][0] - 1e-9:
            out[f.parentJoint] = (z, name)
    return out


def _feet(
    m: pin.Model, d: pin.Data, points: dict[str, np.ndarray], notes: list[str]
) -> dict[str, _Foot]:
    lowest = _lowest_points(m, d, points)
    if not lowest:
        raise RobotDescriptionError("urdf: no link hangs from a moving joint: no legs to walk on")
    order = sorted(lowest, key=lambda j: (round(lowest[j][0], 4), -len(m.supports[j])))
    first = order[0]
    second = next(
        (j for j in order[1:] if first not in m.supports[j] and j not in m.supports[first]), None
    )
    if second is None:
        raise RobotDescriptionError(
            f"urdf: no second leg beside the lowest link {lowest[first][1]!r}"
        )
    feet = {}
    for joint in (first, second):
        chain = [m.names[j] for j in list(m.supports[joint])[2:]]
        if len(chain) > 6:
            notes.append(
                f"the leg to {lowest[joint][1]!r} has {len(chain)} joints; the first six are the "
                f"leg ({chain[6:]} held at the nominal posture, the foot is {chain[5]!r}'s link)"
            )
            joint = m.getJointId(chain[5])
            chain = chain[:6]
        y = float(d.oMi[joint].translation[1])
        side = "left" if y > 0 else "right"
        feet[side] = _Foot(
            side, joint, "", chain, np.zeros(3), np.zeros(3), SoleShape(0.2, 0.1), True
        )
    if set(feet) != set(SIDES):
        raise RobotDescriptionError(
            "urdf: the two lowest links are on the same side of the root link"
        )
    leg = float(
        np.linalg.norm(
            d.oMi[feet["left"].joint].translation
            - d.oMi[m.getJointId(feet["left"].chain[0])].translation
        )
    )
    for foot in feet.values():
        _sole_of(m, d, points, foot, leg, notes)
    return feet


def _sole_of(
    m: pin.Model,
    d: pin.Data,
    points: dict[str, np.ndarray],
    foot: _Foot,
    leg: float,
    notes: list[str],
) -> None:
    """The footprint rectangle and bottom plane of a foot, as a sole on its link."""
    frames = [(n, i) for n, i in _body_frames(m).items() if m.frames[i].parentJoint == foot.joint]
    # the link that the joint moves (its child), then links fixed to it
    link, lid = min(frames, key=lambda x: np.linalg.norm(m.frames[x[1]].placement.translation))
    foot.link = link
    world = [
        points[n] @ d.oMf[i].rotation.T + d.oMf[i].translation for n, i in frames if n in points
    ]
    M = d.oMf[lid]
    if not world:
        foot.measured = False
        length = round(0.35 * leg, 3)
        foot.shape = SoleShape(length, round(0.5 * length, 3))
        foot.sole_offset = np.zeros(3)
        notes.append(
            f"ASK: {link!r} has no collision geometry: the {foot.side} sole is at its origin, "
            f"{foot.shape.length} x {foot.shape.width} m from the leg length; measure the foot"
        )
    else:
        pts = np.vstack(world)
        zmin = pts[:, 2].min()
        bottom = pts[pts[:, 2] < zmin + FOOTPRINT_DEPTH]
        lo, hi = bottom[:, :2].min(axis=0), bottom[:, :2].max(axis=0)
        centre = np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), zmin])
        length, width = round(float(hi[0] - lo[0]), 3), round(float(hi[1] - lo[1]), 3)
        if width > length:
            ankle = d.oMi[foot.joint].translation
            centre[:2] = ankle[:2]
            length, width = width, length
            notes.append(
                f"the footprint of {link!r} is wider (y) than long (x): its collision geometry is "
                f"probably turned; the {foot.side} sole is {length} m long along x, centred under "
                "the ankle: check it"
            )
        foot.shape = SoleShape(length, width)
        foot.sole_offset = M.actInv(centre)
    foot.sole_rpy = pin.rpy.matrixToRpy(M.rotation.T)


def _children(m: pin.Model) -> dict[int, list[int]]:
    out: dict[int, list[int]] = {j: [] for j in range(m.njoints)}
    for j in range(2, m.njoints):
        out[m.parents[j]].append(j)
    return out


def _arms(m: pin.Model, d: pin.Data, legs: set[str]) -> dict[str, tuple[list[str], str]]:
    """The two leaf chains reaching furthest to each side: (joints, end frame) per side."""
    kids = _children(m)
    leaves = [j for j in range(2, m.njoints) if not kids[j] and m.names[j] not in legs]
    leaves = [j for j in leaves if not any(m.names[a] in legs for a in m.supports[j])]
    if len(leaves) < 2:
        return {}
    y = {j: float(d.oMi[j].translation[1]) for j in leaves}
    left, right = max(leaves, key=y.get), min(leaves, key=y.get)  # type: ignore[arg-type]
    if y[left] <= 0 or y[right] >= 0:
        return {}
    out = {}
    for side, leaf, other in (("left", left, right), ("right", right, left)):
        shared = set(m.supports[other])
        chain = [j for j in list(m.supports[leaf])[2:] if j not in shared]
        chain = [j for j in chain if m.joints[j].nq == 1]
        if len(chain) < 3:
            continue
        bodies = _body_frames(m)
        ends = [
            (float(np.linalg.norm(m.frames[i].placement.translation)), n)
            for n, i in bodies.items()
            if m.frames[i].parentJoint == leaf
        ]
        if not ends:
            continue
        end = max(ends)[1]
        out[side] = ([m.names[j] for j in chain[:ARM_JOINTS]], end)
    return out


def _imu(m: pin.Model) -> str | None:
    """A frame named with "imu", if any: on the root link first, then body frames, then
    by name (the estimator turns an IMU behind joints into the root's orientation
    through the measured joint angles)."""
    found = [
        (f.parentJoint != ROOT_JOINT, f.type != pin.FrameType.BODY, f.name)
        for f in m.frames
        if "imu" in f.name.lower()
    ]
    return min(found)[2] if found else None


def _ft_frame(m: pin.Model, foot: _Foot) -> str:
    on_foot = [
        f.name for f in m.frames if f.parentJoint == foot.joint and f.type == pin.FrameType.BODY
    ]
    ft = [
        n
        for n in on_foot
        if "ft" in n.lower().replace("left", "").replace("right", "").replace("foot", "")
    ]
    return ft[0] if ft else foot.link


def init_description(
    urdf: str | Path, package_dirs: Sequence[str | Path] = (), out: Path | None = None
) -> InitResult:
    """A description of the robot of ``urdf`` (see the module docstring).

    ``out`` is where the YAML will be written (paths in it are then relative to
    it where possible); nothing is written here.
    """
    path = Path(urdf)
    if not path.is_file():
        raise RobotDescriptionError(f"urdf: {path} is not a file")
    dirs = tuple(Path(p).resolve() for p in package_dirs)
    if path.suffix.lower() in (".yaml", ".yml"):
        raise RobotDescriptionError(
            f"urdf: {path} is a YAML file; robot init reads a URDF (robot check reads a "
            "description)"
        )
    check_urdf_file(path)
    try:
        m = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError) as err:
        raise RobotDescriptionError(
            f"urdf: {path} does not parse ({str(err).strip().splitlines()[0]})"
        ) from err
    d = m.createData()
    pin.framesForwardKinematics(m, d, pin.neutral(m))
    notes: list[str] = []
    points = link_collision_points(path, dirs)
    feet = _feet(m, d, points, notes)
    base = next(
        f.name for f in m.frames if f.type == pin.FrameType.BODY and f.parentJoint == ROOT_JOINT
    )
    legs = {j for f in feet.values() for j in f.chain}
    arms = _arms(m, d, legs)
    if len(arms) < 2:
        notes.append("no two arms found: the description has legs only (other joints held)")
    forward = _forward_sign(m, d, points, feet)
    if forward < 0:
        notes.append(
            f"the feet reach further along -x of {base!r} than +x: zmpwalk walks along the root "
            "link's +x, which for this robot may be backwards"
        )
    sole_name = {
        s: f"{s}_sole" if not m.existFrame(f"{s}_sole") else f"zmpwalk_{s}_sole" for s in SIDES
    }
    limbs = []
    for side in SIDES:
        f = feet[side]
        if len(f.chain) < 6:
            notes.append(f"ASK: the {side} leg has {len(f.chain)} joints; zmpwalk needs six")
        limbs.append(Limb(f"{side}_leg", sole_name[side], tuple(f.chain), "pose"))
    for side in SIDES:
        if side in arms:
            joints, end = arms[side]
            limbs.append(Limb(f"{side}_arm", end, tuple(joints), "position"))
    soles: dict[str, Sole] = {
        side: Sole(
            sole_name[side],
            feet[side].shape,
            _ft_frame(m, feet[side]),
            feet[side].link,
            tuple(float(x) for x in feet[side].sole_offset),  # type: ignore[arg-type]
            tuple(float(x) for x in feet[side].sole_rpy),  # type: ignore[arg-type]
        )
        for side in SIDES
    }
    name = path.stem
    desc = RobotDescription(
        name=name,
        urdf=path.resolve(),
        base_frame=base,
        com_height=math.nan,
        soles=soles,
        limbs=tuple(limbs),
        imu_frame=_imu(m),
        package_dirs=dirs,
    )
    loaded: RobotDescription | None = None
    if not any(n.startswith("ASK: the") for n in notes):
        from zmpwalk.robots.derive import derive_missing

        try:
            loaded = derive_missing(desc, (*SETTINGS, "nominal_posture"))
        except RobotDescriptionError as err:
            notes.append(f"ASK: {err}")
    if loaded is not None and forward > 0 and _knees_point(loaded) < 0:
        notes.append(
            f"the bent knees point along -x of {base!r}: the robot faces -x (zmpwalk's left "
            "leg, on +y, is its right); zmpwalk walks along the root link's +x, so a positive "
            "step walks it backwards (a negative --step-length walks it forwards)"
        )
    text = _yaml(loaded or desc, path, dirs, notes, out, loaded is not None, m)
    return InitResult(text, loaded, tuple(notes))


def _knees_point(desc: RobotDescription) -> float:
    """Mean x (root link) of the knees ahead of their hip-ankle lines in the nominal posture.

    A bent knee points the way the robot faces (iCub's root link has x backwards).
    """
    from zmpwalk.robots.derive import leg_geometry
    from zmpwalk.robots.model import RobotModel

    robot = RobotModel(desc)
    m = robot.model
    robot.update(robot.q_nominal)
    total = 0.0
    for side in SIDES:
        g = leg_geometry(robot, side, robot.q_nominal)
        hip = robot.data.oMi[m.getJointId(g.joints[0])].translation
        knee = robot.data.oMi[m.getJointId(g.knee)].translation
        ankle = robot.data.oMi[m.getJointId(g.joints[-1])].translation
        total += 0.5 * float(knee[0] - 0.5 * (hip[0] + ankle[0]))
    return total


def _forward_sign(
    m: pin.Model, d: pin.Data, points: dict[str, np.ndarray], feet: dict[str, _Foot]
) -> float:
    """+1 when the footprints extend further ahead of the ankles along the root's +x."""
    total = 0.0
    for f in feet.values():
        ankle = d.oMi[f.joint].translation[0]
        centre = d.oMf[m.getFrameId(f.link)].act(f.sole_offset)[0]
        total += centre - ankle
    return 1.0 if total >= -0.02 else -1.0


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _rel(p: Path, out: Path | None) -> str:
    if out is None:
        return str(p)
    import os

    try:
        rel = os.path.relpath(p, out.resolve().parent)
    except ValueError:
        return str(p)
    return str(p) if rel.startswith("..") else rel


def _yaml(
    desc: RobotDescription,
    urdf: Path,
    dirs: tuple[Path, ...],
    notes: list[str],
    out: Path | None,
    complete: bool,
    m: pin.Model,
) -> str:
    """The description as commented YAML (``yaml.safe_load`` reads it back)."""
    urdf_value = _urdf_value(urdf)
    if not urdf_value.startswith("example-robot-data:"):
        urdf_value = _rel(urdf.resolve(), out)
    lines = [
        f"# Robot description written by `zmpwalk robot init` from {urdf.name} (zmpwalk "
        f"{__version__}).",
        "# Lengths [m], angles [rad]. Every value is an estimate from the URDF: check it with",
        "# `zmpwalk robot check` and edit what is wrong (docs/robots.md).",
    ]
    lines += [f"# NOTE: {n}" for n in notes]
    lines += [
        f"name: {desc.name}",
        f"urdf: {urdf_value}",
    ]
    if dirs:
        lines.append("package_dirs: [" + ", ".join(_rel(p, out) for p in dirs) + "]")
    lines.append(
        f"base_frame: {desc.base_frame}        # root link: the body frame of the resolution"
    )
    if desc.imu_frame:
        lines.append(f"imu_frame: {desc.imu_frame}")
    else:
        lines.append("# imu_frame: none found; the IMU is simulated at the base frame")
    if complete:
        lines += [
            f"com_height: {desc.com_height:g}         # CoM above the soles in the nominal posture",
            f"step_width: {desc.step_width:g}         # sole distance in the nominal posture",
            f"step_length: {desc.step_length:g}        # default step: half of max_step_length",
            f"max_step_length: {desc.max_step_length:g}    # longest 2-step walk resolved with the knees bent >= 0.2 rad",
            f"max_step_width: {desc.max_step_width:g}     # widest sidestep stance resolved the same way",
            f"servo: {{kp: {desc.servo_kp:g}, kd: {desc.servo_kd:g}}}  # bundled robot's gains x mass x leg length",
        ]
    else:
        lines.append(
            "# com_height, step_width, step_length, max_step_length, max_step_width, servo: derived "
            "at load when absent"
        )
    lines.append("soles:                     # frames zmpwalk creates on the foot links")
    for side in SIDES:
        s = desc.soles[side]
        o = ", ".join(_fmt(x) for x in s.offset)
        r = ", ".join(_fmt(x) for x in s.rpy)
        named = "" if s.frame == f"{side}_sole" else f"name: {s.frame}, "
        lines.append(
            f"  {side}: {{{named}parent: {s.parent}, offset: [{o}], rpy: [{r}],\n"
            f"         length: {s.shape.length:g}, width: {s.shape.width:g}, ankle_ft_frame: {s.ankle_ft_frame}}}"
        )
    lines.append("limbs:")
    for limb in desc.limbs:
        lines.append(f"  - name: {limb.name}")
        lines.append(f"    end_frame: {limb.end_frame}")
        lines.append(
            f"    task: {limb.task}"
            + (
                "              # sole pose (6-D)"
                if limb.task == "pose"
                else "          # hand position (3-D)"
            )
        )
        lines.append(f"    joints: [{', '.join(limb.joints)}]")
    if complete:
        lines.append("nominal_posture:            # bent knees, inside the joint limits")
        for j, v in desc.nominal_posture.items():
            if abs(v) > 1e-12:
                iq = m.joints[m.getJointId(j)].idx_q
                lines.append(
                    f"  {j}: {v:.6f}   # limits [{m.lowerPositionLimit[iq]:.4g}, {m.upperPositionLimit[iq]:.4g}]"
                )
    else:
        lines.append(
            "# nominal_posture: ASK (derived at load when absent: bent knees inside the limits)"
        )
    return "\n".join(lines) + "\n"


def write_description(
    urdf: str | Path, out: str | Path, package_dirs: Sequence[str | Path] = ()
) -> InitResult:
    """:func:`init_description`, written to ``out`` (refused: the URDF itself, a folder,
    a file in a folder that is not one)."""
    target = Path(out)
    if target.exists() and target.resolve() == Path(urdf).resolve():
        raise InvalidParameter("out", f"{target} is the URDF itself; name a .yaml file")
    if target.is_dir():
        raise InvalidParameter("out", f"{target} is a folder; name a .yaml file in it")
    if not target.parent.exists():
        raise InvalidParameter("out", f"{target.parent} does not exist")
    if not target.parent.is_dir():
        raise InvalidParameter("out", f"{target.parent} is not a folder")
    result = init_description(urdf, package_dirs, target)
    target.write_text(result.text, encoding="utf-8")
    if result.description is not None:
        result = dataclasses.replace(
            result, description=dataclasses.replace(result.description, source=target.resolve())
        )
    return result
