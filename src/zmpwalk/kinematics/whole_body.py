"""Whole-body kinematic resolution on a pinocchio model, one tick at a time.

A tick: pinocchio's forward kinematics, joint Jacobians and CoM Jacobian; the
limb Jacobians gathered from them; task-space feedback on the position and
orientation errors (so that integration does not drift); the resolution
(:func:`~zmpwalk.kinematics.resolution.resolve_kernel`); the joint velocity limits.
Everything after pinocchio runs in one numba-compiled function, :func:`tick_kernel`,
a sequence of named compiled steps: the feedback on the soles, the CoM and the body;
the limb Jacobians (the base leg, the other leg as a world limb, the moving arms as
body limbs); the resolution; pinocchio's velocity and its scaling to the joint limits.
Its inputs are grouped in three tuples (pinocchio's kinematics, the targets, the
resolver's constant layout) and it writes into a tuple of fresh output arrays, which
:meth:`KinematicResolver.compute` turns into a :class:`WholeBodyVelocity`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numba import njit

from zmpwalk.config import Config, param
from zmpwalk.constants import SIDES
from zmpwalk.exceptions import InvalidParameter, KinematicsError
from zmpwalk.kinematics.pseudo_inverse import Damping, SolveInfo
from zmpwalk.kinematics.resolution import Resolution, resolve_kernel
from zmpwalk.robots.model import RobotModel

_STILL = 1e-24
"""squared speed [m^2/s^2] below which a body-relative limb command is taken as still"""


@dataclass(frozen=True)
class SoleTarget:
    """Desired sole pose and velocity in world."""

    position: np.ndarray  # (3,) [m]
    rotation: np.ndarray  # (3, 3)
    linear_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))  # [m/s]
    angular_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))  # [rad/s]


@dataclass(frozen=True)
class HandTarget:
    """Desired hand (position-task limb end) position and velocity in the body frame."""

    position_in_body: np.ndarray  # (3,) [m]
    velocity_in_body: np.ndarray = field(default_factory=lambda: np.zeros(3))  # [m/s]


@dataclass(frozen=True)
class WholeBodyTargets:
    """Targets of one tick; ``support`` names the base limb's side."""

    com: np.ndarray  # (3,) world [m]
    com_velocity: np.ndarray  # (3,) world [m/s]
    body_rotation: np.ndarray  # (3, 3) body -> world
    body_angular_velocity: np.ndarray  # (3,) world [rad/s]
    soles: dict[str, SoleTarget]
    support: str
    hands: dict[str, HandTarget] = field(default_factory=dict)
    horizontal_com_feedback: bool = True
    """False: ``com_velocity`` x, y is the CoM command as is (a stabilizer closes that loop)"""

    def at_rest(self) -> WholeBodyTargets:
        """The same poses with every velocity zero (feedback only: a Newton step)."""
        return WholeBodyTargets(
            com=self.com,
            com_velocity=np.zeros(3),
            body_rotation=self.body_rotation,
            body_angular_velocity=np.zeros(3),
            soles={s: SoleTarget(t.position, t.rotation) for s, t in self.soles.items()},
            support=self.support,
            hands={n: HandTarget(h.position_in_body) for n, h in self.hands.items()},
            horizontal_com_feedback=self.horizontal_com_feedback,
        )


@dataclass(frozen=True)
class ResolverConfig(Config):
    """Gains of the task-space feedback and the damping of the pseudo-inverses."""

    gain_com: float = param(40.0, "CoM position feedback gain", "1/s", ge=0.0, cli=False)
    gain_body: float = param(40.0, "body orientation feedback gain", "1/s", ge=0.0, cli=False)
    gain_sole: float = param(40.0, "sole pose feedback gain", "1/s", ge=0.0, cli=False)
    gain_hand: float = param(20.0, "hand position feedback gain", "1/s", ge=0.0, cli=False)
    damping: Damping = field(default_factory=Damping)
    """damping of the pseudo-inverses near singularities"""
    respect_velocity_limits: bool = param(
        True, "scale the whole velocity down uniformly when a joint would exceed its URDF limit"
    )


@dataclass(frozen=True)
class TaskErrors:
    """Task-space errors at the start of a tick (world frame)."""

    com: float  # |c_d - c| [m]
    sole_position: float  # max over both soles [m]
    sole_orientation: float  # max over both soles [rad]
    body_orientation: float  # [rad]


