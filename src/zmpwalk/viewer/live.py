"""Live driving: the closed loop in real time under a velocity command you set as it walks.

:class:`LiveRun` is the loop itself, with no viewer: the online walker (the walking
QP that places the footsteps) is ticked by the MuJoCo closed loop and replans from the
estimated state, so commands and pushes act at once. :class:`Drive` shows it in the
browser viewer (viser): sliders for the command, a push button, start/stop, reset,
live plots of the ZMP and the CoM, and a fall indicator. Its methods
(:meth:`Drive.set_command`, :meth:`Drive.push`, ...) are what the GUI calls, so a
script or a test drives it the same way.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections import deque
from typing import Any

import numpy as np

from zmpwalk.constants import SIDES
from zmpwalk.exceptions import InvalidParameter
from zmpwalk.online.commands import Command, CommandSchedule, Velocity
from zmpwalk.online.config import QpMpcConfig
from zmpwalk.online.source import OnlineWalk, walker_targets
from zmpwalk.pipeline import RunSettings
from zmpwalk.simulation.closed_loop import ClosedLoop, TickRecord
from zmpwalk.simulation.log import DIRECTIONS, Push
from zmpwalk.viewer.recording import SceneFrame

HORIZON = 3600.0
"""longest drive before a reset [s]"""


class LiveCommand(CommandSchedule):
    """The command of a live drive: the last one set, held until the next."""

    def __init__(self) -> None:
        super().__init__([Command(0.0, 0.0, 0.0, 0.0)])
        self.value = Velocity(0.0, 0.0, 0.0)

    def at(self, t: float) -> Velocity:
        return self.value


class LiveRun:
    """The closed loop of ``robot`` under a live command, one controller tick per :meth:`step`."""

    def __init__(self, robot: Any, settings: RunSettings) -> None:
        from zmpwalk.pipeline import check_com_height, check_meshes
        from zmpwalk.simulation.mujoco_model import build_mujoco

        check_meshes(robot)  # (as a walk or stand refuses them, before any stage)
        check_com_height(settings.pattern.com_height, robot)
        self.robot = robot
        self.settings = settings.replace(pushes=())
        self.mj = build_mujoco(robot, settings.simulation)
        self._lock = threading.Lock()
        self.reset()

    def reset(self) -> None:
        """Start again from standing, at the origin, under a zero command."""
        with self._lock:
            self.command = LiveCommand()
            qp = QpMpcConfig(step_width=self.robot.description.step_width)
            walk = OnlineWalk(self.command, HORIZON, qp, stop=False)
            s = self.settings
            self.source = walker_targets(walk, s.pattern, s.recovery)
            self.loop = ClosedLoop(
                self.source, self.robot, s.controller, s.simulation, self.mj, s.sensors
            )
            self.k = 0
            self.pushes: list[Push] = []
            self.fell = False
            self.last: TickRecord | None = None

    @property
    def t(self) -> float:
        """Simulated time since the last reset [s]."""
        return self.loop.t

    def limits(self) -> Velocity:
        """Largest |vx| [m/s], |vy| [m/s], |wz| [rad/s] the step limits allow."""
        return self.source.walker.command_limits()

    def set_command(self, vx: float, vy: float, wz: float) -> None:
        """Command (vx, vy) [m/s] in the heading frame and wz [rad/s]; refused past the limits."""
        self.source.walker.set_command(vx, vy, wz)  # raises InvalidParameter with the maximum
        self.command.value = Velocity(float(vx), float(vy), float(wz))

    def push(self, impulse: float, direction: str, duration: float = 0.1) -> Push:
        """Push the base now: ``impulse`` [N s] along ``direction`` (x, -x, y, -y; world)."""
        p = Push(time=self.t, impulse=impulse, direction=direction, duration=duration)
        with self._lock:
            self.pushes.append(p)
        return p

    def step(self) -> TickRecord:
        """One controller tick (5 ms), then the physics until the next; nothing after a fall."""
        with self._lock:
            if self.fell and self.last is not None:
                return self.last
            if self.k >= self.source.t.shape[0] - 1:
                raise InvalidParameter("duration", f"a drive lasts at most {HORIZON:g} s: reset")
            record = self.loop.step(self.k, tuple(self.pushes))
            self.k += 1
            self.fell = record.fell
            self.last = record
            return record

    def frame(self, record: TickRecord) -> SceneFrame:
        """What the viewer shows of ``record``: the simulated robot, its feet, ZMP, CoM, pushes."""
        q = np.concatenate([record.base_position, record.base_quaternion, record.joints])
        feet = self.source.walker.feet()
        planned: dict[str, np.ndarray] = {
            s: np.array([feet[s].x, feet[s].y, 0.0, feet[s].yaw]) for s in SIDES
        }
        active = [p for p in self.pushes if p.time <= record.t < p.time + p.duration + 0.3]
        return SceneFrame(
            t=record.t,
            q=q,
            com=record.com_true,
            com_ref=np.array([*record.com_ref, self.source.com_height]),
            zmp_ref=record.zmp_ref,
            zmp=record.zmp_measured,
            feet=planned,
            contact=tuple(s for j, s in enumerate(SIDES) if record.normal_force[j] > 10.0),
            forces={s: float(record.normal_force[j]) for j, s in enumerate(SIDES)},
            pushes=[(np.array(DIRECTIONS[p.direction]), p.impulse) for p in active],
            margin=None if np.isnan(record.margin) else record.margin,
        )


class Drive:
    """:class:`LiveRun` in the browser viewer, with its controls; :meth:`run` steps it."""

    PLOT_SECONDS = 5.0

    def __init__(
        self, robot: Any, settings: RunSettings, port: int = 0, host: str = "127.0.0.1"
    ) -> None:
        import viser

        from zmpwalk.viewer.scene import Scene

        self.live = LiveRun(robot, settings)
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.host, self.port = host, int(self.server.get_port())
        self.scene = Scene(self.server, robot, settings.pattern.sole)
        self.server.on_client_connect(self.scene.point_camera)
        self.running = True
        n = round(self.PLOT_SECONDS / self.live.source.dt / 4)
        self._history: deque[tuple[float, ...]] = deque(maxlen=n)
        self._gui()

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}"

    # ------------------------------------------------------------- control API
    def set_command(self, vx: float, vy: float, wz: float) -> None:
        """Command (vx, vy) [m/s] heading frame, wz [rad/s] (as the sliders do)."""
        self.live.set_command(vx, vy, wz)

    def push(self, impulse: float, direction: str) -> None:
        """Push the robot now (as the push button does)."""
        self.live.push(impulse, direction)

    def start(self) -> None:
        self.running = True

    def stop(self) -> None:
        self.running = False

    def reset(self) -> None:
        """Back to standing at the origin (as the reset button does)."""
        self.live.reset()
        self._history.clear()
        for slider in self._sliders:
            slider.value = 0.0  # type: ignore[misc]

    # ------------------------------------------------------------------ loop
    def run(self, duration: float | None = None, realtime: bool = True) -> None:
        """Step the loop for ``duration`` simulated seconds (None: until Ctrl-C).

        ``realtime`` throttles it to the wall clock; without, it runs as fast as it can.
        """
        start_wall, start_sim = time.perf_counter(), self.live.t
        while duration is None or self.live.t - start_sim < duration:
            if not self.running or self.live.fell:
                self._show_state()
                time.sleep(0.05)
                start_wall, start_sim = time.perf_counter(), self.live.t
                if duration is not None and self.live.fell:
                    return
                continue
            record = self.live.step()
            if self.live.k % 4 == 0:
                self._show(record)
            if realtime:
                ahead = (self.live.t - start_sim) - (time.perf_counter() - start_wall)
                if ahead > 0:
                    time.sleep(ahead)

    def close(self) -> None:
        self.server.stop()

    # ------------------------------------------------------------------- GUI
    def _gui(self) -> None:
        gui = self.server.gui
        vx, vy, wz = self.live.limits()
        self._sliders = [
            gui.add_slider("vx [m/s]", -vx, vx, 0.01, 0.0),
            gui.add_slider("vy [m/s]", -vy, vy, 0.01, 0.0),
            gui.add_slider("wz [rad/s]", -wz, wz, 0.01, 0.0),
        ]
        for slider in self._sliders:
            slider.on_update(lambda _: self._command_from_sliders())
        self._impulse = gui.add_number("push [N s]", 15.0, min=0.0, max=200.0, step=1.0)
        self._direction = gui.add_dropdown("push along", tuple(DIRECTIONS), initial_value="x")
        gui.add_button("push").on_click(
            lambda _: self.push(float(self._impulse.value), str(self._direction.value))
        )
        run = gui.add_button("start / stop")
        run.on_click(lambda _: self.stop() if self.running else self.start())
        gui.add_button("reset").on_click(lambda _: self.reset())
        self._state = gui.add_markdown("standing")
        empty = (np.zeros(1),) * 5
        series = (
            {"label": "t [s]"},
            {"label": "ZMP x [m]", "stroke": "green"},
            {"label": "ZMP y [m]", "stroke": "red"},
            {"label": "CoM x [m]", "stroke": "orange"},
            {"label": "CoM y [m]", "stroke": "blue"},
        )
        self._plot = gui.add_uplot(empty, series, title="ZMP and CoM (world)", aspect=1.6)  # type: ignore[arg-type]

    def _command_from_sliders(self) -> None:
        try:
            self.set_command(*(float(s.value) for s in self._sliders))
        except InvalidParameter as err:
            self._state.content = f"**command refused**: {err}"

    def _show(self, record: TickRecord) -> None:
        self.scene.update(self.live.frame(record))
        z = record.zmp_measured
        self._history.append((record.t, z[0], z[1], *record.com_true[:2]))
        data = np.array(self._history).T
        self._plot.data = tuple(np.ascontiguousarray(row) for row in data)
        self._show_state()

    def _show_state(self) -> None:
        if self.live.fell:
            self._state.content = f"**FELL** at {self.live.t:.2f} s: press reset"
        else:
            state = "walking" if self.running else "stopped"
            vx, vy, wz = self.live.command.value
            self._state.content = (
                f"{state}, t = {self.live.t:.1f} s, command ({vx:.2f}, {vy:.2f}, {wz:.2f})"
            )


_KEYS = {265: (0.05, 0.0, 0.0), 264: (-0.05, 0.0, 0.0), 263: (0.0, 0.0, 0.1), 262: (0.0, 0.0, -0.1)}
"""GLFW key codes of the arrow keys -> command change (up/down: vx, left/right: wz)"""


def desktop_problem() -> str | None:
    """Why MuJoCo's passive viewer cannot open a window here (None when it can): GLFW,
    which it opens its window with, must initialize (a display: X11 or Wayland)."""
    import warnings

    try:
        import glfw
    except ImportError as err:  # (installed with mujoco's viewer)
        return f"GLFW is missing ({err.name})"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # glfw warns as it fails; the reason is said below
        if not glfw.init():
            shown = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
            where = (
                f"display {shown!r} unreachable" if shown else "DISPLAY and WAYLAND_DISPLAY unset"
            )
            return f"GLFW cannot open a window ({where})"
        glfw.terminate()
    return None


def drive_in_mujoco(live: LiveRun, impulse: float = 15.0) -> None:
    """The same live drive in MuJoCo's own passive viewer (a desktop with a display).

    Arrow keys: up/down change vx by 0.05 m/s, left/right wz by 0.1 rad/s; P pushes
    ``impulse`` [N s] along x; R resets; closing the window ends the drive.
    """
    import mujoco.viewer

    state = {"reset": False}

    def on_key(key: int) -> None:
        if key in _KEYS:
            vx, vy, wz = (a + b for a, b in zip(live.command.value, _KEYS[key], strict=True))
            with contextlib.suppress(InvalidParameter):  # at the limit: keep the last command
                live.set_command(vx, vy, wz)
        elif key == ord("P"):
            live.push(impulse, "x")
        elif key == ord("R"):
            state["reset"] = True

    while True:
        with mujoco.viewer.launch_passive(live.mj.model, live.loop.data, key_callback=on_key) as v:
            start_wall, start_sim = time.perf_counter(), live.t
            while v.is_running() and not state["reset"]:
                live.step()
                v.sync()
                ahead = (live.t - start_sim) - (time.perf_counter() - start_wall)
                if ahead > 0:
                    time.sleep(ahead)
            if not state["reset"]:
                return
        live.reset()
        state["reset"] = False
