"""Settings of the walking QP (online walker and fixed-plan mode)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from zmpwalk.config import Config, param
from zmpwalk.constants import GRAVITY
from zmpwalk.exceptions import InvalidParameter

BACKEND_PACKAGES = {"daqp": "daqp", "quadprog": "quadprog", "proxqp": "proxsuite", "osqp": "osqp"}
"""the PyPI package of each backend (zmpwalk[bench] installs them all)"""
BACKENDS: tuple[str, ...] = tuple(BACKEND_PACKAGES)
"""qpsolvers backends the walking QP is tested with (daqp measured fastest here)"""
CAPTURE_MARGIN = 0.05
"""[m] ``RecoveryConfig.capture_margin`` when None, for soles of 0.2 m or longer"""


def check_backend(backend: str, owner: type) -> None:
    """Refuse a backend qpsolvers cannot find installed (daqp is a dependency)."""
    import qpsolvers

    if backend not in qpsolvers.available_solvers:
        raise InvalidParameter(
            "backend",
            f"{backend!r} is not installed: pip install {BACKEND_PACKAGES[backend]} "
            "(or zmpwalk[bench]), or use daqp",
            owner=owner,
        )


def _check_period_multiple(
    name: str, value: float, base_name: str, base: float, least: int = 1
) -> int:
    """Return ``value / base`` as an integer (at least ``least``), or raise naming ``name``."""
    n = round(value / base)
    if n < least or abs(n * base - value) > 1e-9 * max(1.0, value):
        raise InvalidParameter(
            name, f"must be a whole multiple of {base_name} = {base:g} s, got {value:g} s"
        )
    return n


def check_duration(duration: float, dt: float) -> float:
    """Return a walk's ``duration`` [s] as float, or refuse one shorter than a control
    tick ``dt`` [s] (or not finite)."""
    if not (math.isfinite(duration) and duration >= dt):
        raise InvalidParameter(
            "duration", f"must be at least one control tick, dt = {dt:g} s, got {duration!r}"
        )
    return float(duration)


HORIZON_MAX = 100
"""largest MPC horizon N [samples]"""


def check_horizon(horizon: int, period: float, step_period: float, owner: type) -> None:
    """Refuse an online walker's horizon of ``horizon`` samples of ``period`` [s] shorter
    than one step (``step_period`` [s], single + double support): a replan would see no
    landing ahead, and the walker, which places its own steps, can let the CoM diverge
    (measured: at N T = 0.5 s against a 0.8 s step a 0.1 m/s walk ran 6 m sideways
    before the QP found no solution; at 0.7 s the command (0.3, 0.1, 0.2) did, where
    0.2 m/s still walked). A fixed plan's known steps need no such bound: a short
    horizon tracks worse, down to about half a single support (shorter, the CoM runs
    away: see ``fixed_plan._short_horizon``)."""
    least = math.ceil(step_period / period - 1e-9)
    if horizon < least:
        hint = f" (at most {HORIZON_MAX}: a longer sampling period)" if least > HORIZON_MAX else ""
        raise InvalidParameter(
            "horizon",
            f"must cover one step (single + double support = {step_period:g} s): at least "
            f"{least} samples of {period:g} s{hint}, got {horizon}",
            owner=owner,
        )


@dataclass(frozen=True)
class QpMpcConfig(Config):
    """The linear MPC of the walk: cart-table model, horizon, weights, solver."""

    sampling_period: float = param(
        0.1, "MPC sampling period T: the jerk is held over it", "s", gt=0.0, le=0.5
    )
    horizon: int = param(
        16, "MPC horizon N (samples of T; online: one step at least)", "", ge=2,
        le=HORIZON_MAX, integer=True,
    )  # fmt: skip
    # dt, com_height, gravity and step_height are the pattern's settings: the command
    # line passes them from there (cli=False: no second flag of the same name)
    dt: float = param(0.005, "control tick: output sample period", "s", gt=0.0, cli=False)
    com_height: float = param(0.8, "constant CoM height z_c", "m", gt=0.0, cli=False)
    gravity: float = param(GRAVITY, "gravity g", "m/s^2", gt=0.0, cli=False)
    backend: str = param("daqp", "qpsolvers backend of the walking QP", choices=BACKENDS)
    velocity_weight: float = param(1.0, "weight on the CoM velocity error", "s^2/m^2", ge=0.0)
    velocity_window: int = param(
        2,
        "steps the velocity error is averaged over (the horizon when shorter; 0: the velocity "
        "at each sample)",
        "",
        ge=0,
        integer=True,
    )
    zmp_weight: float = param(
        1.0, "weight on the ZMP distance to the support-foot centre", "1/m^2", ge=0.0
    )
    jerk_weight: float = param(1e-6, "weight on the CoM jerk", "s^6/m^2", gt=0.0)
    footstep_weight: float = param(
        1.0, "weight pulling each planned step to its nominal placement", "1/m^2", gt=0.0
    )
    terminal_weight: float = param(
        0.0, "weight on the capture point (DCM) distance to the last ZMP target", "1/m^2", ge=0.0
    )
    zmp_margin: float = param(1e-3, "ZMP safety margin inside the sole edges", "m", ge=0.0)
    sole_margin: float = param(
        0.01, "gap the planned steps keep between the soles beyond the step limits' "
        "sole_clearance (the soles collide: a swing lands within its tracking error of the plan)",
        "m", ge=0.0,
    )  # fmt: skip
    step_width: float = param(0.2, "nominal lateral distance between the soles", "m", gt=0.0)
    step_height: float = param(0.05, "swing-foot apex height", "m", ge=0.0, cli=False)
    first_transfer: float = param(
        0.6, "double support before the first step from standing (the CoM shifts)", "s", gt=0.0
    )
    stop_tolerance: float = param(
        0.02, "a step this close to side by side ends the walk when commanded to stop", "m", gt=0.0
    )
    warm_start: bool = param(True, "warm-start the solver from the shifted last solution")

    def check(self) -> None:
        _check_period_multiple("sampling_period", self.sampling_period, "dt", self.dt)
        check_backend(self.backend, type(self))

    @property
    def ticks_per_sample(self) -> int:
        """Control ticks per MPC sample, T / dt."""
        return round(self.sampling_period / self.dt)


@dataclass(frozen=True)
class FixedPlanConfig(Config):
    """The walking QP on a given footstep plan: ZMP tracking under the polygon constraints."""

    name: ClassVar[str] = "qp"

    sampling_period: float = param(
        0.1, "MPC sampling period T: the jerk is held over it", "s", gt=0.0, le=0.5
    )
    horizon: int = param(16, "MPC horizon N (samples of T)", "", ge=2, le=100, integer=True)
    backend: str = param("daqp", "qpsolvers backend of the walking QP", choices=BACKENDS)
    zmp_weight: float = param(
        1.0, "weight on the ZMP error to the plan's reference", "1/m^2", gt=0.0
    )
    jerk_weight: float = param(1e-6, "weight on the CoM jerk", "s^6/m^2", gt=0.0)
    terminal_weight: float = param(
        1.0, "weight on the capture point (DCM) distance to the last ZMP target", "1/m^2", ge=0.0
    )
    zmp_margin: float = param(1e-3, "ZMP safety margin inside the sole edges", "m", ge=0.0)

    def check(self) -> None:
        check_backend(self.backend, type(self))


@dataclass(frozen=True)
class RecoveryConfig(Config):
    """How the online walker reacts to a measured CoM state: replanning and recovery steps.

    The walker compares the estimated divergent component of motion (capture point,
    Pratt 2006; Koolen 2012) xi = c + c'/omega with its plan's at every replan. Above
    ``feedback_threshold`` it replans from the estimate. Standing, a capture point within
    ``capture_margin`` of the support polygon's edge (or outside it) starts recovery
    steps; walking, a capture-point error above ``step_threshold`` does, and retimes the
    current single support: at most ``walking_single_support`` from lift-off and, at
    a recovery's first trigger, at least ``min_landing_time`` after it (two samples or
    more let the QP still move a landing that was one sample away). All times are
    whole multiples of the MPC sampling period. Recovery steps last ``single_support`` +
    ``double_support`` standing and ``walking_single_support`` + ``double_support``
    walking; standing, they end when a step lands beside the other foot, walking after
    ``steps`` landings without a new trigger (the interrupted swing's included), or at
    a landing that leaves the capture point ``stand_margin`` inside both feet's polygon:
    then (``stand_after_capture``) the walker stands on its feet as they landed, holds
    the command and takes it up again once settled (``stand_time``, ``resume_radius``);
    it stands after the ``steps``-th landing too (``stand_after_steps``). A
    standing step starts from rest beside the other foot and is short, so it can be
    quick; pushed sideways, the unloaded foot lifts at the trigger and steps in beside
    the loaded one in ``inner_single_support`` (low: ``inner_step_height``), then the
    loaded one steps out after ``inner_double_support``. A walking one cuts a swing
    under way, and cutting it to one MPC sample asks the swing foot for hundreds of
    m/s^2 and lands hard, so it is slower. A walking push out past the stance foot,
    where the swing foot cannot go, is met with the quick standing timing instead: the
    swing lands beside the stance foot and the stance foot steps out after
    ``inner_double_support``, in ``single_support`` or, where the capture point
    predicted at that landing allows, up to ``walking_single_support``
    (``paced_outward``; bisection figures and capture bounds in docs/simulation.md).
    """

    stepping: bool = param(
        True, "stand and online walk: take recovery steps when the capture point leaves the "
        "support polygon (off: the ankle strategy alone)",
    )  # fmt: skip
    feedback_threshold: float = param(
        0.02, "capture-point error above which the walker replans from the estimate", "m",
        ge=0.0, cli=False,
    )  # fmt: skip
    capture_margin: float | None = param(
        None, "standing: a step starts when the capture point comes this close to the "
        "support polygon's edge (less than half the sole length; None: 0.05 m, or a "
        "quarter of the sole length when that is less)", "m", gt=0.0, cli=False,
    )  # fmt: skip
    step_threshold: float = param(
        0.05, "walking: capture-point error that starts recovery steps (not below "
        "feedback_threshold: a step starts at a replan from the estimate)", "m", gt=0.0,
        cli=False,
    )  # fmt: skip
    single_support: float = param(
        0.2, "single support of a recovery step from standing", "s", gt=0.0, cli=False
    )
    walking_single_support: float = param(
        0.3, "single support of a recovery step while walking (the current swing is cut "
        "to it, counted from lift-off)", "s", gt=0.0, cli=False,
    )  # fmt: skip
    min_landing_time: float = param(
        0.2, "walking: the swing a push interrupts lands at least this long after the "
        "recovery's first trigger (lengthened if need be; quick steps: one sample)", "s",
        gt=0.0, cli=False,
    )  # fmt: skip
    double_support: float = param(
        0.1, "double support of a recovery step (and before the first one)", "s", gt=0.0,
        cli=False,
    )  # fmt: skip
    inner_single_support: float = param(
        0.1, "standing, capture point heading sideways (within 30 deg): single support of "
        "the first step, the unloaded foot's, which lifts at the trigger and steps in beside "
        "the loaded one", "s", gt=0.0, cli=False,
    )  # fmt: skip
    inner_double_support: float = param(
        0.0, "double support between a step in beside the loaded foot and that foot's step "
        "out (standing sideways; walking, a push out past the stance foot); 0: the loaded "
        "foot lifts one control tick after the other lands", "s", ge=0.0, cli=False,
    )  # fmt: skip
    inner_step_height: float = param(
        0.03, "standing: swing apex of that first sideways step in", "m", ge=0.0, cli=False
    )
    lengthened_rise: float = param(
        1.0, "walking: a swing that a recovery lengthens rises by this share of the step "
        "height (at mid-time) on its way to touch-down, to clear the ground as it moves out",
        "", ge=0.0, le=2.0, cli=False,
    )  # fmt: skip
    quick_outward: bool = param(
        True, "walking: meet a push out past the stance foot with quick steps (the "
        "standing recovery's timing; off: walking_single_support)", cli=False,
    )  # fmt: skip
    paced_outward: bool = param(
        True, "walking, quick steps: the stance foot's step out takes the longest single "
        "support from single_support up to walking_single_support whose landing at the step "
        "width limit still catches the capture point the LIP predicts from the estimate at "
        "the inward landing (a slower step lands softer); off: single_support", cli=False,
    )  # fmt: skip
    steps: int = param(
        2, "walking: recovery steps after the last trigger", "", ge=1, integer=True, cli=False
    )
    stand_after_capture: bool = param(
        True, "walking: once a recovery step lands with the capture point stand_margin "
        "inside both feet's polygon, stand on them, the command on hold, until settled",
        cli=False,
    )  # fmt: skip
    stand_after_steps: bool = param(
        True, "walking, with stand_after_capture: stand after the last recovery step too "
        "when no landing put the capture point stand_margin inside (the command resumes "
        "once settled; a standing recovery steps first if need be)", cli=False,
    )  # fmt: skip
    stand_margin: float | None = param(
        None, "walking: how far inside both feet's polygon a recovery step must land the "
        "capture point to end the recovery standing (more than capture_margin, less than "
        "the deepest point of two soles side by side, half a sole length; None: "
        "stand_depth of that depth)", "m", gt=0.0, cli=False,
    )  # fmt: skip
    stand_depth: float = param(
        0.9, "walking: stand_margin when it is None, as a share of the deepest point of two "
        "soles side by side (half the sole length); not beyond capture_margin: no stand",
        "", gt=0.0, lt=1.0, cli=False,
    )  # fmt: skip
    stand_time: float = param(
        0.5, "walking: least time standing after a recovery before the command resumes", "s",
        ge=0.0, cli=False,
    )  # fmt: skip
    resume_radius: float = param(
        0.015, "walking: the command resumes once the capture point lies this close to the "
        "feet's midpoint (or after 4 stand_time)", "m", gt=0.0, cli=False,
    )  # fmt: skip

    def check(self) -> None:
        if self.stepping and self.step_threshold < self.feedback_threshold:
            raise InvalidParameter(
                "step_threshold",
                f"must be >= feedback_threshold = {self.feedback_threshold:g} m (a step "
                f"starts at a replan from the estimate), got {self.step_threshold:g}",
            )
