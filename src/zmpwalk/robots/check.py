"""``robot check``: what zmpwalk makes of a description, and what looks wrong.

:func:`check_robot` loads the description and its model and reports mass, height,
CoM height, hip width, sole size, the per-robot settings (given or derived), the
frames by kind, the joint limits and the nominal posture, and warnings: a joint
of the nominal posture within :data:`NEAR_LIMIT` of a limit, a sole above the
lowest collision point of its foot, a leg without six joints, a left sole on the
base's -y side.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from zmpwalk.constants import SIDES
from zmpwalk.robots.description import SETTINGS, load_description
from zmpwalk.robots.meshes import link_collision_points, links_with_collision, missing_meshes
from zmpwalk.robots.model import RobotModel

NEAR_LIMIT = 0.02
"""[rad] a nominal joint this close to a limit is warned about"""
SOLE_TOLERANCE = 0.002
"""[m] geometry of a foot this far below its sole plane is warned about"""


@dataclass(frozen=True)
class RobotCheck:
    """The report of :func:`check_robot`: its text and the warnings in it."""

    text: str
    warnings: tuple[str, ...]
    mass: float
    height: float
    com_height: float
    hip_width: float


def check_robot(description: str | Path, full: bool = False) -> RobotCheck:
    """Check a description file (or 'bundled', 'talos'); ``full`` lists every frame."""
    desc = load_description(description)
    robot = RobotModel(desc)
    m = robot.model
    robot.update(robot.q_nominal)
    warnings: list[str] = []
    sole_z: dict[str, float] = {
        s: float(robot.frame_pose(robot.sole_frame_ids[s])[0][2]) for s in SIDES
    }
    ground = min(sole_z.values())
    # the links that move with each sole (on its joint)
    foot_links = {
        s: {
            f.name
            for f in m.frames
            if f.type == pin.FrameType.BODY
            and f.parentJoint == m.frames[robot.sole_frame_ids[s]].parentJoint
        }
        for s in SIDES
    }
    # height: the highest collision point (or frame origin) above the soles
    points = link_collision_points(desc.urdf, desc.package_dirs)
    top = max(float(robot.data.oMf[i].translation[2]) for i in range(len(m.frames)))
    for i, f in enumerate(m.frames):
        if f.type == pin.FrameType.BODY and f.name in points:
            M = robot.data.oMf[i]
            w = points[f.name] @ M.rotation.T + M.translation
            top = max(top, float(w[:, 2].max()))
            for side in (s for s in SIDES if f.name in foot_links[s]):
                below = sole_z[side] - float(w[:, 2].min())
                if below > SOLE_TOLERANCE:
                    warnings.append(
                        f"soles.{side}: {f.name!r} reaches {below * 1e3:.1f} mm below the sole "
                        "plane (the sole is not the foot's lowest point)"
                    )
    hips = [robot.data.oMi[m.getJointId(desc.leg(s).joints[0])].translation for s in SIDES]
    _, R_b = robot.base_pose()
    hip_width = float(abs(R_b[:, 1] @ (hips[0] - hips[1])))
    left_y = R_b[:, 1] @ (
        robot.frame_pose(robot.sole_frame_ids["left"])[0]
        - robot.frame_pose(robot.sole_frame_ids["right"])[0]
    )
    if left_y < 0:
        warnings.append("soles.left: the left sole is on the base's -y side of the right one")
    for side in SIDES:
        leg = desc.leg(side)
        if len(leg.joints) != 6:
            warnings.append(f"limbs.{leg.name}: {len(leg.joints)} joints; a leg needs six")
    for missing in missing_meshes(desc.urdf, desc.package_dirs):
        then = "walks and stands refuse the robot" if missing.fatal else "a stand-in is drawn"
        warnings.append(f"urdf: {missing} ({then})")
    colliding = links_with_collision(desc.urdf)
    for side in SIDES:
        foot = m.frames[m.frames[robot.sole_frame_ids[side]].parentFrame].name
        if not foot_links[side] & colliding:
            warnings.append(
                f"soles.{side}: no collision geometry on the sole's link {foot!r}: in MuJoCo "
                "the foot would not touch the floor"
            )
    from zmpwalk.kinematics.reach import highest_com  # (kinematics builds on robots)

    highest = highest_com(robot)
    if desc.com_height >= highest:
        warnings.append(
            f"com_height: {desc.com_height:g} m is not below {highest:.3f} m, the CoM height "
            "with the legs straight: walks and stands are refused"
        )
    lines = [
        f"robot {desc.name} ({desc.urdf})",
        f"mass {robot.mass:.2f} kg, height {top - ground:.3f} m (nominal posture, soles to top)",
        f"CoM height {float(robot.com[2]) - ground:.3f} m in the nominal posture, "
        f"{highest:.3f} m with the legs straight; walking com_height {desc.com_height:g} m",
        f"hip width {hip_width:.3f} m (first leg joints), sole {desc.soles['left'].shape.length:g} x "
        f"{desc.soles['left'].shape.width:g} m",
        "settings (derived when not in the file):",
    ]
    for key in SETTINGS:
        mark = "derived" if key in desc.derived else "given"
        lines.append(f"  {key}: {getattr(desc, key):g} ({mark})")
    kinds = {
        "links": pin.FrameType.BODY,
        "operational frames": pin.FrameType.OP_FRAME,
        "joint frames": pin.FrameType.JOINT,
        "fixed-joint frames": pin.FrameType.FIXED_JOINT,
        "sensor frames": pin.FrameType.SENSOR,
    }
    lines.append("frames by kind:")
    for label, kind in kinds.items():
        names = [f.name for f in m.frames if f.type == kind]
        if not names:
            continue
        shown = names if full or label in ("links", "operational frames") else names[:8]
        more = (
            "" if len(shown) == len(names) else f", ... (robot check --full lists all {len(names)})"
        )
        lines.append(f"  {label} ({len(names)}): {', '.join(shown)}{more}")
    lines.append(
        "joints: nominal [rad] within limits [lower, upper] rad, velocity rad/s, effort N m"
    )
    for name in robot.joint_names:
        jid = m.getJointId(name)
        iq, iv = m.joints[jid].idx_q, m.joints[jid].idx_v
        q, lo, hi = robot.q_nominal[iq], m.lowerPositionLimit[iq], m.upperPositionLimit[iq]
        limb = next((lb.name for lb in desc.limbs if name in lb.joints), "held")
        lines.append(
            f"  {name:28s} {q:8.4f} in [{lo:8.4f}, {hi:8.4f}]  v {m.velocityLimit[iv]:6.2f}  "
            f"tau {m.effortLimit[iv]:7.1f}  ({limb})"
        )
        if hi > lo and min(q - lo, hi - q) < NEAR_LIMIT:
            bound = lo if q - lo < hi - q else hi
            warnings.append(
                f"nominal_posture.{name}: {q:.4f} rad is within {NEAR_LIMIT} rad of its limit {bound:g}"
            )
    if not np.all(np.isfinite(robot.q_nominal)):
        warnings.append("nominal_posture: not finite")
    lines.append(f"warnings ({len(warnings)}):")
    lines += [f"  {w}" for w in warnings] or ["  none"]
    return RobotCheck(
        "\n".join(lines) + "\n",
        tuple(warnings),
        robot.mass,
        top - ground,
        float(robot.com[2]) - ground,
        hip_width,
    )
