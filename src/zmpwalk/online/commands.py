"""Velocity commands: a constant command or a schedule held from each row's time."""

from __future__ import annotations

import bisect
import csv
import math
from pathlib import Path
from typing import NamedTuple

from zmpwalk.online.errors import CommandFileError

COLUMNS = ("t", "vx", "vy", "wz")
"""CSV columns: time [s] from which the row holds, vx, vy [m/s] (heading frame), wz [rad/s]"""


class Command(NamedTuple):
    """A velocity command held from time ``t`` [s]: (vx, vy) [m/s] heading frame, wz [rad/s]."""

    t: float
    vx: float
    vy: float
    wz: float


class Velocity(NamedTuple):
    """A walking velocity: (vx, vy) [m/s] in the heading frame, yaw rate wz [rad/s]."""

    vx: float
    vy: float
    wz: float


class CommandSchedule:
    """Commands in time order; each holds from its ``t`` until the next one's, and
    before the first row's ``t`` the command is zero (the walker stands)."""

    def __init__(
        self, rows: tuple[Command, ...] | list[Command], source: str | None = None
    ) -> None:
        self.source = source
        """the command file the rows come from, if any (errors name it)"""
        rows = tuple(rows)
        if not rows:
            raise CommandFileError("a command schedule needs at least one row")
        for i in range(1, len(rows)):
            if not rows[i].t > rows[i - 1].t:
                raise CommandFileError(f"row {i + 1}: column 't': times must increase")
        self.rows = rows
        self._times = [r.t for r in rows]

    @classmethod
    def constant(cls, vx: float, vy: float, wz: float) -> CommandSchedule:
        """One command held from t = 0."""
        return cls((Command(0.0, float(vx), float(vy), float(wz)),))

    def at(self, t: float) -> Velocity:
        """The command in force at time ``t`` [s] (zero before the first row)."""
        i = bisect.bisect_right(self._times, t + 1e-12) - 1
        if i < 0:
            return Velocity(0.0, 0.0, 0.0)
        r = self.rows[i]
        return Velocity(r.vx, r.vy, r.wz)

    def __repr__(self) -> str:
        return f"CommandSchedule({len(self.rows)} rows)"


def load_commands(path: str | Path) -> CommandSchedule:
    """Read a CSV schedule with header ``t,vx,vy,wz``; values are data, never evaluated.

    A malformed file raises :class:`CommandFileError` with one line naming the row
    (the file's line number) and the column.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")  # (a byte-order mark, as spreadsheets write)
    except UnicodeDecodeError as exc:
        raise CommandFileError(
            f"{p}: not a UTF-8 text file (byte {exc.start}); give a CSV t,vx,vy,wz"
        ) from exc
    except OSError as exc:
        raise CommandFileError(f"{p}: cannot read the command file ({exc.strerror})") from exc
    reader = csv.reader(text.splitlines())
    rows: list[Command] = []
    header: list[str] | None = None
    for line_no, fields in enumerate(reader, start=1):
        if not fields or all(not f.strip() for f in fields):
            continue
        cells = [f.strip() for f in fields]
        if header is None:
            if tuple(cells) != COLUMNS:
                raise CommandFileError(
                    f"{p}: row {line_no}: header must be {','.join(COLUMNS)}, got {','.join(cells)}"
                )
            header = cells
            continue
        if len(cells) != len(COLUMNS):
            col = COLUMNS[min(len(cells), len(COLUMNS) - 1)]
            raise CommandFileError(
                f"{p}: row {line_no}: column '{col}': expected {len(COLUMNS)} values, "
                f"got {len(cells)}"
            )
        values = []
        for name, cell in zip(COLUMNS, cells, strict=True):
            try:
                v = float(cell)
            except ValueError:
                raise CommandFileError(
                    f"{p}: row {line_no}: column '{name}': not a number: {cell!r}"
                ) from None
            if not math.isfinite(v):
                raise CommandFileError(f"{p}: row {line_no}: column '{name}': must be finite")
            values.append(v)
        if values[0] < 0.0:
            raise CommandFileError(f"{p}: row {line_no}: column 't': must be >= 0 s")
        if rows and not values[0] > rows[-1].t:
            raise CommandFileError(
                f"{p}: row {line_no}: column 't': {values[0]:g} s does not follow "
                f"{rows[-1].t:g} s (times must increase)"
            )
        rows.append(Command(*values))
    if header is None:
        raise CommandFileError(f"{p}: row 1: empty file, expected the header {','.join(COLUMNS)}")
    if not rows:
        raise CommandFileError(f"{p}: row 2: no command rows after the header")
    return CommandSchedule(rows, source=str(p))
