"""State estimation from sensors: measured ZMP (ankle F/T) and CoM (encoders, IMU, stance foot).

Frames: a sole frame sits at the centre of the sole, z up out of the ground.
Wrenches are (force [N], moment [N m]). Per-foot arrays have two rows: left, right.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numba import njit

from zmpwalk.constants import GRAVITY, SIDES
from zmpwalk.planar import yaw_of, yaw_rotation_3d
from zmpwalk.robots.model import ROOT_JOINT, RobotModel


@dataclass(frozen=True)
class FootSensor:
    """Where an ankle F/T sensor sits and what hangs below it."""

    sensor_in_sole: pin.SE3
    """placement of the sensor frame in the sole frame"""
    foot_mass: float
    """mass below the sensor [kg]"""
    foot_com_in_sole: np.ndarray
    """its CoM in the sole frame [m], (3,)"""


@njit(cache=True)
def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@njit(cache=True)
def ground_wrench_in_sole(
    force_in_sensor: np.ndarray,
    torque_in_sensor: np.ndarray,
    sensor_rotation: np.ndarray,
    sensor_position: np.ndarray,
    foot_mass: float,
    foot_com: np.ndarray,
    gravity_in_sole: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Ground reaction (force, moment) on the foot, in the sole frame, about the sole origin.

    The sensor (rotation and position in the sole frame) measures the wrench the
    leg (parent) exerts on the foot (child), about the sensor origin, in the sensor
    frame (MuJoCo's force/torque sensor convention). Quasi-statically, ground + leg
    + foot weight = 0; the foot weighs ``foot_mass`` at ``foot_com`` (sole frame).
    """
    f_leg = np.zeros(3)
    m_leg = np.zeros(3)
    for i in range(3):
        for j in range(3):
            f_leg[i] += sensor_rotation[i, j] * force_in_sensor[j]
            m_leg[i] += sensor_rotation[i, j] * torque_in_sensor[j]
    m_leg += _cross(sensor_position, f_leg)
    f_w = foot_mass * gravity_in_sole
    m_w = _cross(foot_com, f_w)
    return -f_leg - f_w, -m_leg - m_w


