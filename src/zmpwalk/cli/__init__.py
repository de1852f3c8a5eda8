"""The ``zmpwalk`` command line: options derived from the library's configs.

Every user error is one line ``error: <option>: <what broke>`` on stderr with
exit code 2, no traceback, and no result file (results are published together
only when a run succeeds).
"""

from __future__ import annotations

import functools
import os
import re
import signal
from collections.abc import Callable
from typing import Any

import click
from rich.markup import escape

from zmpwalk.cli import commands
from zmpwalk.cli.console import err_console
from zmpwalk.cli.options import COMMAND_LINE, flag_named, flag_of, given
from zmpwalk.exceptions import (
    InvalidFootstepPlan,
    InvalidParameter,
    KinematicsError,
    PlanFileError,
    RobotDescriptionError,
    UnstableDesign,
    ZmpwalkError,
)
from zmpwalk.footsteps import StepTiming
from zmpwalk.memory import MemoryLimit
from zmpwalk.online.errors import CommandFileError
from zmpwalk.sweep.command import sweep as sweep_command

__all__ = ["app", "main"]


def message_of(err: ZmpwalkError) -> str:
    """The one-line message of a library error, naming the option that set the field
    (the plan's timing breaking a limit with ``--footsteps``: that file's field)."""
    ctx = click.get_current_context(silent=True)
    text = str(err)
    by_flag = ctx is not None and "robot_name" in ctx.params  # (--robot; a spec's key stays)
    if isinstance(err, RobotDescriptionError) and by_flag:  # (a description's own key follows)
        return "--robot: " + text.removeprefix("robot: ")
    if isinstance(err, UnstableDesign) and ctx is not None:  # the settings it names: flags
        for name in err.fields:
            flag = flag_named(name, err.owner)
            text = re.sub(rf"\b{re.escape(name)}\b", flag, text) if flag else text
        return text
    if isinstance(err, KinematicsError) and ctx is not None:
        return _steps_advice(text, ctx.info_name)
    if isinstance(err, PlanFileError):  # the file an option gave: that option first
        dest = "commands" if isinstance(err, CommandFileError) else "footsteps"
        if given(dest):
            return f"{COMMAND_LINE.write(dest)}: {text.removeprefix('footsteps file: ')}"
    if not isinstance(err, InvalidParameter) or getattr(err, "spec_key", False):
        return text  # (a sweep spec's key: spec_key, not a flag of the same name)
    if isinstance(err, MemoryLimit) and err.field == "run":  # the options that size the run
        sized = [COMMAND_LINE.write(d) for d in RUN_SIZE if given(d)]
        return f"{' / '.join(sized) or 'run'}: {err.message}"
    plan = ctx.params.get("footsteps") if ctx is not None else None
    if plan is not None and isinstance(err, InvalidFootstepPlan) and err.owner is StepTiming:
        return f"{plan}: timing.{err.field}: {err.message}"
    if plan is None and isinstance(err, InvalidFootstepPlan) and err.field.startswith("footsteps["):
        flag = _generator_flag(err.message)
        if flag is not None:  # a generated step: the option that sized it
            what = "stand" if ctx is not None and ctx.info_name == "stand" else "walk"
            return f"{flag}: {err.field} of the generated {what}: {err.message}"
    stand = ctx is not None and ctx.info_name == "stand"
    if stand and "multiple of dt" in err.message and not _has_option(flag_of(err)):
        return (
            f"--dt: must divide the recovery steps' MPC {err.field} into whole ticks "
            f"({err.field} {err.message})"
        )
    period = "multiple of sampling_period" in err.message and given("qp_sampling_period")
    if period and not given(err.field):  # the period set breaks a timing left as it was
        return (
            "--qp-sampling-period: must divide the step timing into whole samples "
            f"({flag_of(err)}: {err.message})"
        )
    message = err.message
    if "sampling_period =" in message:  # the walking QP's sampling period: its flag
        message = message.replace("sampling_period =", "--qp-sampling-period =")
    return f"{flag_of(err)}: {message}"


