"""Run a sweep: check every run, skip the finished ones, run the rest on Ray, write the results.

Engines: ``workers=1`` (and no address) runs the runs one after the other in this
process, without Ray. Otherwise every run is a Ray task (one CPU each) on a local
Ray started with ``num_cpus=workers`` (the machine's cores by default) or, with
``address``, on an existing Ray cluster. A bounded number of tasks is in flight
(twice the CPUs); each row is written to results.csv as its task finishes.
"""

from __future__ import annotations

import importlib.util
import os
import socket
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from zmpwalk.exceptions import ZmpwalkError
from zmpwalk.sweep.execute import execute_run
from zmpwalk.sweep.results import SUMMARY, ResultsFile, write_json
from zmpwalk.sweep.spec import RunSpec, SpecError, SweepSpec, check_runs, load_spec

Row = dict[str, Any]


@dataclass
class SweepResult:
    """What a call of :func:`run_sweep` did, and where its files are."""

    out_dir: Path
    total: int
    """runs in the spec"""
    ran: int
    """runs this call ran (the others were in results.csv already)"""
    rows: list[Row]
    """every finished run, by index"""
    elapsed: float
    """seconds of this call, from its first run to its last row [s]"""
    engine: str
    """'serial' or 'ray'"""
    workers: int
    summary: dict[str, Any] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)

    @property
    def falls(self) -> int:
        return sum(bool(r["fell"]) for r in self.rows)

    @property
    def errors(self) -> int:
        return sum(r["error"] is not None for r in self.rows)


def run_sweep(
    spec: SweepSpec | str | Path,
    out_dir: str | Path,
    workers: int | None = None,
    address: str | None = None,
    progress: bool = True,
    figures: bool = True,
) -> SweepResult:
    """Run the sweep ``spec`` (a :class:`SweepSpec` or a spec file) into ``out_dir``.

    Every run is checked before the first starts (a bad spec raises
    :class:`SpecError` naming its key, and writes nothing). Runs already in
    ``out_dir/results.csv`` are skipped; a folder holding another spec's results
    is refused. ``workers``: 1 runs in this process without Ray; N starts a local
    Ray with N CPUs (default: this machine's cores); with ``address`` the sweep
    joins that Ray cluster and uses its CPUs (at most ``workers`` tasks at once
    when given). Writes results.csv, summary.json and, with ``figures``, one PNG
    per varied parameter.
    """
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec)
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise SpecError("workers", f"must be an integer >= 1, got {workers!r}", spec_key=False)
    runs = check_runs(spec)
    check_address(address)
    serial = workers == 1 and address is None
    if not serial and importlib.util.find_spec("ray") is None:
        raise ZmpwalkError(
            "sweep: more than one worker runs on Ray, which is not installed: "
            "pip install 'ray>=2.40' (or --workers 1: one run after the other, no Ray)"
        )
    # a cluster is joined before any file is written (a local Ray starts only if runs remain)
    joined = not serial and address is not None and _start_ray(workers, address)
    try:
        return _run(spec, runs, Path(out_dir), workers, address, serial, figures, progress)
    finally:
        if joined:
            import ray

            ray.shutdown()


def _run(
    spec: SweepSpec, runs: list[RunSpec], out: Path, workers: int | None, address: str | None,
    serial: bool, figures: bool, progress: bool,
) -> SweepResult:  # fmt: skip
    """The runs not in ``out``'s results yet, appended as they finish; the summary."""
    with ResultsFile(out, spec) as results:
        done = results.open()
        pending = [r for r in runs if r.index not in done]
        rows = dict(done)
        start = time.perf_counter()
        with _Progress(spec.size, done.values(), progress) as bar:
            if serial or not pending:  # nothing to run: no Ray to start
                source = _serial_rows(spec, pending)
            else:
                source = _ray_rows(spec, pending, workers, address)
            try:
                for row in source:
                    results.append(row)
                    rows[row["run"]] = row
                    bar.advance(row)
            except KeyboardInterrupt:
                bar.note(
                    f"interrupted: {len(rows)} of {spec.size} runs are in {results.path}; "
                    "run the same command again to finish"
                )
                raise
            finally:
                close = getattr(source, "close", None)
                if close is not None:
                    close()
        elapsed = time.perf_counter() - start
    result = SweepResult(
        out_dir=out,
        total=spec.size,
        ran=len(rows) - len(done),
        rows=[rows[i] for i in sorted(rows)],
        elapsed=elapsed,
        engine="serial" if serial else "ray",
        workers=1 if serial else workers or (os.cpu_count() or 1),
    )
    from zmpwalk.sweep.report import plot_sweep, sweep_summary

    result.summary = sweep_summary(spec, result.rows)
    if figures:
        result.figures = plot_sweep(spec, result.rows, out)
        result.summary["figures"] = [p.name for p in result.figures]
    write_json(out / SUMMARY, result.summary)
    return result


