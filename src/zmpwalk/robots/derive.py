"""Per-robot settings derived from the URDF and the description, when a file omits them.

All quantities are computed on the pinocchio model with the base at the world
origin, upright:

- **nominal posture** (:func:`bent_knee_posture`): each leg solved (bounded least
  squares inside its joint limits, less a margin) so that its sole keeps its
  stretched-leg orientation and rises by ``drop`` towards the hip, the knee bent
  the way its joint limits allow (the side with the larger range); joints of no
  leg at 0, or at the nearest limit less the margin when 0 is outside.
- **com_height**: the CoM above the soles in the nominal posture [m].
- **step_width**: the lateral distance of the sole centres in the nominal posture [m].
- **max_step_length** (:func:`reach`): the longest step of a two-step walk at
  ``com_height`` (default timing) that the whole-body resolution follows with
  every joint inside its limits and each knee bent at least :data:`KNEE_MARGIN`
  the nominal way (a straight knee is a singularity: the walk stops tracking),
  by bisection to about 1 cm.
- **max_step_width** (:func:`side_reach`): the widest stance (lateral distance of
  the sole centres) a sidestep reaches at ``com_height`` (default timing: the lead
  foot steps out, the other closes), to either side, under the same conditions as
  ``max_step_length``, by bisection to about 1 cm.
- **step_length**: half of ``max_step_length``, to the centimetre below.
- **servo gains**: those measured on the bundled robot (kp 3e4 N m/rad, kd 400
  N m s/rad for 45.8 kg and 0.71 m legs, hip to sole) scaled with mass x leg length
  (the gravity torque a joint holds), kd / kp kept: the bundled URDF derives its own.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from zmpwalk.constants import SIDES
from zmpwalk.exceptions import RobotDescriptionError
from zmpwalk.footsteps.footstep import FootstepPlan, StepLimits
from zmpwalk.robots.description import RobotDescription
from zmpwalk.robots.model import RobotModel

KNEE_MARGIN = 0.2
"""[rad] smallest knee bend a walk keeps for max_step_length (on the bundled robot at
z_c 0.68 m a 0.30 m step keeps 0.40 rad and walks; a 0.35 m step straightens the knee
and falls)"""
LIMIT_MARGIN = 0.05
"""[rad] distance the derived posture keeps from every joint limit"""
REFERENCE_KP, REFERENCE_KD = 3.0e4, 400.0
REFERENCE_MASS, REFERENCE_LEG = 45.8, 0.71
"""the bundled robot's servo gains, mass [kg] and hip-to-sole length [m] (as
:func:`leg_geometry` measures it: first leg joint to sole, stretched)"""


@dataclass(frozen=True)
class LegGeometry:
    """Joints and lengths of one leg at the stretched (all-zero) configuration."""

    joints: tuple[str, ...]
    knee: str
    knee_sign: float
    """+1 or -1: the sign of a bent knee"""
    length: float
    """hip (first joint) to sole [m]"""


def _joint_axis_and_origin(
    robot: RobotModel, q: np.ndarray, name: str
) -> tuple[np.ndarray, np.ndarray]:
    m, d = robot.model, robot.data
    jid = m.getJointId(name)
    pin.computeJointJacobians(m, d, q)
    return d.J[3:6, m.joints[jid].idx_v].copy(), d.oMi[jid].translation.copy()


def leg_geometry(robot: RobotModel, side: str, q: np.ndarray | None = None) -> LegGeometry:
    """The knee of a leg: the pitch joint (axis along the base's y) nearest the leg's middle."""
    m = robot.model
    q = pin.neutral(m) if q is None else q
    leg = robot.description.leg(side)
    pin.framesForwardKinematics(m, robot.data, q)
    sole = robot.data.oMf[robot.sole_frame_ids[side]].translation.copy()
    info = [(j, *_joint_axis_and_origin(robot, q, j)) for j in leg.joints]
    hip = info[0][2]
    length = float(np.linalg.norm(sole - hip))
    middle = 0.5 * (hip[2] + sole[2])
    pitch = [(abs(p[2] - middle), j) for j, axis, p in info if abs(axis[1]) > 0.9]
    if not pitch:
        raise RobotDescriptionError(
            f"limbs.{leg.name}: no joint turns about the base's y axis (no knee); give nominal_posture"
        )
    knee = min(pitch)[1]
    iq = m.joints[m.getJointId(knee)].idx_q
    lo, hi = m.lowerPositionLimit[iq], m.upperPositionLimit[iq]
    return LegGeometry(leg.joints, knee, 1.0 if hi >= -lo else -1.0, length)


def _margin(lo: float, hi: float) -> float:
    return min(LIMIT_MARGIN, 0.25 * (hi - lo))


def _rest_posture(robot: RobotModel) -> np.ndarray:
    """Every joint at 0, or inside its limits by the margin when 0 is not."""
    m = robot.model
    q = pin.neutral(m)
    for k in range(7, m.nq):
        lo, hi = m.lowerPositionLimit[k], m.upperPositionLimit[k]
        if hi > lo:
            e = _margin(lo, hi)
            q[k] = min(max(0.0, lo + e), hi - e)
    return q


def bent_knee_posture(
    robot: RobotModel, knee_bend: float = 0.8, smaller: bool = True
) -> dict[str, float]:
    """A nominal posture with both knees bent about ``knee_bend`` [rad], inside the limits.

    With ``smaller``, tries 0.6 and 0.4 rad if the legs' limits refuse that one; raises
    :class:`RobotDescriptionError` naming the leg and its knee when none fits.
    """
    from scipy.optimize import least_squares

    m, d = robot.model, robot.data
    q0 = _rest_posture(robot)
    legs = {side: leg_geometry(robot, side) for side in SIDES}
    out = {name: float(q0[m.joints[m.getJointId(name)].idx_q]) for name in robot.joint_names}
    for side in SIDES:
        g = legs[side]
        fid = robot.sole_frame_ids[side]
        iq = [m.joints[m.getJointId(j)].idx_q for j in g.joints]
        qs = pin.neutral(m)
        pin.framesForwardKinematics(m, d, qs)
        stretched = d.oMf[fid].copy()
        lo = m.lowerPositionLimit[iq].copy()
        hi = m.upperPositionLimit[iq].copy()
        for i in range(len(iq)):
            e = _margin(lo[i], hi[i])
            lo[i], hi[i] = lo[i] + e, hi[i] - e
        k = g.joints.index(g.knee)
        axes = [_joint_axis_and_origin(robot, qs, j)[0] for j in g.joints]
        found = None
        why = ""
        for bend in (knee_bend, 0.6, 0.4) if smaller else (knee_bend,):
            drop = g.length * (1.0 - math.cos(0.5 * bend))
            target = pin.SE3(stretched.rotation, stretched.translation + np.array([0, 0, drop]))
            # bent knee only: the knee's bound on the straight side is half the bend
            klo, khi = lo[k], hi[k]
            if g.knee_sign > 0:
                klo = max(klo, 0.5 * bend)
            else:
                khi = min(khi, -0.5 * bend)
            if klo >= khi:
                continue
            blo, bhi = lo.copy(), hi.copy()
            blo[k], bhi[k] = klo, khi
            x0 = np.zeros(len(iq))
            x0[k] = g.knee_sign * bend
            for i, a in enumerate(axes):  # hip and ankle pitch share the bend
                if i != k and abs(a[1]) > 0.9:
                    x0[i] = -0.5 * g.knee_sign * bend * float(np.sign(a[1] * axes[k][1]))
            free_x0 = x0.copy()
            x0 = np.clip(x0, blo + 1e-9, bhi - 1e-9)

            def residual(
                x: np.ndarray,
                iq: list[int] = iq,
                target: pin.SE3 = target,
                qs: np.ndarray = qs,
                fid: int = fid,
            ) -> np.ndarray:
                q = qs.copy()
                q[iq] = x
                pin.framesForwardKinematics(m, d, q)
                return pin.log6(target.actInv(d.oMf[fid])).vector

            sol = least_squares(residual, x0, bounds=(blo, bhi), xtol=1e-14, ftol=1e-14, gtol=1e-14)
            if np.linalg.norm(sol.fun) < 1e-8:
                found = sol.x
                break
            # the same posture with only the knee bounded: which limits forbid it
            flo, fhi = np.full(len(iq), -math.pi), np.full(len(iq), math.pi)
            flo[k], fhi[k] = klo, khi
            free = least_squares(
                residual, np.clip(free_x0, flo + 1e-9, fhi - 1e-9), bounds=(flo, fhi),
                xtol=1e-14, ftol=1e-14, gtol=1e-14,
            )  # fmt: skip
            if np.linalg.norm(free.fun) < 1e-8:
                why = _beyond_limits(m, g.joints, iq, free.x, bend)
        if found is None:
            iqk = iq[k]
            raise RobotDescriptionError(
                f"nominal_posture: no bent-knee posture of the {side} leg inside its joint limits "
                f"(knee {g.knee!r} in [{m.lowerPositionLimit[iqk]:g}, {m.upperPositionLimit[iqk]:g}] rad"
                f"{why}); give nominal_posture"
            )
        for j, x in zip(g.joints, found, strict=True):
            out[j] = float(x)
    return out


def _beyond_limits(
    m: pin.Model, joints: tuple[str, ...], iq: list[int], x: np.ndarray, bend: float
) -> str:
    """Which joints a level sole with the knee bent ``bend`` puts beyond their URDF limits."""
    out = []
    for j, i, v in zip(joints, iq, x, strict=True):
        lo, hi = m.lowerPositionLimit[i], m.upperPositionLimit[i]
        if v < lo or v > hi:
            side = f"below its lower limit {lo:g}" if v < lo else f"above its upper limit {hi:g}"
            out.append(f"{j!r} at {v:.3g} rad, {side}")
    return f"; a level sole at a {bend:g} rad bend needs " + ", ".join(out) if out else ""


def nominal_measures(robot: RobotModel) -> tuple[float, float]:
    """CoM height above the soles and lateral sole distance in the nominal posture [m]."""
    robot.update(robot.q_nominal)
    p = {s: robot.frame_pose(robot.sole_frame_ids[s])[0].copy() for s in SIDES}
    _, R_b = robot.base_pose()
    height = float(robot.com[2] - 0.5 * (p["left"][2] + p["right"][2]))
    width = float(abs(R_b[:, 1] @ (p["left"] - p["right"])))
    return height, width


def _resolves(robot: RobotModel, plan: FootstepPlan, com_height: float) -> bool:
    """Whether ``plan`` resolves at ``com_height`` inside the joint limits with both knees
    bent at least :data:`KNEE_MARGIN` the nominal way."""
    from zmpwalk.exceptions import ZmpwalkError
    from zmpwalk.kinematics.joint_trajectory import resolve_pattern
    from zmpwalk.pattern import PatternConfig, generate_pattern

    cfg = PatternConfig(
        com_height=com_height, sole=robot.description.soles["left"].shape, limits=PROBE_LIMITS
    )
    try:
        traj = resolve_pattern(generate_pattern(plan, cfg), robot)
    except ZmpwalkError:
        return False
    m = robot.model
    for side in SIDES:
        g = leg_geometry(robot, side, robot.q_nominal)
        knee = traj.q[:, m.joints[m.getJointId(g.knee)].idx_q]
        if float(np.min(g.knee_sign * knee)) < KNEE_MARGIN:
            return False
    return True


PROBE_LIMITS = StepLimits(max_step_length=3.0, min_step_width=0.0, max_step_width=3.0)
"""the step limits of a probe walk: wide open, so that only the legs refuse a step (the
soles may still not overlap)"""


def walk_reaches(robot: RobotModel, length: float, com_height: float, width: float) -> bool:
    """Whether a two-step walk of ``length`` [m] steps resolves with the knees bent (module doc)."""
    from zmpwalk.footsteps import straight

    return _resolves(robot, straight(2, length, width), com_height)


def sidestep_reaches(robot: RobotModel, stance: float, com_height: float, width: float) -> bool:
    """Whether a sidestep out to ``stance`` [m] between the sole centres (from ``width``,
    then closing to it) resolves with the knees bent, to the left and to the right."""
    from zmpwalk.footsteps import sideways

    shift = stance - width
    return all(_resolves(robot, sideways(1, s, width), com_height) for s in (shift, -shift))


def _bisect(ok: Callable[[float], bool], lo: float, hi: float, iterations: int) -> float:
    """The largest value in [lo, hi] that ``ok`` accepts, ``ok(lo)`` assumed (bisection)."""
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def reach(robot: RobotModel, com_height: float, width: float, iterations: int = 7) -> float:
    """Longest step [m] (bisection to ~1 cm) the legs walk at ``com_height``; 0 if none."""
    leg = leg_geometry(robot, "left").length
    if not walk_reaches(robot, 0.02, com_height, width):
        return 0.0
    return _bisect(lambda x: walk_reaches(robot, x, com_height, width), 0.0, 1.2 * leg, iterations)


def side_reach(robot: RobotModel, com_height: float, width: float, iterations: int = 7) -> float:
    """Widest stance [m] (bisection to ~1 cm) a sidestep from ``width`` reaches at
    ``com_height``; ``width`` itself if a 1 cm wider one does not."""
    leg = leg_geometry(robot, "left").length
    if not sidestep_reaches(robot, width + 0.01, com_height, width):
        return width
    return _bisect(
        lambda w: sidestep_reaches(robot, w, com_height, width), width, width + leg, iterations
    )


def servo_gains(robot: RobotModel) -> tuple[float, float]:
    """kp [N m/rad], kd [N m s/rad] scaled from the bundled robot's with mass x leg length."""
    leg = leg_geometry(robot, "left").length
    scale = robot.mass * leg / (REFERENCE_MASS * REFERENCE_LEG)
    kp = REFERENCE_KP * scale
    return kp, kp * REFERENCE_KD / REFERENCE_KP


MIN_REACH = 0.1
"""[m] a derived posture whose legs reach less than this step is tried with less knee bend"""


def derive_missing(desc: RobotDescription, missing: tuple[str, ...]) -> RobotDescription:
    """``desc`` with the settings named in ``missing`` derived (see the module docstring).

    Without a nominal posture, knee bends of 0.8, 0.6 and 0.4 rad are tried in turn;
    the first whose legs reach a :data:`MIN_REACH` step at its own CoM height is kept
    (else the one reaching furthest); none inside the limits raises. The sidestep
    stance is derived once, on the posture kept.
    """
    rest = tuple(k for k in missing if k != "max_step_width")
    robot = RobotModel(desc)
    if "nominal_posture" in missing:
        out = _kept_posture(desc, robot, rest)
        robot = RobotModel(out)
    else:
        out = _derive(desc, robot, rest)
    if "max_step_width" in missing:
        wide = math.floor(side_reach(robot, out.com_height, out.step_width) * 100) / 100
        out = dataclasses.replace(out, max_step_width=max(out.step_width, wide))
    return dataclasses.replace(out, derived=frozenset(missing))


def _kept_posture(
    desc: RobotDescription, robot: RobotModel, missing: tuple[str, ...]
) -> RobotDescription:
    """The settings derived on the first bent-knee posture whose legs walk (derive_missing)."""
    best: tuple[float, RobotDescription] | None = None
    problem: RobotDescriptionError | None = None
    for bend in (0.8, 0.6, 0.4):
        try:
            posture = bent_knee_posture(robot, bend, smaller=False)
            candidate = dataclasses.replace(desc, nominal_posture=posture)
            out = _derive(candidate, RobotModel(candidate), missing)
        except RobotDescriptionError as err:
            problem = err
            continue
        if out.max_step_length >= MIN_REACH:
            return out
        if best is None or out.max_step_length > best[0]:
            best = (out.max_step_length, out)
    if best is not None and best[0] > 0.0:
        return best[1]
    raise problem or RobotDescriptionError(
        "nominal_posture: no bent-knee posture inside the joint limits lets the legs walk; "
        "give nominal_posture"
    )


def _derive(
    desc: RobotDescription, robot: RobotModel, missing: tuple[str, ...]
) -> RobotDescription:
    values: dict[str, object] = {}
    height, width = nominal_measures(robot)
    com_height = desc.com_height if "com_height" not in missing else round(height, 3)
    step_width = desc.step_width if "step_width" not in missing else round(width, 3)
    if "com_height" in missing:
        values["com_height"] = com_height
    if "step_width" in missing:
        values["step_width"] = step_width
    if "max_step_length" in missing:
        values["max_step_length"] = math.floor(reach(robot, com_height, step_width) * 100) / 100
    max_step = float(values.get("max_step_length", desc.max_step_length))  # type: ignore[arg-type]
    if max_step <= 0.0:
        raise RobotDescriptionError(
            f"com_height: the legs walk no step at {com_height:g} m with the knees bent "
            f">= {KNEE_MARGIN:g} rad inside the joint limits; lower com_height or give nominal_posture"
        )
    if "step_length" in missing:
        values["step_length"] = math.floor(50 * max_step) / 100
    if "servo_kp" in missing or "servo_kd" in missing:
        kp, kd = servo_gains(robot)
        if "servo_kp" in missing:
            values["servo_kp"] = float(f"{kp:.3g}")
        if "servo_kd" in missing:
            values["servo_kd"] = float(f"{kd:.3g}")
    return dataclasses.replace(desc, derived=frozenset(missing), **values)  # type: ignore[arg-type]
