"""Pattern to joints: resolve a walking pattern into joint trajectories.

At every sample of the pattern the targets are the planned CoM (at the robot's
CoM height), the planned soles and a body frame upright with the feet's mean
heading; the hands are held where the nominal posture puts them in the body
frame. The base limb is the support foot; in double support it is the foot
that carries the next single support (the foot the ZMP is moving onto), and
after the last step the last support foot. Switching base limb only changes how
velocities are resolved, never the configuration, so joint positions do not jump.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from zmpwalk.constants import SIDES
from zmpwalk.exceptions import KinematicsError, RobotDescriptionError
from zmpwalk.kinematics.whole_body import (
    KinematicResolver,
    ResolverConfig,
    SoleTarget,
    WholeBodyTargets,
)
from zmpwalk.pattern import WalkingPattern
from zmpwalk.planar import yaw_rotation_3d
from zmpwalk.robots.model import RobotModel

rot_z = yaw_rotation_3d
"""rotation by a yaw [rad] about z, (3, 3)"""


def base_limb_sides(phase: np.ndarray) -> np.ndarray:
    """Support side per sample: single support as is, double support -> next single support."""
    out = np.empty(phase.shape[0], dtype=object)
    nxt = None
    for k in range(phase.shape[0] - 1, -1, -1):
        if phase[k] != "double":
            nxt = phase[k]
        out[k] = nxt
    prev = None
    for k in range(phase.shape[0]):  # after the last single support: keep the last one
        if phase[k] != "double":
            prev = phase[k]
        if out[k] is None:
            out[k] = prev or "left"
    return out.astype(str)


@dataclass(frozen=True)
class IkErrors:
    """Largest task errors over a resolved trajectory (after each sample's solve)."""

    com: float  # [m]
    sole_position: float  # [m]
    sole_orientation: float  # [rad]
    joint_limit_violation: float  # [rad], 0 when every joint stays within its limits

    def as_dict(self) -> dict[str, float]:
        return {
            "max_com_error": self.com,
            "max_sole_position_error": self.sole_position,
            "max_sole_orientation_error": self.sole_orientation,
            "max_joint_limit_violation": self.joint_limit_violation,
        }


@dataclass(frozen=True)
class JointTrajectory:
    """Configurations at the pattern's samples: ``q[k]`` is pinocchio's configuration."""

    t: np.ndarray  # (N,)
    q: np.ndarray  # (N, nq): base position, quaternion (x, y, z, w), joint angles
    joint_names: tuple[str, ...]
    base_limb: np.ndarray  # (N,) side of the base limb per sample
    errors: IkErrors

    @property
    def base_position(self) -> np.ndarray:
        return self.q[:, :3]

    @property
    def base_quaternion(self) -> np.ndarray:
        """(x, y, z, w) of the body frame in world."""
        return self.q[:, 3:7]

    @property
    def joints(self) -> np.ndarray:
        return self.q[:, 7:]


@dataclass(frozen=True)
class PatternResolution:
    """Settings of :func:`resolve_pattern`."""

    resolver: ResolverConfig = field(default_factory=ResolverConfig)
    refine_iterations: int = 4
    """extra Newton iterations per sample when an error exceeds ``tolerance``"""
    tolerance: float = 1e-7
    """[m] / [rad]; tight, so that every sample is the exact IK solution and the joint
    trajectory is smooth enough to differentiate twice (multibody ZMP)"""
    reach_tolerance: float = 0.001
    """an error above this after refinement means the legs cannot follow [m] / [rad]
    (on the bundled robot at z_c 0.68 m a 0.35 m step straightens the knee and leaves
    4.4 mm; walks it follows leave < 1e-6 m)"""
    limit_tolerance: float = 1e-6
    """a joint beyond its URDF limit by more than this [rad] refuses the pattern"""


def targets_at(pattern: WalkingPattern, k: int, support: str, z_c: float) -> WholeBodyTargets:
    """Whole-body targets of sample ``k`` (world frame)."""
    g = pattern.gait
    feet = {
        "left": (g.left_foot[k], g.left_foot_vel[k]),
        "right": (g.right_foot[k], g.right_foot_vel[k]),
    }
    soles = {}
    for side, (pose, vel) in feet.items():
        soles[side] = SoleTarget(
            position=pose[:3].copy(),
            rotation=rot_z(float(pose[3])),
            linear_velocity=vel[:3].copy(),
            angular_velocity=np.array([0.0, 0.0, vel[3]]),
        )
    yl, yr = float(g.left_foot[k, 3]), float(g.right_foot[k, 3])
    yaw = yr + 0.5 * ((yl - yr + math.pi) % (2 * math.pi) - math.pi)
    yaw_rate = 0.5 * (g.left_foot_vel[k, 3] + g.right_foot_vel[k, 3])
    com = pattern.com[k].copy()
    com[2] = z_c
    com_vel = pattern.com_vel[k].copy()
    com_vel[2] = 0.0
    return WholeBodyTargets(
        com=com,
        com_velocity=com_vel,
        body_rotation=rot_z(yaw),
        body_angular_velocity=np.array([0.0, 0.0, yaw_rate]),
        soles=soles,
        support=support,
    )


def initial_configuration(
    resolver: KinematicResolver, targets: WholeBodyTargets, iterations: int = 200
) -> np.ndarray:
    """Nominal posture placed over the first footprints, then solved to the first targets."""
    robot = resolver.robot
    q = robot.q_nominal.copy()
    robot.update(q)
    mid_now = 0.5 * sum(robot.frame_pose(robot.sole_frame_ids[s])[0] for s in SIDES)
    mid_goal = 0.5 * (targets.soles["left"].position + targets.soles["right"].position)
    q[:3] += mid_goal - mid_now
    q[3:7] = pin.Quaternion(targets.body_rotation).coeffs()
    still = targets.at_rest()
    dt = 1.0 / max(resolver.config.gain_com, resolver.config.gain_sole, 1.0)
    for _ in range(iterations):
        w = resolver.compute(q, still)
        if max(w.errors.com, w.errors.sole_position, w.errors.sole_orientation) < 1e-9:
            break
        q = resolver.integrate(q, w.v, dt)
    return q


class _LimitCheck:
    """Joint limits and knee direction of every sample: a pattern beyond them is refused.

    The legs have six joints for six task rows: no redundancy is left to steer them
    away from a limit, so a sample past one means the pattern asks what the robot
    cannot do. The knee (see :func:`zmpwalk.robots.derive.leg_geometry`) must keep
    the sign of its nominal bend: through zero it would bend backwards.
    """

    def __init__(self, robot: RobotModel, tolerance: float) -> None:
        from zmpwalk.robots.derive import leg_geometry

        m = robot.model
        self.robot = robot
        self.lower = robot.lower[7:] - tolerance
        self.upper = robot.upper[7:] + tolerance
        self.tolerance = tolerance
        self.knees: list[tuple[str, int, float]] = []
        for side in SIDES:
            try:
                knee = leg_geometry(robot, side, robot.q_nominal).knee
            except RobotDescriptionError:  # a leg without a pitch joint: no knee to watch
                continue
            iq = m.joints[m.getJointId(knee)].idx_q
            bend = float(robot.q_nominal[iq])
            if abs(bend) > 0.05:
                self.knees.append((knee, iq, math.copysign(1.0, bend)))

    def check(self, q: np.ndarray, t: float) -> None:
        joints = q[7:]
        if np.any(joints < self.lower) or np.any(joints > self.upper):
            below = self.lower - joints
            above = joints - self.upper
            i = int(np.argmax(np.maximum(below, above)))
            name = self.robot.joint_names[i]
            kind, bound = ("lower", self.robot.lower[7 + i]) if below[i] > above[i] else (
                "upper", self.robot.upper[7 + i])  # fmt: skip
            raise KinematicsError(
                f"joint limits: {name!r} reaches {joints[i]:.4f} rad at t = {t:.3f} s, beyond "
                f"its {kind} limit {bound:g} rad; shorten or lower the steps (--step-height), "
                "change --com-height or the robot's nominal_posture"
            )
        for name, iq, sign in self.knees:
            if sign * q[iq] < -self.tolerance:
                raise KinematicsError(
                    f"joint limits: knee {name!r} straightens and bends backwards "
                    f"({q[iq]:.4f} rad) at t = {t:.3f} s; shorten the steps or lower --com-height"
                )


def _check_rates(robot: RobotModel, Q: np.ndarray, t: np.ndarray) -> None:
    """Refuse joint rates (finite differences of ``Q`` over ``t``) past the URDF's
    velocity limits (joints whose limit is 0, i.e. not given, are not checked)."""
    if Q.shape[0] < 2:
        return
    limit = robot.model.velocityLimit[6:]
    rate = np.abs(np.diff(Q[:, 7:], axis=0)) / np.diff(t)[:, None]
    ratio = np.where(limit > 0.0, rate / np.where(limit > 0.0, limit, 1.0), 0.0)
    k, i = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    if ratio[k, i] > 1.0:
        raise KinematicsError(
            f"joint velocity limits: {robot.joint_names[i]!r} turns at {rate[k, i]:.3g} rad/s "
            f"at t = {t[k + 1]:.3f} s, beyond its limit {limit[i]:g} rad/s; lengthen "
            "--single-support / --double-support or shorten the steps"
        )


def resolve_pattern(
    pattern: WalkingPattern,
    robot: RobotModel,
    settings: PatternResolution | None = None,
    z_c: float | None = None,
) -> JointTrajectory:
    """Joint trajectory that realises ``pattern`` on ``robot``; raise if the legs cannot follow."""
    cfg = settings or PatternResolution()
    resolver = KinematicResolver(robot, cfg.resolver)
    height = pattern.config.com_height if z_c is None else z_c
    sides = base_limb_sides(pattern.phase)
    n = pattern.t.shape[0]
    dt = pattern.dt
    q = initial_configuration(resolver, targets_at(pattern, 0, sides[0], height))
    Q = np.empty((n, robot.model.nq))
    worst = np.zeros(3)
    limits = _LimitCheck(robot, cfg.limit_tolerance)
    limits.check(q, 0.0)
    gains = resolver.config
    newton_dt = 1.0 / max(gains.gain_com, gains.gain_sole, gains.gain_body, 1.0)
    for k in range(n):
        tgt = targets_at(pattern, k, sides[k], height)
        w = resolver.compute(q, tgt)
        # Refine the configuration at sample k with pure feedback (Newton steps).
        for _ in range(cfg.refine_iterations):
            e = w.errors
            if max(e.com, e.sole_position, e.sole_orientation) <= cfg.tolerance:
                break
            q = resolver.integrate(q, resolver.compute(q, tgt.at_rest()).v, newton_dt)
            w = resolver.compute(q, tgt)
        e = w.errors
        worst = np.maximum(worst, [e.com, e.sole_position, e.sole_orientation])
        if max(e.com, e.sole_position) > cfg.reach_tolerance:
            raise KinematicsError(
                f"pattern: the legs cannot follow the pattern at t = {pattern.t[k]:.3f} s "
                f"(CoM error {e.com * 1e3:.1f} mm, sole error {e.sole_position * 1e3:.1f} mm, "
                f"smallest singular value {w.resolution.info.sigma_min:.3g}); lower --com-height "
                "or shorten the steps"
            )
        limits.check(q, float(pattern.t[k]))
        Q[k] = q
        if k + 1 < n:
            q = resolver.integrate(q, w.v, dt)
    _check_rates(robot, Q, pattern.t)
    lower, upper = robot.lower[7:], robot.upper[7:]
    joints = Q[:, 7:]
    violation = float(max(0.0, (lower - joints).max(), (joints - upper).max()))
    return JointTrajectory(
        t=pattern.t,
        q=Q,
        joint_names=robot.joint_names,
        base_limb=sides,
        errors=IkErrors(float(worst[0]), float(worst[1]), float(worst[2]), violation),
    )