_H2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes([0, 0, 0, 4, 0, 0, 0, 0, 0])
"""HTTP/2's client connection preface and an empty SETTINGS frame (RFC 9113, sec. 3.4)"""


def _grpc_answer(connection: socket.socket, timeout: float) -> str:
    """ "" when the server answers HTTP/2's preface with its SETTINGS frame, as the gRPC
    servers of a Ray cluster (its GCS, the Ray Client server) do at once; else what it
    did instead."""
    connection.settimeout(timeout)
    head = b""
    try:
        connection.sendall(_H2_PREFACE)
        while len(head) < 9:  # a frame header: length (3), type (1), flags, stream id
            chunk = connection.recv(9 - len(head))
            if not chunk:
                return "it closed the connection" if not head else "it answered, not in HTTP/2"
            head += chunk
    except TimeoutError:
        return f"no answer within {timeout:g} s"
    except OSError as err:
        return err.strerror or type(err).__name__
    return "" if head[3] == 4 else "it answered, not in HTTP/2"


def check_address(address: str | None, timeout: float = 5.0) -> None:
    """Refuse a Ray cluster address no Ray server answers at (``ray.init`` waits minutes
    for one, then fails): ``HOST:PORT`` or ``ray://HOST:PORT`` must accept a TCP
    connection within ``timeout`` [s] per resolved address (name resolution takes the
    resolver's own time) and answer as a gRPC server within ``timeout`` (another kind of
    server, an HTTP one say, made ``ray.init`` wait minutes too; with ``RAY_USE_TLS`` the
    TLS handshake is left to Ray). ``auto`` and ``local`` are left to Ray."""
    if address is None or address in ("auto", "local"):
        return
    scheme, has_scheme, rest = address.partition("://")
    if has_scheme and scheme != "ray":
        raise SpecError(
            "address",
            f"must be HOST:PORT, ray://HOST:PORT, auto or local, got {address!r}",
            spec_key=False,
        )
    host, sep, port = (rest if has_scheme else address).rpartition(":")
    host = host.strip("[]")  # an IPv6 literal
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise SpecError(
            "address",
            f"must be HOST:PORT, ray://HOST:PORT, auto or local, got {address!r}",
            spec_key=False,
        )
    try:
        connection = socket.create_connection((host, int(port)), timeout=timeout)
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise SpecError(
            "address", f"no Ray cluster answers at {address} ({reason})", spec_key=False
        ) from None
    if os.environ.get("RAY_USE_TLS", "0").lower() in ("1", "true"):
        connection.close()  # a TLS cluster: its handshake is Ray's
        return
    with connection:
        why = _grpc_answer(connection, timeout)
    if why:
        raise SpecError(
            "address", f"the server at {address} is not a Ray cluster's ({why})", spec_key=False
        )


def _serial_rows(spec: SweepSpec, pending: list[RunSpec]) -> Iterator[Row]:
    for run in pending:
        yield execute_run(spec, run)