@dataclass(frozen=True)
class WholeBodyVelocity:
    """Output of a tick: pinocchio velocity ``v`` (base twist in the body frame, joint rates)."""

    v: np.ndarray  # (nv,)
    body_twist_in_world: np.ndarray  # (6,) [v_b; omega_b]
    resolution: Resolution
    errors: TaskErrors
    scale: float = 1.0
    """< 1 when the velocity was scaled down to respect the joint velocity limits"""


@njit(cache=True)
def log3(R: np.ndarray) -> np.ndarray:
    """Rotation vector w (|w| <= pi) with exp([w]x) = R, for a rotation matrix R (3, 3)."""
    c = min(1.0, max(-1.0, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)))
    v0, v1, v2 = R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]
    theta = math.atan2(0.5 * math.sqrt(v0 * v0 + v1 * v1 + v2 * v2), c)  # acos loses digits
    out = np.empty(3)
    if theta < math.pi - 1e-3:
        # theta / (2 sin theta) = (1 + theta^2 / 6) / 2 + O(theta^4) near 0
        f = 0.5 + theta * theta / 12.0 if theta < 1e-4 else theta / (2.0 * math.sin(theta))
        out[0], out[1], out[2] = f * v0, f * v1, f * v2
        return out
    # near pi: the axis from the symmetric part, (R + R') / 2 - c I = (1 - c) a a'
    k = 0
    for i in range(1, 3):
        if R[i, i] > R[k, k]:
            k = i
    for i in range(3):
        out[i] = 0.5 * (R[i, k] + R[k, i]) - (c if i == k else 0.0)
    norm = math.sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2])
    sign = 1.0 if out[0] * v0 + out[1] * v1 + out[2] * v2 >= 0.0 else -1.0
    for i in range(3):
        out[i] *= sign * theta / norm
    return out


@njit(cache=True)
def _rotation_error(R_d: np.ndarray, poses: np.ndarray, f: int) -> np.ndarray:
    """log3(R_d R_f') for the rotation of frame f in ``poses``: the error in world axes."""
    E = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            E[i, j] = (
                R_d[i, 0] * poses[f, j, 0] + R_d[i, 1] * poses[f, j, 1] + R_d[i, 2] * poses[f, j, 2]
            )
    return log3(E)


@njit(cache=True)
def _limb_jacobian(
    J_world: np.ndarray, Jcom: np.ndarray, idx: np.ndarray, n: int, poses: np.ndarray, f: int
) -> tuple[np.ndarray, np.ndarray]:
    """Columns ``idx[:n]`` of the Jacobian of frame f's origin (world axes) and of the CoM's.

    ``J_world`` is pinocchio's ``data.J``: joint motion axes in world, the linear
    part that of the point at the world origin; at p it is v + w x p.
    """
    p0, p1, p2 = poses[f, 0, 3], poses[f, 1, 3], poses[f, 2, 3]
    Jl = np.empty((6, n))
    Jc = np.empty((3, n))
    for j in range(n):
        col = idx[j]
        w0, w1, w2 = J_world[3, col], J_world[4, col], J_world[5, col]
        Jl[0, j] = J_world[0, col] + w1 * p2 - w2 * p1
        Jl[1, j] = J_world[1, col] + w2 * p0 - w0 * p2
        Jl[2, j] = J_world[2, col] + w0 * p1 - w1 * p0
        Jl[3, j], Jl[4, j], Jl[5, j] = w0, w1, w2
        for a in range(3):
            Jc[a, j] = Jcom[a, col]
    return Jl, Jc


