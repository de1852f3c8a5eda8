"""Shared helpers of the viewer and report tests: a recorded run, a headless Chromium.

Browser tests need playwright (Python package) and a Chromium binary:
/usr/bin/chromium or ``chromium`` on PATH (Debian: apt-get install chromium).
Playwright's own browser download is not used.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def chromium_path() -> str | None:
    if os.access("/usr/bin/chromium", os.X_OK):
        return "/usr/bin/chromium"
    return shutil.which("chromium")


def browser_missing() -> str | None:
    """Why browser tests cannot run here, or None when they can."""
    if importlib.util.find_spec("playwright") is None:
        return "playwright is not installed (pip install playwright)"
    if chromium_path() is None:
        return (
            "no Chromium: neither /usr/bin/chromium nor chromium on PATH (apt-get install chromium)"
        )
    return None


needs_browser = pytest.mark.skipif(browser_missing() is not None, reason=browser_missing() or "")


@contextmanager
def chromium_page(viewport: tuple[int, int] = (1100, 900)) -> Iterator[Any]:
    """A page of a fresh headless Chromium (new profile directory, no network services)."""
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as profile, sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            profile,
            executable_path=chromium_path(),
            headless=True,
            args=CHROMIUM_ARGS,
            viewport={"width": viewport[0], "height": viewport[1]},
        )
        try:
            yield context.new_page()
        finally:
            context.close()


_RUNS: dict[str, Path] = {}


def recorded_walk(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 2-step closed-loop walk written by the CLI (once per test session)."""
    if "walk" not in _RUNS:
        out = tmp_path_factory.mktemp("walk2")
        cmd = [sys.executable, "-m", "zmpwalk", "walk", "--steps", "2", "--no-video"]
        res = subprocess.run(
            [*cmd, "--out", str(out)], capture_output=True, text=True, timeout=120, check=False
        )
        assert res.returncode == 0, res.stdout + res.stderr
        _RUNS["walk"] = out
    return _RUNS["walk"]
