"""The commands: plan, walk, stand, plot.

Each builds the library's settings from its options (``cli.settings``), runs
the pipeline (``zmpwalk.pipeline``), and writes every result file into a staging
folder that is published only when the run has succeeded (``results.output``).
"""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import click
from rich.markup import escape

from zmpwalk.cli import settings as cli_settings
from zmpwalk.cli.console import report_plan, report_simulation, stage_progress
from zmpwalk.cli.options import GroupedCommand, Values, option, with_options
from zmpwalk.footsteps import standing as standing_plan
from zmpwalk.results.output import ResultSet, check_out_dir


@click.command(cls=GroupedCommand)
@with_options(
    *cli_settings.WALK, *cli_settings.ONLINE, *cli_settings.PATTERN, *cli_settings.CONTROLLER
)
@cli_settings.footsteps_option
@cli_settings.standing_option
@cli_settings.velocity_option
@cli_settings.commands_option
@cli_settings.duration_option
@cli_settings.controller_option
@cli_settings.robot_option(None)
@cli_settings.out_option("out/plan")
def plan(
    values: Values,
    footsteps: Path | None,
    standing: float,
    velocity: str | None,
    commands: Path | None,
    duration: float | None,
    controller: str,
    robot_name: str | None,
    out_dir: str,
) -> None:
    """Plan a walk: footsteps -> ZMP reference -> CoM (-> joints with --robot)."""
    from zmpwalk.pipeline import plan_run
    from zmpwalk.results.files import write_json
    from zmpwalk.results.summary import (
        PlanSummary,
        correction_summary,
        ik_summary,
        online_summary,
        pattern_summary,
        robot_summary,
    )

    robot = _load_robot(robot_name) if robot_name else None
    desc = robot.description if robot else cli_settings.robot_description(None)
    source = cli_settings.walk_source(
        values, footsteps, standing, velocity, commands, duration, desc
    )
    cli_settings.refuse_ignored(controller, source, footsteps)
    cfg = cli_settings.pattern_config(values, controller, desc)
    with ResultSet(out_dir) as results, stage_progress() as progress:
        planned = plan_run(source, cfg, robot, values["multibody_correction"], progress.stage)
        summary = PlanSummary(
            pattern=pattern_summary(planned.pattern),
            robot=robot_summary(robot) if robot else None,
            ik=ik_summary(planned.joints) if planned.joints is not None else None,
            multibody_zmp=correction_summary(planned.correction) if planned.correction else None,
            online=online_summary(planned.online) if planned.online else None,
        ).to_dict()
        progress.stage("writing results")
        _write_pattern_files(results, planned)
        write_json(results.path("summary.json"), summary)
        _draw(results)
        report_plan(summary)
        results.publish(progress.wrote)


def _load_robot(name: str) -> Any:
    from zmpwalk.robots import load_robot

    return load_robot(name)


def _write_pattern_files(results: ResultSet, planned: Any) -> None:
    from zmpwalk.results.joint_files import write_joints_csv
    from zmpwalk.results.pattern_files import write_trajectory_csv

    before = planned.correction.zmp_before if planned.correction else None
    write_trajectory_csv(results.path("trajectory.csv"), planned.pattern, before)
    if planned.online is not None:
        from zmpwalk.online.rollout import write_landings_csv

        write_landings_csv(results.path("footsteps.csv"), planned.online.landings)
    if planned.joints is not None:
        write_joints_csv(results.path("joints.csv"), planned.joints)


def _draw(results: ResultSet) -> None:
    from zmpwalk.results.plots import plot_run

    plot_run(results.staging)