@njit(cache=True)
def _stack_limbs(
    J_world: np.ndarray,
    Jcom: np.ndarray,
    poses: np.ndarray,
    limb_idx: np.ndarray,
    limb_n: np.ndarray,
    limbs: np.ndarray,
    frames: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians of the limbs ``limbs`` (ending at ``frames``), padded: (k, 6, N), (k, 3, N)."""
    N = limb_idx.shape[1]
    J = np.zeros((limbs.shape[0], 6, N))
    Jc = np.zeros((limbs.shape[0], 3, N))
    for i in range(limbs.shape[0]):
        n = limb_n[limbs[i]]
        Jl, Jcl = _limb_jacobian(J_world, Jcom, limb_idx[limbs[i]], n, poses, frames[i])
        J[i, :, :n] = Jl
        Jc[i, :, :n] = Jcl
    return J, Jc


@njit(cache=True)
def _sole_feedback(
    poses: np.ndarray,
    frame: int,
    sole_d: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    gain: float,
    twist: np.ndarray,
    offset: np.ndarray,
) -> tuple[float, float]:
    """Sole twist x_i' = x_i'_d + K (x_i_d - x_i) and offset r_i = p_i - p_b, world axes.

    ``sole_d`` = (p_d, R_d, v_d, omega_d) of the sole of frame ``frame``; fills
    ``twist`` (6,) and ``offset`` (3,); returns |position error| [m] and
    |orientation error| [rad].
    """
    p_d, R_d, v_d, w_d = sole_d
    e_o = _rotation_error(R_d, poses, frame)
    sp, so = 0.0, 0.0
    for a in range(3):
        e_p = p_d[a] - poses[frame, a, 3]
        sp += e_p * e_p
        so += e_o[a] * e_o[a]
        twist[a] = v_d[a] + gain * e_p
        twist[3 + a] = w_d[a] + gain * e_o[a]
        offset[a] = poses[frame, a, 3] - poses[0, a, 3]
    return math.sqrt(sp), math.sqrt(so)


@njit(cache=True)
def _com_feedback(
    com: np.ndarray,
    poses: np.ndarray,
    com_d: np.ndarray,
    com_velocity_d: np.ndarray,
    gain: float,
    horizontal: bool,
) -> tuple[np.ndarray, np.ndarray, float]:
    """CoM command c'_d + K (c_d - c) (x, y feedback only if ``horizontal``), r_c = c - p_b, |c_d - c|."""
    cdot = np.empty(3)
    rc = np.empty(3)
    sc = 0.0
    for a in range(3):
        e = com_d[a] - com[a]
        sc += e * e
        cdot[a] = com_velocity_d[a] + (gain * e if horizontal or a == 2 else 0.0)
        rc[a] = com[a] - poses[0, a, 3]
    return cdot, rc, math.sqrt(sc)


@njit(cache=True)
def _body_feedback(
    poses: np.ndarray, rotation_d: np.ndarray, angular_velocity_d: np.ndarray, gain: float
) -> tuple[np.ndarray, float]:
    """Body angular velocity command omega_d + K log(R_d R_b') (world axes) and its error [rad]."""
    e = _rotation_error(rotation_d, poses, 0)
    omega = np.empty(3)
    for a in range(3):
        omega[a] = angular_velocity_d[a] + gain * e[a]
    return omega, math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])


@njit(cache=True)
def _hand_velocities(
    poses: np.ndarray, position_d: np.ndarray, velocity_d: np.ndarray, gain: float
) -> tuple[np.ndarray, np.ndarray]:
    """Hands' relative velocities u_j (A, 6), world axes, and which hands move (A,).

    In the body frame u_b = v_d + K (r_d - r), r = R_b' (p_hand - p_b); u_j = [R_b u_b; 0]
    (orientation held). A hand with |u_b|^2 <= _STILL is still: its arm is skipped.
    """
    A = position_d.shape[0]
    U = np.zeros((A, 6))
    moving = np.zeros(A, dtype=np.bool_)
    u_b = np.empty(3)
    for h in range(A):
        for a in range(3):
            r = 0.0
            for c in range(3):
                r += poses[0, c, a] * (poses[3 + h, c, 3] - poses[0, c, 3])
            u_b[a] = velocity_d[h, a] + gain * (position_d[h, a] - r)
        if u_b[0] * u_b[0] + u_b[1] * u_b[1] + u_b[2] * u_b[2] > _STILL:
            moving[h] = True
            for a in range(3):
                U[h, a] = (
                    poses[0, a, 0] * u_b[0] + poses[0, a, 1] * u_b[1] + poses[0, a, 2] * u_b[2]
                )
    return U, moving


