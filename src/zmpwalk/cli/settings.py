"""The options of each command, and the library settings built from them.

Each option is a field of a library config (:class:`FieldOption`); the few that
are not (a file, a choice of class, a shorthand) are declared here with the fields
they set.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from zmpwalk.balance.controller import ArmMotion, ControllerConfig
from zmpwalk.balance.foot_damping import FootDampingGains
from zmpwalk.balance.stabilizer import StabilizerGains
from zmpwalk.cli.options import COMMAND_LINE, FieldOption, SetBy, Values, given, option
from zmpwalk.config import default_of, params
from zmpwalk.exceptions import InvalidParameter
from zmpwalk.footsteps import FootstepPlan, StandardWalk, StepTiming, load_plan
from zmpwalk.footsteps.footstep import walk_duration
from zmpwalk.memory import MemoryUse, check_memory
from zmpwalk.online.commands import CommandSchedule, load_commands
from zmpwalk.online.config import FixedPlanConfig, QpMpcConfig, RecoveryConfig
from zmpwalk.online.source import OnlineWalk
from zmpwalk.pattern import CONTROLLERS, TRACKERS, PatternConfig
from zmpwalk.pipeline import RunSettings
from zmpwalk.reference.gait import GaitConfig
from zmpwalk.robots.description import RobotDescription, load_description
from zmpwalk.simulation.log import Push
from zmpwalk.simulation.mujoco_model import SimulationConfig
from zmpwalk.simulation.sensors import SensorConfig
from zmpwalk.tracking.mpc import MpcConfig
from zmpwalk.tracking.preview import PreviewConfig

ROBOT_DEFAULT = "the robot's"

WALK = (
    FieldOption(StandardWalk, "steps", "walk"),
    FieldOption(StandardWalk, "step_length", "walk", default=None, default_text=ROBOT_DEFAULT),
    FieldOption(StandardWalk, "step_width", "walk", default=None, default_text=ROBOT_DEFAULT),
    FieldOption(StandardWalk, "turn", "walk"),
    FieldOption(StandardWalk, "sideways", "walk"),
    FieldOption(StepTiming, "single_support", "walk"),
    FieldOption(StepTiming, "double_support", "walk"),
)
ONLINE = (FieldOption(OnlineWalk, "stop", "walk"),)
"""options of an online walk (--velocity, --commands)"""
PATTERN = (
    FieldOption(PatternConfig, "com_height", "pattern", default=None, default_text=ROBOT_DEFAULT),
    FieldOption(PatternConfig, "dt", "pattern"),
    FieldOption(GaitConfig, "step_height", "pattern"),
)
CONTROLLER = (
    FieldOption(PreviewConfig, "preview_time", "controller"),
    FieldOption(MpcConfig, "Np", "controller"),
    FieldOption(MpcConfig, "Nc", "controller"),
    FieldOption(MpcConfig, "Nl", "controller"),
    FieldOption(MpcConfig, "r_w", "controller"),
    FieldOption(MpcConfig, "terminal_cost", "controller"),
    FieldOption(RunSettings, "multibody_correction", "controller"),
    FieldOption(FixedPlanConfig, "sampling_period", "controller", prefix="qp-"),
    FieldOption(FixedPlanConfig, "horizon", "controller", prefix="qp-"),
    FieldOption(FixedPlanConfig, "backend", "controller", prefix="qp-"),
)
ONLINE_SHARED = ("sampling_period", "horizon", "backend")
"""walking-QP settings that --controller qp and an online walk share"""
STABILIZER = (
    FieldOption(ControllerConfig, "stabilizer", "simulation"),
    FieldOption(StabilizerGains, "k_c", "simulation"),
    FieldOption(StabilizerGains, "k_p", "simulation"),
    FieldOption(FootDampingGains, "damping", "simulation"),
    FieldOption(ArmMotion, "amplitude", "simulation"),
    FieldOption(ArmMotion, "frequency", "simulation"),
    FieldOption(RunSettings, "video", "output"),
)
PHYSICS = tuple(
    FieldOption(
        SimulationConfig, f.name, "simulation", prefix="servo-", default=None,
        default_text=ROBOT_DEFAULT,
    )
    if f.name in ("kp", "kd")
    else FieldOption(SimulationConfig, f.name, "simulation")
    for f, p in params(SimulationConfig)
    if p.cli
)  # fmt: skip
SENSORS = (
    *(FieldOption(SensorConfig, f.name, "sensors") for f, p in params(SensorConfig) if p.cli),
    FieldOption(RecoveryConfig, "stepping", "simulation"),
    FieldOption(ControllerConfig, "delay_gain_scaling", "sensors"),
)
PUSHES = (
    FieldOption(Push, "time", "pushes", multiple=True),
    FieldOption(Push, "impulse", "pushes", multiple=True),
    FieldOption(Push, "direction", "pushes", multiple=True),
    FieldOption(Push, "duration", "pushes"),
)

footsteps_option = option(
    "--footsteps", group="walk", default=None, type=Path, sets=("footsteps",),
    help="footstep plan file (YAML/JSON); replaces the walk options",
)  # fmt: skip
standing_option = option(
    "--standing", group="walk", type=float, default=1.0, show_default=True,
    sets=("initial_standing", "final_standing"),
    help="standing time at the start and at the end [s] (>= 0)",
)  # fmt: skip
controller_option = option(
    "--controller", group="controller", type=click.Choice(CONTROLLERS),
    default="preview", show_default=True, sets=("controller",),
    help="ZMP tracker of a footstep plan (an online walk: the walking QP)",
)  # fmt: skip
velocity_option = option(
    "--velocity", group="walk", type=str, default=None, sets=("vx", "vy", "wz"),
    help="walk online under a constant command VX,VY,WZ [m/s, m/s, rad/s] (heading frame); "
    "the walking QP places the footsteps",
)  # fmt: skip
commands_option = option(
    "--commands", group="walk", type=Path, default=None, sets=("commands",),
    help="walk online under a schedule: a CSV with columns t,vx,vy,wz, each held from its t "
    "(standing before the first; rows past --duration are not reached)",
)  # fmt: skip
duration_option = option(
    "--duration", group="walk", type=float, default=None, sets=("duration",),
    help="length of an online walk under its command [s] (> 0); it then stops and rests "
    "(--no-stop: it ends mid-stride)  [default: 10 with --velocity or --commands]",
)  # fmt: skip
ft_noise_option = option(
    "--ft-noise", "ft_noise", group="sensors", type=str, default=None,
    sets=("ft_force_noise", "ft_torque_noise"),
    help="ankle F/T noise per axis N,NM [N, N m] (white, per tick)",
)  # fmt: skip
dance_option = option(
    "--dance", "dance", group="simulation", is_flag=True, sets=("arm_motion",),
    help="move the arms to a rhythm while balancing (hand tasks embedded in the CoM Jacobian)",
)  # fmt: skip


report_option = option(
    "--report/--no-report", "report", group="output", default=True, show_default=True,
    help="write report.html (one self-contained page: figures, 3D replay, video)",
)  # fmt: skip


video_format_option = option(
    "--video-format", "video_format", group="output", type=click.Choice(["mp4", "gif"]),
    default="mp4", show_default=True, sets=("video_format",),
    help="walk.mp4 (H.264; a GIF when no encoder is installed) or walk.gif",
)  # fmt: skip


def robot_option(default: str | None) -> Any:
    return option(
        "--robot", "robot_name", group="robot", type=str, default=default,
        show_default=default is not None, sets=("robot",),
        help="'bundled', 'talos' (needs zmpwalk[robots]) or a robot description YAML",
    )  # fmt: skip


def out_option(default: str) -> Any:
    return option(
        "--out", "out_dir", group="output", type=str, default=default, show_default=True,
        sets=("out",), help="output folder (its earlier zmpwalk results are replaced)",
    )  # fmt: skip


def walk_source(
    values: Values,
    footsteps: Path | None,
    standing: float,
    velocity: str | None,
    commands: Path | None,
    duration: float | None,
    robot: RobotDescription,
) -> FootstepPlan | OnlineWalk:
    """A footstep plan, or an online walk under ``--velocity`` / ``--commands``."""
    if velocity is None and commands is None:
        if duration is not None:
            raise InvalidParameter(
                "duration", "sets the length of an online walk: add --velocity or --commands"
            )
        return footstep_plan(values, footsteps, standing, robot)
    if velocity is not None and commands is not None:
        raise InvalidParameter("commands", "give --velocity or --commands, not both")
    if footsteps is not None:
        raise InvalidParameter(
            "footsteps", "an online walk places its own footsteps: drop --footsteps"
        )
    schedule = load_commands(commands) if commands is not None else _constant(velocity or "")
    timing = StepTiming(**values.of(StepTiming, WALK))
    qp = QpMpcConfig(
        **{k: v for k, v in values.of(FixedPlanConfig, CONTROLLER).items() if k in ONLINE_SHARED},
        step_width=values["step_width"] or robot.step_width,
    )
    length = 10.0 if duration is None else duration
    return OnlineWalk(schedule, length, qp, timing, **values.of(OnlineWalk, ONLINE))


_GENERATOR = ("steps", "step_length", "turn", "sideways")
"""the options that make the footsteps of a standard walk (an online walk places its own)"""


def refuse_ignored(
    controller: str, source: FootstepPlan | OnlineWalk, footsteps: Path | None
) -> None:
    """Options set on the command line that this walk would not use, refused: with
    --footsteps the step generator's and the timing (the file gives both), with an online
    walk the generator's, --standing, a --controller other than qp and the preview / MPC
    settings, without one --stop; a tracker's settings with another --controller."""
    online = isinstance(source, OnlineWalk)
    unused: list[tuple[FieldOption | str, str]] = []
    if footsteps is not None:
        why = "the footsteps file gives the steps and their timing (its own, or the defaults)"
        unused = [(s, why) for s in WALK] + [("standing", why)]
        unused += [(s, "sets an online walk (--velocity, --commands)") for s in ONLINE]
    elif online:
        why = "an online walk places its own footsteps"
        unused = [(s, why) for s in WALK if s.name in _GENERATOR]
        unused.append(
            ("standing", "an online walk starts with its first transfer, ends at its stop")
        )
    else:
        unused = [(s, "sets an online walk (--velocity, --commands)") for s in ONLINE]
    for s, why in unused:
        if isinstance(s, str):  # a plain option: --standing
            name, dest, flag, owner = "initial_standing", s, f"--{s}", None
        else:
            name, dest, owner = s.name, s.dest, s.cls
            flag = f"--{s.flag}"
            if isinstance(default_of(s.cls, s.name), bool):
                flag += f" / --no-{s.flag}"
        if given(dest):
            raise InvalidParameter(name, f"{why}: drop {flag}", owner=owner)
    if online and given("controller") and controller != FixedPlanConfig.name:
        raise InvalidParameter(
            "controller",
            "an online walk tracks with the walking QP (--qp-*): drop --controller "
            "(or --controller qp)",
        )
    refuse_other_trackers(controller, online)
    ctx = click.get_current_context(silent=True)
    live = isinstance(source, OnlineWalk) or len(source.footsteps) == 2  # (2: a stand)
    refuse_unused_stepping(live, ctx.params.get("stepping") if ctx is not None else None)