RUN_SIZE = (
    "steps", "single_support", "double_support", "standing", "duration", "footsteps",
    "commands", "dt",
)  # fmt: skip
"""the options that set how many samples a run has (named by a memory refusal)"""


def _steps_advice(text: str, command: str | None) -> str:
    """A kinematics error's advice in the running command's terms: a stand has no steps
    to shorten, an online walk shortens them by a slower command."""
    if command == "stand":  # a stand has no steps, timing or step height to change
        for walking in (
            "lengthen --single-support / --double-support or shorten the steps",
            " or shorten the steps", "shorten the steps or ",
            "shorten or lower the steps (--step-height), ",
        ):  # fmt: skip
            text = text.replace(walking, "")
        return text
    for dest in ("velocity", "commands"):
        if given(dest):
            slower = f"command a slower {COMMAND_LINE.write(dest)} (shorter steps)"
            return text.replace("shorten the steps", slower)
    return text


def _has_option(flag: str) -> bool:
    """Whether the running command has the option ``flag`` (``--name``)."""
    ctx = click.get_current_context(silent=True)
    return ctx is not None and any(flag in p.opts for p in ctx.command.params)


def _generator_flag(message: str) -> str | None:
    """The option of the step generator that set the quantity a plan's limit names."""
    sideways = given("sideways")  # its lateral shift per stride is --step-length
    for quantity, dests in (
        ("step length", ("step_length",)),
        ("step width", ("step_length", "step_width") if sideways else ("step_width", "turn")),
        ("yaw change", ("turn",)),
    ):
        if message.startswith(quantity):
            set_ = [d for d in dests if given(d)]
            return " / ".join(COMMAND_LINE.write(d) for d in (set_ or dests[:1]))
    return None


def user_errors(command: Callable[..., Any]) -> Callable[..., Any]:
    """Turn zmpwalk errors into a one-line message and exit code 2."""

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return command(*args, **kwargs)
        except ZmpwalkError as err:
            err_console.print(f"[bold red]error:[/] {escape(message_of(err))}")
            raise SystemExit(2) from None

    return wrapper


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 110})
@click.version_option(package_name="zmpwalk")
def app() -> None:
    """zmpwalk: ZMP walking patterns, kinematic resolution and balance for humanoids."""


for _command in (
    commands.plan, commands.walk, commands.stand, commands.plot, commands.report, commands.view,
    commands.robot_init, commands.robot_check, sweep_command, commands.drive,
):  # fmt: skip
    assert _command.callback is not None
    _command.callback = user_errors(_command.callback)
for _command in (
    commands.plan, commands.walk, commands.stand, commands.plot, commands.report, commands.view,
    commands.robot, sweep_command, commands.drive,
):  # fmt: skip
    app.add_command(_command)


_EXIT = {"aborted": 130}
"""the exit code of an interrupted run: 128 + the signal (SIGINT 2; SIGTERM 15)"""


def _terminated(signum: int, frame: Any) -> None:
    _EXIT["aborted"] = 128 + signum
    raise KeyboardInterrupt  # the cleanup of Ctrl-C: the staged results are removed


def main() -> None:
    """Entry point of the ``zmpwalk`` command."""
    # MuJoCo picks its OpenGL backend when first imported: offscreen EGL unless set.
    os.environ.setdefault("MUJOCO_GL", "egl")
    signal.signal(signal.SIGTERM, _terminated)
    try:
        app.main(prog_name="zmpwalk", standalone_mode=False)
    except click.exceptions.Abort:
        err_console.print("aborted: no result written")
        raise SystemExit(_EXIT["aborted"]) from None
    except click.exceptions.NoArgsIsHelpError as err:  # a group called bare: its help
        click.echo(err.format_message(), err=True)
        raise SystemExit(2) from None
    except click.UsageError as err:
        err_console.print(f"[bold red]error:[/] {escape(err.format_message())}")
        raise SystemExit(2) from None
    except click.ClickException as err:
        err_console.print(f"[bold red]error:[/] {escape(err.format_message())}")
        raise SystemExit(err.exit_code) from None