@click.command(cls=GroupedCommand)
@with_options(
    *cli_settings.WALK,
    *cli_settings.ONLINE,
    *cli_settings.PATTERN,
    *cli_settings.CONTROLLER,
    *cli_settings.STABILIZER,
    *cli_settings.PHYSICS,
    *cli_settings.SENSORS,
    *cli_settings.PUSHES,
)
@cli_settings.footsteps_option
@cli_settings.standing_option
@cli_settings.velocity_option
@cli_settings.commands_option
@cli_settings.duration_option
@cli_settings.controller_option
@cli_settings.ft_noise_option
@cli_settings.dance_option
@cli_settings.robot_option("bundled")
@cli_settings.report_option
@cli_settings.video_format_option
@cli_settings.out_option("out/walk")
def walk(
    values: Values,
    footsteps: Path | None,
    standing: float,
    velocity: str | None,
    commands: Path | None,
    duration: float | None,
    controller: str,
    ft_noise: str | None,
    dance: bool,
    robot_name: str,
    report: bool,
    video_format: str,
    out_dir: str,
) -> None:
    """Plan, resolve and walk in MuJoCo with the stabilizer (trajectory, joints, sim.csv, summary, walk.png, video)."""
    check_out_dir(out_dir)
    robot = _load_robot(robot_name)
    desc = robot.description
    source = cli_settings.walk_source(
        values, footsteps, standing, velocity, commands, duration, desc
    )
    cli_settings.refuse_ignored(controller, source, footsteps)
    cfg = cli_settings.pattern_config(values, controller, desc)
    multibody = values["multibody_correction"]
    run_settings = cli_settings.run_settings(values, cfg, desc, dance, multibody, ft_noise)
    _simulate("walk", source, run_settings, robot, out_dir, report, video_format)


_STAND_PATTERN = tuple(o for o in cli_settings.PATTERN if o.name != "step_height")
_STAND_WIDTH = tuple(o for o in cli_settings.WALK if o.name == "step_width")


@click.command(cls=GroupedCommand)
@with_options(
    *_STAND_WIDTH, *_STAND_PATTERN, *cli_settings.STABILIZER, *cli_settings.PHYSICS,
    *cli_settings.SENSORS,
    *cli_settings.PUSHES,
)  # fmt: skip
@option(
    "--duration", group="walk", type=float, default=5.0, show_default=True,
    sets=("duration",), help="standing time [s] (> 0; the run adds the stand's closing 0.1 s "
    "double support)",
)  # fmt: skip
@cli_settings.ft_noise_option
@cli_settings.dance_option
@cli_settings.robot_option("bundled")
@cli_settings.report_option
@cli_settings.video_format_option
@cli_settings.out_option("out/stand")
def stand(
    values: Values,
    duration: float,
    ft_noise: str | None,
    dance: bool,
    robot_name: str,
    report: bool,
    video_format: str,
    out_dir: str,
) -> None:
    """Balance in place in MuJoCo; optional pushes (push recovery) and arm rhythm (--dance)."""
    from zmpwalk.exceptions import InvalidParameter

    check_out_dir(out_dir)
    if not (math.isfinite(duration) and duration > 0):
        raise InvalidParameter("duration", f"must be finite and > 0 [s], got {duration:g}")
    robot = _load_robot(robot_name)
    footstep_plan = standing_plan(values["step_width"] or robot.description.step_width, duration)
    cfg = cli_settings.pattern_config(values, "preview", robot.description)
    settings = cli_settings.run_settings(values, cfg, robot.description, dance, False, ft_noise)
    _simulate("stand", footstep_plan, settings, robot, out_dir, report, video_format)


def _simulate(
    command: str,
    footstep_plan: Any,
    settings: Any,
    robot: Any,
    out_dir: str,
    report: bool,
    video_format: str,
) -> None:
    """Run the closed loop, then write and publish every result file."""
    from zmpwalk.pipeline import simulate_run
    from zmpwalk.results.files import write_json
    from zmpwalk.results.joint_files import write_sim_joints_csv
    from zmpwalk.results.sim_files import write_live_landings_csv, write_sim_csv
    from zmpwalk.results.summary import run_summary

    with ResultSet(out_dir) as results, stage_progress() as progress:
        run = simulate_run(footstep_plan, settings, robot, progress.stage, progress.tick)
        summary = run_summary(run, robot, command)
        _write_pattern_files(results, run.planned)
        write_sim_csv(results.path("sim.csv"), run.log)
        write_sim_joints_csv(results.path("sim_joints.csv"), run.log, robot.joint_names)
        if run.recovery is not None:  # (a live run: the walker's landings, as set down)
            write_live_landings_csv(results.path("landings.csv"), run.recovery, run.log)
        video, note = _video(run, results, progress, video_format)
        data = summary.to_dict()
        data.update(video=video, video_note=note)
        write_json(results.path("summary.json"), data)
        progress.stage("figures")
        _draw(results)
        if report:
            from zmpwalk.results.report import write_report

            progress.stage("report")
            write_report(results.staging, name=results.out_dir.name)
        report_simulation(data)
        results.publish(progress.wrote)


