"""Offscreen video of a simulation (MuJoCo renderer, GIF through Pillow).

Rendering needs an OpenGL context without a display: ``MUJOCO_GL=egl`` (the
CLI's default) or ``osmesa``. When none can be made, :func:`make_recorder`
returns None and the caller says so in one line.

During the simulation the recorder only copies the state at the video's frame
rate; the frames are rendered afterwards, in :meth:`GifRecorder.write`. Rendering
inside the loop (software OpenGL on a machine without a GPU, ~60 ms a frame, with
its own threads) slowed the closed loop itself and so its real-time factor.
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np


class GifRecorder:
    """Collects frames at ``fps`` from a tracking camera and writes an animated GIF."""

    def __init__(
        self,
        model: mujoco.MjModel,
        body: int,
        fps: float = 25.0,
        size: tuple[int, int] = (480, 360),
    ) -> None:
        self.renderer = mujoco.Renderer(model, height=size[1], width=size[0])
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self.camera.trackbodyid = body
        self.camera.distance = 2.6
        self.camera.azimuth = 120.0
        self.camera.elevation = -15.0
        self.period = 1.0 / fps
        self.next_time = 0.0
        self.model = model
        self.states: list[np.ndarray] = []  # qpos at each frame time

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if data.time + 1e-9 < self.next_time:
            return
        self.next_time += self.period
        self.states.append(data.qpos.copy())

    def render(self) -> list[np.ndarray]:
        """The recorded states as RGB frames (height, width, 3)."""
        data = mujoco.MjData(self.model)
        frames = []
        for qpos in self.states:
            data.qpos[:] = qpos
            mujoco.mj_forward(self.model, data)
            self.renderer.update_scene(data, camera=self.camera)
            frames.append(self.renderer.render().copy())
        return frames

    def write(self, path: Path) -> Path | None:
        if not self.states:
            return None
        from PIL import Image

        images = [Image.fromarray(f) for f in self.render()]
        tmp = path.with_name(f".{path.name}.tmp")
        images[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            duration=round(1000 * self.period),
            loop=0,
        )
        tmp.replace(path)
        self.renderer.close()
        return path


def make_recorder(model: mujoco.MjModel, body: int) -> tuple[GifRecorder | None, str]:
    """A recorder, or None and the reason when offscreen rendering is unavailable.

    MuJoCo picks its OpenGL backend from ``MUJOCO_GL`` when it is first imported;
    the CLI sets ``egl`` unless the user chose another.
    """
    backend = os.environ.get("MUJOCO_GL", "glfw")
    try:
        return GifRecorder(model, body), backend
    except Exception as err:  # no GL context of this kind on this machine
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        return None, f"MUJOCO_GL={backend}: {first}"
