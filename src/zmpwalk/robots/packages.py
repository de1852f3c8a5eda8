"""``package://NAME/rest`` URIs of a URDF resolved to files on this machine.

A package folder is searched, in this order, in:

1. the description's ``package_dirs`` (each either the package folder itself,
   named NAME, or a folder holding NAME/);
2. the folders of the ``ROS_PACKAGE_PATH`` environment variable (same rule);
3. the ancestors of the URDF named NAME (the ROS package layout);
4. the installed example-robot-data (``package://example-robot-data/robots/...``
   and ``package://<robot>_description/...``).

The URDF itself is never edited on disk: :func:`resolve_text` returns its text
with absolute paths, for importers that cannot take a package path (MuJoCo).
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path

from zmpwalk.exceptions import RobotDescriptionError

PACKAGE_URI = re.compile(r"package://([^/\"']+)/([^\"']+)")


def _erd_share() -> Path | None:
    """The ``share`` folder holding example-robot-data, if installed."""
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return None
    path = Path(str(dist.locate_file("cmeel.prefix/share")))
    return path if path.is_dir() else None


def search_dirs(urdf: Path, package_dirs: Sequence[Path] = ()) -> list[Path]:
    """Folders searched for packages, in order (see the module docstring)."""
    dirs = [Path(p) for p in package_dirs]
    dirs += [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    dirs += list(urdf.resolve().parents)
    share = _erd_share()
    if share is not None:
        dirs += [share, share / "example-robot-data" / "robots"]
    return dirs


def resolve_package(name: str, rest: str, urdf: Path, package_dirs: Sequence[Path] = ()) -> Path:
    """Absolute path of ``package://name/rest``; raise naming the folders searched."""
    dirs = search_dirs(urdf, package_dirs)
    for d in dirs:
        root = d if d.name == name else d / name
        if (root / rest).exists():
            return root / rest
    searched = ", ".join(str(d) for d in dirs[:6]) + (", ..." if len(dirs) > 6 else "")
    raise RobotDescriptionError(
        f"urdf: package://{name}/{rest} not found; add the folder holding {name!r} to "
        f"package_dirs (or ROS_PACKAGE_PATH); searched {searched}"
    )


def resolve_uri(uri: str, urdf: Path, package_dirs: Sequence[Path] = ()) -> Path:
    """A mesh filename of the URDF (package://, file://, relative or absolute) as a path."""
    m = PACKAGE_URI.fullmatch(uri)
    if m:
        return resolve_package(m.group(1), m.group(2), urdf, package_dirs)
    if uri.startswith("file://"):
        uri = uri[len("file://") :]
    p = Path(uri)
    return p if p.is_absolute() else urdf.resolve().parent / p


def resolve_text(text: str, urdf: Path, package_dirs: Sequence[Path] = ()) -> str:
    """The URDF's text with every ``package://`` URI replaced by an absolute path."""

    def repl(match: re.Match[str]) -> str:
        return str(resolve_package(match.group(1), match.group(2), urdf, package_dirs))

    return PACKAGE_URI.sub(repl, text)


def pinocchio_package_dirs(urdf: Path, package_dirs: Sequence[Path] = ()) -> list[str]:
    """``package_dirs`` for pinocchio's geometry loaders (folders that hold packages)."""
    out = []
    for d in search_dirs(urdf, package_dirs):
        out.append(str(d.parent if d.is_dir() else d))
        out.append(str(d))
    return list(dict.fromkeys(out))
