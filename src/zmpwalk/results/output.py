"""The output folder of a run: its files appear together, or not at all.

Files are written into a hidden staging folder inside the output folder and
moved into place only when the run has succeeded. A failure or Ctrl-C removes
the staging folder; the previous run's files are left as they were. Publishing
removes the files an earlier zmpwalk run left there (known result names only, and
only beside that run's summary.json), so a folder never mixes two runs and a user's
own files of those names in another folder are never touched.
"""

from __future__ import annotations

import errno
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from types import TracebackType

from zmpwalk.exceptions import InvalidParameter

RESULT_FILES = (
    "trajectory.csv", "joints.csv", "sim.csv", "sim_joints.csv", "footsteps.csv", "landings.csv",
    "summary.json",
    "plan.png", "walk.png", "stand.png", "walk.gif", "walk.mp4", "report.html",
)  # fmt: skip
"""every file name a zmpwalk run writes"""


def check_out_dir(out_dir: Path | str) -> Path:
    """The output folder, refused up front if it cannot hold results."""
    if str(out_dir).strip() == "":
        raise InvalidParameter("out", "must name a folder, got an empty string")
    path = Path(out_dir)
    if path.exists() and not path.is_dir():
        raise InvalidParameter("out", f"{path} exists and is not a folder")
    return path


_FULL = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS)
"""write errors of the output folder's file system (full, over quota, read-only)"""


class ResultSet:
    """A staging folder for one run's files; :meth:`publish` moves them into ``out_dir``."""

    def __init__(self, out_dir: Path | str) -> None:
        self.out_dir = check_out_dir(out_dir)
        # the folders this run creates, the output folder first (removed again when empty)
        self._created = [d for d in (self.out_dir, *self.out_dir.parents) if not d.exists()]
        try:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            self.staging = Path(tempfile.mkdtemp(prefix=".zmpwalk-", dir=self.out_dir))
        except OSError as err:
            self._remove_created()
            raise InvalidParameter(
                "out", f"cannot write in {self.out_dir} ({err.strerror or err})"
            ) from None

    def path(self, name: str) -> Path:
        """Where to write result file ``name`` now (inside the staging folder)."""
        return self.staging / name

    def publish(self, on_file: Callable[[Path], None] | None = None) -> list[Path]:
        """Replace the folder's earlier results by the staged ones; return their paths."""
        staged = sorted(p for p in self.staging.iterdir() if not p.name.startswith("."))
        names = {p.name for p in staged}
        if (self.out_dir / "summary.json").is_file():  # an earlier run's folder
            for old in RESULT_FILES:
                if old not in names:
                    (self.out_dir / old).unlink(missing_ok=True)
        published = []
        for p in staged:
            target = self.out_dir / p.name
            p.replace(target)
            published.append(target)
            if on_file is not None:
                on_file(target)
        shutil.rmtree(self.staging, ignore_errors=True)
        return published

    def discard(self) -> None:
        """Remove the staged files (and the output folder if this run made it empty)."""
        shutil.rmtree(self.staging, ignore_errors=True)
        self._remove_created()

    def _remove_created(self) -> None:
        for d in self._created:
            if not d.is_dir() or any(d.iterdir()):
                return
            d.rmdir()

    def __enter__(self) -> ResultSet:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is not None:
            self.discard()
            if isinstance(exc, OSError) and exc.errno in _FULL:
                raise InvalidParameter(
                    "out", f"cannot write the results in {self.out_dir} ({exc.strerror or exc})"
                ) from None
