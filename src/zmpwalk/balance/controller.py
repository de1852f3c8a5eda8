"""The balance controller tick: estimation -> stabilizer -> kinematic resolution -> joint targets.

Pure numpy/pinocchio: it receives a :class:`Measurement` and returns joint
position targets; it never sees the simulator.

The controller keeps a kinematic reference robot ``q_ref`` whose soles follow
the plan. Each tick, the stabilizer's commanded CoM velocity (or, without the
stabilizer, the planned one) is resolved into joint velocities (Choi 2007) and
integrated into ``q_ref``; its joint angles are the servo targets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from zmpwalk.balance.estimation import FootSensor, KinematicEstimator, ZmpEstimator
from zmpwalk.balance.foot_damping import FootDamping, FootDampingGains
from zmpwalk.balance.stabilizer import CoMZmpStabilizer, StabilizerGains, delay_scaled_gains
from zmpwalk.balance.state_estimation import (
    CoMKalman,
    EstimatorConfig,
    OrientationFilter,
    kinematic_noise,
)
from zmpwalk.balance.targets import Anchor, CoMFeedback, PatternTargets, TargetSource, TickTargets
from zmpwalk.config import Config, param
from zmpwalk.constants import SIDES
from zmpwalk.kinematics.joint_trajectory import initial_configuration
from zmpwalk.kinematics.reach import LegReach
from zmpwalk.kinematics.whole_body import (
    HandTarget,
    KinematicResolver,
    ResolverConfig,
    SoleTarget,
    WholeBodyTargets,
)
from zmpwalk.pattern import WalkingPattern
from zmpwalk.robots.model import RobotModel


@dataclass(frozen=True)
class Measurement:
    """Sensor readings of one tick."""

    t: float
    joints: np.ndarray  # encoder angles, pinocchio joint order [rad]
    imu_rotation: np.ndarray  # IMU orientation in world (3, 3)
    forces: np.ndarray  # ankle F/T forces, rows left, right, each in its sensor frame [N], (2, 3)
    torques: np.ndarray  # ankle F/T moments about the sensor origins, same frames [N m], (2, 3)
    gyro: np.ndarray | None = None  # IMU angular rate in the IMU frame [rad/s], (3,)
    accelerometer: np.ndarray | None = None  # IMU specific force in the IMU frame [m/s^2], (3,)


@dataclass(frozen=True)
class ArmMotion(Config):
    """Rhythmic hand motion in the body frame while balancing (the paper's 'dancing').

    Each hand moves on an ellipse in the body's x-z plane about its nominal position;
    in phase (both arms swing forward and up together, which moves the CoM the most)
    unless ``antiphase``.
    """

    amplitude: float = param(
        0.08, "hand motion amplitude", "m", ge=0.0, le=0.2, flag="dance-amplitude"
    )
    frequency: float = param(
        0.5, "hand motion frequency", "Hz", gt=0.0, le=5.0, flag="dance-frequency"
    )
    antiphase: bool = param(False, "the arms move in antiphase", cli=False)

    def targets(self, t: float, nominal: dict[str, np.ndarray]) -> dict[str, HandTarget]:
        out = {}
        w = 2.0 * math.pi * self.frequency
        for i, (name, p0) in enumerate(sorted(nominal.items())):
            phase = math.pi * i if self.antiphase else 0.0
            s, c = math.sin(w * t + phase), math.cos(w * t + phase)
            # ramp in over one period so the motion starts at rest
            ramp = min(1.0, t * self.frequency)
            offset = self.amplitude * ramp * np.array([0.5 * s, 0.0, 0.5 * (1.0 - c)])
            vel = self.amplitude * ramp * w * np.array([0.5 * c, 0.0, 0.5 * s])
            out[name] = HandTarget(p0 + offset, vel)
        return out


@dataclass(frozen=True)
class ControllerConfig(Config):
    """Settings of the balance controller."""

    stabilizer: bool = param(
        True,
        "close the loop with the CoM/ZMP stabilizer (off: the reference played back "
        "without feedback)",
    )
    gains: StabilizerGains = field(default_factory=StabilizerGains)
    foot_damping: FootDampingGains = field(default_factory=FootDampingGains)
    """the stance ankle's CoP loop (with the stabilizer only; damping 0: off)"""
    resolver: ResolverConfig = field(default_factory=ResolverConfig)
    arm_motion: ArmMotion | None = None
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    """orientation complementary filter and CoM Kalman filter"""
    land_flat: bool = param(
        True, "single support: turn the swing sole's target by the inverse of the measured "
        "stance-sole tilt about its CoP, so that the foot lands flat when the robot tips",
        cli=False,
    )  # fmt: skip
    land_flat_deadband: float = param(
        0.017, "stance-sole tilt below which land flat does nothing (sensor noise, the "
        "nominal walk); beyond it, the tilt less this", "rad", ge=0.0, cli=False,
    )  # fmt: skip
    land_flat_time: float = param(
        0.03, "time constant of the land-flat mapping's onset after lift-off and fade after "
        "touch-down", "s", gt=0.0,
        cli=False,
    )  # fmt: skip
    reach_knee: float = param(
        0.65, "double support: a sole that its leg reaches only with the knee bent less than "
        "this share of its bend at the start is lifted to where the leg reaches it, instead "
        "of the leg's extension pushing the robot up (0: off)", "", ge=0.0, lt=1.0, cli=False,
    )  # fmt: skip
    zmp_filter: float = param(
        0.02, "time constant of the first-order low-pass on the measured ZMP (0: none)", "s",
        ge=0.0, cli=False,
    )  # fmt: skip
    delay_gain_scaling: bool = param(
        True, "with --latency, lower k_p so that the ZMP loop keeps the gain margin the gains "
        "have without a delay (k_p set by hand is lowered too; off: the gains as given)",
    )  # fmt: skip
    servo_lag: float = param(
        0.015, "time constant of the CoM velocity's response to its command, in the delay "
        "gain scaling's loop model (identified on the bundled robot)", "s", gt=0.0, cli=False,
    )  # fmt: skip


@dataclass(frozen=True)
class ControllerOutput:
    """Result of a tick."""

    joint_targets: np.ndarray  # servo targets at the next tick, pinocchio joint order [rad]
    joint_velocities: np.ndarray  # reference joint rates until then [rad/s]
    com_estimate: np.ndarray  # world [m]
    zmp_measured: np.ndarray  # world (x, y) [m], NaN when no foot is loaded
    com_command: np.ndarray  # commanded CoM velocity (x, y) in world [m/s]
    normal_force: np.ndarray  # ground normal force on the left and right foot [N], (2,)
    com_velocity_estimate: np.ndarray  # estimated CoM velocity (x, y), world [m/s]
    reference: TickTargets  # the tick's reference (CoM, ZMP, phase) and next targets


class BalanceController:
    """Runs a walking pattern (or any :class:`TargetSource`) on a robot, closing the loop on
    the measured ZMP and the estimated CoM.

    ``measurement_delay`` [s] is the known age of every measurement: the estimate is
    predicted across it (:meth:`CoMKalman.predict`) and the ZMP feedback compares the
    measured ZMP with the reference of the tick it was measured at. ``imu_noise``
    [deg per axis] is the known noise of the IMU's orientation: the CoM filter weighs
    the kinematic CoM by it (:func:`kinematic_noise`).
    """

    def __init__(
        self,
        robot: RobotModel,
        pattern: WalkingPattern | TargetSource,
        sensors: dict[str, FootSensor],
        config: ControllerConfig | None = None,
        measurement_delay: float = 0.0,
        imu_noise: float = 0.0,
    ) -> None:
        self.robot = robot
        source: TargetSource = (
            PatternTargets(pattern) if isinstance(pattern, WalkingPattern) else pattern
        )
        self.source = source
        self.config = config or ControllerConfig()
        self.dt = dt = source.dt
        self.z_c = source.com_height
        self.delay = round(measurement_delay / dt)
        self.stabilizer = CoMZmpStabilizer(self._gains(), self.z_c, source.gravity)
        self.resolver = KinematicResolver(robot, self.config.resolver)
        g = 1.0 / dt
        self.step_resolver = KinematicResolver(
            robot,
            replace(self.config.resolver, gain_com=g, gain_body=g, gain_sole=g, gain_hand=g),
        )
        self.estimator = KinematicEstimator(robot)
        self.zmp_estimator = ZmpEstimator(sensors, source.gravity)
        est = self.config.estimator
        self.orientation = OrientationFilter(est.orientation_crossover, dt)
        noise = kinematic_noise(est.kinematic_noise, imu_noise, self.z_c)
        self.kinematic_noise = noise if est.com_filter else None
        """[m] the kinematic CoM noise the CoM filter weighs by (None: no filter)"""
        self.com_filter = (
            CoMKalman(dt, self.z_c, source.gravity, noise, est.force_noise)
            if est.com_filter
            else None
        )
        self.q_ref = initial_configuration(self.resolver, source.initial())
        self.zmp_filtered: np.ndarray | None = None
        self._zero3 = np.zeros(3)
        self.foot_damping = FootDamping(self.config.foot_damping, dt)
        tau = self.config.zmp_filter
        self._alpha = 1.0 if tau <= 0 else dt / (tau + dt)
        # per tick: the anchor and the reference (for a delayed measurement's tick)
        self._anchors: dict[int, Anchor] = {}
        self._refs: dict[int, TickTargets] = {}
        self._prev_anchor: Anchor | None = None
        # land flat: the swing side, the applied tilt (rotation vector) and its pivot
        self._tilt_side: str | None = None
        self._tilt_r = np.zeros(3)
        self._tilt_p = np.zeros(3)
        self._tilt_rate = dt / (self.config.land_flat_time + dt)
        # the tick's switches, read once here
        self._stabilizer = self.config.stabilizer
        self._damping = self.config.stabilizer and self.config.foot_damping.enabled
        share = self.config.reach_knee
        self.reach = LegReach(robot, share, self.q_ref) if share > 0 else None

    def _gains(self) -> StabilizerGains:
        """The configured gains; with a measurement delay, ``delay_gain_scaling`` and the CoM
        filter (whose prediction across the delay the loop model assumes), k_p lowered to
        keep the no-delay gain margin (:func:`delay_scaled_gains`)."""
        cfg = self.config
        if not (self.delay and cfg.delay_gain_scaling and cfg.estimator.com_filter):
            return cfg.gains  # (the model predicts the CoM across the delay: the filter)
        cfg.gains.check_iss(self.z_c, self.source.gravity)  # as configured, before scaling
        omega = math.sqrt(self.source.gravity / self.z_c)
        return delay_scaled_gains(
            cfg.gains, omega, self.delay * self.dt, self.dt, cfg.servo_lag, cfg.zmp_filter
        )

    def _yaw(self, anchor: Anchor) -> float | None:
        """The estimator's heading anchor: the stance sole's planned yaw [rad] (None: the
        IMU's heading, ``EstimatorConfig.stance_heading`` off)."""
        return anchor.stance_yaw if self.config.estimator.stance_heading else None

    def _land_flat(
        self,
        soles: dict[str, SoleTarget],
        planned: dict[str, SoleTarget],
        phase: str,
        rotations: np.ndarray,
        cop: np.ndarray,
    ) -> dict[str, SoleTarget]:
        """Single support: the swing sole's target through the inverse stance tilt
        (:func:`_stance_tilt`), low-passed with ``land_flat_time`` from lift-off; after
        touch-down the mapping fades on the landed foot with the same time constant, so
        the targets stay continuous."""
        target = self._zero3
        if phase in SIDES:
            swing = "right" if phase == "left" else "left"
            if swing != self._tilt_side:
                self._tilt_r[:] = 0.0
                self._tilt_side = swing
            tilt = _stance_tilt(planned, phase, rotations, cop, self.config.land_flat_deadband)
            if tilt is not None:
                target, self._tilt_p = tilt
        elif self._tilt_side is None:
            return soles
        if target is self._zero3 and not self._tilt_r.any():
            return soles  # at rest: the low-pass keeps it there
        self._tilt_r += (target - self._tilt_r) * self._tilt_rate
        if not self._tilt_r.any():
            return soles
        out = dict(soles)
        side = self._tilt_side
        out[side] = _untilt(soles[side], self._tilt_r, self._tilt_p)
        return out

    def update(self, k: int, meas: Measurement) -> ControllerOutput:
        """Tick ``k``; advances ``q_ref`` by one period. ``meas`` was taken ``delay`` ticks ago."""
        dt = self.dt
        j = max(0, k - self.delay)  # the tick the measurement belongs to
        anchor_k = self._anchors[k] = self.source.anchor(k)
        anchor = self._anchors.get(j, anchor_k)
        R_imu = self.orientation.update(meas.imu_rotation, meas.gyro)
        est = self.estimator.estimate(
            meas.joints, R_imu, anchor.support, anchor.stance_sole, self._yaw(anchor)
        )
        prev = self._prev_anchor
        if (
            self.com_filter is not None
            and prev is not None
            and (
                prev.support != anchor.support
                or prev.stance_sole.tolist() != anchor.stance_sole.tolist()
            )
        ):
            # the anchor moved to another sole (or print): the kinematic CoM jumps by
            # the new sole's offset from where the old anchor puts it; the filter's
            # state moves with it, so the jump does not read as a velocity
            before = self.estimator.com_at(prev.support, prev.stance_sole, self._yaw(prev))
            self.com_filter.shift(est.com - before)
        self._prev_anchor = anchor
        zmp = self.zmp_estimator.measure(
            meas.forces, meas.torques, est.sole_positions, est.sole_rotations
        )
        if not math.isnan(zmp.zmp[0]):
            if self.zmp_filtered is None:
                self.zmp_filtered = zmp.zmp.copy()
            else:
                self.zmp_filtered += self._alpha * (zmp.zmp - self.zmp_filtered)
        # CoM state at tick j, then predicted to tick k through the commanded ZMPs
        settling = self.orientation.settling  # the kinematic CoM still moves with the tilt
        if self.com_filter is not None:
            if settling:
                self.com_filter.restart()  # estimate: the robot starts at rest
            x = self.com_filter.update(est.com, zmp.zmp)
            if self.delay:
                x = self.com_filter.predict(
                    x, [self._refs[i].zmp for i in range(j, k) if i in self._refs]
                )
            com_xy, com_v = x[0], x[1]
        else:
            com_xy, com_v = est.com[:2], np.zeros(2)
        # no feedback while the orientation filter settles: the estimate rests on too
        # few readings to start a recovery from
        ref = self.source.step(k, None if settling else CoMFeedback(com_xy, com_v))
        self._refs[k] = ref
        for old in (k - self.delay - 2,):
            self._refs.pop(old, None)
            self._anchors.pop(old, None)
        ref_j = self._refs.get(j, ref)
        # Task targets at the end of this tick (tick k+1), reached by one step of
        # length dt: the commanded task velocities are (x_d(k+1) - x(k)) / dt (the
        # resolver's feedback gains are 1/dt, feed-forward zero). This keeps the
        # reference robot on the plan without drift and without lag.
        nxt = ref.next
        hands = {}
        if self.config.arm_motion is not None:
            hands = {
                name: HandTarget(h.position_in_body)
                for name, h in self.config.arm_motion.targets(
                    meas.t + (self.delay + 1) * dt, self.resolver.nominal_hands
                ).items()
            }
        stabilize = self._stabilizer and self.zmp_filtered is not None
        soles = nxt.soles
        if stabilize and self._damping:
            phase = ref_j.phase
            self.foot_damping.update(
                phase if phase in ("left", "right") else None,
                ref_j.zmp_ref, zmp.cop, zmp.normal_force, est.sole_rotations,
            )  # fmt: skip
            soles = self.foot_damping.tilt_soles(soles)
        if self.reach is not None and ref.phase not in SIDES:
            lifts = self.reach.lifts(self.q_ref, soles)
            if lifts.any():  # (the lift ends with the double support: swings start on prints)
                soles = LegReach.raised(soles, lifts)
        if self.config.land_flat:
            soles = self._land_flat(soles, nxt.soles, str(ref_j.phase), est.sole_rotations, zmp.cop)
        if stabilize and self.zmp_filtered is not None:
            u = self.stabilizer.update(ref.com, ref.com_vel, ref_j.zmp, com_xy, self.zmp_filtered)
            u0, u1 = u.tolist()
            com_velocity = np.array([u0, u1, 0.0])
        else:
            u = ref.com_vel
            com_velocity = self._zero3
        tgt = WholeBodyTargets(
            com=nxt.com,
            com_velocity=com_velocity,
            body_rotation=nxt.body_rotation,
            body_angular_velocity=nxt.body_angular_velocity,
            soles=soles,
            support=anchor_k.support,
            hands=hands,
            horizontal_com_feedback=not stabilize,
        )
        w = self.step_resolver.compute(self.q_ref, tgt)
        self.q_ref = pin.integrate(self.robot.model, self.q_ref, w.v * dt)
        return ControllerOutput(
            joint_targets=self.q_ref[7:].copy(),
            joint_velocities=w.v[6:].copy(),
            com_estimate=np.array([*com_xy.tolist(), est.com[2]]),
            zmp_measured=zmp.zmp,
            com_command=np.asarray(u, dtype=float),
            normal_force=zmp.normal_force,
            com_velocity_estimate=np.asarray(com_v, dtype=float),
            reference=ref,
        )


def _stance_tilt(
    soles: dict[str, SoleTarget],
    stance: str,
    rotations: np.ndarray,
    cop: np.ndarray,
    deadband: float = 0.0,
) -> tuple[np.ndarray, np.ndarray] | None:
    """The stance sole's tilt (rotation vector, world) and its pivot; None when flat.

    The servos hold the reference robot's joint angles; with the stance sole tipped
    onto an edge by the rotation R (measured sole -> commanded sole) about a pivot p
    on the ground, every point of the robot is where R puts the reference's. A swing
    target P_w, R_w in world therefore needs the reference target
    p + R^T (P_w - p), R^T R_w: the foot lands flat and at ground height instead of
    toe first and early. p is the stance foot's CoP (its sole centre without one).
    """
    j = SIDES.index(stance)
    st = soles[stance]
    R = rotations[j] @ st.rotation.T  # measured stance sole relative to its target, world
    z = R[:, 2]
    angle = math.acos(max(-1.0, min(1.0, float(z[2]))))
    if angle <= deadband:
        return None
    # the tilt alone (no yaw): the smallest rotation taking world z to R's z axis
    axis = np.cross([0.0, 0.0, 1.0], z)
    axis /= np.linalg.norm(axis)
    p = st.position.copy()
    if np.all(np.isfinite(cop[j])):
        p[:2] = cop[j]
    p[2] = 0.0
    return axis * (angle - deadband), p


def _untilt(t: SoleTarget, rotvec: np.ndarray, p: np.ndarray) -> SoleTarget:
    """``t`` mapped through the inverse of the rotation ``rotvec`` about ``p``."""
    Rt = pin.exp3(rotvec)
    return SoleTarget(
        p + Rt.T @ (t.position - p), Rt.T @ t.rotation, t.linear_velocity, t.angular_velocity
    )
