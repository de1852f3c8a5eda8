"""Result files: CSV tables and JSON summaries, written atomically.

A file is first written beside its destination under a temporary name and
renamed into place only when complete, so a failed run never leaves a
half-written result behind.
"""

from __future__ import annotations

import csv
import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np


def atomic_write(path: Path, write: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            write(fh)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_csv(
    path: Path,
    columns: Sequence[str],
    data: np.ndarray,
    text: dict[str, Sequence[str]] | None = None,
) -> None:
    """Write a numeric table ``data`` (N, len(columns)) plus optional text columns appended."""
    text = text or {}
    header = ",".join(list(columns) + list(text))
    n = data.shape[0]

    def write(fh: Any) -> None:
        fh.write(header + "\n")
        num = [",".join(f"{v:.9g}" for v in row) for row in data]
        extras = list(text.values())
        for k in range(n):
            fh.write(
                num[k] + ("," + ",".join(str(col[k]) for col in extras) if extras else "") + "\n"
            )

    atomic_write(path, write)


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """Read a numeric CSV written by :func:`write_csv` (text columns dropped).

    A column is numeric when its first row parses as a number (or its second does:
    the first then holds a bad cell); the table is then read by numpy's C parser,
    column by column of those. A table that does not parse (a text cell in a numeric
    column, a row shorter or longer than its header, no rows) raises
    :class:`~zmpwalk.exceptions.ResultFileError` naming the file, the line and the column.
    """
    from zmpwalk.exceptions import ResultFileError

    with open(path, encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
        first = fh.readline().strip().split(",")
        second = fh.readline().strip().split(",")
    _check_row_lengths(path, len(header))
    keep = [j for j, value in enumerate(first) if _is_number(value)]
    if not keep:
        raise ResultFileError(f"{path}: no row of numbers under its header")
    for j, value in enumerate(first):
        if j not in keep and j < len(second) and _is_number(second[j]):
            raise ResultFileError(f"{path}: line 2, column {header[j]}: {value!r} is not a number")
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=keep, ndmin=2)
    except ValueError:
        raise ResultFileError(_bad_cell(path, header, keep)) from None
    return [header[j] for j in keep], data


def _check_row_lengths(path: Path, n_cells: int) -> None:
    """Refuse a row whose cell count is not its header's: numpy reads the columns it is
    asked for and would take a longer row's cells shifted by an inserted one unseen."""
    from zmpwalk.exceptions import ResultFileError

    with open(path, encoding="utf-8", newline="") as fh:
        for n, line in enumerate(fh, start=1):
            if line.count(",") == n_cells - 1 or not line.strip():
                continue
            row = next(csv.reader([line]))
            if len(row) != n_cells:
                raise ResultFileError(
                    f"{path}: line {n} has {len(row)} cells, its header {n_cells}"
                )


def _bad_cell(path: Path, header: list[str], numeric: list[int]) -> str:
    """Where a CSV that numpy could not read breaks: the first text cell (rows have
    their header's length, :func:`_check_row_lengths`)."""
    with open(path, encoding="utf-8", newline="") as fh:
        for n, row in enumerate(csv.reader(fh), start=1):
            if n == 1:
                continue
            for j in numeric:
                if not _is_number(row[j]):
                    return f"{path}: line {n}, column {header[j]}: {row[j]!r} is not a number"
    return f"{path}: does not parse as a table of numbers"


def read_columns(path: Path) -> Columns:
    """A result CSV's numeric columns by name (:func:`read_csv`); a missing one is a
    damaged file (:class:`Columns`)."""
    names, data = read_csv(path)
    return Columns(path, {n: data[:, j] for j, n in enumerate(names)})


class Columns(dict[str, np.ndarray]):
    """A result CSV's columns by name; a missing column is a damaged file (one line)."""

    def __init__(self, path: Path, columns: dict[str, np.ndarray]) -> None:
        super().__init__(columns)
        self.path = path

    def __missing__(self, name: str) -> np.ndarray:
        from zmpwalk.exceptions import ResultFileError

        raise ResultFileError(f"{self.path}: no {name} column")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    return value


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as indented JSON (numpy values converted)."""
    atomic_write(path, lambda fh: json.dump(_jsonable(data), fh, indent=2))