def _video(
    run: Any, results: ResultSet, progress: Any, video_format: str
) -> tuple[str | None, str | None]:
    """Write the run's video; its final path and, when there is none, why."""
    if run.video_frames is None:
        why = run.video_problem or "video off"
        if why == "video off":
            return None, "no video (--no-video)"
        return None, f"no video: offscreen rendering unavailable ({why})"
    progress.stage("video")
    written = run.video_frames.write(results.path(f"walk.{video_format}"))
    if written is None:
        return None, "no video: no frames were recorded"
    return str(results.out_dir / Path(written).name), None


@click.command()
@click.argument("run_dir", type=click.Path(path_type=Path))
def plot(run_dir: Path) -> None:
    """Redraw the figures of a run folder from its CSVs and summary.json."""
    from zmpwalk.results.plots import plot_run

    _check_run_dir(run_dir)
    with _reading(run_dir):
        path = plot_run(run_dir)  # written beside as a temp file, then renamed
    click.echo(f"  wrote {path}")


@click.command()
@click.argument("run_dir", type=click.Path(path_type=Path))
def report(run_dir: Path) -> None:
    """Write RUN_DIR/report.html: one self-contained page (figures, 3D replay, video)."""
    from zmpwalk.results.report import write_report

    _check_run_dir(run_dir)
    with _reading(run_dir):
        path = write_report(run_dir)
    click.echo(f"  wrote {path}")


def _host(ctx: click.Context, param: click.Parameter, value: str) -> str:
    """The address to serve on, refused unless it resolves to an address of this machine
    that a server answers at: a socket binds to it, listens, and takes a connection
    (multicast and broadcast addresses bind but serve nobody; the wildcards 0.0.0.0 and
    :: are reached on the loopback); else the server hangs or serves nobody."""
    import socket

    try:
        found = socket.getaddrinfo(value, None, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError):
        raise click.BadParameter(f"{value!r} does not resolve to an address") from None
    reason = ""
    for family, kind, _, _, address in found:
        try:
            _serves(family, kind, address)
            return value
        except OSError as err:
            reason = err.strerror or str(err) or type(err).__name__
    raise click.BadParameter(f"{value!r} is not an address of this machine ({reason})")


def _serves(family: int, kind: int, address: tuple[Any, ...]) -> None:
    """Bind, listen and connect at ``address`` (any port); raise OSError if one fails."""
    import ipaddress
    import socket

    ip = ipaddress.ip_address(str(address[0]).split("%")[0])
    if ip.is_multicast:
        raise OSError("a multicast address")
    with socket.socket(family, kind) as server:
        server.bind((address[0], 0, *address[2:]))
        server.listen(1)
        port = server.getsockname()[1]
        target = (
            ("::1" if family == socket.AF_INET6 else "127.0.0.1")
            if ip.is_unspecified
            else address[0]
        )
        with socket.socket(family, kind) as client:
            client.settimeout(1.0)
            client.connect((target, port, *address[2:]))


def check_port(host: str, port: int) -> None:
    """Refuse a given ``port`` that a server cannot bind at any address ``host`` resolves
    to (viser would serve on the next free one instead, away from the address the user
    forwards)."""
    import errno
    import socket

    if not port:
        return
    reasons = []
    for family, kind, _, _, address in socket.getaddrinfo(host, port, type=socket.SOCK_STREAM):
        with socket.socket(family, kind) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as a server binds
            try:
                probe.bind(address)
                return
            except OSError as err:
                reasons.append(err)
    taken = any(err.errno == errno.EADDRINUSE for err in reasons)
    why = "is taken" if taken else "cannot be bound"
    detail = "; ".join(sorted({r.strerror or str(r) for r in reasons}))
    raise click.BadParameter(
        f"{port} {why} on {host} ({detail}); give another, or 0 for a free one",
        param_hint="'--port'",
    )


def server_options(command: Any) -> Any:
    """--port and --host of the servers (view, drive); 127.0.0.1 by default."""
    command = option(
        "--host", group="output", default="127.0.0.1", show_default=True, callback=_host,
        help="address to serve on (127.0.0.1: this machine only)",
    )(command)  # fmt: skip
    return option(
        "--port", group="output", type=click.IntRange(0, 65535), default=0, show_default=True,
        help="port (0: a free one)",
    )(command)  # fmt: skip