def refuse_unused_stepping(live: bool, stepping: object, user: SetBy = COMMAND_LINE) -> None:
    """Recovery steps asked for (``stepping`` true, set by the ``user``) on a walk of a
    footstep plan, refused: the ``live`` walker takes them (a stand, a plan of two
    footprints, an online walk); a plan's walk follows its plan (``stepping`` false
    holds there: the ankle alone)."""
    if not live and user.is_set("stepping") and stepping is not False:
        raise InvalidParameter(
            "stepping",
            "recovery steps are the live walker's (stand, walk --velocity or --commands); "
            f"a walk of footsteps follows its plan: drop {user.write('stepping', True)}",
            owner=RecoveryConfig,
        )


def refuse_other_trackers(
    controller: str, online: bool = False, user: SetBy = COMMAND_LINE
) -> None:
    """The settings of a tracker other than ``controller`` (an ``online`` walk: the
    walking QP), set by the ``user``, refused."""
    used = FixedPlanConfig if online else TRACKERS[controller]
    names = {cls: name for name, cls in TRACKERS.items()}
    for s in CONTROLLER:
        if s.cls in names and s.cls is not used and user.is_set(s.dest):
            target = (
                "an online walk (the walking QP)"
                if online
                else user.write("controller", controller)
            )
            raise InvalidParameter(
                s.name,
                f"sets {user.write('controller', names[s.cls])}, unused by {target}",
                owner=s.cls,
            )


