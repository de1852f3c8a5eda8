"""One run through the walk's stages, as the command line and campaigns call it.

footsteps -> pattern (:func:`plan_run`: ZMP reference, tracker, joints, multibody
correction) -> closed loop (:func:`simulate_run`: MuJoCo, estimation, stabilizer).
Each stage returns a named result; writing files is the caller's business
(``zmpwalk.results``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from zmpwalk.balance.controller import ControllerConfig
from zmpwalk.config import Config, param
from zmpwalk.exceptions import InvalidParameter
from zmpwalk.footsteps.footstep import FootstepPlan
from zmpwalk.memory import MemoryUse, check_memory
from zmpwalk.online.config import RecoveryConfig
from zmpwalk.online.source import OnlineWalk, online_pattern, walker_targets
from zmpwalk.pattern import PatternConfig, WalkingPattern, generate_pattern, n_samples
from zmpwalk.simulation.log import Push, SimulationLog, check_pushes

if TYPE_CHECKING:
    from zmpwalk.dynamics.correction import MultibodyCorrection
    from zmpwalk.kinematics.joint_trajectory import JointTrajectory
    from zmpwalk.online.live import WalkerTargets
    from zmpwalk.online.rollout import OnlineRollout
    from zmpwalk.robots.model import RobotModel
    from zmpwalk.simulation.mujoco_model import MujocoRobot, SimulationConfig
    from zmpwalk.simulation.sensors import SensorConfig


def _simulation_config() -> SimulationConfig:
    from zmpwalk.simulation.mujoco_model import SimulationConfig

    return SimulationConfig()


def _sensor_config() -> SensorConfig:
    from zmpwalk.simulation.sensors import SensorConfig

    return SensorConfig()


@dataclass(frozen=True)
class RunSettings(Config):
    """Everything a walk or a stand needs besides its footsteps and its robot."""

    pattern: PatternConfig = field(default_factory=PatternConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    simulation: SimulationConfig = field(default_factory=_simulation_config)
    pushes: tuple[Push, ...] = ()
    sensors: SensorConfig = field(default_factory=_sensor_config)
    """sensor noise, latency and seed of the closed loop"""
    recovery: RecoveryConfig = field(default_factory=RecoveryConfig)
    """replanning from the estimate and recovery steps (online walks and stands)"""
    multibody_correction: bool = param(
        False, "second preview stage on the multibody ZMP error (needs a robot)"
    )
    video: bool = param(True, "write a video of the run (needs offscreen OpenGL)")

    def check(self) -> None:
        from zmpwalk.simulation.mujoco_model import physics_steps

        if self.controller.stabilizer:
            self.controller.gains.check_iss(self.pattern.com_height, self.pattern.gravity)
        # the controller's tick against the physics step and the latency, before any stage
        physics_steps(self.pattern.dt, self.simulation.timestep, PatternConfig)
        self.sensors.delay_ticks(self.pattern.dt)


Stage = Callable[[str], None]
"""called with the name of each stage as it starts"""
Tick = Callable[[int, int], None]
"""called with (tick, ticks) during the closed loop"""


def _quiet(*_: Any) -> None:
    return None


Source = FootstepPlan | OnlineWalk
"""what a walk follows: a footstep plan, or a velocity command the walking QP steps to"""


@dataclass(frozen=True)
class PlannedRun:
    """A pattern and, with a robot, its joints (after the multibody correction if asked)."""

    pattern: WalkingPattern
    joints: JointTrajectory | None = None
    correction: MultibodyCorrection | None = None
    online: OnlineRollout | None = None
    """the online walker's roll-out (landings, statistics) of an online walk"""


def _samples(source: Source, dt: float) -> int:
    return source.n_samples(dt) if isinstance(source, OnlineWalk) else n_samples(source, dt)


def check_correction(multibody_correction: bool, source: Source, config: PatternConfig) -> None:
    """Refuse the multibody correction of a pattern the walking QP makes (an online walk,
    the ``qp`` controller): its second preview stage corrects a linear tracker's."""
    from zmpwalk.online.config import FixedPlanConfig

    if multibody_correction and (
        isinstance(source, OnlineWalk) or isinstance(config.tracker, FixedPlanConfig)
    ):
        raise InvalidParameter(
            "multibody_correction",
            "corrects the pattern of a linear tracker (controller preview or mpc), "
            "not the walking QP's",
            owner=RunSettings,
        )


