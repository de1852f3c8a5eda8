"""Replay a recorded run in the browser: a viser server with a timeline.

``serve_replay(run_dir)`` starts a viser server (127.0.0.1 and a free port by
default), draws the run's :class:`~zmpwalk.viewer.scene.Scene` and adds a panel:
timeline slider, play/pause, playback speed, camera follow, and the run's
summary figures. Open the printed address in a browser; on a remote machine
forward the port (``ssh -L 8080:127.0.0.1:PORT host``).
"""

from __future__ import annotations

import threading
import time
import webbrowser
from pathlib import Path
from typing import Any

import numpy as np

from zmpwalk.results.sim_files import fall_state
from zmpwalk.viewer.recording import RecordedRun
from zmpwalk.viewer.scene import Scene

SPEEDS = ("0.1", "0.25", "0.5", "1", "2")
PLAYBACK_RATE = 30.0
"""scene updates per second while playing"""


class ReplayViewer:
    """A recorded run shown in a viser server; ``set_time`` moves the whole scene."""

    def __init__(self, run: RecordedRun, port: int = 0, host: str = "127.0.0.1") -> None:
        import viser

        self.run = run
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.scene = Scene(self.server, run.robot, run.sole, run.footsteps)
        self._lock = threading.RLock()
        self._t = run.t0
        self._setting = False
        self.playing = False
        self.speed = 1.0
        gui = self.server.gui
        step = run.dt if run.dt > 0 else 0.01
        self._slider = gui.add_slider(
            "time [s]", min=run.t0, max=run.duration, step=step, initial_value=run.t0
        )
        self._play = gui.add_button("Play")
        self._speed = gui.add_dropdown("speed", SPEEDS, initial_value="1")
        self._follow = gui.add_checkbox("camera follows", initial_value=True)
        self._show_robot = gui.add_checkbox("show robot", initial_value=True)
        gui.add_markdown(self._summary_text())
        self._slider.on_update(self._on_slider)
        self._play.on_click(lambda _: self.toggle_play())
        self._speed.on_update(lambda _: setattr(self, "speed", float(self._speed.value)))
        self._follow.on_update(lambda _: setattr(self.scene, "follow", bool(self._follow.value)))
        self._show_robot.on_update(lambda _: self._set_show_robot(bool(self._show_robot.value)))
        self.server.on_client_connect(self.scene.point_camera)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="zmpwalk-replay", daemon=True)
        self.set_time(run.t0)
        self._thread.start()

    # ------------------------------------------------------------------ state
    @property
    def host(self) -> str:
        return str(self.server.get_host())

    @property
    def port(self) -> int:
        return int(self.server.get_port())

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}"

    @property
    def time(self) -> float:
        return self._t

    def set_time(self, t: float) -> float:
        """Show the run at time ``t`` [s] (clamped to the record); return the time shown."""
        with self._lock:
            frame = self.run.frame_at(t)
            self.scene.update(frame)
            self._t = frame.t
            self._setting = True
            try:
                self._slider.value = frame.t  # type: ignore[misc]
            finally:
                self._setting = False
            return frame.t

    def robot_configuration(self) -> np.ndarray | None:
        """The pinocchio configuration last sent to the scene."""
        return self.scene.robot_configuration()

    def toggle_play(self) -> None:
        self.playing = not self.playing
        self._play.label = "Pause" if self.playing else "Play"

    def _set_show_robot(self, show: bool) -> None:
        self.scene.show_robot = show
        self.set_time(self._t)

    def _on_slider(self, _event: Any) -> None:
        if not self._setting:
            self.set_time(float(self._slider.value))

    def _loop(self) -> None:
        last = time.perf_counter()
        while not self._stop.wait(1.0 / PLAYBACK_RATE):
            now = time.perf_counter()
            if self.playing:
                t = self._t + self.speed * (now - last)
                self.set_time(self.run.t0 if t > self.run.duration else t)
            last = now

    def _summary_text(self) -> str:
        s = self.run.summary
        sim = s.get("simulation") or {}
        lines = [f"**{s.get('command', 'plan')}** `{self.run.dir.name}`"]
        if sim:
            z = sim.get("zmp_error") or {}
            lines.append(fall_state(sim))
            if z:
                lines.append(f"ZMP error rms {z['rms'] * 1e3:.1f} mm, max {z['max'] * 1e3:.1f} mm")
        lines.append(
            "green: support polygon, ZMP reference; red: measured ZMP; orange: CoM; "
            "grey arrows: foot forces; magenta: push"
        )
        return "\n\n".join(lines)

    # ------------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Stop playback and the server."""
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.server.stop()

    def wait(self) -> None:
        """Block until interrupted (Ctrl-C), then close."""
        try:
            while not self._stop.is_set():
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
        finally:
            self.close()

    def __enter__(self) -> ReplayViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def serve_replay(
    run_dir: str | Path, port: int = 0, host: str = "127.0.0.1", open_browser: bool = True
) -> ReplayViewer:
    """Serve the replay of ``run_dir`` (port 0: a free port); return the running viewer."""
    viewer = ReplayViewer(RecordedRun(run_dir), port=port, host=host)
    if open_browser:
        webbrowser.open(viewer.url)
    return viewer
