"""A robot as zmpwalk sees it: a pinocchio model with a free-flyer base and limbs.

Configuration ``q`` is pinocchio's: base position [m] and quaternion (x, y, z, w)
of the body frame in world, then the joint angles [rad]. Velocities used here are
world-frame: ``v_b`` [m/s] and ``omega_b`` [rad/s] of the body frame, expressed in
world axes, and joint rates [rad/s].
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from zmpwalk.exceptions import RobotDescriptionError
from zmpwalk.robots.description import Limb, RobotDescription, Sole
from zmpwalk.robots.urdf_file import check_urdf_file


@dataclass(frozen=True)
class LimbIndex:
    """Where a limb lives in pinocchio's vectors."""

    limb: Limb
    frame_id: int
    idx_q: np.ndarray | slice  # indices into q (a slice when contiguous)
    idx_v: np.ndarray | slice  # indices into v (a slice when contiguous)


def _as_slice(idx: list[int]) -> np.ndarray | slice:
    """A slice for contiguous increasing indices (a view, cheaper to take), else an array."""
    if idx and all(b == a + 1 for a, b in itertools.pairwise(idx)):
        return slice(idx[0], idx[-1] + 1)
    return np.array(idx)


def _names_hint(names: list[str], wanted: str = "", limit: int = 12) -> str:
    """The names, the nearest first ("did you mean"), cut after ``limit``."""
    import difflib

    near = difflib.get_close_matches(wanted, names, n=3, cutoff=0.5) if wanted else []
    hint = f"did you mean {', '.join(repr(n) for n in near)}? " if near else ""
    shown = ", ".join(names[:limit])
    return hint + shown + (f", ... ({len(names)} in all)" if len(names) > limit else "")


def sole_placement(sole: Sole) -> pin.SE3:
    """Placement of a created sole frame in its parent link's frame."""
    return pin.SE3(pin.rpy.rpyToMatrix(*sole.rpy), np.array(sole.offset))


def _add_sole_frame(m: pin.Model, sole: Sole, parent_id: int, side: str) -> None:
    """The frame ``sole.frame`` on link ``sole.parent`` (an operational frame)."""
    if m.existFrame(sole.frame):
        raise RobotDescriptionError(
            f"soles.{side}: the URDF already has a frame {sole.frame!r}; give "
            f"{{frame: {sole.frame}}} instead of parent and offset"
        )
    parent = m.frames[parent_id]
    placement = parent.placement * sole_placement(sole)
    m.addFrame(
        pin.Frame(sole.frame, parent.parentJoint, parent_id, placement, pin.FrameType.OP_FRAME)
    )


ROOT_JOINT = 1
"""pinocchio's index of the free-flyer root joint (0 is the universe)"""


