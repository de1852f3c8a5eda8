"""Memory budget of a run: refuse up front what would not fit, never run out midway.

A pattern, its joints and its simulation log are arrays with one row per
sample; their size is known from the plan before anything is computed. The
per-sample costs below are peak resident bytes measured on the bundled robot
(``bench/bench_memory.py``, 2026-12-16 and 2026-12-21) with a margin (22 to 100 %); the limit is the memory available
now (``/proc/meminfo`` MemAvailable) or ``ZMPWALK_MEMORY_LIMIT`` (bytes, or with
a K/M/G suffix).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from zmpwalk.exceptions import InvalidParameter

PATTERN_BYTES = 500
"""peak bytes per sample of a pattern (gait, tracker, result arrays); measured 354"""
JOINTS_BYTES_PER_DOF = 40
"""peak bytes per sample and degree of freedom of the joint trajectory; measured ~20"""
SIMULATION_BYTES = 8_000
"""peak bytes per controller tick of the closed loop (targets, log with the simulated
joint angles); measured 6,541 (2026-12-21)"""


class MemoryLimit(InvalidParameter, MemoryError):
    """A run whose arrays would not fit in memory."""


@dataclass(frozen=True)
class MemoryUse:
    """Estimated peak memory of a run."""

    samples: int
    dt: float
    """sample period [s]"""
    bytes: int

    @classmethod
    def pattern(cls, samples: int, dt: float) -> MemoryUse:
        return cls(samples, dt, samples * PATTERN_BYTES)

    @classmethod
    def run(cls, samples: int, dt: float, n_dof: int, simulate: bool) -> MemoryUse:
        """A pattern with its joints of ``n_dof`` DoF and, if ``simulate``, its closed loop."""
        per = PATTERN_BYTES + JOINTS_BYTES_PER_DOF * n_dof + (SIMULATION_BYTES if simulate else 0)
        return cls(samples, dt, samples * per)


def memory_limit() -> int:
    """Bytes a run may use: ``ZMPWALK_MEMORY_LIMIT`` if set, else the available memory."""
    text = os.environ.get("ZMPWALK_MEMORY_LIMIT", "").strip()
    if text:
        scale = {"K": 1 << 10, "M": 1 << 20, "G": 1 << 30}.get(text[-1].upper(), 1)
        digits = text[:-1] if scale > 1 else text
        try:
            return int(float(digits) * scale)
        except ValueError:
            raise InvalidParameter(
                "ZMPWALK_MEMORY_LIMIT", f"must be a number of bytes (e.g. 2G), got {text!r}"
            ) from None
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))


def check_memory(use: MemoryUse) -> None:
    """Raise :class:`MemoryLimit` when ``use`` exceeds :func:`memory_limit`."""
    limit = memory_limit()
    if use.bytes > limit:
        seconds = (use.samples - 1) * use.dt
        raise MemoryLimit(
            "run",
            f"a run of {seconds:g} s has {use.samples:,} samples at {use.dt:g} s and needs "
            f"about {_size(use.bytes)} of memory, more than the {_size(limit)} available "
            "(ZMPWALK_MEMORY_LIMIT sets the limit)",
        )


def _size(n: int) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n} B"
