"""Numba's on-disk cache of zmpwalk's compiled kernels, kept consistent across modules.

numba keys a cached kernel on its own source file only (numba issue #1833): after an
edit of ``pseudo_inverse.py`` the cached tick of ``whole_body.py``, which calls it,
would still run the old solve. :func:`refresh` (run when zmpwalk is imported) compares a
digest of every kernel module's source with the one stored beside the cache and, when
they differ, deletes those modules' cache files; numba then recompiles (~10 s, once).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

KERNEL_MODULES = (
    "kinematics/pseudo_inverse.py",
    "kinematics/resolution.py",
    "kinematics/whole_body.py",
    "balance/estimation.py",
    "balance/foot_damping.py",
    "balance/state_estimation.py",
    "tracking/tracker.py",
)
"""modules with ``@njit(cache=True)`` kernels, relative to the package directory"""

STAMP = "__pycache__/numba-kernels.sha256"


def refresh(package_dir: Path | None = None) -> bool:
    """Delete stale kernel caches; True when the sources changed since the last check.

    Best effort: where the package directory cannot be read or written (an installed,
    read-only package, whose sources do not change) nothing happens.
    """
    root = package_dir or Path(__file__).resolve().parent
    try:
        digest = hashlib.sha256()
        for rel in KERNEL_MODULES:
            digest.update(rel.encode())
            digest.update((root / rel).read_bytes())
        stamp = root / STAMP
        if stamp.is_file() and stamp.read_text() == digest.hexdigest():
            return False
        for rel in KERNEL_MODULES:
            path = root / rel
            for pattern in (f"{path.stem}.*.nbi", f"{path.stem}.*.nbc"):
                for cached in (path.parent / "__pycache__").glob(pattern):
                    cached.unlink()
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:
        return False
    return True