@njit(cache=True)
def _pinocchio_velocity(
    poses: np.ndarray,
    body_twist: np.ndarray,
    joint_rates: np.ndarray,
    limb_idx: np.ndarray,
    limb_n: np.ndarray,
    v: np.ndarray,
) -> None:
    """Fill pinocchio's ``v``: the base twist in the body frame, then every limb's joint rates."""
    v[:] = 0.0
    for a in range(3):
        for c in range(3):
            v[a] += poses[0, c, a] * body_twist[c]
            v[3 + a] += poses[0, c, a] * body_twist[3 + c]
    for i in range(limb_idx.shape[0]):
        for k in range(limb_n[i]):
            v[limb_idx[i, k]] = joint_rates[i, k]


@njit(cache=True)
def _velocity_limit_scale(v: np.ndarray, inv_velocity_limit: np.ndarray) -> float:
    """The largest scale <= 1 keeping every joint rate within its limit (1 / limit, 0: none)."""
    ratio = 0.0
    for k in range(inv_velocity_limit.shape[0]):
        ratio = max(ratio, abs(v[6 + k]) * inv_velocity_limit[k])
    return 1.0 / ratio if ratio > 1.0 else 1.0


@njit(cache=True)
def tick_kernel(kinematics: tuple, targets: tuple, layout: tuple, out: tuple) -> None:
    """One resolution tick (Choi 2007, eq. 166-180) on arrays, written into ``out``.

    ``kinematics`` = (J_world (6, nv), Jcom (3, nv), com (3,), poses (F, 4, 4)):
    pinocchio's joint Jacobians and CoM Jacobian, the CoM and the frame poses in
    world; frames 0 the body, 1 and 2 the left and right soles, 3 + a arm a's end.

    ``targets`` = (support (0 left, 1 right), com_d, com_velocity_d, body_rotation_d,
    body_angular_velocity_d, left_sole, right_sole, hand_position_d (A, 3),
    hand_velocity_d (A, 3), horizontal_com_feedback), world axes; a sole is
    (p_d, R_d, v_d, omega_d), hands are in the body frame.

    ``layout`` = (limb_idx (L, N) velocity indices, padded; limb_n (L,) joints;
    limb_m (L,) task rows; inv_velocity_limit (nv - 6,) 1 / limit (0: none);
    gains (4,) CoM, body, sole, hand [1/s]; damping (2,) threshold, max damping);
    limbs 0 and 1 the legs, 2 + a the arms.

    ``out`` = (v (nv,), body_twist (6,), joint_rates (L, N), J_fsem (3, n_1),
    cdot_fsem (3,), solve (3,): scale, sigma_min, lambda; errors (4,): CoM, sole
    position, sole orientation, body orientation). v and body_twist are scaled to
    the velocity limits; joint_rates are before scaling (zero for a still arm).
    """
    J_world, Jcom, com, poses = kinematics
    (
        support, com_d, com_velocity_d, body_rotation_d, body_angular_velocity_d,
        left_sole, right_sole, hand_position_d, hand_velocity_d, horizontal,
    ) = targets  # fmt: skip
    limb_idx, limb_n, limb_m, inv_velocity_limit, gains, damping = layout
    v, body_twist, joint_rates, J_fsem, cdot_fsem, solve, errors = out
    g_com, g_body, g_sole, g_hand = gains[0], gains[1], gains[2], gains[3]
    other = 1 - support

    # task-space feedback: x' = x'_d + K (x_d - x) on the soles, the CoM and the body
    twists = np.empty((2, 6))
    offsets = np.empty((2, 3))
    ep_l, eo_l = _sole_feedback(poses, 1, left_sole, g_sole, twists[0], offsets[0])
    ep_r, eo_r = _sole_feedback(poses, 2, right_sole, g_sole, twists[1], offsets[1])
    cdot, rc, errors[0] = _com_feedback(com, poses, com_d, com_velocity_d, g_com, horizontal)
    omega, errors[3] = _body_feedback(poses, body_rotation_d, body_angular_velocity_d, g_body)
    errors[1], errors[2] = max(ep_l, ep_r), max(eo_l, eo_r)

    # limbs in world axes (eq. 166-171): the base leg, the other leg (a world limb)
    # and the arms whose hands move relative to the body (body limbs; still ones: q' = 0)
    J1, Jc1 = _limb_jacobian(J_world, Jcom, limb_idx[support], limb_n[support], poses, 1 + support)
    world = np.array([other])
    Jw, Jcw = _stack_limbs(J_world, Jcom, poses, limb_idx, limb_n, world, 1 + world)
    U, moving = _hand_velocities(poses, hand_position_d, hand_velocity_d, g_hand)
    arms = np.flatnonzero(moving)
    Jb, Jcb = _stack_limbs(J_world, Jcom, poses, limb_idx, limb_n, 2 + arms, 3 + arms)

    # the resolution (eq. 172-180)
    q1, qw, qb, xo, J_fsem[:], cdot_fsem[:], solve[1], solve[2] = resolve_kernel(
        J1, Jc1, offsets[support].copy(), twists[support].copy(), rc, cdot, omega,
        Jw, Jcw, limb_m[world], limb_n[world], offsets[world], twists[world],
        Jb, Jcb, limb_m[2 + arms], limb_n[2 + arms], U[arms],
        damping[0], damping[1],
    )  # fmt: skip
    joint_rates[:] = 0.0
    joint_rates[support, : q1.shape[0]] = q1
    joint_rates[other] = qw[0]
    for j in range(arms.shape[0]):
        joint_rates[2 + arms[j]] = qb[j]

    # pinocchio's v, scaled down uniformly to the joint velocity limits
    _pinocchio_velocity(poses, xo, joint_rates, limb_idx, limb_n, v)
    scale = _velocity_limit_scale(v, inv_velocity_limit)
    solve[0] = scale
    v *= scale
    body_twist[:] = xo * scale