def _constant(text: str) -> CommandSchedule:
    parts = text.split(",")
    try:
        vx, vy, wz = (float(p) for p in parts)
    except ValueError:
        raise InvalidParameter("vx", f"expected three numbers VX,VY,WZ, got {text!r}") from None
    return CommandSchedule.constant(vx, vy, wz)


def footstep_plan(
    values: Values, footsteps: Path | None, standing: float, robot: RobotDescription
) -> FootstepPlan:
    """The plan: from a file, else from the walk options (step size: the robot's by default)."""
    if footsteps is not None:
        return load_plan(footsteps)
    timing = StepTiming(
        **values.of(StepTiming, WALK), initial_standing=standing, final_standing=standing
    )
    walk: dict[str, Any] = {"step_length": robot.step_length, "step_width": robot.step_width}
    walk.update(values.of(StandardWalk, WALK))
    standard = StandardWalk(**walk)
    # the run's length before its footprints: a walk too long for memory is refused now
    dt = values.get("dt") or 0.0
    dt = dt if 0.0 < dt < float("inf") else PatternConfig().dt  # a bad --dt: refused later
    length = walk_duration(standard.n_steps, timing)
    check_memory(MemoryUse.pattern(round(length / dt) + 1, dt))
    return standard.plan(timing)


def pattern_config(values: Values, controller: str, robot: RobotDescription) -> PatternConfig:
    """The pattern settings; the robot gives the CoM height and the soles by default."""
    kwargs = values.of(PatternConfig, PATTERN)
    kwargs.setdefault("com_height", robot.com_height)
    tracker_cls = TRACKERS[controller]
    return PatternConfig(
        **kwargs,
        gait=GaitConfig(**values.of(GaitConfig, PATTERN)),
        tracker=tracker_cls(**values.of(tracker_cls, CONTROLLER)),
        sole=robot.soles["left"].shape,
        limits=robot.step_limits(),
    )