@click.command(cls=GroupedCommand)
@click.argument("run_dir", type=click.Path(path_type=Path))
@server_options
@option("--no-browser", group="output", is_flag=True, help="do not open a browser (servers)")
def view(run_dir: Path, port: int, host: str, no_browser: bool) -> None:
    """Replay the run in RUN_DIR (a folder walk, stand or plan wrote) in a browser 3D
    viewer (viser); prints its URL, serves until Ctrl-C."""
    check_port(host, port)
    _check_run_dir(run_dir, needs_sim=False)
    try:
        from zmpwalk.viewer.replay import serve_replay
    except ImportError as err:
        from zmpwalk.exceptions import ZmpwalkError

        raise ZmpwalkError(
            f"view: needs the viewer extra ({err.name} is missing): pip install 'zmpwalk[viewer]'"
        ) from None
    with _reading(run_dir):
        viewer = serve_replay(run_dir, port=port, host=host, open_browser=not no_browser)
    click.echo(f"viewer at {viewer.url} (Ctrl-C to stop)")
    viewer.wait()


def _check_run_dir(run_dir: Path, needs_sim: bool = True) -> None:
    """Refuse a folder that is not one run's results (a sweep's, a damaged one) in one line;
    ``needs_sim``: a simulated run's sim.csv too (the figures draw it; a replay can go
    without)."""
    import json

    from zmpwalk.exceptions import InvalidParameter

    if not run_dir.is_dir():
        raise InvalidParameter("RUN_DIR", f"{run_dir} is not a folder")
    if (run_dir / "sweep.json").is_file():
        raise InvalidParameter(
            "RUN_DIR", f"{run_dir} is a sweep's folder (results.csv): give one run's --out folder"
        )
    for name in ("summary.json", "trajectory.csv"):
        if not (run_dir / name).is_file():
            raise InvalidParameter("RUN_DIR", f"{run_dir} holds no {name} of a zmpwalk run")
    try:
        summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    except (ValueError, OSError) as err:
        raise InvalidParameter(
            "RUN_DIR", f"{run_dir}/summary.json is not readable JSON ({err})"
        ) from None
    if not isinstance(summary, dict):
        raise InvalidParameter("RUN_DIR", f"{run_dir}/summary.json does not hold a run's summary")
    missing = _summary_gap(summary)
    if missing:
        raise InvalidParameter(
            "RUN_DIR", f"{run_dir}/summary.json: no {missing!r} entry (not a whole zmpwalk summary)"
        )
    if needs_sim and "simulation" in summary and not (run_dir / "sim.csv").is_file():
        raise InvalidParameter(
            "RUN_DIR",
            f"{run_dir} holds no sim.csv, the log of the simulation its summary.json records",
        )


def _summary_gap(summary: dict[str, Any]) -> str:
    """The first entry every run's summary.json holds that ``summary`` lacks ('' if none):
    the command, the pattern's inputs (a plan's at the top, a walk's or stand's under
    'pattern') and a simulated run's 'simulation'."""
    command = summary.get("command", "plan" if "inputs" in summary else None)
    if command is None:  # (a plan's summary could lack its command: read as a plan's)
        return "command"
    if command == "plan":
        return "" if "inputs" in summary else "inputs"
    for key in ("pattern", "simulation"):
        if not isinstance(summary.get(key), dict):
            return key
    return "" if "inputs" in summary["pattern"] else "pattern.inputs"


@contextlib.contextmanager
def _reading(run_dir: Path) -> Iterator[None]:
    """A summary.json without an entry the figures read is a damaged run folder: one line
    (a CSV's missing column or bad cell is a ResultFileError of its own); what the
    library warns of while reading (a robot it cannot load) is a note line."""
    from zmpwalk.exceptions import ResultFileError, ZmpwalkWarning

    caught: list[warnings.WarningMessage] = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ZmpwalkWarning)  # (others: as filtered)
            yield
    except KeyError as err:
        raise ResultFileError(
            f"{run_dir}/summary.json: no {err} entry (not a whole zmpwalk summary)"
        ) from None
    finally:
        for w in caught:
            if issubclass(w.category, ZmpwalkWarning):
                click.echo(f"  note: {w.message}", err=True)
            else:  # someone else's: passed on as it came
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


