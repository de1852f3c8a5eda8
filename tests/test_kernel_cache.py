"""The guard against numba's stale cross-module kernel caches, on real files."""

from __future__ import annotations

import shutil
from pathlib import Path

import zmpwalk
from zmpwalk.kernel_cache import KERNEL_MODULES, refresh


def make_tree(tmp_path: Path) -> Path:
    root = tmp_path / "zmpwalk"
    package = Path(zmpwalk.__file__).parent
    for rel in KERNEL_MODULES:
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(package / rel, root / rel)
    return root


def fake_cache(root: Path) -> list[Path]:
    files = []
    for rel in KERNEL_MODULES:
        path = root / rel
        cache = path.parent / "__pycache__"
        cache.mkdir(exist_ok=True)
        for suffix in ("kernel-10.py311.nbi", "kernel-10.py311.1.nbc"):
            files.append(cache / f"{path.stem}.{suffix}")
            files[-1].write_text("cached")
    other = root / "kinematics" / "__pycache__" / "joint_trajectory.cpython-311.pyc"
    other.write_text("not a kernel cache")
    return files


def test_refresh_deletes_kernel_caches_only_when_a_kernel_source_changes(tmp_path) -> None:
    root = make_tree(tmp_path)
    files = fake_cache(root)
    assert refresh(root)  # no stamp yet: caches of unknown origin are dropped
    assert not any(f.exists() for f in files)
    assert (root / "kinematics" / "__pycache__" / "joint_trajectory.cpython-311.pyc").exists()
    files = fake_cache(root)
    assert not refresh(root)  # same sources: the caches stay
    assert all(f.exists() for f in files)
    solve = root / "kinematics" / "pseudo_inverse.py"
    solve.write_text(solve.read_text() + "\n# edited\n")
    assert refresh(root)  # one callee edited: every kernel cache goes
    assert not any(f.exists() for f in files)


def test_refresh_is_silent_without_sources(tmp_path) -> None:
    assert not refresh(tmp_path / "missing")
