"""Walking pattern: footsteps -> ZMP reference -> tracker -> CoM trajectory.

This module wires stages 1 to 3 of the walk together and returns one
:class:`WalkingPattern` sampled at ``dt``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from zmpwalk.config import Config, param
from zmpwalk.constants import GRAVITY
from zmpwalk.footsteps.footstep import FootstepPlan, SoleShape, StepLimits
from zmpwalk.memory import MemoryUse, check_memory
from zmpwalk.online.config import FixedPlanConfig
from zmpwalk.reference.gait import GaitConfig, GaitSamples, sample_gait
from zmpwalk.reference.support_polygon import support_polygon
from zmpwalk.tracking.cart_table import CartTable
from zmpwalk.tracking.mpc import MpcConfig
from zmpwalk.tracking.preview import PreviewConfig
from zmpwalk.tracking.tracker import LinearZmpTracker

TrackerConfig = PreviewConfig | MpcConfig | FixedPlanConfig
"""the settings of a ZMP tracker; their ``name`` is the controller's"""
TRACKERS: dict[str, type[PreviewConfig] | type[MpcConfig] | type[FixedPlanConfig]] = {
    c.name: c for c in (PreviewConfig, MpcConfig, FixedPlanConfig)
}
CONTROLLERS: tuple[str, ...] = tuple(TRACKERS)


@dataclass(frozen=True)
class PatternConfig(Config):
    """Everything that shapes a walking pattern besides the footsteps.

    Composes the cart-table model (``com_height``, ``gravity``), the gait
    timeline (``gait``), the ZMP tracker (``tracker``) and the robot's soles and
    step limits.
    """

    com_height: float = param(0.8, "CoM height z_c", "m", gt=0.0)
    dt: float = param(
        0.005, "sample period of the pattern and the controller (walk, stand: a whole multiple "
        "of the 1 ms physics step)", "s", gt=0.0, le=0.1,
    )  # fmt: skip
    gravity: float = param(GRAVITY, "gravity g", "m/s^2", gt=0.0, cli=False)
    gait: GaitConfig = field(default_factory=GaitConfig)
    tracker: TrackerConfig = field(default_factory=PreviewConfig)
    sole: SoleShape = field(default_factory=SoleShape)
    limits: StepLimits = field(default_factory=StepLimits)

    @property
    def controller(self) -> str:
        """The tracker's name: 'preview', 'mpc' or 'qp'."""
        return self.tracker.name

    @property
    def cart(self) -> CartTable:
        """The cart-table model of this pattern."""
        return CartTable(self.com_height, self.gravity)

    def make_tracker(self) -> LinearZmpTracker:
        """Build the configured linear ZMP tracker (may raise :class:`UnstableDesign`)."""
        if isinstance(self.tracker, FixedPlanConfig):
            raise TypeError("the walking QP is not a linear tracker: use generate_pattern")
        return self.tracker.build(self.cart, self.dt)


@dataclass(frozen=True)
class WalkingPattern:
    """A walking pattern sampled at ``t[k] = k dt`` (all quantities in world)."""

    t: np.ndarray
    """time [s], (N,)"""
    com: np.ndarray
    """CoM position [m], (N, 3); z is the constant height z_c"""
    com_vel: np.ndarray
    """CoM velocity [m/s], (N, 3)"""
    com_acc: np.ndarray
    """CoM acceleration [m/s^2], (N, 3)"""
    zmp: np.ndarray
    """cart-table ZMP p = c - z_c/g c'' [m], (N, 2)"""
    zmp_ref: np.ndarray
    """ZMP reference [m], (N, 2)"""
    gait: GaitSamples
    """feet poses/velocities and contact phases"""
    plan: FootstepPlan
    config: PatternConfig
    spectral_radius: float
    """closed-loop spectral radius of the tracker"""

    @property
    def dt(self) -> float:
        return self.config.dt

    @property
    def phase(self) -> np.ndarray:
        return self.gait.phase

    @property
    def left_foot(self) -> np.ndarray:
        return self.gait.left_foot

    @property
    def right_foot(self) -> np.ndarray:
        return self.gait.right_foot

    def support_polygon(self, k: int) -> np.ndarray:
        """Support polygon at sample ``k`` in world, (m, 2) [m]."""
        return support_polygon(
            self.gait.left_foot[k],
            self.gait.right_foot[k],
            str(self.gait.phase[k]),
            self.config.sole,
        )

    def zmp_error(self) -> np.ndarray:
        """|zmp - zmp_ref| per sample [m], (N,)."""
        return np.linalg.norm(self.zmp - self.zmp_ref, axis=1)

    def __repr__(self) -> str:
        e = self.zmp_error()
        return (
            f"WalkingPattern({self.plan.n_steps} steps, {self.t[-1]:.2f} s at dt={self.dt} s, "
            f"controller={self.config.controller}, max ZMP error={e.max() * 1e3:.2f} mm)"
        )