def check_meshes(robot: RobotModel) -> None:
    """Refuse a robot whose URDF hands MuJoCo a collision mesh that is not there."""
    from zmpwalk.exceptions import RobotDescriptionError
    from zmpwalk.robots.meshes import missing_meshes

    d = robot.description
    fatal = [m for m in missing_meshes(Path(d.urdf), d.package_dirs) if m.fatal]
    if fatal:
        more = f" (and {len(fatal) - 1} more: robot check lists them)" if len(fatal) > 1 else ""
        raise RobotDescriptionError(f"robot: urdf: {fatal[0]}{more}")


def check_com_height(com_height: float, robot: RobotModel) -> None:
    """Refuse a CoM height [m] the robot's straight legs do not reach."""
    from zmpwalk.kinematics.reach import highest_com

    top = highest_com(robot)
    if com_height >= top:
        raise InvalidParameter(
            "com_height",
            f"must be below {top:.3f} m, the CoM height of the nominal posture with the legs "
            f"straight (the legs reach no higher; a walk needs bent knees), got {com_height:g}",
            owner=PatternConfig,
        )


def plan_run(
    source: Source,
    config: PatternConfig,
    robot: RobotModel | None = None,
    multibody_correction: bool = False,
    on_stage: Stage = _quiet,
) -> PlannedRun:
    """Pattern of ``source``; with ``robot``, its joints (and the two-stage correction)."""

    if multibody_correction and robot is None:
        raise InvalidParameter(
            "multibody_correction",
            "needs a robot: the multibody ZMP is that of its resolved joints",
        )
    check_correction(multibody_correction, source, config)
    dt = config.dt
    if robot is not None:
        check_memory(MemoryUse.run(_samples(source, dt), dt, robot.model.nv, False))
        check_com_height(config.com_height, robot)
    on_stage("pattern")
    online = None
    if isinstance(source, OnlineWalk):
        check_memory(MemoryUse.pattern(source.n_samples(dt), dt))
        pattern, online = online_pattern(source, config)
    else:
        pattern = generate_pattern(source, config)
    if robot is None:
        return PlannedRun(pattern, online=online)
    if not multibody_correction:
        from zmpwalk.kinematics.joint_trajectory import resolve_pattern

        on_stage("joints")
        return PlannedRun(pattern, resolve_pattern(pattern, robot), online=online)
    from zmpwalk.dynamics.correction import correct_multibody_zmp

    on_stage("multibody correction")
    c = correct_multibody_zmp(pattern, robot)
    return PlannedRun(c.pattern, c.trajectory, c, online)


@dataclass(frozen=True)
class SimulatedRun:
    """A planned run and its closed loop in MuJoCo."""

    planned: PlannedRun
    log: SimulationLog
    settings: RunSettings
    video_frames: Any = None
    """the video recorder holding the run's frames (None without video)"""
    video_problem: str | None = None
    """why there is no video, when there is none"""
    recovery: RecoveryReport | None = None
    """recovery steps and capture-point excursion of a run the walker drove live"""

    @property
    def pattern(self) -> WalkingPattern:
        return self.planned.pattern


@dataclass(frozen=True)
class RecoveryReport:
    """What the live walker did about disturbances (world frame, SI units)."""

    steps: tuple[tuple[float, float, str, float, float, float], ...]
    """recovery steps: (decided at [s], landed at [s], side, x [m], y [m], yaw [rad])"""
    triggers: tuple[tuple[float, str], ...]
    """(time [s], 'standing' or 'walking') of every recovery trigger"""
    n_feedback: int
    """replans that started from the estimated state"""
    max_capture_point_excursion: float
    """largest distance of the estimated capture point outside the support polygon [m]
    (0: it stayed inside)"""
    min_capture_point_margin: float
    """least signed distance of the estimated capture point inside the support polygon [m]"""
    stands: tuple[Any, ...] = ()
    """stands after walking recoveries, the command on hold:
    :class:`~zmpwalk.online.walker.RecoveryStand` (t_start [s], t_end [s], ended)"""
    landings: tuple[Any, ...] = ()
    """every footprint the live walker set down in the closed loop, recovery steps among
    them: :class:`~zmpwalk.online.walker.Landing` (t_land [s], side, x, y [m], yaw [rad],
    world)"""

    def as_dict(self) -> dict[str, Any]:
        return {
            "recovery_steps": [
                {"t_trigger": a, "t_land": b, "side": s, "x": x, "y": y, "yaw": yaw}
                for a, b, s, x, y, yaw in self.steps
            ],
            "n_recovery_steps": len(self.steps),
            "triggers": [{"t": t, "kind": k} for t, k in self.triggers],
            "n_feedback_replans": self.n_feedback,
            "max_capture_point_excursion": self.max_capture_point_excursion,
            "min_capture_point_margin": self.min_capture_point_margin,
            "recovery_stands": [p._asdict() for p in self.stands],
        }


