"""The files of a sweep: results.csv (one row per run, appended as each finishes) and sweep.json.

``sweep.json`` holds the spec and its digest: a rerun in the same folder resumes
(the finished runs are skipped) only if its spec is the same. ``results.csv`` is
flushed after every row, so an interrupted sweep loses at most the runs in flight;
a half-written last line (the process killed mid-write) is cut on resume.
"""

from __future__ import annotations

import csv
import fcntl
import io
import json
import os
from pathlib import Path
from typing import IO, Any

from zmpwalk.sweep.execute import METRICS
from zmpwalk.sweep.parameters import parameters
from zmpwalk.sweep.spec import SpecError, SweepSpec

RESULTS = "results.csv"
MANIFEST = "sweep.json"
SUMMARY = "summary.json"


def columns(spec: SweepSpec) -> tuple[str, ...]:
    """results.csv's columns: run, seed, each varied parameter, then :data:`METRICS`."""
    return ("run", "seed", *spec.vary, *METRICS)


def format_value(value: Any) -> str:
    """A cell: floats at full precision (``repr``: they read back bit for bit), None empty."""
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def parse_row(spec: SweepSpec, row: dict[str, str]) -> dict[str, Any]:
    """A row of results.csv as Python values (the inverse of :func:`format_value`)."""
    table = parameters(spec.run)
    out: dict[str, Any] = {}
    for key, text in row.items():
        if text == "":
            out[key] = None
        elif key in ("run", "seed", "recovery_steps"):
            out[key] = int(text)
        elif key in ("fell", "falling_at_end"):
            out[key] = text == "True"
        elif key == "error":
            out[key] = text
        elif key in spec.vary:
            kind = table[key].kind
            out[key] = (text == "True") if kind is bool else kind(text)
        else:
            out[key] = float(text)
    return out


class ResultsFile:
    """results.csv of ``out_dir`` for ``spec``, open for appending (locked while open)."""

    def __init__(self, out_dir: str | Path, spec: SweepSpec) -> None:
        self.dir = Path(out_dir)
        self.spec = spec
        self.columns = columns(spec)
        self.path = self.dir / RESULTS
        self._file: IO[str] | None = None
        self._writer: Any = None

    def open(self) -> dict[int, dict[str, Any]]:
        """Check the folder against the spec, lock it, and return the rows already there."""
        self.dir.mkdir(parents=True, exist_ok=True)
        manifest = self.dir / MANIFEST
        if manifest.exists():
            try:
                digest = json.loads(manifest.read_text(encoding="utf-8")).get("digest")
            except (OSError, ValueError, AttributeError):
                digest = None
            if digest != self.spec.digest:
                raise SpecError(
                    "out",
                    f"{self.dir} holds the results of another spec (sweep.json's digest differs): "
                    "use another folder, or remove it to start over",
                    spec_key=False,
                )
        elif self.path.exists():
            raise SpecError(
                "out",
                f"{self.path} exists without {MANIFEST}: not a sweep's folder",
                spec_key=False,
            )
        else:
            _write_atomic(manifest, json.dumps(self.manifest(), indent=2) + "\n")
        self._file = open(self.path, "a+", encoding="utf-8", newline="")  # noqa: SIM115
        try:
            fcntl.flock(self._file.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._file.close()
            self._file = None
            raise SpecError(
                "out", f"{self.dir} is in use by another sweep", spec_key=False
            ) from None
        done = self._read_and_repair()
        self._writer = csv.writer(self._file, lineterminator="\n")
        if self._file.tell() == 0:
            self._writer.writerow(self.columns)
            self._file.flush()
        return done

    def manifest(self) -> dict[str, Any]:
        from zmpwalk import __version__

        return {
            "digest": self.spec.digest,
            "runs": self.spec.size,
            "zmpwalk": __version__,
            "spec": self.spec.to_data(),
        }

    def _read_and_repair(self) -> dict[int, dict[str, Any]]:
        """The finished rows; a last line without its newline (cut mid-write) is removed."""
        assert self._file is not None
        self._file.seek(0)
        text = self._file.read()
        if text and not text.endswith("\n"):
            keep = text.rfind("\n") + 1
            text = text[:keep]
            self._file.truncate(len(text.encode("utf-8")))
        self._file.seek(0, os.SEEK_END)
        if not text:
            return {}
        reader = csv.reader(io.StringIO(text))
        header = tuple(next(reader))
        if header != self.columns:
            raise SpecError(
                "out", _header_mismatch(self.path, header, self.columns), spec_key=False
            )
        done = {}
        for cells in reader:
            if len(cells) != len(header):
                raise SpecError(
                    "out", f"{self.path} holds a malformed row: {','.join(cells)}", spec_key=False
                )
            row = parse_row(self.spec, dict(zip(header, cells, strict=True)))
            done[row["run"]] = row
        return done

    def append(self, row: dict[str, Any]) -> None:
        """Write ``row`` and flush it to the file."""
        assert self._file is not None and self._writer is not None
        self._writer.writerow([format_value(row.get(c)) for c in self.columns])
        self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self) -> ResultsFile:
        return self

    def __exit__(self, *_: Any) -> None:
        self.close()


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


def write_json(path: Path, data: Any) -> None:
    _write_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def _header_mismatch(path: Path, header: tuple[str, ...], expected: tuple[str, ...]) -> str:
    """Why ``path``'s header cannot be resumed: the columns it lacks or has beyond ours."""
    missing = [c for c in expected if c not in header]
    extra = [c for c in header if c not in expected]
    parts = [f"lacks {', '.join(missing)}"] if missing else []
    parts += [f"has {', '.join(extra)} beyond them"] if extra else []
    why = "; ".join(parts) or "its columns are in another order"
    return (
        f"{path}'s columns are not this spec's ({why}): another spec or zmpwalk version "
        "wrote it; resume with that one or write to a new folder"
    )
