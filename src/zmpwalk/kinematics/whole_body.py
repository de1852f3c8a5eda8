"""Whole-body kinematic resolution on a pinocchio model, one tick at a time.

A tick: pinocchio's forward kinematics, joint Jacobians and CoM Jacobian; the
limb Jacobians gathered from them; task-space feedback on the position and
orientation errors (so that integration does not drift); the resolution
(:func:`~zmpwalk.kinematics.resolution.resolve_kernel`); the joint velocity limits.
Everything after pinocchio runs in one numba-compiled function, :func:`tick_kernel`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numba import njit

from zmpwalk.exceptions import InvalidParameter, KinematicsError
from zmpwalk.kinematics.pseudo_inverse import Damping, SolveInfo
from zmpwalk.kinematics.resolution import Resolution, resolve_kernel
from zmpwalk.robots.model import RobotModel

SIDES = ("left", "right")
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
class ResolverConfig:
    """Gains [1/s] of the task-space feedback and the damping of the pseudo-inverses."""

    gain_com: float = 40.0
    gain_body: float = 40.0
    gain_sole: float = 40.0
    gain_hand: float = 20.0
    damping: Damping = field(default_factory=Damping)
    respect_velocity_limits: bool = True
    """scale the whole velocity down uniformly when a joint would exceed its URDF limit"""

    def validate(self) -> None:
        for name in ("gain_com", "gain_body", "gain_sole", "gain_hand"):
            v = getattr(self, name)
            if not np.isfinite(v) or v < 0:
                raise InvalidParameter(name, f"must be finite and >= 0, got {v!r}")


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
def tick_kernel(
    J_world: np.ndarray,
    Jcom: np.ndarray,
    com: np.ndarray,
    poses: np.ndarray,
    limb_idx: np.ndarray,
    limb_n: np.ndarray,
    limb_m: np.ndarray,
    support: int,
    com_d: np.ndarray,
    com_velocity_d: np.ndarray,
    body_rotation_d: np.ndarray,
    body_angular_velocity_d: np.ndarray,
    left_sole: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    right_sole: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    hand_position_d: np.ndarray,
    hand_velocity_d: np.ndarray,
    gains: np.ndarray,
    horizontal_com_feedback: bool,
    inv_velocity_limit: np.ndarray,
    threshold: float,
    max_damping: float,
):
    """One resolution tick on arrays.

    Frames in ``poses`` (k, 4, 4), world: 0 the body, 1 and 2 the left and right
    soles, 3 + a the end of arm a. Limbs in ``limb_idx`` (velocity indices, padded)
    / ``limb_n`` joints / ``limb_m`` task rows: 0 and 1 the legs, 2 + a the arms.
    Sole targets (world): (position, rotation, linear and angular velocity); hand
    targets in the body frame (A, 3). gains: CoM, body, sole, hand [1/s].
    ``inv_velocity_limit`` (nv - 6,) holds 1 / limit (0: none).
    Returns v and x_o (both scaled to the velocity limits), the scale, q_1', the
    other leg's q_i', the arms' q_j' (A, N), J_fsem, c'_fsem, sigma_min, lambda and
    the task errors (CoM, sole position, sole orientation, body orientation); the
    joint rates are those before scaling.
    """
    nv = J_world.shape[1]
    g_com, g_body, g_sole, g_hand = gains[0], gains[1], gains[2], gains[3]
    # sole feedback: x_i' = x_i'_d + K (x_i_d - x_i); r_i = p_i - p_b
    twists = np.empty((2, 6))
    offsets = np.empty((2, 3))
    err_p, err_o = 0.0, 0.0
    for s in range(2):
        p_d, R_d, v_d, w_d = left_sole if s == 0 else right_sole
        eo = _rotation_error(R_d, poses, 1 + s)
        sp, so = 0.0, 0.0
        for a in range(3):
            ep = p_d[a] - poses[1 + s, a, 3]
            sp += ep * ep
            so += eo[a] * eo[a]
            twists[s, a] = v_d[a] + g_sole * ep
            twists[s, 3 + a] = w_d[a] + g_sole * eo[a]
            offsets[s, a] = poses[1 + s, a, 3] - poses[0, a, 3]
        err_p, err_o = max(err_p, math.sqrt(sp)), max(err_o, math.sqrt(so))
    e_body = _rotation_error(body_rotation_d, poses, 0)
    cdot = np.empty(3)
    omega = np.empty(3)
    rc = np.empty(3)
    sc, sb = 0.0, 0.0
    for a in range(3):
        e = com_d[a] - com[a]
        sc += e * e
        sb += e_body[a] * e_body[a]
        fb = horizontal_com_feedback or a == 2
        cdot[a] = com_velocity_d[a] + (g_com * e if fb else 0.0)
        omega[a] = body_angular_velocity_d[a] + g_body * e_body[a]
        rc[a] = com[a] - poses[0, a, 3]
    # the base limb and the other leg (a world limb)
    other = 1 - support
    n2, m2 = limb_n[other], limb_m[other]
    J1, Jc1 = _limb_jacobian(J_world, Jcom, limb_idx[support], limb_n[support], poses, 1 + support)
    J2, Jc2 = _limb_jacobian(J_world, Jcom, limb_idx[other], n2, poses, 1 + other)
    N = limb_idx.shape[1]
    Jw = np.zeros((1, 6, N))
    Jcw = np.zeros((1, 3, N))
    for j in range(n2):
        for a in range(6):
            Jw[0, a, j] = J2[a, j]
        for a in range(3):
            Jcw[0, a, j] = Jc2[a, j]
    rw = offsets[other : other + 1].copy()
    xw = twists[other : other + 1].copy()
    # arms: hands held or moved relative to the body; still ones are skipped (q' = 0)
    A = hand_position_d.shape[0]
    U = np.zeros((A, 6))
    moving = np.zeros(A, dtype=np.bool_)
    for h in range(A):
        u_b = np.empty(3)
        for a in range(3):  # r_hand = R_b' (p_hand - p_b), body frame
            r = 0.0
            for c in range(3):
                r += poses[0, c, a] * (poses[3 + h, c, 3] - poses[0, c, 3])
            u_b[a] = hand_velocity_d[h, a] + g_hand * (hand_position_d[h, a] - r)
        if u_b[0] * u_b[0] + u_b[1] * u_b[1] + u_b[2] * u_b[2] > _STILL:
            moving[h] = True
            for a in range(3):  # relative velocity in world axes; orientation held
                U[h, a] = (
                    poses[0, a, 0] * u_b[0] + poses[0, a, 1] * u_b[1] + poses[0, a, 2] * u_b[2]
                )
    B = 0
    for h in range(A):
        B += moving[h]
    Jb = np.zeros((B, 6, N))
    Jcb = np.zeros((B, 3, N))
    mb = np.zeros(B, dtype=np.int64)
    nb = np.zeros(B, dtype=np.int64)
    ub = np.zeros((B, 6))
    arm_of = np.zeros(B, dtype=np.int64)
    j = 0
    for h in range(A):
        if moving[h]:
            n = limb_n[2 + h]
            Ja, Jca = _limb_jacobian(J_world, Jcom, limb_idx[2 + h], n, poses, 3 + h)
            for c in range(n):
                for a in range(6):
                    Jb[j, a, c] = Ja[a, c]
                for a in range(3):
                    Jcb[j, a, c] = Jca[a, c]
            mb[j], nb[j] = limb_m[2 + h], n
            for a in range(6):
                ub[j, a] = U[h, a]
            arm_of[j] = h
            j += 1
    q1, qw, qb, xo, J_fsem, cdot_fsem, sigma_min, lam = resolve_kernel(
        J1, Jc1, offsets[support].copy(), twists[support].copy(), rc, cdot, omega,
        Jw, Jcw, np.array([m2]), np.array([n2]), rw, xw, Jb, Jcb, mb, nb, ub,
        threshold, max_damping,
    )  # fmt: skip
    # pinocchio's v: base twist in the body frame, then the joint rates
    v = np.zeros(nv)
    for a in range(3):
        for c in range(3):
            v[a] += poses[0, c, a] * xo[c]
            v[3 + a] += poses[0, c, a] * xo[3 + c]
    for k in range(limb_n[support]):
        v[limb_idx[support, k]] = q1[k]
    q2 = np.empty(n2)
    for k in range(n2):
        q2[k] = qw[0, k]
        v[limb_idx[other, k]] = qw[0, k]
    q_arms = np.zeros((A, N))
    for j in range(B):
        h = arm_of[j]
        for k in range(nb[j]):
            q_arms[h, k] = qb[j, k]
            v[limb_idx[2 + h, k]] = qb[j, k]
    ratio = 0.0
    for k in range(nv - 6):
        ratio = max(ratio, abs(v[6 + k]) * inv_velocity_limit[k])
    scale = 1.0 / ratio if ratio > 1.0 else 1.0
    for k in range(nv):
        v[k] *= scale
    xo_scaled = np.empty(6)
    for a in range(6):
        xo_scaled[a] = xo[a] * scale
    errors = np.array([math.sqrt(sc), err_p, err_o, math.sqrt(sb)])
    return v, xo_scaled, scale, q1, q2, q_arms, J_fsem, cdot_fsem, sigma_min, lam, errors


class KinematicResolver:
    """Choi et al. 2007 resolution on a :class:`RobotModel`."""

    def __init__(self, robot: RobotModel, config: ResolverConfig | None = None) -> None:
        self.robot = robot
        self.config = config or ResolverConfig()
        self.config.validate()
        desc = robot.description
        self.legs = {side: robot.limbs[desc.leg(side).name] for side in SIDES}
        leg_names = {li.limb.name for li in self.legs.values()}
        self.arms = [li for name, li in robot.limbs.items() if name not in leg_names]
        vlim = robot.velocity_limit[6:].copy()
        self._inv_vlim = np.zeros_like(vlim)  # 0: no limit
        if self.config.respect_velocity_limits:
            self._inv_vlim[vlim > 0] = 1.0 / vlim[vlim > 0]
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
        self._limb_n = np.array([c.shape[0] for c in cols], dtype=np.int64)
        self._limb_idx = np.zeros((len(limbs), int(self._limb_n.max())), dtype=np.int64)
        for i, c in enumerate(cols):
            self._limb_idx[i, : c.shape[0]] = c
        self._limb_m = np.array([li.limb.task_dim for li in limbs], dtype=np.int64)
        self._poses = np.zeros((len(self._frame_ids), 4, 4))
        self._gains = np.array(
            [
                self.config.gain_com,
                self.config.gain_body,
                self.config.gain_sole,
                self.config.gain_hand,
            ]
        )
        self._hand_p = np.zeros((len(self.arms), 3))
        self._hand_v = np.zeros((len(self.arms), 3))
        # compile (or load) the tick kernel now, not in the first control tick
        robot.update(robot.q_nominal)
        soles = {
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
        robot, cfg = self.robot, self.config
        if targets.support not in SIDES:
            raise InvalidParameter("support", f"must be 'left' or 'right', got {targets.support!r}")
        robot.update(q)
        d = robot.data
        poses = self._poses
        for i, fid in enumerate(self._frame_ids):
            poses[i] = d.oMf[fid].homogeneous
        hands = targets.hands
        for a, li in enumerate(self.arms):
            ht = hands.get(li.limb.name) if hands else None
            if ht is None:
                self._hand_p[a] = self.nominal_hands[li.limb.name]
                self._hand_v[a] = 0.0
            else:
                self._hand_p[a] = ht.position_in_body
                self._hand_v[a] = ht.velocity_in_body
        left, right = targets.soles["left"], targets.soles["right"]
        try:
            v, xo, scale, q1, q2, q_arms, J_fsem, cdot_fsem, sigma_min, lam, err = tick_kernel(
                d.J, robot.Jcom, d.com[0], poses,
                self._limb_idx, self._limb_n, self._limb_m,
                0 if targets.support == "left" else 1,
                targets.com, targets.com_velocity, targets.body_rotation,
                targets.body_angular_velocity,
                (left.position, left.rotation, left.linear_velocity, left.angular_velocity),
                (right.position, right.rotation, right.linear_velocity, right.angular_velocity),
                self._hand_p, self._hand_v,
                self._gains, targets.horizontal_com_feedback, self._inv_vlim,
                cfg.damping.threshold, cfg.damping.max_damping,
            )  # fmt: skip
        except np.linalg.LinAlgError as error:
            raise KinematicsError(
                f"jacobian: not finite at this configuration ({error})"
            ) from error
        resolution = Resolution(
            base_qdot=q1,
            world_qdots=(q2,),
            body_qdots=tuple(q_arms[a, :n] for a, n in enumerate(self._limb_n[2:].tolist())),
            body_twist=xo / scale,
            J_fsem=J_fsem,
            cdot_fsem=cdot_fsem,
            info=SolveInfo(sigma_min, lam),
        )
        return WholeBodyVelocity(
            v=v,
            body_twist_in_world=xo,
            resolution=resolution,
            errors=TaskErrors(*err.tolist()),
            scale=scale,
        )

    def integrate(self, q: np.ndarray, v: np.ndarray, dt: float) -> np.ndarray:
        """q (+) v dt on the configuration manifold."""
        return pin.integrate(self.robot.model, q, v * dt)