@njit(cache=True)
def zmp_kernel(
    forces: np.ndarray,
    torques: np.ndarray,
    sensor_rotations: np.ndarray,
    sensor_positions: np.ndarray,
    foot_masses: np.ndarray,
    foot_coms: np.ndarray,
    sole_positions: np.ndarray,
    sole_rotations: np.ndarray,
    gravity: float,
    min_normal_force: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-foot CoP and the combined ZMP (world x, y) from both feet's F/T readings.

    Rows: left, right. A foot is loaded above ``min_normal_force`` [N]; its CoP on
    the sole plane is (-m_y / f_z, m_x / f_z) in the sole frame, mapped to world
    through the sole's pose; the ZMP is the CoPs' mean weighted by normal force
    (flat ground). Returns (zmp (2,), normal force (2,), CoPs (2, 2)), NaN where
    nothing is loaded.
    """
    zmp = np.zeros(2)
    fz = np.zeros(2)
    cops = np.full((2, 2), np.nan)
    total = 0.0
    for s in range(2):
        R = sole_rotations[s]
        g_sole = np.array([-gravity * R[2, 0], -gravity * R[2, 1], -gravity * R[2, 2]])
        f, m = ground_wrench_in_sole(
            forces[s], torques[s], sensor_rotations[s], sensor_positions[s],
            foot_masses[s], foot_coms[s], g_sole,
        )  # fmt: skip
        fz[s] = R[2, 0] * f[0] + R[2, 1] * f[1] + R[2, 2] * f[2]  # world z of the force
        if fz[s] > min_normal_force:
            cx, cy = -m[1] / f[2], m[0] / f[2]
            for a in range(2):
                cops[s, a] = sole_positions[s, a] + R[a, 0] * cx + R[a, 1] * cy
                zmp[a] += fz[s] * cops[s, a]
            total += fz[s]
    for a in range(2):
        zmp[a] = zmp[a] / total if total > 0.0 else np.nan
    return zmp, fz, cops


@dataclass(frozen=True)
class ZmpMeasurement:
    """Measured ZMP and per-foot loads (rows or entries: left, right)."""

    zmp: np.ndarray
    """combined ZMP in world (x, y) [m]; NaN if no foot is loaded"""
    normal_force: np.ndarray
    """ground normal force per foot [N], (2,)"""
    cop: np.ndarray
    """per-foot CoP in world (x, y) [m], (2, 2) (NaN when unloaded)"""


class ZmpEstimator:
    """The ZMP from the two ankle F/T sensors."""

    def __init__(
        self,
        sensors: dict[str, FootSensor],
        gravity: float = GRAVITY,
        min_normal_force: float = 10.0,
    ) -> None:
        self.gravity = gravity
        self.min_normal_force = min_normal_force
        self._R = np.array([sensors[s].sensor_in_sole.rotation for s in SIDES])
        self._t = np.array([sensors[s].sensor_in_sole.translation for s in SIDES])
        self._mass = np.array([sensors[s].foot_mass for s in SIDES], dtype=float)
        self._com = np.array([sensors[s].foot_com_in_sole for s in SIDES], dtype=float)
        # compile (or load) the kernel now, not in the first control tick
        self.measure(
            np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)), np.array([np.eye(3)] * 2)
        )

    def measure(
        self,
        forces: np.ndarray,
        torques: np.ndarray,
        sole_positions: np.ndarray,
        sole_rotations: np.ndarray,
    ) -> ZmpMeasurement:
        """ZMP from F/T readings (2, 3) in the sensor frames and sole poses in world."""
        zmp, fz, cop = zmp_kernel(
            forces, torques, self._R, self._t, self._mass, self._com,
            sole_positions, sole_rotations, self.gravity, self.min_normal_force,
        )  # fmt: skip
        return ZmpMeasurement(zmp=zmp, normal_force=fz, cop=cop)


@dataclass(frozen=True)
class KinematicEstimate:
    """Configuration, CoM and sole poses estimated from encoders, IMU and the stance foot."""

    q: np.ndarray
    com: np.ndarray  # world [m]
    sole_positions: np.ndarray  # world [m], (2, 3) left, right
    sole_rotations: np.ndarray  # sole -> world, (2, 3, 3)


class KinematicEstimator:
    """Floating-base estimate: joint encoders + IMU orientation, anchored at the stance sole.

    The base orientation is the IMU's, turned by the IMU's mounting: fixed on the root
    link (its frame's placement there); on a link behind joints (a chest IMU after the
    torso joints), R_root = R_imu R_ri(q)^T each tick, R_ri(q) the IMU frame's rotation in
    the root link at the measured joint angles (forward kinematics). The base position
    is chosen so that the stance sole sits at its known world position (the planned
    footprint: the stance foot is assumed not to slip). Given the stance sole's planned
    yaw, the whole estimate is also turned about the vertical so that the sole has it
    (the foot is assumed not to turn either): the CoM and the other sole are then placed
    relative to the stance sole as the joints place them, in the plan's frame, whatever
    yaw the IMU reads; tilts are the IMU's.
    """

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        m = robot.model
        imu = robot.imu_frame_id
        self._imu_behind_joints: int | None = None
        """the IMU frame's id when it moves in the root link (None: fixed on it)"""
        self._imu_in_root = np.eye(3)
        """the IMU's fixed rotation in the root link (on the root link, or none: the base)"""
        if imu is not None and m.frames[imu].parentJoint != ROOT_JOINT:
            self._imu_behind_joints = imu
        elif imu is not None:
            self._imu_in_root = m.frames[imu].placement.rotation
        self._sole_ids = [robot.sole_frame_ids[s] for s in SIDES]
        # the last kinematics with the base at the origin: CoM (3,), sole positions (2, 3)
        # and rotations (2, 3, 3), the base oriented by the IMU
        self._com = np.zeros(3)
        self._positions = np.zeros((2, 3))
        self._rotations = np.array([np.eye(3)] * 2)

    def estimate(
        self,
        joints: np.ndarray,
        imu_rotation: np.ndarray,
        stance: str,
        stance_sole_position: np.ndarray,
        stance_yaw: float | None = None,
    ) -> KinematicEstimate:
        """The estimate from the encoders ``joints`` [rad], the IMU frame's orientation
        ``imu_rotation`` (IMU -> world), the stance sole's world position [m] and its
        planned yaw [rad] (world; None: the heading is the IMU's)."""
        m, d = self.model, self.data
        q = np.empty(m.nq)
        q[:3] = 0.0
        q[7:] = joints
        if self._imu_behind_joints is None:
            R_base = imu_rotation @ self._imu_in_root.T
            q[3:7] = pin.Quaternion(R_base).coeffs()
            com, positions, rotations = self._kinematics(q)
        else:
            # kinematics with the root at identity, then the whole tree turned about the
            # root's origin onto the orientation the IMU reads
            q[3:7] = (0.0, 0.0, 0.0, 1.0)
            com, positions, rotations = self._kinematics(q)
            R_ri = pin.updateFramePlacement(m, d, self._imu_behind_joints).rotation
            R_base = imu_rotation @ R_ri.T
            q[3:7] = pin.Quaternion(R_base).coeffs()
            com, positions, rotations = R_base @ com, positions @ R_base.T, R_base @ rotations
        self._com, self._positions, self._rotations = com, positions, rotations
        if stance_yaw is not None:  # turned onto the plan's heading
            Rz = self._heading(stance, stance_yaw)
            com, positions, rotations = Rz @ com, positions @ Rz.T, Rz @ rotations
            q[3:7] = pin.Quaternion(Rz @ R_base).coeffs()
        # every point shifts by the same translation, the one that puts the stance sole
        # where it stands
        shift = stance_sole_position - positions[SIDES.index(stance)]
        q[:3] = shift
        return KinematicEstimate(
            q=q, com=com + shift, sole_positions=positions + shift, sole_rotations=rotations
        )

    def _heading(self, stance: str, stance_yaw: float | None) -> np.ndarray:
        """The rotation about world z (3, 3) that gives the last kinematics' ``stance``
        sole the yaw ``stance_yaw`` [rad] (None: identity)."""
        if stance_yaw is None:
            return np.eye(3)
        return yaw_rotation_3d(stance_yaw - yaw_of(self._rotations[SIDES.index(stance)]))

    def _kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CoM (3,), sole positions (2, 3) and rotations (2, 3, 3) at ``q``, base at the origin."""
        m, d = self.model, self.data
        com = pin.centerOfMass(m, d, q)
        positions = np.empty((2, 3))
        rotations = np.empty((2, 3, 3))
        for i, fid in enumerate(self._sole_ids):
            M = pin.updateFramePlacement(m, d, fid)
            positions[i] = M.translation
            rotations[i] = M.rotation
        return com, positions, rotations

    def com_at(
        self, stance: str, stance_sole_position: np.ndarray, stance_yaw: float | None = None
    ) -> np.ndarray:
        """The last estimate's CoM with another anchor: what :meth:`estimate` of the same
        readings returns with ``stance`` standing at ``stance_sole_position`` with the
        planned yaw ``stance_yaw``."""
        Rz = self._heading(stance, stance_yaw)
        sole = Rz @ self._positions[SIDES.index(stance)]
        return Rz @ self._com + (stance_sole_position - sole)
