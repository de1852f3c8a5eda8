"""Online walking: velocity commands in, CoM and feet out, one control tick at a time.

Every sampling period T the walker solves the walking QP (:mod:`zmpwalk.online.qp`)
from the current CoM state (the planned one, or a measured one) and applies its first
jerk for T, integrated exactly at the control tick dt. The phase timeline is the one
of :mod:`zmpwalk.reference.gait`: standing (double support, feet side by side), then
per step a double-support transfer and a single support, and at a stop a final
transfer to the feet midpoint and standing again.

Frames: the command ``(vx, vy, wz)`` is in the heading frame (x forward along the
walker's heading, y to its left) [m/s, m/s, rad/s]; every output is in world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from zmpwalk.constants import Side
from zmpwalk.exceptions import InvalidParameter, check_finite
from zmpwalk.footsteps.footstep import Footstep, SoleShape, StepLimits, StepTiming
from zmpwalk.online.commands import Velocity
from zmpwalk.online.config import (
    CAPTURE_MARGIN,
    QpMpcConfig,
    RecoveryConfig,
    _check_period_multiple,
    check_horizon,
)
from zmpwalk.online.qp import Prediction, QpResult, QpWeights, WalkingQp, ds, ss
from zmpwalk.planar import wrap_angle, yaw_rotation
from zmpwalk.reference.support_polygon import signed_distance_inside, support_polygon

MID = ((0, 0.5), (1, 0.5))
E0 = ((0, 1.0),)
E1 = ((1, 1.0),)


@dataclass(frozen=True)
class CoMState:
    """A CoM state in world: position (x, y) [m], velocity [m/s], acceleration [m/s^2].

    ``acceleration`` None keeps the walker's planned acceleration (a measurement
    usually gives position and velocity only).
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray | None = None


class WalkerTick(NamedTuple):
    """The walker at the end of one control tick (world frame)."""

    t: float
    """time [s]"""
    com: np.ndarray
    """CoM position (x, y, z) [m], (3,)"""
    com_vel: np.ndarray
    """CoM velocity [m/s], (3,)"""
    com_acc: np.ndarray
    """CoM acceleration [m/s^2], (3,)"""
    zmp: np.ndarray
    """cart-table ZMP c - (z_c/g) c'' [m], (2,)"""
    left_foot: np.ndarray
    """left sole pose (x, y, z, yaw) [m, rad], (4,)"""
    right_foot: np.ndarray
    """right sole pose (x, y, z, yaw) [m, rad], (4,)"""
    left_foot_vel: np.ndarray
    """left sole velocity (vx, vy, vz, yaw rate) [m/s, rad/s], (4,)"""
    right_foot_vel: np.ndarray
    """right sole velocity, (4,)"""
    phase: str
    """'double', or the support foot 'left' / 'right'"""
    replanned: bool
    """whether the QP was solved at the start of this tick"""


class RecoveryStep(NamedTuple):
    """A recovery step: when its recovery was first triggered [s], when it landed [s],
    its side, and where it landed (world)."""

    t_trigger: float
    t_land: float
    side: str
    x: float
    y: float
    yaw: float


class RecoveryStand(NamedTuple):
    """A stand after a walking recovery, the command on hold: from the landing that
    caught the capture point [s] to its end [s], and how it ended: 'settled' (the
    capture point near the feet's midpoint), 'timed out' (4 ``stand_time``) or 'pushed'
    (a standing recovery step started). ``t_end`` and ``ended`` None: standing at the
    end of the run."""

    t_start: float
    t_end: float | None
    ended: str | None


class Landing(NamedTuple):
    """A footstep as it landed: time [s], side, sole centre (x, y) and yaw in world."""

    t_land: float
    side: str
    x: float
    y: float
    yaw: float


def _quintic(
    p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, p1: np.ndarray, D: float
) -> np.ndarray:
    """Coefficients (6, k) of the quintic from (p0, v0, a0) to (p1, 0, 0) in time D."""
    h = p1 - p0
    c = np.empty((6, p0.shape[0]))
    c[0], c[1], c[2] = p0, v0, 0.5 * a0
    c[3] = (20.0 * h - 12.0 * v0 * D - 3.0 * a0 * D * D) / (2.0 * D**3)
    c[4] = (-30.0 * h + 16.0 * v0 * D + 3.0 * a0 * D * D) / (2.0 * D**4)
    c[5] = (12.0 * h - 6.0 * v0 * D - a0 * D * D) / (2.0 * D**5)
    return c


def _lift(s: float) -> tuple[float, float]:
    """The lift profile h(s) = 64 s^3 (1 - s)^3 and dh/ds at one s (clipped to [0, 1]):
    :func:`zmpwalk.reference.swing_foot.lift_profile` on a float, for the control tick."""
    s = min(1.0, max(0.0, s))
    r = 1.0 - s
    return 64.0 * s**3 * r**3, 192.0 * s * s * r * r * (1.0 - 2.0 * s)


def _capture_margin(recovery: RecoveryConfig | None, sole: SoleShape) -> float:
    """The standing trigger's margin for ``sole`` [m]: ``capture_margin``, or 0.05 m and at
    most a quarter of the sole length (half the depth of two soles side by side). One not
    less than half the sole length is refused: the capture point at rest, at the centre
    of two soles side by side, would start recovery steps."""
    deepest = 0.5 * sole.length
    if recovery is None or recovery.capture_margin is None:
        return min(CAPTURE_MARGIN, 0.5 * deepest)
    if recovery.capture_margin >= deepest:
        raise InvalidParameter(
            "recovery.capture_margin",
            f"must be less than half the sole length = {deepest:g} m (the capture point at "
            f"rest would start a step), got {recovery.capture_margin:g} m",
        )
    return recovery.capture_margin