def recovery_report(source: Any, n_ticks: int) -> RecoveryReport:
    """The :class:`RecoveryReport` of a live walker source after ``n_ticks`` ticks."""
    import numpy as np

    w = source.walker
    m = source.capture_margin[:n_ticks]
    m = m[np.isfinite(m)]
    least = float(m.min()) if m.size else float("nan")
    return RecoveryReport(
        steps=tuple(
            (float(s.t_trigger), float(s.t_land), s.side, float(s.x), float(s.y), float(s.yaw))
            for s in w.recovery_steps
        ),
        triggers=tuple((float(t), k) for t, k in w.triggers),
        n_feedback=w.n_feedback,
        max_capture_point_excursion=max(0.0, -least) if m.size else 0.0,
        min_capture_point_margin=least,
        stands=tuple(w.recovery_stands),
        landings=tuple(w.landings),
    )


def _is_standing(plan: FootstepPlan) -> bool:
    return len(plan.footsteps) == 2


def _live_walker(source: Source, settings: RunSettings) -> WalkerTargets | None:
    """The walker ticked by the closed loop: an online walk's, or a stand's when it takes
    recovery steps; None for a walk on a footstep plan."""
    if isinstance(source, OnlineWalk):
        return walker_targets(source, settings.pattern, settings.recovery)
    if _is_standing(source) and settings.recovery.stepping:
        from zmpwalk.online.source import standing_walk

        walk = standing_walk(source, settings.pattern)
        return walker_targets(walk, settings.pattern, settings.recovery)
    return None


def simulate_run(
    source: Source,
    settings: RunSettings,
    robot: RobotModel,
    on_stage: Stage = _quiet,
    on_tick: Tick = _quiet,
    mj: MujocoRobot | None = None,
) -> SimulatedRun:
    """Plan ``source`` on ``robot`` and run it in MuJoCo with the balance controller.

    ``mj``: a MuJoCo model of ``robot`` to simulate instead of the one built from
    ``settings.simulation`` (e.g. with varied masses: the controller keeps the nominal
    model).

    An online walk runs live: the walker is ticked by the closed loop and replans from
    the estimated state (``settings.recovery``). So does a stand (a plan of two
    footprints) when ``settings.recovery.stepping`` is on: the walker stands under a
    zero command and steps when a push calls for it.
    """
    check_pushes(
        settings.pushes,
        source.total_duration if isinstance(source, OnlineWalk) else source.duration,
    )
    dt = settings.pattern.dt
    check_memory(MemoryUse.run(_samples(source, dt), dt, robot.model.nv, True))
    check_meshes(robot)
    live = _live_walker(source, settings)  # (built first: its settings refused before any stage)
    planned = plan_run(source, settings.pattern, robot, settings.multibody_correction, on_stage)
    from zmpwalk.simulation.closed_loop import simulate
    from zmpwalk.simulation.mujoco_model import build_mujoco

    on_stage("simulation")
    mj = mj or build_mujoco(robot, settings.simulation)
    recorder, why = None, "video off"
    if settings.video:
        from zmpwalk.simulation.video import make_recorder

        recorder, why = make_recorder(mj.model, mj.base_body)
    if live is None:
        log = simulate(
            planned.pattern, robot, settings.controller, settings.simulation, settings.pushes,
            mj=mj, on_tick=on_tick, frame_callback=recorder, sensors=settings.sensors,
        )  # fmt: skip
        report = None
    else:
        from zmpwalk.simulation.closed_loop import simulate_source

        log = simulate_source(
            live, robot, settings.controller, settings.simulation, settings.pushes,
            mj=mj, on_tick=on_tick, frame_callback=recorder, sensors=settings.sensors,
        )  # fmt: skip
        report = recovery_report(live, log.t.shape[0])
    return SimulatedRun(planned, log, settings, recorder, None if recorder else why, report)
