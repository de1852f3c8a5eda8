"""report.html: one self-contained file; opened from disk by a real headless Chromium."""

from __future__ import annotations

import io
import json
import re
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest
from browser import chromium_page, needs_browser, recorded_walk

from zmpwalk.results.report import write_report

BACKGROUND = np.array([0xF4, 0xF6, 0xF8]) / 255.0


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_report(recorded_walk(tmp_path_factory))


def _data(html: str) -> dict:
    m = re.search(r'<script id="data" type="application/json">(.*?)</script>', html, re.S)
    assert m
    return json.loads(m.group(1))


def test_report_is_one_self_contained_file(report: Path) -> None:
    text = report.read_text(encoding="utf-8")
    assert report.name == "report.html" and report.parent.joinpath("summary.json").is_file()
    # nothing fetched: no external script, style, image or frame
    assert not re.search(r"""(src|href)\s*=\s*["'](?!data:|#)""", text)
    assert "<script src" not in text
    data = _data(text)
    assert [f["id"] for f in data["figures"]] == ["fig_x", "fig_y", "fig_margin", "fig_forces"]
    summary = json.loads(report.parent.joinpath("summary.json").read_text())
    assert data["duration"] == pytest.approx(summary["simulation"]["duration"])
    assert "data:image/png;base64," in text  # walk.png, the static fallback
    assert len(data["scene"]["shapes"]) > 10


def _image(png: bytes) -> np.ndarray:
    return mpimg.imread(io.BytesIO(png), format="png")[..., :3]


@needs_browser
def test_report_in_chromium(report: Path) -> None:
    with chromium_page() as page:
        problems: list[str] = []
        requests: list[str] = []
        page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: problems.append(str(e)))
        page.on("request", lambda r: requests.append(r.url))
        page.goto(report.as_uri())
        page.wait_for_function("window.zmpwalkReport !== undefined")
        assert problems == []
        assert all(u.startswith(("file:", "data:")) for u in requests), requests
        # the figures: four plot canvases with lines drawn on them
        inked = page.evaluate(
            """() => [...document.querySelectorAll('.plot canvas')].map((c) => {
                const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                let n = 0; for (let i = 3; i < d.length; i += 4) if (d[i] > 0) n++;
                return n / (d.length / 4); })"""
        )
        assert len(inked) == 4 and min(inked) > 0.01, inked
        scene = page.locator("#scene")
        first = _image(scene.screenshot())
        drawn = np.mean(np.any(np.abs(first - BACKGROUND) > 0.02, axis=-1))
        assert drawn > 0.05, drawn  # the 3D canvas shows the ground, footprints and robot
        # move the timeline with its slider: the picture changes
        page.locator("#time").fill("600")
        t = page.evaluate("window.zmpwalkReport.time")
        data = _data(report.read_text(encoding="utf-8"))
        assert t == pytest.approx(data["t0"] + 0.6 * (data["duration"] - data["t0"]), abs=1e-6)
        assert page.locator("#tlabel").inner_text() == f"{t:.3f} s"
        second = _image(scene.screenshot())
        changed = np.mean(np.any(np.abs(first - second) > 0.02, axis=-1))
        assert changed > 0.005, changed
        assert problems == []
