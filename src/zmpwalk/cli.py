"""Command-line interface: ``zmpwalk plan`` (and, with a robot, the later stages).

Every user error is reported as one line ``error: <field>: <what broke>`` on
stderr with exit code 2 and no traceback; no result file is written.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import click
import numpy as np
from rich.console import Console

from zmpwalk.exceptions import InvalidParameter, ZmpwalkError, check_finite, check_positive
from zmpwalk.footsteps import StepTiming, arc, load_plan, sideways, straight, turn_in_place
from zmpwalk.footsteps.footstep import FootstepPlan
from zmpwalk.pattern import CONTROLLERS, PatternConfig, WalkingPattern, generate_pattern
from zmpwalk.robots.model import RobotModel
from zmpwalk.tracking.mpc import MpcConfig

err_console = Console(stderr=True, highlight=False, soft_wrap=True)
out_console = Console(highlight=False, soft_wrap=True)


@dataclass(frozen=True)
class WalkOptions:
    """Walk and tracker options shared by the commands (CLI names in the help)."""

    steps: int = 10
    step_length: float = 0.2
    step_width: float = 0.2
    turn: float = 0.0
    sideways: bool = False
    single_support: float = 0.7
    double_support: float = 0.1
    standing: float = 1.0
    com_height: float | None = None
    dt: float = 0.005
    step_height: float = 0.05
    footsteps: Path | None = None
    controller: str = "preview"
    preview_time: float = 1.6
    np: int = 320
    nc: int = 320
    nl: int = 320
    rw: float = 1e-3
    terminal_cost: bool = False
    multibody_correction: bool = False

    def validate_numbers(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                raise InvalidParameter(
                    f.name.replace("_", "-"), f"must be a finite number, got {v!r}"
                )

    def plan(self) -> FootstepPlan:
        """The footstep plan: from --footsteps, else from the walk options."""
        self.validate_numbers()
        if self.footsteps is not None:
            return load_plan(self.footsteps)
        if self.steps < 1:
            raise InvalidParameter("steps", f"must be >= 1, got {self.steps}")
        timing = StepTiming(
            single_support=check_positive("single-support", self.single_support),
            double_support=check_positive("double-support", self.double_support),
            initial_standing=self.standing,
            final_standing=self.standing,
        )
        if self.standing < 0:
            raise InvalidParameter("standing", f"must be >= 0, got {self.standing:g}")
        length = check_finite("step-length", self.step_length)
        width = check_positive("step-width", self.step_width)
        if self.sideways:
            return sideways(self.steps, length, width, timing)
        if self.turn != 0.0 and length == 0.0:
            return turn_in_place(self.steps, width, self.turn, timing)
        if self.turn != 0.0:
            return arc(self.steps, length, width, self.turn, timing)
        return straight(self.steps, length, width, timing)

    def pattern_config(self, default_com_height: float = 0.8, **overrides: Any) -> PatternConfig:
        """The pattern settings; ``overrides`` replace fields of :class:`PatternConfig`."""
        self.validate_numbers()
        com_height = default_com_height if self.com_height is None else self.com_height
        check_positive("com-height", com_height)
        check_positive("dt", self.dt)
        check_positive("preview-time", self.preview_time)
        if self.step_height < 0:
            raise InvalidParameter("step-height", f"must be >= 0, got {self.step_height:g}")
        if self.controller not in CONTROLLERS:
            raise InvalidParameter(
                "controller",
                f"unknown controller {self.controller!r}; choose one of {list(CONTROLLERS)}",
            )
        mpc = MpcConfig(
            Np=self.np, Nc=self.nc, Nl=self.nl, r_w=self.rw, terminal_cost=self.terminal_cost
        )
        if self.controller == "mpc":
            mpc.validate()
        kwargs: dict[str, Any] = dict(
            com_height=com_height,
            dt=self.dt,
            controller=self.controller,
            preview_time=self.preview_time,
            mpc=mpc,
            step_height=self.step_height,
        )
        kwargs.update(overrides)
        return PatternConfig(**kwargs)


_WALK_OPTIONS = [
    click.option("--steps", type=int, default=10, show_default=True, help="number of steps (a closing step is added)"),
    click.option("--step-length", type=float, default=0.2, show_default=True, help="step length [m]; < 0 walks backward; with --sideways, the lateral shift per stride"),
    click.option("--step-width", type=float, default=0.2, show_default=True, help="lateral distance between the sole centres [m]"),
    click.option("--turn", type=float, default=0.0, show_default=True, help="heading change per step [rad]; with --step-length 0, turn in place"),
    click.option("--sideways", is_flag=True, help="walk sideways (left if --step-length > 0)"),
    click.option("--single-support", type=float, default=0.7, show_default=True, help="single-support duration [s]"),
    click.option("--double-support", type=float, default=0.1, show_default=True, help="double-support duration [s]"),
    click.option("--standing", type=float, default=1.0, show_default=True, help="standing time at start and end [s]"),
    click.option("--com-height", type=float, default=None, help="CoM height z_c [m]; default: the robot's, or 0.8"),
    click.option("--dt", type=float, default=0.005, show_default=True, help="sample period [s]"),
    click.option("--step-height", type=float, default=0.05, show_default=True, help="swing-foot apex height [m]"),
    click.option("--footsteps", type=click.Path(path_type=Path), default=None, help="footstep plan file (YAML/JSON); replaces the walk options"),
    click.option("--controller", type=str, default="preview", show_default=True, help="ZMP tracker: preview | mpc"),
    click.option("--preview-time", type=float, default=1.6, show_default=True, help="preview window of the preview controller [s]"),
    click.option("--np", "np", type=int, default=320, show_default=True, help="MPC prediction horizon Np [samples]"),
    click.option("--nc", type=int, default=320, show_default=True, help="MPC control horizon Nc [samples]"),
    click.option("--nl", type=int, default=320, show_default=True, help="MPC preview horizon Nl [samples]"),
    click.option("--rw", type=float, default=1e-3, show_default=True, help="MPC weight r_w on the jerk increments"),
    click.option("--terminal-cost/--no-terminal-cost", default=False, show_default=True, help="MPC: add the DARE cost-to-go at the horizon end"),
    click.option("--multibody-correction", is_flag=True, help="second preview stage on the multibody ZMP error (needs a robot)"),
]  # fmt: skip
_WALK_NAMES = {f.name for f in fields(WalkOptions)}


def walk_options(command: Callable[..., Any]) -> Callable[..., Any]:
    """Add the walk options to a command; it receives them as ``walk: WalkOptions``."""

    @functools.wraps(command)
    def wrapper(**kwargs: Any) -> Any:
        walk = WalkOptions(**{k: kwargs.pop(k) for k in list(kwargs) if k in _WALK_NAMES})
        return command(walk=walk, **kwargs)

    for option in reversed(_WALK_OPTIONS):
        wrapper = option(wrapper)
    return wrapper


def user_errors(command: Callable[..., Any]) -> Callable[..., Any]:
    """Turn zmpwalk errors into a one-line message and exit code 2."""

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return command(*args, **kwargs)
        except ZmpwalkError as err:
            err_console.print(f"[bold red]error:[/] {err}")
            raise SystemExit(2) from None

    return wrapper


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="zmpwalk")
def app() -> None:
    """zmpwalk: ZMP walking patterns, kinematic resolution and balance for humanoids."""


def load_robot_or_fail(robot: str | None) -> RobotModel | None:
    if robot is None:
        return None
    from zmpwalk.robots import load_robot

    return load_robot(robot)


def run_plan(
    walk: WalkOptions, out_dir: Path, robot_name: str | None = None
) -> tuple[WalkingPattern, list[Path]]:
    """Plan a walk and write its files to ``out_dir``.

    Everything is computed before the first file is written, so a failure leaves
    no result behind.
    """
    from zmpwalk.results.pattern_files import write_pattern_summary, write_trajectory_csv
    from zmpwalk.results.plots import plot_pattern

    robot = load_robot_or_fail(robot_name)
    overrides: dict[str, Any] = {}
    if robot is not None:
        soles = robot.description.soles
        overrides["sole"] = soles["left"].shape
    default_height = robot.description.com_height if robot is not None else 0.8
    pattern = generate_pattern(walk.plan(), walk.pattern_config(default_height, **overrides))
    extra: dict[str, Any] = {}
    trajectory = None
    overlays: dict[str, np.ndarray] = {}
    if walk.multibody_correction and robot is None:
        raise InvalidParameter(
            "multibody-correction", "needs a robot: add --robot bundled (or a description)"
        )
    if robot is not None:
        from zmpwalk.results.joint_files import ik_summary, robot_summary

        pattern, trajectory, mb = resolve_with_correction(pattern, robot, walk.multibody_correction)
        extra = {"robot": robot_summary(robot), "ik": ik_summary(trajectory)}
        if mb is not None:
            extra["multibody_zmp"] = mb
            overlays = {
                "multibody ZMP, uncorrected": np.array(mb.pop("_before")),
                "multibody ZMP, corrected": np.array(mb.pop("_after")),
            }
    paths = [out_dir / "trajectory.csv", out_dir / "summary.json", out_dir / "plan.png"]
    write_trajectory_csv(paths[0], pattern)
    if trajectory is not None:
        from zmpwalk.results.joint_files import write_joints_csv

        paths.append(out_dir / "joints.csv")
        write_joints_csv(paths[-1], trajectory)
    write_pattern_summary(paths[1], pattern, extra)
    plot_pattern(paths[2], pattern, extra_zmp=overlays)
    return pattern, paths


def resolve_with_correction(
    pattern: WalkingPattern, robot: RobotModel, correct: bool
) -> tuple[WalkingPattern, Any, dict[str, Any] | None]:
    """Joints of ``pattern`` on ``robot``, after the multibody ZMP correction if asked."""
    from zmpwalk.kinematics.joint_trajectory import resolve_pattern

    if not correct:
        return pattern, resolve_pattern(pattern, robot), None
    from zmpwalk.dynamics.correction import correct_multibody_zmp

    c = correct_multibody_zmp(pattern, robot)
    block = {
        "passes": len(c.history) - 1,
        "before": {"rms": c.before.rms, "max": c.before.max},
        "after": {"rms": c.after.rms, "max": c.after.max},
        "per_pass_rms": [h.rms for h in c.history],
        "unit": "m",
        "of": "multibody ZMP of the resolved joints against the ZMP reference",
        "_before": c.zmp_before,
        "_after": c.zmp_after,
    }
    return c.pattern, c.trajectory, block


def out_option(default: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """The ``--out`` folder option of a command."""
    return click.option(
        "--out",
        "out_dir",
        type=click.Path(path_type=Path),
        default=Path(default),
        show_default=True,
        help="output folder",
    )


_ROBOT_OPTION = click.option(
    "--robot",
    "robot_name",
    type=str,
    default=None,
    help="'bundled', 'talos' (needs zmpwalk[robots]) or a robot description YAML",
)


@app.command()
@walk_options
@_ROBOT_OPTION
@out_option("out/plan")
@user_errors
def plan(walk: WalkOptions, out_dir: Path, robot_name: str | None) -> None:
    """Plan a walk: footsteps -> ZMP reference -> CoM (-> joints with --robot)."""
    pattern, paths = run_plan(walk, out_dir, robot_name)
    err = pattern.zmp_error()
    out_console.print(
        f"planned {pattern.plan.n_steps} steps over {pattern.t[-1]:.2f} s with the "
        f"{pattern.config.controller} controller: ZMP tracking error max {err.max() * 1e3:.2f} mm, "
        f"spectral radius {pattern.spectral_radius:.6f}"
    )
    for p in paths:
        out_console.print(f"  wrote {p}")


_SIM_OPTIONS = [
    click.option("--robot", "robot_name", type=str, default="bundled", show_default=True, help="'bundled', 'talos' (needs zmpwalk[robots]) or a robot description YAML"),
    click.option("--no-stabilizer", is_flag=True, help="play the pattern back without the CoM/ZMP stabilizer"),
    click.option("--k-c", "k_c", type=float, default=None, help="stabilizer CoM gain k_c [1/s] (> omega_n); default 5"),
    click.option("--k-p", "k_p", type=float, default=None, help="stabilizer ZMP gain k_p [1/s] (0 < k_p < omega_n); default 1"),
    click.option("--foot-damping", type=float, default=1200.0, show_default=True, help="damping D [N m s/rad] of the stance ankle's CoP loop in single support, with the stabilizer (0: off)"),
    click.option("--push-time", type=float, multiple=True, help="time of a push [s] (repeat for several)"),
    click.option("--push-impulse", type=float, multiple=True, help="impulse of the push [N s]"),
    click.option("--push-direction", type=str, multiple=True, help="direction of the push: x, -x, y or -y (world)"),
    click.option("--push-duration", type=float, default=0.1, show_default=True, help="duration of each push [s]"),
    click.option("--dance", is_flag=True, help="move the arms to a rhythm while balancing (hand tasks embedded in the CoM Jacobian)"),
    click.option("--dance-amplitude", type=float, default=0.08, show_default=True, help="hand motion amplitude [m]"),
    click.option("--dance-frequency", type=float, default=0.5, show_default=True, help="hand motion frequency [Hz]"),
    click.option("--video/--no-video", default=True, show_default=True, help="write walk.gif (needs offscreen OpenGL: MUJOCO_GL=egl or osmesa)"),
]  # fmt: skip


@dataclass(frozen=True)
class SimOptions:
    """Options of the simulation commands."""

    robot_name: str
    no_stabilizer: bool
    k_c: float | None
    k_p: float | None
    foot_damping: float
    push_time: tuple[float, ...]
    push_impulse: tuple[float, ...]
    push_direction: tuple[str, ...]
    push_duration: float
    dance: bool
    dance_amplitude: float
    dance_frequency: float
    video: bool

    def pushes(self) -> tuple[Any, ...]:
        from zmpwalk.simulation.closed_loop import Push

        n = max(len(self.push_time), len(self.push_impulse), len(self.push_direction))
        if n == 0:
            return ()
        if len(self.push_impulse) != n:
            raise InvalidParameter(
                "push-impulse", f"give one per push: {n} pushes, {len(self.push_impulse)} impulses"
            )
        if len(self.push_direction) != n:
            raise InvalidParameter(
                "push-direction",
                f"give one per push (x, -x, y or -y): {n} pushes, {len(self.push_direction)} directions",
            )
        times = self.push_time or (1.0,) * n
        if len(times) != n:
            raise InvalidParameter(
                "push-time", f"give one per push: {n} pushes, {len(times)} times"
            )
        pushes = tuple(
            Push(time=t, impulse=j, direction=d, duration=self.push_duration)
            for t, j, d in zip(times, self.push_impulse, self.push_direction, strict=True)
        )
        for p in pushes:
            p.validate()
        return pushes

    def controller_config(self) -> Any:
        from zmpwalk.balance.controller import ArmMotion, ControllerConfig
        from zmpwalk.balance.foot_damping import FootDampingGains
        from zmpwalk.balance.stabilizer import StabilizerGains

        base = StabilizerGains()
        gains = StabilizerGains(
            k_c=base.k_c if self.k_c is None else self.k_c,
            k_p=base.k_p if self.k_p is None else self.k_p,
        )
        arms = None
        if self.dance:
            check_positive("dance-frequency", self.dance_frequency)
            if not math.isfinite(self.dance_amplitude) or not 0 <= self.dance_amplitude <= 0.2:
                raise InvalidParameter(
                    "dance-amplitude", f"must be in [0, 0.2] m, got {self.dance_amplitude!r}"
                )
            arms = ArmMotion(self.dance_amplitude, self.dance_frequency)
        foot = FootDampingGains(damping=self.foot_damping)
        foot.check()
        return ControllerConfig(
            stabilizer=not self.no_stabilizer, gains=gains, foot_damping=foot, arm_motion=arms
        )


def sim_options(command: Callable[..., Any]) -> Callable[..., Any]:
    names = {f.name for f in fields(SimOptions)}

    @functools.wraps(command)
    def wrapper(**kwargs: Any) -> Any:
        sim = SimOptions(**{k: kwargs.pop(k) for k in list(kwargs) if k in names})
        return command(sim=sim, **kwargs)

    for option in reversed(_SIM_OPTIONS):
        wrapper = option(wrapper)
    return wrapper


def standing_plan(width: float, duration: float) -> FootstepPlan:
    """Feet side by side ``width`` apart for ``duration`` [s]."""
    if not math.isfinite(duration) or duration <= 0:
        raise InvalidParameter("duration", f"must be > 0 s, got {duration!r}")
    feet = straight(1, 0.0, check_positive("step-width", width)).footsteps[:2]
    return FootstepPlan(feet, StepTiming(0.7, 0.1, duration, 0.0))


def run_simulation(
    walk: WalkOptions, sim: SimOptions, out_dir: Path, plan: FootstepPlan | None = None
) -> tuple[dict[str, Any], list[Path]]:
    """Plan, resolve and simulate; write every result file to ``out_dir``."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from zmpwalk.results.files import write_json
    from zmpwalk.results.joint_files import ik_summary, robot_summary, write_joints_csv
    from zmpwalk.results.pattern_files import pattern_summary, write_trajectory_csv
    from zmpwalk.results.plots import plot_walk
    from zmpwalk.results.sim_files import simulation_summary, write_sim_csv
    from zmpwalk.simulation.closed_loop import simulate
    from zmpwalk.simulation.mujoco_model import SimulationConfig, build_mujoco
    from zmpwalk.simulation.video import make_recorder

    pushes = sim.pushes()
    controller = sim.controller_config()
    robot = load_robot_or_fail(sim.robot_name)
    assert robot is not None
    soles = robot.description.soles
    cfg = walk.pattern_config(robot.description.com_height, sole=soles["left"].shape)
    controller.gains.check(cfg.com_height, cfg.gravity)
    pattern = generate_pattern(plan or walk.plan(), cfg)
    pattern, trajectory, mb = resolve_with_correction(pattern, robot, walk.multibody_correction)
    if mb is not None:
        del mb["_before"], mb["_after"]
    sim_cfg = SimulationConfig()
    mj = build_mujoco(robot, sim_cfg)
    recorder, why = make_recorder(mj.model, mj.base_body) if sim.video else (None, "--no-video")
    with Progress(
        TextColumn("simulating"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"), TimeRemainingColumn(),
        console=err_console, transient=True,
    ) as progress:  # fmt: skip
        task = progress.add_task("sim", total=pattern.t.shape[0])
        log = simulate(
            pattern, robot, controller, sim_cfg, pushes, mj=mj,
            on_tick=lambda k, n: progress.update(task, completed=k + 1) if k % 20 == 0 else None,
            frame_callback=recorder,
        )  # fmt: skip
    summary: dict[str, Any] = {
        "command": "walk" if plan is None else "stand",
        "simulation": simulation_summary(log, pattern),
        "robot": robot_summary(robot),
        "ik": ik_summary(trajectory),
        "stabilizer": {
            "enabled": controller.stabilizer,
            "k_c": controller.gains.k_c,
            "k_p": controller.gains.k_p,
            "omega_n": math.sqrt(cfg.gravity / cfg.com_height),
            "zmp_filter_time_constant": controller.zmp_filter,
            "foot_damping": {
                "enabled": controller.stabilizer and controller.foot_damping.enabled,
                "damping": controller.foot_damping.damping,
                "leak_time": controller.foot_damping.leak_time,
                "unit": "N m s/rad, s",
            },
        },
        "physics": {
            "timestep": sim_cfg.timestep,
            "controller_period": pattern.dt,
            "servo_kp": sim_cfg.kp,
            "servo_kd": sim_cfg.kd,
            "armature": sim_cfg.armature,
            "integrator": "implicitfast",
        },
        "dance": {"amplitude": sim.dance_amplitude, "frequency": sim.dance_frequency}
        if sim.dance
        else None,
        "pattern": pattern_summary(pattern),
        "multibody_zmp": mb,
    }
    paths = [
        out_dir / n for n in ("trajectory.csv", "joints.csv", "sim.csv", "summary.json", "walk.png")
    ]
    write_trajectory_csv(paths[0], pattern)
    write_joints_csv(paths[1], trajectory)
    write_sim_csv(paths[2], log)
    state = f"FELL at {log.fall_time:.2f} s" if log.fell else "did not fall"
    title = f"{summary['command']}: {'stabilizer on' if controller.stabilizer else 'no stabilizer'}, {state}"
    plot_walk(paths[4], log, pattern, title)
    video = None
    if recorder is not None:
        video = recorder.write(out_dir / "walk.gif")
        if video:
            paths.append(video)
    summary["video"] = str(video) if video else None
    if video:
        summary["video_note"] = None
    elif not sim.video:
        summary["video_note"] = "no video (--no-video)"
    else:
        summary["video_note"] = f"no video: offscreen rendering unavailable ({why})"
    write_json(paths[3], summary)
    return summary, paths


def _report_simulation(summary: dict[str, Any], paths: list[Path]) -> None:
    s = summary["simulation"]
    state = f"FELL at {s['fall_time']:.2f} s" if s["fell"] else "did not fall"
    out_console.print(
        f"{summary['command']}: {state}; walked {s['distance_walked']:.3f} of {s['planned_distance']:.3f} m; "
        f"ZMP error RMS {s['zmp_error']['rms'] * 1e3:.1f} mm ({s['zmp_error']['rms_below_3hz'] * 1e3:.1f} mm "
        f"below 3 Hz), max {s['zmp_error']['max'] * 1e3:.1f} mm; "
        f"ZMP inside the support polygon {100 * (s['zmp_inside_support_share'] or 0):.1f}% of the time; "
        f"{s['real_time_factor']:.1f}x real time"
    )
    for push in s["pushes"]:
        if summary["command"] == "walk":
            settle = "(settling is measured standing)"
        elif push["settle_time"] is None:
            settle = "did not settle within 2 s"
        else:
            settle = f"settled in {push['settle_time']:.2f} s"
        out_console.print(
            f"  push {push['impulse']:g} N s along {push['direction']} at {push['time']:g} s: peak ZMP excursion "
            f"{push['peak_zmp_excursion'] * 1e3:.0f} mm, max foot tilt {math.degrees(push['max_foot_tilt']):.1f} deg, {settle}"
        )
    if summary.get("video_note"):
        out_console.print(f"  {summary['video_note']}")
    for p in paths:
        out_console.print(f"  wrote {p}")


@app.command()
@walk_options
@sim_options
@out_option("out/walk")
@user_errors
def walk(walk: WalkOptions, sim: SimOptions, out_dir: Path) -> None:
    """Plan, resolve and walk in MuJoCo with the stabilizer (trajectory, joints, sim.csv, summary, walk.png, walk.gif)."""
    summary, paths = run_simulation(walk, sim, out_dir)
    _report_simulation(summary, paths)


@app.command()
@click.option("--duration", type=float, default=5.0, show_default=True, help="standing time [s]")
@click.option(
    "--step-width",
    type=float,
    default=0.2,
    show_default=True,
    help="distance between the sole centres [m]",
)
@click.option(
    "--com-height", type=float, default=None, help="CoM height z_c [m]; default: the robot's"
)
@click.option("--dt", type=float, default=0.005, show_default=True, help="controller period [s]")
@sim_options
@out_option("out/stand")
@user_errors
def stand(
    duration: float,
    step_width: float,
    com_height: float | None,
    dt: float,
    sim: SimOptions,
    out_dir: Path,
) -> None:
    """Balance in place in MuJoCo; optional pushes (push recovery) and arm rhythm (--dance)."""
    walk = WalkOptions(com_height=com_height, dt=dt, step_width=step_width)
    summary, paths = run_simulation(walk, sim, out_dir, plan=standing_plan(step_width, duration))
    _report_simulation(summary, paths)


def main() -> None:
    """Entry point of the ``zmpwalk`` command."""
    # MuJoCo picks its OpenGL backend when first imported: offscreen EGL unless set.
    os.environ.setdefault("MUJOCO_GL", "egl")
    app(prog_name="zmpwalk")