def _start_ray(workers: int | None, address: str | None) -> bool:
    """Join the cluster at ``address``, or start a local Ray of ``workers`` CPUs; False
    when Ray was initialised already (the caller's, left running)."""
    import ray

    if ray.is_initialized():
        return False
    quiet: dict[str, Any] = {"logging_level": "ERROR", "log_to_driver": False}
    if address is not None:
        try:
            ray.init(address=address, **quiet)
        except (ConnectionError, RuntimeError) as err:  # a server there, not Ray's
            first = str(err).strip().splitlines()[0] if str(err).strip() else repr(err)
            raise SpecError(
                "address", f"Ray could not join {address}: {first}", spec_key=False
            ) from None
    else:
        # Ray runs its workers at nice 15 by default: a sweep's runs are the work here
        os.environ.setdefault("RAY_worker_niceness", "0")
        ray.init(num_cpus=workers or os.cpu_count(), include_dashboard=False, **quiet)
    return True


def _ray_rows(
    spec: SweepSpec, pending: list[RunSpec], workers: int | None, address: str | None
) -> Iterator[Row]:
    """The rows of ``pending`` as their Ray tasks finish (in any order)."""
    import ray

    started = _start_ray(workers, address)
    inflight: dict[Any, RunSpec] = {}
    try:
        cpus = int(ray.cluster_resources().get("CPU", 1))
        slots = 2 * (min(workers, cpus) if workers else cpus)
        task = ray.remote(num_cpus=1)(execute_run)
        spec_ref = ray.put(spec)
        queue = iter(pending)

        def submit() -> None:
            run = next(queue, None)
            if run is not None:
                inflight[task.remote(spec_ref, run)] = run

        for _ in range(slots):
            submit()
        while inflight:
            ready, _ = ray.wait(list(inflight), num_returns=1)
            for ref in ready:
                inflight.pop(ref)
                submit()
                yield ray.get(ref)
    finally:
        for ref in inflight:
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()


class _Progress:
    """A rich bar on a terminal (runs done, falls so far, ETA); a line now and then otherwise."""

    def __init__(self, total: int, done: Any, enabled: bool) -> None:
        rows = list(done)
        self.total = total
        self.count = len(rows)
        self.falls = sum(bool(r["fell"]) for r in rows)
        self.errors = sum(r["error"] is not None for r in rows)
        self.enabled = enabled
        self.start = time.perf_counter()
        self.first = self.count
        self.last_line = 0.0
        self.bar: Any = None
        self.task: Any = None
        from zmpwalk.cli.console import err_console

        self.console = err_console

    def __enter__(self) -> _Progress:
        if self.enabled and self.console.is_terminal:
            from rich import progress as rp

            self.bar = rp.Progress(
                rp.TextColumn("sweep"), rp.BarColumn(), rp.MofNCompleteColumn(),
                rp.TextColumn("runs"), rp.TextColumn("[red]{task.fields[falls]} falls"),
                rp.TextColumn("{task.fields[errors]}"), rp.TimeElapsedColumn(),
                rp.TextColumn("ETA"), rp.TimeRemainingColumn(),
                console=self.console,
            )  # fmt: skip
            self.bar.start()
            self.task = self.bar.add_task(
                "sweep", total=self.total, completed=self.count, falls=self.falls,
                errors=self._errors_text(),
            )  # fmt: skip
        elif self.enabled and self.count:
            self.note(f"sweep: resuming, {self.count} of {self.total} runs done")
        return self

    def _errors_text(self) -> str:
        return f"{self.errors} errors" if self.errors else ""

    def advance(self, row: Row) -> None:
        self.count += 1
        self.falls += bool(row["fell"])
        self.errors += row["error"] is not None
        if self.bar is not None:
            self.bar.update(self.task, advance=1, falls=self.falls, errors=self._errors_text())
            return
        now = time.perf_counter()
        if self.enabled and (now - self.last_line > 30.0 or self.count == self.total):
            self.last_line = now
            self.note(self.line(now))

    def line(self, now: float) -> str:
        rate = (self.count - self.first) / max(now - self.start, 1e-9)
        left = self.total - self.count
        eta = f", ETA {_duration(left / rate)}" if rate > 0 and left else ""
        return f"sweep: {self.count}/{self.total} runs, {self.falls} falls{eta}"

    def note(self, text: str) -> None:
        if self.enabled:
            if self.bar is not None:
                self.bar.console.print(text)
            else:
                print(text, file=sys.stderr, flush=True)

    def __exit__(self, *_: Any) -> None:
        if self.bar is not None:
            self.bar.stop()


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


OnRow = Callable[[Row], None]
