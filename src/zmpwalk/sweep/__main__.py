"""``python -m zmpwalk.sweep SPEC.yaml --out DIR [--workers N] [--address ADDR]``."""

from __future__ import annotations

import os

import click
from rich.markup import escape

from zmpwalk.cli import user_errors
from zmpwalk.cli.console import err_console
from zmpwalk.sweep.command import sweep


def main() -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    assert sweep.callback is not None
    sweep.callback = user_errors(sweep.callback)
    try:
        sweep.main(prog_name="python -m zmpwalk.sweep", standalone_mode=False)
    except click.UsageError as err:
        err_console.print(f"[bold red]error:[/] {escape(err.format_message())}")
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