def generate_pattern(plan: FootstepPlan, config: PatternConfig | None = None) -> WalkingPattern:
    """Validate ``plan`` and compute the CoM trajectory that tracks its ZMP reference."""
    cfg = config or PatternConfig()
    plan.validate(cfg.limits, cfg.sole)
    check_memory(MemoryUse.pattern(n_samples(plan, cfg.dt), cfg.dt))
    gait = sample_gait(plan, cfg.dt, cfg.gait)
    if isinstance(cfg.tracker, FixedPlanConfig):
        return _walking_qp_pattern(gait, plan, cfg, cfg.tracker)
    return pattern_from_reference(gait, plan, cfg, cfg.make_tracker())


def _walking_qp_pattern(
    gait: GaitSamples, plan: FootstepPlan, cfg: PatternConfig, qp: FixedPlanConfig
) -> WalkingPattern:
    """The pattern of the ZMP-constrained walking QP on the fixed plan (Wieber 2006)."""
    from zmpwalk.online.fixed_plan import fixed_plan_trajectory

    tr = fixed_plan_trajectory(plan, cfg.dt, cfg.com_height, cfg.gravity, cfg.sole, cfg.limits, qp)
    return assemble_pattern(gait, plan, cfg, tr.state, tr.zmp, float("nan"))


def n_samples(plan: FootstepPlan, dt: float) -> int:
    """Number of samples of ``plan``'s pattern at period ``dt`` [s]."""
    return round(plan.duration / dt) + 1


def pattern_from_reference(
    gait: GaitSamples, plan: FootstepPlan, cfg: PatternConfig, tracker: LinearZmpTracker
) -> WalkingPattern:
    """Track ``gait.zmp_ref`` with ``tracker`` and assemble the pattern."""
    tr = tracker.track(gait.zmp_ref)
    return assemble_pattern(gait, plan, cfg, tr.state, tr.zmp, tracker.gains.spectral_radius)


def assemble_pattern(
    gait: GaitSamples,
    plan: FootstepPlan,
    cfg: PatternConfig,
    state: np.ndarray,
    zmp: np.ndarray,
    spectral_radius: float,
    zmp_ref: np.ndarray | None = None,
) -> WalkingPattern:
    """A pattern from the horizontal CoM ``state`` [c, c', c''] per axis (N, 3, 2) at z_c."""
    n = gait.t.shape[0]
    com = np.empty((n, 3))
    com[:, :2] = state[:, 0]
    com[:, 2] = cfg.com_height
    com_vel = np.zeros((n, 3))
    com_vel[:, :2] = state[:, 1]
    com_acc = np.zeros((n, 3))
    com_acc[:, :2] = state[:, 2]
    return WalkingPattern(
        t=gait.t,
        com=com,
        com_vel=com_vel,
        com_acc=com_acc,
        zmp=zmp,
        zmp_ref=gait.zmp_ref if zmp_ref is None else zmp_ref,
        gait=gait,
        plan=plan,
        config=cfg,
        spectral_radius=spectral_radius,
    )
