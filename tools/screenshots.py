"""Screenshots of the report and the viewer for the README (headless Debian Chromium).

Run after ``make demo``: ``.venv/bin/python tools/screenshots.py out/demo``; writes
docs/images/report.png and docs/images/viewer.png.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from playwright.sync_api import sync_playwright

ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]  # fmt: skip
IMAGES = Path(__file__).parents[1] / "docs" / "images"


def main(run_dir: Path) -> None:
    from zmpwalk.viewer.replay import serve_replay

    IMAGES.mkdir(parents=True, exist_ok=True)
    viewer = serve_replay(run_dir, open_browser=False)
    viewer.set_time(5.3)
    with tempfile.TemporaryDirectory() as profile, sync_playwright() as p:
        browser = p.chromium.launch_persistent_context(
            profile,
            executable_path="/usr/bin/chromium",
            args=ARGS,
            viewport={"width": 1200, "height": 800},
        )
        page = browser.new_page()
        page.goto((run_dir / "report.html").resolve().as_uri())
        page.wait_for_timeout(1500)
        page.screenshot(path=str(IMAGES / "report.png"), full_page=False)
        page.goto(viewer.url)
        time.sleep(8)
        page.mouse.click(288, 100)  # close viser's "software WebGL" notice
        time.sleep(1)
        page.screenshot(path=str(IMAGES / "viewer.png"))
        browser.close()
    viewer.close()


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/demo"))