@click.group()
def robot() -> None:
    """Describe a robot for zmpwalk: write a description from a URDF, check one."""


@robot.command("init")
@click.argument("urdf", type=click.Path(path_type=Path))
@click.option(
    "--out",
    "out",
    type=click.Path(path_type=Path),
    default=None,
    help="description YAML to write (default: print it)",
)
@click.option(
    "--package-dir",
    "package_dirs",
    multiple=True,
    type=click.Path(path_type=Path, exists=True, file_okay=False),
    help="a folder holding ROS packages, for package:// paths (repeat for several)",
)
def robot_init(urdf: Path, out: Path | None, package_dirs: tuple[Path, ...]) -> None:
    """Write a commented description of URDF that walks as it is (or says what it needs)."""
    from zmpwalk.cli.console import err_console
    from zmpwalk.robots.init import init_description, write_description

    if out is None:
        result = init_description(urdf, package_dirs)
        click.echo(result.text, nl=False)
    else:
        result = write_description(urdf, out, package_dirs)
        click.echo(f"  wrote {out}")
    for note in result.notes:
        err_console.print(f"note: {escape(note)}")


@robot.command("check")
@click.argument("description", type=str)
@click.option("--full", is_flag=True, help="list every frame and joint")
def robot_check(description: str, full: bool) -> None:
    """Print a robot's mass, size, frames by kind, joint limits and warnings."""
    from zmpwalk.robots.check import check_robot

    click.echo(check_robot(description, full=full).text)


_DRIVE_OPTIONS = tuple(o for o in cli_settings.STABILIZER if o.name != "video")


@click.command(cls=GroupedCommand)
@with_options(*_DRIVE_OPTIONS, *cli_settings.PHYSICS, *cli_settings.SENSORS)
@cli_settings.ft_noise_option
@cli_settings.robot_option("bundled")
@option(
    "--viewer", "viewer", group="output", type=click.Choice(["browser", "mujoco"]),
    default="browser", show_default=True,
    help="browser: the viser viewer with controls; mujoco: MuJoCo's passive viewer (a desktop)",
)  # fmt: skip
@server_options
@option("--no-browser", group="output", is_flag=True, help="do not open a browser (servers)")
def drive(
    values: Values,
    ft_noise: str | None,
    robot_name: str,
    viewer: str,
    port: int,
    host: str,
    no_browser: bool,
) -> None:
    """Walk the robot live in real time: set the velocity, push it, reset it after a fall."""
    if viewer == "browser":
        check_port(host, port)
    robot = _load_robot(robot_name)
    desc = robot.description
    values.setdefault("video", False)
    for key in ("push_time", "push_impulse", "push_direction"):
        values.setdefault(key, ())
    values.setdefault("push_duration", 0.1)
    values.setdefault("multibody_correction", False)
    cfg = cli_settings.pattern_config(values, "preview", desc)
    settings = cli_settings.run_settings(values, cfg, desc, None, False, ft_noise)
    try:
        from zmpwalk.viewer.live import Drive, LiveRun, desktop_problem, drive_in_mujoco
    except ImportError as err:
        from zmpwalk.exceptions import ZmpwalkError

        raise ZmpwalkError(
            f"drive: needs the viewer extra ({err.name} is missing): pip install 'zmpwalk[viewer]'"
        ) from None
    if viewer == "mujoco":
        problem = desktop_problem()
        if problem is not None:
            from zmpwalk.exceptions import InvalidParameter

            raise InvalidParameter(
                "--viewer", f"mujoco needs a desktop: {problem}; --viewer browser serves the "
                "drive to a browser instead"
            )  # fmt: skip
        drive_in_mujoco(LiveRun(robot, settings))
        return
    live = Drive(robot, settings, port=port, host=host)
    click.echo(f"drive at {live.url} (Ctrl-C to stop)")
    if not no_browser:
        import webbrowser

        webbrowser.open(live.url)
    try:
        live.run()
    finally:
        live.close()


for _param in drive.params:  # accepted and refused (drive moves no arms), not advertised
    if isinstance(_param, click.Option) and (_param.name or "").startswith("dance_"):
        _param.hidden = True