class KinematicResolver:
    """Choi et al. 2007 resolution on a :class:`RobotModel`."""

    def __init__(self, robot: RobotModel, config: ResolverConfig | None = None) -> None:
        self.robot = robot
        self.config = cfg = config or ResolverConfig()
        desc = robot.description
        self.legs = {side: robot.limbs[desc.leg(side).name] for side in SIDES}
        leg_names = {li.limb.name for li in self.legs.values()}
        self.arms = [li for name, li in robot.limbs.items() if name not in leg_names]
        robot.update(robot.q_nominal)
        p_b, R_b = robot.base_pose()
        self.nominal_hands = {
            li.limb.name: R_b.T @ (robot.frame_pose(li.frame_id)[0] - p_b) for li in self.arms
        }
        # the tick kernel's layout: frames (body, soles, arm ends) and limbs (legs, arms)
        limbs = [self.legs["left"], self.legs["right"], *self.arms]
        self._frame_ids = [
            robot.base_frame_id,
            self.legs["left"].frame_id,
            self.legs["right"].frame_id,
            *[li.frame_id for li in self.arms],
        ]
        cols = [np.arange(robot.model.nv)[li.idx_v] for li in limbs]
        limb_n = np.array([c.shape[0] for c in cols], dtype=np.int64)
        limb_idx = np.zeros((len(limbs), int(limb_n.max())), dtype=np.int64)
        for i, c in enumerate(cols):
            limb_idx[i, : c.shape[0]] = c
        limb_m = np.array([li.limb.task_dim for li in limbs], dtype=np.int64)
        vlim = robot.velocity_limit[6:].copy()
        inv_vlim = np.zeros_like(vlim)  # 0: no limit
        if cfg.respect_velocity_limits:
            inv_vlim[vlim > 0] = 1.0 / vlim[vlim > 0]
        gains = np.array([cfg.gain_com, cfg.gain_body, cfg.gain_sole, cfg.gain_hand])
        damping = np.array([cfg.damping.threshold, cfg.damping.max_damping])
        self._limb_n = limb_n
        self._layout = (limb_idx, limb_n, limb_m, inv_vlim, gains, damping)
        self._poses = np.zeros((len(self._frame_ids), 4, 4))
        self._nominal_hand_p = np.array([self.nominal_hands[li.limb.name] for li in self.arms])
        self._nominal_hand_p = self._nominal_hand_p.reshape(len(self.arms), 3)
        self._still_hand_v = np.zeros((len(self.arms), 3))
        self._hand_p = np.zeros((len(self.arms), 3))
        self._hand_v = np.zeros((len(self.arms), 3))
        # compile (or load) the tick kernel now, not in the first control tick
        robot.update(robot.q_nominal)
        soles: dict[str, SoleTarget] = {
            side: SoleTarget(*(a.copy() for a in robot.frame_pose(li.frame_id)))
            for side, li in self.legs.items()
        }
        self.compute(
            robot.q_nominal,
            WholeBodyTargets(robot.com.copy(), np.zeros(3), R_b.copy(), np.zeros(3), soles, "left"),
        )

    def hand_targets(self) -> dict[str, HandTarget]:
        """Hands held where the nominal posture puts them, in the body frame."""
        return {name: HandTarget(p.copy()) for name, p in self.nominal_hands.items()}

    def compute(self, q: np.ndarray, targets: WholeBodyTargets) -> WholeBodyVelocity:
        """Resolve the targets at configuration ``q`` into a velocity ``v``."""
        if targets.support not in SIDES:
            raise InvalidParameter("support", f"must be 'left' or 'right', got {targets.support!r}")
        support = SIDES.index(targets.support)
        kinematics = self._kinematics(q)
        out = self._outputs(support)
        try:
            tick_kernel(kinematics, self._targets(support, targets), self._layout, out)
        except np.linalg.LinAlgError as error:
            raise KinematicsError(
                f"jacobian: not finite at this configuration ({error})"
            ) from error
        return self._velocity(support, *out)

    def _kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Pinocchio at ``q``: joint Jacobians, CoM Jacobian, CoM and frame poses (world)."""
        robot = self.robot
        robot.update(q)
        d = robot.data
        poses, oMf = self._poses, d.oMf
        for i, fid in enumerate(self._frame_ids):
            poses[i] = oMf[fid].homogeneous
        return d.J, robot.Jcom, d.com[0], poses

    def _targets(self, support: int, targets: WholeBodyTargets) -> tuple:
        """The kernel's targets: soles in world, hands (nominal unless given) in the body frame."""
        hand_p, hand_v = self._nominal_hand_p, self._still_hand_v
        if targets.hands:
            hand_p, hand_v = self._hand_p, self._hand_v  # filled here, read by this tick only
            for a, li in enumerate(self.arms):
                ht = targets.hands.get(li.limb.name)
                hand_p[a] = self._nominal_hand_p[a] if ht is None else ht.position_in_body
                hand_v[a] = 0.0 if ht is None else ht.velocity_in_body
        left, right = targets.soles["left"], targets.soles["right"]
        return (
            support,
            targets.com,
            targets.com_velocity,
            targets.body_rotation,
            targets.body_angular_velocity,
            (left.position, left.rotation, left.linear_velocity, left.angular_velocity),
            (right.position, right.rotation, right.linear_velocity, right.angular_velocity),
            hand_p,
            hand_v,
            targets.horizontal_com_feedback,
        )

    def _outputs(self, support: int) -> tuple[np.ndarray, ...]:
        """Fresh output arrays of one tick (see :func:`tick_kernel`)."""
        limb_idx = self._layout[0]
        return (
            np.empty(self.robot.model.nv),  # v
            np.empty(6),  # body twist, world
            np.empty(limb_idx.shape),  # joint rates per limb
            np.empty((3, int(self._limb_n[support]))),  # J_fsem
            np.empty(3),  # c'_fsem
            np.empty(3),  # scale, sigma_min, lambda
            np.empty(4),  # task errors
        )

    def _velocity(
        self,
        support: int,
        v: np.ndarray,
        body_twist: np.ndarray,
        joint_rates: np.ndarray,
        J_fsem: np.ndarray,
        cdot_fsem: np.ndarray,
        solve: np.ndarray,
        errors: np.ndarray,
    ) -> WholeBodyVelocity:
        """The tick's outputs as a :class:`WholeBodyVelocity`."""
        scale, sigma_min, damping = solve.tolist()
        n = self._limb_n.tolist()
        other = 1 - support
        resolution = Resolution(
            base_qdot=joint_rates[support, : n[support]],
            world_qdots=(joint_rates[other, : n[other]],),
            body_qdots=tuple(joint_rates[2 + a, : n[2 + a]] for a in range(len(self.arms))),
            body_twist=body_twist / scale,
            J_fsem=J_fsem,
            cdot_fsem=cdot_fsem,
            info=SolveInfo(sigma_min, damping),
        )
        return WholeBodyVelocity(
            v=v,
            body_twist_in_world=body_twist,
            resolution=resolution,
            errors=TaskErrors(*errors.tolist()),
            scale=scale,
        )

    def integrate(self, q: np.ndarray, v: np.ndarray, dt: float) -> np.ndarray:
        """q (+) v dt on the configuration manifold."""
        return pin.integrate(self.robot.model, q, v * dt)