def _stand_margin(recovery: RecoveryConfig | None, sole: SoleShape, capture: float) -> float:
    """The stand's margin for ``sole`` [m]; inf without a stand. A ``stand_margin`` the
    soles cannot hold (two soles side by side are half a sole length deep, their
    centres at least a sole length less a sole width apart: the walker would never
    stand) is refused, and so is one not beyond the standing trigger's ``capture``
    margin [m] (a stand would start a standing recovery at once). Derived from the sole
    (``stand_depth``), such a margin leaves the stand out."""
    if recovery is None or not recovery.stand_after_capture:
        return math.inf
    deepest = 0.5 * sole.length
    if recovery.stand_margin is None:
        margin = recovery.stand_depth * deepest
        return margin if margin > capture else math.inf
    margin = recovery.stand_margin
    if margin <= capture:
        raise InvalidParameter(
            "recovery.stand_margin",
            f"must exceed capture_margin = {capture:g} m (standing, a capture point that "
            f"close to the edge starts a step), got {margin:g} m",
        )
    if margin >= deepest:
        raise InvalidParameter(
            "recovery.stand_margin",
            f"must be less than half the sole length = {deepest:g} m (the deepest point of "
            f"two soles side by side: the walker would never stand), got {margin:g} m",
        )
    return margin