def pushes(values: Values) -> tuple[Push, ...]:
    """The pushes: one time, impulse and direction each."""
    times, impulses, directions = (
        values["push_time"],
        values["push_impulse"],
        values["push_direction"],
    )
    n = max(len(times), len(impulses), len(directions))
    if n == 0 and given("push_duration"):
        raise InvalidParameter(
            "duration", "sets each push's duration: add a push (--push-time, --push-impulse, "
            "--push-direction) or drop --push-duration", owner=Push,
        )  # fmt: skip
    for name, listed in (("time", times), ("impulse", impulses), ("direction", directions)):
        if len(listed) != n:
            raise InvalidParameter(
                name, f"give one per push: {_count(n, 'push')}, {len(listed)} given", owner=Push
            )
    return tuple(
        Push(time=t, impulse=j, direction=d, duration=values["push_duration"])
        for t, j, d in zip(times, impulses, directions, strict=True)
    )


def _ft_noise(text: str | None) -> dict[str, Any]:
    """``--ft-noise N,NM`` as SensorConfig's force and moment noise."""
    if text is None:
        return {}
    try:
        force, torque = (float(p) for p in text.split(","))
    except ValueError:
        raise InvalidParameter(
            "ft_force_noise", f"expected N,NM (two numbers), got {text!r}"
        ) from None
    return {"ft_force_noise": force, "ft_torque_noise": torque}


def _count(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "es" if word.endswith("sh") else "s")


def _refuse_unused_gains(values: Values, dance: bool | None, user: SetBy) -> None:
    """The arm motion's settings without --dance (``dance`` None: a command without arm
    motion), the stabilizer's and the foot damping's with --no-stabilizer: set by the
    ``user``, refused."""
    off = user.write("stabilizer", False)
    for s in STABILIZER:
        if not user.is_set(s.dest):
            continue
        if s.cls is ArmMotion and not dance:
            why = (
                f"add {user.write('dance', True)}"
                if dance is not None
                else f"this command moves no arms: drop {user.write(s.dest)}"
            )
            raise InvalidParameter(s.name, f"sets the arm motion: {why}", owner=s.cls)
        if s.cls in (StabilizerGains, FootDampingGains) and values.get("stabilizer") is False:
            raise InvalidParameter(
                s.name, f"sets the stabilizer, off with {off}: drop one of the two", owner=s.cls
            )
    if user.is_set("delay_gain_scaling") and values.get("stabilizer") is False:
        raise InvalidParameter(
            "delay_gain_scaling",
            f"scales the stabilizer's k_p, off with {off}: drop one of the two",
            owner=ControllerConfig,
        )


def run_settings(
    values: Values,
    pattern: PatternConfig,
    robot: RobotDescription,
    dance: bool | None,
    multibody: bool = False,
    ft_noise: str | None = None,
    user: SetBy = COMMAND_LINE,
) -> RunSettings:
    """The settings of a walk or stand (servo gains: the robot's by default); ``dance``:
    --dance, None for a command without arm motion; settings the run would not use, set
    by the ``user``, refused."""
    _refuse_unused_gains(values, dance, user)
    if user.is_set("video_format") and values.get("video") is False:
        raise InvalidParameter(
            "video_format", "sets the video's format, off with --no-video: drop one of the two"
        )
    controller = ControllerConfig(
        stabilizer=values["stabilizer"],
        gains=StabilizerGains(**values.of(StabilizerGains, STABILIZER)),
        foot_damping=FootDampingGains(**values.of(FootDampingGains, STABILIZER)),
        arm_motion=ArmMotion(**values.of(ArmMotion, STABILIZER)) if dance else None,
        delay_gain_scaling=values["delay_gain_scaling"],
    )
    return RunSettings(
        pattern=pattern,
        controller=controller,
        simulation=SimulationConfig(
            **{"kp": robot.servo_kp, "kd": robot.servo_kd, **values.of(SimulationConfig, PHYSICS)}
        ),
        sensors=SensorConfig(**values.of(SensorConfig, SENSORS), **_ft_noise(ft_noise)),
        recovery=RecoveryConfig(**values.of(RecoveryConfig, SENSORS)),
        pushes=pushes(values),
        multibody_correction=multibody,
        video=values["video"],
    )


def robot_description(name: str | None) -> RobotDescription:
    """The description of ``name`` (the bundled robot's when None), without building models."""
    return load_description(name or "bundled")
