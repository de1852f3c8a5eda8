"""One run through the walk's stages, as the command line and campaigns call it.

footsteps -> pattern (:func:`plan_run`: ZMP reference, tracker, joints, multibody
correction) -> closed loop (:func:`simulate_run`: MuJoCo, estimation, stabilizer).
Each stage returns a named result; writing files is the caller's business
(``zmpwalk.results``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from zmpwalk.balance.controller import ControllerConfig
from zmpwalk.config import Config, param
from zmpwalk.footsteps.footstep import FootstepPlan
from zmpwalk.memory import MemoryUse, check_memory
from zmpwalk.online.source import OnlineWalk, online_pattern
from zmpwalk.pattern import PatternConfig, WalkingPattern, generate_pattern, n_samples
from zmpwalk.simulation.log import Push, SimulationLog, check_pushes

if TYPE_CHECKING:
    from zmpwalk.dynamics.correction import MultibodyCorrection
    from zmpwalk.kinematics.joint_trajectory import JointTrajectory
    from zmpwalk.online.rollout import OnlineRollout
    from zmpwalk.robots.model import RobotModel
    from zmpwalk.simulation.mujoco_model import SimulationConfig


def _simulation_config() -> SimulationConfig:
    from zmpwalk.simulation.mujoco_model import SimulationConfig

    return SimulationConfig()


@dataclass(frozen=True)
class RunSettings(Config):
    """Everything a walk or a stand needs besides its footsteps and its robot."""

    pattern: PatternConfig = field(default_factory=PatternConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    simulation: SimulationConfig = field(default_factory=_simulation_config)
    pushes: tuple[Push, ...] = ()
    multibody_correction: bool = param(
        False, "second preview stage on the multibody ZMP error (needs a robot)"
    )
    video: bool = param(True, "write a video of the run (needs offscreen OpenGL)")

    def check(self) -> None:
        if self.controller.stabilizer:
            self.controller.gains.check_iss(self.pattern.com_height, self.pattern.gravity)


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


def _duration(source: Source) -> float:
    return source.duration


def plan_run(
    source: Source,
    config: PatternConfig,
    robot: RobotModel | None = None,
    multibody_correction: bool = False,
    on_stage: Stage = _quiet,
) -> PlannedRun:
    """Pattern of ``source``; with ``robot``, its joints (and the two-stage correction)."""
    from zmpwalk.exceptions import InvalidParameter

    if multibody_correction and robot is None:
        raise InvalidParameter(
            "multibody_correction",
            "needs a robot: the multibody ZMP is that of its resolved joints",
        )
    dt = config.dt
    if robot is not None:
        check_memory(MemoryUse.run(_samples(source, dt), dt, robot.model.nv, False))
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

    @property
    def pattern(self) -> WalkingPattern:
        return self.planned.pattern


def simulate_run(
    source: Source,
    settings: RunSettings,
    robot: RobotModel,
    on_stage: Stage = _quiet,
    on_tick: Tick = _quiet,
) -> SimulatedRun:
    """Plan ``source`` on ``robot`` and run it in MuJoCo with the balance controller."""
    check_pushes(settings.pushes, _duration(source))
    dt = settings.pattern.dt
    check_memory(MemoryUse.run(_samples(source, dt), dt, robot.model.nv, True))
    planned = plan_run(source, settings.pattern, robot, settings.multibody_correction, on_stage)
    from zmpwalk.simulation.closed_loop import simulate
    from zmpwalk.simulation.mujoco_model import build_mujoco

    on_stage("simulation")
    mj = build_mujoco(robot, settings.simulation)
    recorder, why = None, "video off"
    if settings.video:
        from zmpwalk.simulation.video import make_recorder

        recorder, why = make_recorder(mj.model, mj.base_body)
    log = simulate(
        planned.pattern, robot, settings.controller, settings.simulation, settings.pushes,
        mj=mj, on_tick=on_tick, frame_callback=recorder,
    )  # fmt: skip
    return SimulatedRun(planned, log, settings, recorder, None if recorder else why)