class OnlineWalker:
    """Velocity-commanded walking with footsteps placed by the walking QP.

    ``start`` is the initial heading frame (x, y, yaw) in world: the feet stand side
    by side about it, ``config.step_width`` apart, the CoM above their midpoint.
    ``recovery`` (None: the walker ignores estimates passed to :meth:`observe`) sets
    when it replans from an estimated state and when it takes recovery steps.
    """

    def __init__(
        self,
        config: QpMpcConfig | None = None,
        timing: StepTiming | None = None,
        sole: SoleShape | None = None,
        limits: StepLimits | None = None,
        start: tuple[float, float, float] = (0.0, 0.0, 0.0),
        recovery: RecoveryConfig | None = None,
    ) -> None:
        self.config = cfg = config or QpMpcConfig()
        self.recovery = recovery
        self.timing = timing or StepTiming()
        self.sole = sole or SoleShape()
        self.limits = limits or StepLimits()
        T = cfg.sampling_period
        self._s = cfg.ticks_per_sample
        self._n_ds = _check_period_multiple(
            "double_support", self.timing.double_support, "sampling_period", T
        )
        self._n_ss = _check_period_multiple(
            "single_support", self.timing.single_support, "sampling_period", T
        )
        self._n_first = _check_period_multiple(
            "first_transfer", cfg.first_transfer, "sampling_period", T
        )
        check_horizon(cfg.horizon, T, self.timing.step_period, QpMpcConfig)
        self._nominal = (self._n_ds, self._n_ss)
        self._rec = self._rec_walk = self._nominal
        self._n_lead = self._n_inner = 1
        self._n_inner_ds = self._n_ds
        if recovery is not None:
            self._n_lead = _check_period_multiple(
                "recovery.min_landing_time", recovery.min_landing_time, "sampling_period", T
            )
            n_ds = _check_period_multiple(
                "recovery.double_support", recovery.double_support, "sampling_period", T
            )
            self._rec = (
                n_ds,
                _check_period_multiple(
                    "recovery.single_support", recovery.single_support, "sampling_period", T
                ),
            )
            self._n_inner = _check_period_multiple(
                "recovery.inner_single_support", recovery.inner_single_support, "sampling_period", T
            )
            self._n_inner_ds = _check_period_multiple(
                "recovery.inner_double_support", recovery.inner_double_support,
                "sampling_period", T, least=0,
            )  # fmt: skip
            self._rec_walk = (
                n_ds,
                _check_period_multiple(
                    "recovery.walking_single_support",
                    recovery.walking_single_support,
                    "sampling_period",
                    T,
                ),
            )
        self.capture_margin = _capture_margin(recovery, self.sole)
        """[m] standing, a capture point this close to the support polygon's edge starts
        recovery steps (``RecoveryConfig.capture_margin``, or 0.05 m, at most a quarter of
        this sole's length)"""
        self.stand_margin = _stand_margin(recovery, self.sole, self.capture_margin)
        """[m] how far inside both feet's polygon a recovery step lands the capture point
        to end the recovery standing (``RecoveryConfig.stand_margin``, or its
        ``stand_depth`` of half this sole's length; inf: no stand)"""
        self._stand_last = (
            recovery is not None and recovery.stand_after_steps and self.stand_margin < math.inf
        )  # the last recovery step ends in a stand, caught or not
        self.omega = math.sqrt(cfg.gravity / cfg.com_height)
        self._estimate: CoMState | None = None
        self._recovering = 0  # recovery steps left (0: none)
        self._held_since: float | None = None  # [s] the command on hold (standing) since
        self._quick = False  # walking recovery with quick steps (a push out past the stance)
        self._t_trigger = 0.0
        self._z_coef: np.ndarray | None = None  # z quintic after a retimed swing
        self._z_t0 = 0
        self._apex: float | None = None  # [m] this swing's apex (None: step_height)
        self._ds_after: int | None = None  # double support after this swing (samples)
        self._z_rise = 0.0  # [m] a lengthened swing's lift over its quintic (at mid-time)
        self.recovery_steps: list[RecoveryStep] = []
        """every recovery step that landed, in order"""
        self.recovery_stands: list[RecoveryStand] = []
        """every stand after a walking recovery, in order"""
        self.triggers: list[tuple[float, str]] = []
        """(time [s], 'standing' or 'walking') of each recovery trigger"""
        self.n_feedback = 0
        """replans that started from the estimate"""
        self.step_period = self.timing.single_support + self.timing.double_support
        self.prediction = Prediction(
            T,
            cfg.horizon,
            cfg.com_height,
            cfg.gravity,
            cfg.dt,
            window=cfg.velocity_window * (self._n_ds + self._n_ss),
        )
        weights = QpWeights(
            cfg.velocity_weight, cfg.zmp_weight, cfg.jerk_weight, cfg.footstep_weight,
            cfg.terminal_weight,
        )  # fmt: skip
        planned = self.limits.replace(sole_clearance=self.limits.sole_clearance + cfg.sole_margin)
        self.qp = WalkingQp(
            self.prediction, weights, self.sole, planned, cfg.zmp_margin, cfg.backend
        )
        lo = float(self.qp.min_step_width(np.array([0.0]))[0])
        if not lo <= cfg.step_width <= self.limits.max_step_width:
            raise InvalidParameter(
                "step_width",
                f"must lie in [{lo:g}, {self.limits.max_step_width:g}] m (step limits, sole, "
                f"sole_margin), got {cfg.step_width:g}",
            )
        dt = cfg.dt
        self._A = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        self._B = np.array([[dt**3 / 6.0], [dt * dt / 2.0], [dt]])
        self._eta = cfg.com_height / cfg.gravity
        x0, y0, yaw0 = (check_finite(n, v) for n, v in zip(("x", "y", "yaw"), start, strict=True))
        c, s = math.cos(yaw0), math.sin(yaw0)
        w = 0.5 * cfg.step_width
        left = Footstep(x0 - s * w, y0 + c * w, yaw0, "left")
        right = Footstep(x0 + s * w, y0 - c * w, yaw0, "right")
        self._other, self._stance = left, right
        self._feet: dict[str, Footstep] = {"left": left, "right": right}
        self._theta = yaw0
        self._x = np.zeros((3, 2))
        self._x[0] = (x0, y0)
        self._u = np.zeros(2)
        self._k = 0
        self._mode = "standing"
        self._kind = "ds"
        self._from_mid = True
        self._pk = 0
        self._pl: int | None = None
        self._command = self._wanted = (0.0, 0.0, 0.0)
        self._target: Footstep | None = None
        self._swing_coef = np.zeros((6, 3))
        self._swing_t0 = 0
        self._swing_vel = np.zeros(4)
        self._swing_pose = np.zeros(4)
        self.last_result: QpResult | None = None
        self._last_x: np.ndarray | None = None
        self._landed_since = False
        self.planned_footsteps: tuple[Footstep, ...] = ()
        """footsteps of the last solve, in landing order (world)"""
        self.landings: list[Landing] = []
        """every footstep that landed, in order"""
        self.solve_times: list[float] = []
        """build + solve time of every replan [s]"""
        self.n_replans = 0
        self.last_zmp_target = 0.5 * (left.position_in_world + right.position_in_world)

    # ---------------------------------------------------------------- command
    def command_limits(self) -> Velocity:
        """Largest |vx| [m/s], |vy| [m/s], |wz| [rad/s] the step limits allow."""
        L, Ts = self.limits, self.step_period
        lo = float(self.qp.min_step_width(np.array([0.0]))[0])
        return Velocity(
            L.max_step_length / Ts,
            (L.max_step_width - lo) / (2.0 * Ts),
            L.max_yaw_change / Ts,
        )

    def set_command(self, vx: float, vy: float, wz: float) -> None:
        """Command the CoM velocity (vx, vy) [m/s] in the heading frame and yaw rate wz [rad/s].

        A command beyond the step limits is refused with :class:`InvalidParameter`.
        """
        limits = self.command_limits()
        why = (
            "max_step_length / (single_support + double_support)",
            "(max_step_width - max(min_step_width, sole width + sole_clearance + sole_margin)) "
            "/ (2 (single_support + double_support))",
            "max_yaw_change / (single_support + double_support)",
        )
        values = []
        for name, v, vmax, text, unit in zip(
            ("vx", "vy", "wz"), (vx, vy, wz), limits, why, ("m/s", "m/s", "rad/s"), strict=True
        ):
            v = check_finite(name, v)
            if abs(v) > vmax * (1.0 + 1e-9):
                raise InvalidParameter(
                    name,
                    f"|{name}| = {abs(v):g} {unit} exceeds {name}_max = {vmax:.4g} {unit} ({text})",
                )
            values.append(v)
        self._wanted = (values[0], values[1], values[2])
        if self._held_since is None:
            self._command = self._wanted

    @property
    def command(self) -> tuple[float, float, float]:
        """The last command set, (vx, vy, wz) [m/s, m/s, rad/s] in the heading frame (what
        the walker executes: :attr:`active_command`)."""
        return self._wanted

    @property
    def active_command(self) -> tuple[float, float, float]:
        """The command the walker executes: :attr:`command`, or zero while it is on hold."""
        return self._command

    @property
    def command_on_hold(self) -> bool:
        """Whether the walker stands after a walking recovery, the command on hold."""
        return self._held_since is not None

    # ------------------------------------------------------------------ state
    @property
    def t(self) -> float:
        """Current time [s]."""
        return self._k * self.config.dt

    @property
    def state(self) -> np.ndarray:
        """CoM state [c, c', c''] per axis (3, 2) in world."""
        return self._x.copy()

    @property
    def heading(self) -> float:
        """Heading of the command frame in world [rad]."""
        return self._theta

    @property
    def mode(self) -> str:
        """'standing', 'walking' or 'stopping' (final transfer)."""
        return self._mode

    @property
    def phase(self) -> str:
        return self._stance.side if self._kind == "ss" else "double"

    def zmp_target(self) -> np.ndarray:
        """The ZMP-centring target of the current tick in world [m], (2,).

        The gait's ZMP reference convention: the support sole's centre in single
        support, a linear transfer in double support, the feet midpoint standing.
        """
        mid = 0.5 * (self._other.position_in_world + self._stance.position_in_world)
        if self._mode == "standing":
            return mid
        if self._kind == "ss":
            return self._stance.position_in_world
        a = self._pk / self._pl if self._pl else 1.0
        if self._mode == "stopping":
            start, end = self._other.position_in_world, mid
        else:
            start = mid if self._from_mid else self._other.position_in_world
            end = self._stance.position_in_world
        return (1.0 - a) * start + a * end

    def feet(self) -> dict[str, Footstep]:
        """The footprints on the ground (the swing foot's lift-off print in single support)."""
        return dict(self._feet)

    def set_state(self, state: CoMState) -> None:
        """Replace the CoM state (a measurement); the next replan starts from it."""
        if state is not self._estimate:  # (observe checked the estimate)
            _check_state(state)
        self._x[0] = np.asarray(state.position, dtype=float)[:2]
        self._x[1] = np.asarray(state.velocity, dtype=float)[:2]
        if state.acceleration is not None:
            self._x[2] = np.asarray(state.acceleration, dtype=float)[:2]

    # --------------------------------------------------------------- feedback
    def observe(self, estimate: CoMState) -> None:
        """The estimated CoM state of this tick (position, velocity); used with ``recovery``."""
        _check_state(estimate)
        self._estimate = estimate

    def capture_point(self, state: CoMState | None = None) -> np.ndarray:
        """Capture point xi = c + c'/omega of ``state`` (default: the plan's) in world [m], (2,)."""
        if state is None:
            return self._x[0] + self._x[1] / self.omega
        return (
            np.asarray(state.position, float)[:2]
            + np.asarray(state.velocity, float)[:2] / self.omega
        )

    def support_polygon(self, phase: str | None = None) -> np.ndarray:
        """The support polygon of the footprints in world (m, 2) [m]: of the current phase
        (both feet in double support), or of ``phase`` ('double', 'left', 'right')."""
        f = self._feet
        lf = np.array([f["left"].x, f["left"].y, 0.0, f["left"].yaw])
        rf = np.array([f["right"].x, f["right"].y, 0.0, f["right"].yaw])
        return support_polygon(lf, rf, phase or self.phase, self.sole)

    def _feet_midpoint(self) -> np.ndarray:
        """Midpoint of the two footprints in world [m], (2,)."""
        return 0.5 * (self._feet["left"].position_in_world + self._feet["right"].position_in_world)

    @property
    def recovering(self) -> bool:
        """Whether the walker is taking recovery steps."""
        return self._recovering > 0

    def _standing_trigger(self) -> None:
        """Standing: start recovery steps when the estimated capture point nears the edge."""
        rc = self.recovery
        assert rc is not None and self._estimate is not None
        if not rc.stepping or self._mode not in ("standing", "stopping"):
            return
        xi = self.capture_point(self._estimate)
        poly = self.support_polygon()
        if signed_distance_inside(xi, poly) >= self.capture_margin:
            return
        if self._held_since is not None:  # pushed while standing after a recovery
            self._end_hold("pushed")
        self.set_state(self._estimate)
        self.n_feedback += 1
        mid = self._feet_midpoint()
        c, s = math.cos(self._theta), math.sin(self._theta)
        d = xi - mid
        lateral = -s * d[0] + c * d[1]
        # the unloaded foot (away from the capture point) can lift at once: it steps
        # first, towards the other; the loaded one steps out next (no crossing)
        lead: Side = "right" if lateral >= 0.0 else "left"
        self._begin_recovery("standing")
        sideways = abs(lateral) > 0.5 * math.sqrt(3.0) * float(np.linalg.norm(d))
        if not sideways or self._mode != "standing":  # (stopping: the ZMP is in transfer)
            self._start_walking(lead, self._rec[0])
            return
        # heading sideways: the foot away from xi carries no weight, it lifts now and its
        # short step in beside the loaded foot is quick and low
        self._start_walking(lead, 0)
        self._end_phase()
        self._pl = self._n_inner * self._s
        self._apex = rc.inner_step_height
        self._ds_after = self._n_inner_ds
        self._zmp_onto_stance()

    def _zmp_onto_stance(self) -> None:
        """Set the plan's CoM acceleration so that its ZMP c - c''/omega^2 starts on the
        stance sole (the nearest point; the physical ZMP is there already, the pushed
        robot loading that foot), not between the feet where the standing plan had it."""
        st = self._stance
        R = yaw_rotation(st.yaw)
        half = 0.5 * np.array([self.sole.length, self.sole.width]) - self.config.zmp_margin
        zmp = self._x[0] - self._eta * self._x[2]
        local = np.clip(R.T @ (zmp - st.position_in_world), -half, half)
        self._x[2] = (self._x[0] - (st.position_in_world + R @ local)) / self._eta

    def _feedback(self) -> None:
        """At a replan: restart from the estimate when its capture point strays from the plan's."""
        rc = self.recovery
        assert rc is not None and self._estimate is not None
        d = self.capture_point(self._estimate) - self.capture_point()
        err = float(np.linalg.norm(d))
        if err <= rc.feedback_threshold:
            return
        self.set_state(self._estimate)
        self.n_feedback += 1
        if rc.stepping and self._mode == "walking" and err > rc.step_threshold:
            quick = rc.quick_outward and self._towards_stance(d, err)
            first = not self._recovering
            self._begin_recovery("walking", quick=quick)
            if quick and first:  # the swing lands beside the stance foot, which steps out
                self._ds_after = self._n_inner_ds
            if self._kind == "ss" and self._pl is not None:
                # land at most the recovery single support from lift-off and, at the
                # first trigger, at least min_landing_time from now (quick steps: one
                # sample), so that the landing can still move; whole samples
                e = self._pk // self._s
                least = 1 if quick or not first else self._n_lead
                left = max(least, min(self._pl // self._s - e, self._n_ss - e))
                pl = self._pk + left * self._s
                if pl != self._pl:
                    rise = pl > self._pl
                    self._pl = pl
                    self._retime_lift(rise=rise)

    def _towards_stance(self, d: np.ndarray, err: float) -> bool:
        """Whether a capture-point error ``d`` (world) points out past the stance foot:
        within 30 deg of the stance sole's outward lateral direction (away from the swing
        side)."""
        st = self._stance
        out = 1.0 if st.side == "left" else -1.0
        lateral = -math.sin(st.yaw) * d[0] + math.cos(st.yaw) * d[1]
        return out * lateral > 0.5 * err * math.sqrt(3.0)

    def _begin_recovery(self, why: str, quick: bool = False) -> None:
        assert self.recovery is not None
        if not self._recovering:
            self._t_trigger = self.t
            # the steps keep the timing of what started them (standing: quick steps);
            # walking, a push out past the stance foot needs the stance foot to step out
            # soon: the swing lands at once, quick steps follow, and until the recovery
            # ends every landing may be re-placed up to its last sample (a re-trigger
            # keeps the timing the first trigger chose)
            self._n_ds, self._n_ss = self._rec_walk if why == "walking" and not quick else self._rec
            self._quick = why == "walking" and quick
        self.triggers.append((self.t, why))
        self._recovering = self.recovery.steps

    def _end_recovery(self) -> None:
        self._recovering = 0
        self._ds_after = None
        self._quick = False
        self._n_ds, self._n_ss = self._nominal

    def _retime_lift(self, rise: bool = False) -> None:
        """The swing height from its state now to touch-down (0, at rest) at the new landing;
        ``rise``: lifted by ``lengthened_rise`` x the step height at mid-time (a lengthened
        swing, which may be near the ground now and must clear it while it moves out)."""
        dt = self.config.dt
        z, vz = float(self._swing_pose[2]), float(self._swing_vel[2])
        assert self._pl is not None
        D = (self._pl - self._pk) * dt
        self._z_coef = _quintic(np.array([z]), np.array([vz]), np.zeros(1), np.zeros(1), D)
        self._z_t0 = self._pk
        assert self.recovery is not None  # (a retimed swing is a recovery's)
        self._z_rise = self.recovery.lengthened_rise * self.config.step_height if rise else 0.0

    # ------------------------------------------------------------------- tick
    def update(self, measured: CoMState | None = None) -> WalkerTick:
        """Advance one control tick dt; replan first when the tick starts an MPC sample."""
        if measured is not None:
            self.set_state(measured)
        if self._estimate is not None and self.recovery is not None:
            self._standing_trigger()
        replanned = False
        if self._pk % self._s == 0:
            if self._estimate is not None and self.recovery is not None:
                self._feedback()
            self._replan()
            replanned = True
        self.tick_start_state = self._x.copy()
        """the CoM state [c, c', c''] (3, 2) this tick started from (after any reset)"""
        self._x = self._A @ self._x + self._B * self._u
        self._k += 1
        self._pk += 1
        self._theta += self._command[2] * self.config.dt
        if self._kind == "ss":
            self._advance_swing()
        if self._pl is not None and self._pk >= self._pl:
            self._end_phase()
        return self._tick(replanned)

    def _tick(self, replanned: bool) -> WalkerTick:
        x = self._x
        left, right = self._feet["left"], self._feet["right"]
        if self._kind == "ss":
            pose, vel = self._swing_pose, self._swing_vel
            if self._stance.side == "left":
                lp, lv = np.array([left.x, left.y, 0.0, left.yaw]), np.zeros(4)
                rp, rv = pose, vel
            else:
                rp, rv = np.array([right.x, right.y, 0.0, right.yaw]), np.zeros(4)
                lp, lv = pose, vel
        else:
            lp, lv = np.array([left.x, left.y, 0.0, left.yaw]), np.zeros(4)
            rp, rv = np.array([right.x, right.y, 0.0, right.yaw]), np.zeros(4)
        com = np.empty((3, 3))
        com[:, :2] = x
        com[0, 2] = self.config.com_height
        com[1:, 2] = 0.0
        return WalkerTick(
            self._k * self.config.dt,
            com[0],
            com[1],
            com[2],
            x[0] - self._eta * x[2],
            lp, rp, lv, rv,
            self._stance.side if self._kind == "ss" else "double",
            replanned,
        )  # fmt: skip

    # ------------------------------------------------------------------ phases
    def _end_phase(self) -> None:
        s = self._s
        if self._kind == "ss":
            assert self._target is not None
            new = self._target
            old_stance = self._stance
            stand = False
            self._other, self._stance = old_stance, new
            self._feet[new.side] = new
            self.landings.append(Landing(self.t, new.side, new.x, new.y, new.yaw))
            if self._recovering:
                self.recovery_steps.append(
                    RecoveryStep(self._t_trigger, self.t, new.side, new.x, new.y, new.yaw)
                )
                if self._command != (0.0, 0.0, 0.0):
                    self._recovering -= 1
                    stand = self._captured() or (not self._recovering and self._stand_last)
                    if not self._recovering or stand:
                        self._end_recovery()
            self._z_coef = None
            self._apex = None
            self._landed_since = True
            self._target = None
            self._kind = "ds"
            self._from_mid = False
            self._pk, self._pl = 0, self._n_ds * s
            inner_ds, self._ds_after = self._ds_after, None
            if stand:
                self._stand()
            elif self._command == (0.0, 0.0, 0.0) and self._side_by_side(old_stance, new):
                self._mode = "stopping"
            elif inner_ds is not None:  # landed beside the loaded foot, which steps out
                self._pl = inner_ds * s
                if self._quick and self.recovery is not None and self.recovery.paced_outward:
                    # the estimate is this tick's start: the landing tick, then the double support
                    hold = 1 + max(self._pl, 1)
                    self._n_ss = self._outward_single_support(old_stance, new, hold)
        elif self._mode == "walking":
            self._kind = "ss"
            self._pk, self._pl = 0, self._n_ss * s
            lift = self._other
            self._swing_pose = np.array([lift.x, lift.y, 0.0, lift.yaw])
            self._swing_vel = np.zeros(4)
            self._swing_coef = np.zeros((6, 3))
            self._swing_coef[0] = (lift.x, lift.y, lift.yaw)
            self._swing_t0 = 0
        else:  # end of the final transfer
            self._mode = "standing"
            self._pk, self._pl = 0, None
            if self._recovering:
                self._end_recovery()

    def _outward_single_support(self, loaded: Footstep, inward: Footstep, n_hold: int) -> int:
        """Samples of single support for the loaded foot's step out past the ``inward``
        sole just landed beside it, ``n_hold`` ticks after the estimate: the most, from
        the quick ``single_support`` up to ``walking_single_support``, whose landing at
        the step width limit (``max_step_width`` out from ``inward``, sole centre) still
        has the capture point inside. Lateral LIP in ``loaded``'s frame (Koolen 2012):
        xi(t) = p + (xi_0 - p) exp(omega t), the ZMP p at the loaded sole's outer edge
        through the double support, then at the inward sole's edge on that side."""
        short, long = self._rec[1], self._rec_walk[1]
        if self._estimate is None or long <= short:
            return short
        out = 1.0 if loaded.side == "left" else -1.0
        R = yaw_rotation(loaded.yaw)

        def outward(v: np.ndarray) -> float:  # [m] along the loaded sole's outward lateral axis
            return out * float((R.T @ (v - loaded.position_in_world))[1])

        edge = 0.5 * self.sole.width - self.config.zmp_margin
        y_in = outward(inward.position_in_world)
        reach = y_in + self.limits.max_step_width
        w, T = self.omega, self.config.sampling_period
        xi = edge + (outward(self.capture_point(self._estimate)) - edge) * math.exp(
            w * n_hold * self.config.dt
        )
        for n in range(long, short, -1):
            if y_in + edge + (xi - y_in - edge) * math.exp(w * n * T) <= reach:
                return n
        return short

    def _captured(self) -> bool:
        """Whether the estimated capture point lies :attr:`stand_margin` inside the double
        support polygon of the feet now on the ground: the recovery has caught it (never
        without a stand: the margin is inf)."""
        if self._estimate is None:
            return False
        poly = self.support_polygon("double")
        return signed_distance_inside(self.capture_point(self._estimate), poly) >= self.stand_margin

    def _stand(self) -> None:
        """Stop on the feet as they landed (the ZMP's transfer to their midpoint first),
        the command on hold until :meth:`_resume`."""
        self._held_since = self.t
        self.recovery_stands.append(RecoveryStand(self.t, None, None))
        self._command = (0.0, 0.0, 0.0)
        self._mode = "stopping"

    def _end_hold(self, how: str) -> None:
        self._held_since = None
        self.recovery_stands[-1] = self.recovery_stands[-1]._replace(t_end=self.t, ended=how)
        self._command = self._wanted

    def _resume(self) -> None:
        """Take the command up again once settled: standing at least ``stand_time`` with
        the capture point within ``resume_radius`` of the feet's midpoint, or standing
        4 ``stand_time``. The command picks the first foot as from a stand, except
        without a lateral or turning part, or timed out: then the foot away from the
        capture point (the unloaded one) steps first. A zero command steps the feet side
        by side."""
        rc = self.recovery
        assert rc is not None and self._held_since is not None
        held = self.t - self._held_since
        if self._mode != "standing" or held < rc.stand_time - 1e-9:
            return
        xi = self.capture_point(self._estimate)
        f = self._feet
        left, right = f["left"].position_in_world, f["right"].position_in_world
        settled = float(np.linalg.norm(xi - self._feet_midpoint())) <= rc.resume_radius
        if not settled and held < 4.0 * rc.stand_time - 1e-9:
            return
        self._end_hold("settled" if settled else "timed out")
        if self._command != (0.0, 0.0, 0.0) or not self._side_by_side(f["right"], f["left"]):
            away: Side = (
                "left" if np.linalg.norm(left - xi) > np.linalg.norm(right - xi) else "right"
            )
            _, vy, wz = self._command
            self._start_walking(None if settled and (vy or wz) else away)

    def _side_by_side(self, stance: Footstep, new: Footstep) -> bool:
        c, s = math.cos(stance.yaw), math.sin(stance.yaw)
        dx, dy = new.x - stance.x, new.y - stance.y
        fwd, lat = c * dx + s * dy, -s * dx + c * dy
        out = lat if new.side == "left" else -lat
        tol = self.config.stop_tolerance
        if self._recovering:  # after recovery steps: stop at the first step roughly beside
            tol *= 2.5
        return (
            abs(fwd) <= tol
            and abs(out - self.config.step_width) <= tol
            and abs(wrap_angle(new.yaw - stance.yaw)) <= 0.01
        )

    def _start_walking(self, lead: Side | None = None, transfer: int | None = None) -> None:
        """Start walking: ``lead`` swings first after a transfer of ``transfer`` samples."""
        _, vy, wz = self._command
        if lead is None:
            lead = "left" if (vy > 0.0 or (vy == 0.0 and wz > 0.0)) else "right"
        other: Side = "right" if lead == "left" else "left"
        self._other, self._stance = self._feet[lead], self._feet[other]
        self._mode = "walking"
        self._kind = "ds"
        self._from_mid = True
        self._pk, self._pl = 0, (self._n_first if transfer is None else transfer) * self._s

    # ------------------------------------------------------------------ replan
    def _horizon(self) -> tuple[list[tuple[object, ...]], int, list[int]]:
        """Intervals of the horizon, the number of known prints and each print's landing sample."""
        N, nd, ns = self.config.horizon, self._n_ds, self._n_ss
        e = self._pk // self._s
        out: list[tuple[object, ...]] = []
        if self._mode == "standing":
            return [ds(0, 1, MID, MID, 0.0, 0.0)] * N, 2, []
        if self._mode == "stopping":
            for i in range(e, nd):
                out.append(ds(0, 1, E0, MID, i / nd, (i + 1) / nd))
            out += [ds(0, 1, MID, MID, 0.0, 0.0)] * (N - len(out))
            return out[:N], 2, []
        K = 2
        n_now = (self._pl // self._s) if self._pl is not None else 0
        if self._kind == "ds":
            start = MID if self._from_mid else E0
            nt = n_now
            for i in range(e, nt):
                if len(out) < N:
                    out.append(ds(0, 1, start, E1, i / nt, (i + 1) / nt))
            remaining_ss = ns
        else:
            remaining_ss = n_now - e
            if remaining_ss == 1 and self._target is not None and not self._quick:
                K = 3  # the landing is one sample away: keep it where it was planned
        land: list[int] = []
        m = 1
        nd_next = nd if self._ds_after is None else self._ds_after
        while len(out) < N:
            out += [ss(m)] * min(remaining_ss, N - len(out))
            remaining_ss = ns
            if len(out) >= N:
                break
            land.append(len(out))
            nd_now, nd_next = nd_next, nd
            for i in range(nd_now):
                if len(out) < N:
                    out.append(
                        ds(m, m + 1, ((m, 1.0),), ((m + 1, 1.0),), i / nd_now, (i + 1) / nd_now)
                    )
            m += 1
        return out, K, land

    def _replan(self) -> None:
        cfg = self.config
        if self._held_since is not None:
            self._resume()
        if self._mode == "standing" and self._command != (0.0, 0.0, 0.0):
            self._start_walking()
            if self._recovering:  # a command after standing recovery: nominal steps
                self._end_recovery()
        intervals, K, land = self._horizon()
        n_prints = 2 + len(land)
        K = min(K, n_prints)
        M = n_prints - K
        st = self.qp.structure(intervals, K, M)
        T = cfg.sampling_period
        vx, vy, wz = self._command
        theta = self._theta
        walking = self._mode == "walking"
        yaw = np.empty(n_prints)
        side = np.empty(n_prints)
        yaw[0], yaw[1] = self._other.yaw, self._stance.yaw
        s1 = 1.0 if self._stance.side == "left" else -1.0
        side[0], side[1] = -s1, s1
        known = [self._other.position_in_world, self._stance.position_in_world]
        dmax = self.limits.max_yaw_change
        for p in range(2, n_prints):
            side[p] = -side[p - 1]
            if p < K:
                assert self._target is not None
                yaw[p] = self._target.yaw
                known.append(self._target.position_in_world)
            else:
                want = theta + wz * land[p - 2] * T
                d = wrap_angle(want - yaw[p - 1])
                yaw[p] = yaw[p - 1] + max(-dmax, min(dmax, d))
        known_xy = np.array(known)
        N = cfg.horizon
        vt = self.prediction.v_times
        if walking and (vx or vy):
            th = theta + wz * vt
            c, s = np.cos(th), np.sin(th)
            v_ref = np.stack([c * vx - s * vy, s * vx + c * vy], axis=1)
        else:
            v_ref = np.zeros((vt.shape[0], 2))
        Ts = (self._n_ss + self._n_ds) * T
        nominal = np.empty((M, 2))
        if M:
            sp = side[K:]
            lo = self.qp.min_step_width(yaw[K:] - yaw[K - 1 : n_prints - 1])
            L = self.limits
            nominal[:, 0] = np.clip(vx * Ts, -L.max_step_length, L.max_step_length)
            nominal[:, 1] = sp * _nominal_widths(sp * vy * Ts, cfg.step_width, lo, L.max_step_width)
        init = None
        if cfg.warm_start and self._last_x is not None and self._last_x.shape[0] == 2 * st.n:
            init = self._shifted_guess(st.n, N, M)
        res = self.qp.solve(
            st, self._x, known_xy, yaw, side, v_ref, nominal, t=self.t, initvals=init
        )
        self._last_x = res.x
        self._landed_since = False
        self._u = res.jerk[0].copy()
        self.n_replans += 1
        self.solve_times.append(res.build_time + res.solve_time)
        self.last_result = res
        planned = []
        for p in range(2, n_prints):
            xy = known_xy[p] if p < K else res.footsteps[p - K]
            planned.append(
                Footstep(
                    float(xy[0]), float(xy[1]), float(yaw[p]), "left" if side[p] > 0 else "right"
                )
            )
        self.planned_footsteps = tuple(planned)
        if self._kind == "ss" and walking and planned:
            self._target = planned[0]
            self._replan_swing()
        elif self._kind == "ds" and walking and planned:
            self._target = None

    def _shifted_guess(self, n: int, N: int, M: int) -> np.ndarray:
        assert self._last_x is not None
        old = self._last_x
        g = np.empty_like(old)
        for a in (0, 1):
            o = old[a * n : (a + 1) * n]
            u = np.empty(N)
            u[:-1], u[-1] = o[1:N], o[N - 1]
            f = o[N:]
            if self._landed_since and M:
                f = np.concatenate([f[1:], f[-1:]])
            g[a * n : a * n + N] = u
            g[a * n + N : (a + 1) * n] = f
        return g

    # ------------------------------------------------------------------- swing
    def _replan_swing(self) -> None:
        """A quintic from the swing foot's current state to the (moved) landing, per x, y, yaw."""
        assert self._target is not None
        tau = (self._pk - self._swing_t0) * self.config.dt
        p, v, a = self._swing_eval(tau)
        tgt = self._target
        yaw_end = p[2] + wrap_angle(tgt.yaw - p[2])
        D = (self._pl - self._pk) * self.config.dt if self._pl else self.config.dt
        self._swing_coef = _quintic(p, v, a, np.array([tgt.x, tgt.y, yaw_end]), D)
        self._swing_t0 = self._pk

    def _swing_eval(self, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c = self._swing_coef
        t2 = tau * tau
        pw = np.array([1.0, tau, t2, t2 * tau, t2 * t2, t2 * t2 * tau])
        dw = np.array([0.0, 1.0, 2.0 * tau, 3.0 * t2, 4.0 * t2 * tau, 5.0 * t2 * t2])
        aw = np.array([0.0, 0.0, 2.0, 6.0 * tau, 12.0 * t2, 20.0 * t2 * tau])
        return pw @ c, dw @ c, aw @ c

    def _advance_swing(self) -> None:
        dt = self.config.dt
        tau = (self._pk - self._swing_t0) * dt
        c = self._swing_coef
        t2 = tau * tau
        pw = np.array([1.0, tau, t2, t2 * tau, t2 * t2, t2 * t2 * tau])
        dw = np.array([0.0, 1.0, 2.0 * tau, 3.0 * t2, 4.0 * t2 * tau, 5.0 * t2 * t2])
        p, v = pw @ c, dw @ c
        if self._z_coef is not None:  # retimed swing: quintic to touch-down
            tz = (self._pk - self._z_t0) * dt
            tz2 = tz * tz
            zw = np.array([1.0, tz, tz2, tz2 * tz, tz2 * tz2, tz2 * tz2 * tz])
            zd = np.array([0.0, 1.0, 2.0 * tz, 3.0 * tz2, 4.0 * tz2 * tz, 5.0 * tz2 * tz2])
            z = float(zw @ self._z_coef[:, 0])
            vz = float(zd @ self._z_coef[:, 0])
            if self._z_rise:  # + rise h(tz / D): no change at either end
                assert self._pl is not None
                span = (self._pl - self._z_t0) * dt  # D of _retime_lift (landing fixed since)
                h, dh = _lift(tz / span)
                z += self._z_rise * h
                vz += self._z_rise * dh / span
            z = max(0.0, z)
        else:
            t_ss = (self._pl or self._n_ss * self._s) * dt
            h, dh = _lift(self._pk * dt / t_ss)
            H = self.config.step_height if self._apex is None else self._apex
            z, vz = H * h, H * dh / t_ss
        self._swing_pose = np.array([p[0], p[1], z, p[2]])
        self._swing_vel = np.array([v[0], v[1], vz, v[2]])


def _nominal_widths(shift: np.ndarray, width: float, least: np.ndarray, most: float) -> np.ndarray:
    """Nominal step widths [m] of prints moved ``shift`` [m] outward (negative: inward).

    A stride's outer step is wider, its inner step narrower, by |shift| each, about
    ``width``; where the inner step would go below ``least``, the pair moves out
    together, so the stride still gains 2 |shift| (up to ``most``).
    """
    d = np.abs(shift)
    outer = np.minimum(np.maximum(width + d, least + 2.0 * d), most)
    inner = np.maximum(outer - 2.0 * d, least)
    return np.where(shift > 0.0, outer, inner)


def _check_state(state: CoMState) -> None:
    """Refuse a CoM state whose x, y are not finite (an estimate gone astray would
    start a recovery from nowhere and fail inside the QP)."""
    for name, unit in (("position", "m"), ("velocity", "m/s"), ("acceleration", "m/s^2")):
        value = getattr(state, name)
        if value is None and name == "acceleration":
            continue
        try:
            ok = math.isfinite(value[0]) and math.isfinite(value[1])
        except (TypeError, IndexError):
            ok = False
        if not ok:
            raise InvalidParameter(
                f"state.{name}",
                f"must hold finite x, y in world [{unit}], got {np.asarray(value).tolist()!r}",
            )