class RobotModel:
    """Pinocchio model and data of a described robot, with limb bookkeeping."""

    def __init__(self, description: RobotDescription) -> None:
        self.description = description
        check_urdf_file(Path(description.urdf))
        try:
            self.model = pin.buildModelFromUrdf(str(description.urdf), pin.JointModelFreeFlyer())
        except (RuntimeError, ValueError) as err:
            raise RobotDescriptionError(
                f"urdf: {description.urdf} does not parse ({str(err).strip().splitlines()[0]})"
            ) from err
        m = self.model
        link_frames = [f.name for f in m.frames if f.type == pin.FrameType.BODY]
        link_frames += [f.name for f in m.frames if f.type == pin.FrameType.OP_FRAME]
        joint_names = list(m.names)[2:]  # skip 'universe' and the free flyer
        self.joint_names = tuple(joint_names)

        def frame_id(name: str, field: str) -> int:
            if not m.existFrame(name):
                raise RobotDescriptionError(
                    f"{field}: frame {name!r} is not in {description.urdf.name}; link frames: "
                    f"{_names_hint(link_frames, name)}"
                )
            return m.getFrameId(name)

        for side, sole in description.soles.items():
            if sole.parent is not None:
                _add_sole_frame(m, sole, frame_id(sole.parent, f"soles.{side}.parent"), side)
        self.data = self.model.createData()

        self.base_frame_id = frame_id(description.base_frame, "base_frame")
        if m.frames[self.base_frame_id].parentJoint != ROOT_JOINT:
            raise RobotDescriptionError(
                f"base_frame: {description.base_frame!r} must be the URDF's root link"
            )
        self.sole_frame_ids = {
            side: frame_id(s.frame, f"soles.{side}.frame") for side, s in description.soles.items()
        }
        self.ankle_ft_frame_ids = {
            side: frame_id(s.ankle_ft_frame, f"soles.{side}.ankle_ft_frame")
            for side, s in description.soles.items()
            if s.ankle_ft_frame
        }
        self.imu_frame_id = (
            frame_id(description.imu_frame, "imu_frame") if description.imu_frame else None
        )
        if self.imu_frame_id is not None and m.frames[self.imu_frame_id].parentJoint == 0:
            raise RobotDescriptionError(
                f"imu_frame: {description.imu_frame!r} is a world frame, not on the robot: "
                "name a frame on one of its links"
            )
        for side in description.soles:
            if description.leg(side).task != "pose":
                raise RobotDescriptionError(f"limbs: the {side} leg's task must be 'pose'")
        self.limbs: dict[str, LimbIndex] = {}
        used: set[str] = set()
        for limb in description.limbs:
            fid = frame_id(limb.end_frame, f"limbs.{limb.name}.end_frame")
            iq, iv = [], []
            support = set(m.supports[m.frames[fid].parentJoint])
            for j in limb.joints:
                if not m.existJointName(j):
                    raise RobotDescriptionError(
                        f"limbs.{limb.name}.joints: joint {j!r} is not in {description.urdf.name}; "
                        f"joints: {_names_hint(joint_names, j)}"
                    )
                if j in used:
                    raise RobotDescriptionError(f"limbs.{limb.name}.joints: {j!r} is in two limbs")
                jid = m.getJointId(j)
                if m.joints[jid].nq != 1 or m.joints[jid].nv != 1:
                    raise RobotDescriptionError(
                        f"limbs.{limb.name}.joints: {j!r} is not a 1-DoF joint"
                    )
                if jid not in support:
                    raise RobotDescriptionError(
                        f"limbs.{limb.name}.joints: {j!r} does not move {limb.end_frame!r}"
                    )
                used.add(j)
                iq.append(m.joints[jid].idx_q)
                iv.append(m.joints[jid].idx_v)
            if len(iv) < limb.task_dim and limb.task == "pose":
                raise RobotDescriptionError(
                    f"limbs.{limb.name}: a pose task needs 6 joints, got {len(iv)}"
                )
            self.limbs[limb.name] = LimbIndex(limb, fid, _as_slice(iq), _as_slice(iv))
        q = pin.neutral(m)
        for name, value in description.nominal_posture.items():
            if not m.existJointName(name):
                raise RobotDescriptionError(
                    f"nominal_posture: joint {name!r} is not in {description.urdf.name}; joints: "
                    f"{_names_hint(joint_names, name)}"
                )
            iq = m.joints[m.getJointId(name)].idx_q
            lo, hi = m.lowerPositionLimit[iq], m.upperPositionLimit[iq]
            if not lo - 1e-9 <= value <= hi + 1e-9:
                raise RobotDescriptionError(
                    f"nominal_posture.{name}: {value:g} rad is outside the joint limits "
                    f"[{lo:g}, {hi:g}] rad"
                )
            q[iq] = value
        self.q_nominal = q
        self.lower = m.lowerPositionLimit.copy()
        self.upper = m.upperPositionLimit.copy()
        self.velocity_limit = m.velocityLimit.copy()
        self.effort_limit = m.effortLimit.copy()
        self.mass = float(pin.computeTotalMass(m))
        self.Jcom = np.zeros((3, m.nv))

    # ---------------------------------------------------------------- kinematics
    def update(self, q: np.ndarray) -> None:
        """Forward kinematics, frame placements, joint Jacobians, CoM and its Jacobian at ``q``.

        ``jacobianCenterOfMass`` runs the kinematics and fills ``data.J`` (the joint
        Jacobians in world) on the way, so no separate ``computeJointJacobians``.
        """
        m, d = self.model, self.data
        self.Jcom = pin.jacobianCenterOfMass(m, d, q, False)
        pin.updateFramePlacements(m, d)

    @property
    def com(self) -> np.ndarray:
        """Whole-body CoM in world [m] (after :meth:`update`)."""
        return self.data.com[0]

    def frame_pose(self, frame_id: int) -> tuple[np.ndarray, np.ndarray]:
        """Position [m] and rotation matrix of a frame in world (after :meth:`update`)."""
        M = self.data.oMf[frame_id]
        return M.translation, M.rotation

    def base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        return self.frame_pose(self.base_frame_id)

    def frame_jacobian(self, frame_id: int) -> np.ndarray:
        """(6, nv) Jacobian of a frame: origin velocity and angular velocity in world axes."""
        return pin.getFrameJacobian(self.model, self.data, frame_id, pin.LOCAL_WORLD_ALIGNED)

    def joint_q(self, q: np.ndarray) -> np.ndarray:
        """Joint angles (everything after the free flyer) [rad]."""
        return q[7:]

    def configuration(
        self, base_position: np.ndarray, base_rotation: np.ndarray, joints: np.ndarray
    ) -> np.ndarray:
        """Pinocchio configuration from a base pose in world and joint angles."""
        quat = pin.Quaternion(base_rotation).coeffs()  # x, y, z, w
        return np.concatenate([base_position, quat, joints])

    def __repr__(self) -> str:
        return (
            f"RobotModel({self.description.name!r}, {self.model.nv - 6} joints, mass={self.mass:.2f} kg, "
            f"limbs={list(self.limbs)})"
        )


def load_robot(robot: str) -> RobotModel:
    """Load 'bundled', 'talos' or a description file path."""
    from zmpwalk.robots.description import load_description

    return RobotModel(load_description(robot))
