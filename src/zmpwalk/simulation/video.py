"""Offscreen video of a simulation: MP4 (H.264 through imageio-ffmpeg's ffmpeg) or GIF.

Rendering needs an OpenGL context without a display: ``MUJOCO_GL=egl`` (the
CLI's default) or ``osmesa``. MuJoCo reads ``MUJOCO_GL`` once, when it is first
imported, and that import raises on a value it does not know: call
:func:`gl_backend_problem` before anything imports MuJoCo. When no context can
be made, :func:`make_recorder` returns None and the reason, which the caller
states in one line.

During the simulation the recorder only copies the state at the video's frame
rate; :meth:`VideoRecorder.write` renders the frames afterwards (rendering inside
the loop, software OpenGL on a machine without a GPU, slowed the closed loop and
its real-time factor) and streams them to the encoder as they come. The scene is
drawn without shadows and without multisampling: with llvmpipe (software
OpenGL) they were 90 % of the cost of a frame (see docs/simulation.md).

This module imports MuJoCo only inside its functions, so that importing it does
not choose the OpenGL backend.
"""

from __future__ import annotations

import os
import platform
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import mujoco

FPS = 20.0
"""frames per second of simulated time (each frame costs ~9 ms of software rendering)"""
SIZE = (480, 360)
"""width, height [pixels]"""

_OFF = ("disable", "disabled", "off", "false", "0")
_DEFAULT = ("", "enable", "enabled", "on", "true", "1")
_BACKENDS = {"Linux": ("egl", "osmesa", "glx", "glfw"), "Windows": ("wgl", "glfw")}
_rejected: list[str] = []  # the invalid MUJOCO_GL replaced by "disable", once


def gl_backend_problem() -> str | None:
    """Why MuJoCo will not render offscreen with this ``MUJOCO_GL``, or None.

    A value MuJoCo does not know (``MUJOCO_GL=foo``) makes ``import mujoco``
    raise. Called before MuJoCo is imported, this function then sets
    ``MUJOCO_GL=disable``, so that MuJoCo imports and simulates without
    rendering, and keeps returning the note. Once MuJoCo is imported, its
    backend is chosen and the variable no longer matters: None.
    """
    if _rejected:
        return _not_a_backend(_rejected[0])
    value = os.environ.get("MUJOCO_GL", "")
    key = value.strip().lower()
    if key in _OFF:
        return f"MUJOCO_GL={value}: rendering is disabled"
    if key in _DEFAULT or key in _backends() or "mujoco" in sys.modules:
        return None
    _rejected.append(value)
    os.environ["MUJOCO_GL"] = "disable"
    return _not_a_backend(value)


def _backends() -> tuple[str, ...]:
    return _BACKENDS.get(platform.system(), ("cgl", "glfw"))


def _not_a_backend(value: str) -> str:
    return f"MUJOCO_GL={value} is not an OpenGL backend of MuJoCo; known: {', '.join(_backends())}"


def mp4_available() -> bool:
    """Whether imageio-ffmpeg (it ships an ffmpeg binary) is installed."""
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True


class VideoRecorder:
    """Copies the state at ``fps`` from a running simulation; renders and encodes it after.

    Called as ``recorder(model, data)`` at every control tick.
    """

    def __init__(
        self, model: mujoco.MjModel, body: int, fps: float = FPS, size: tuple[int, int] = SIZE
    ) -> None:
        import mujoco

        quality = model.vis.quality
        samples = quality.offsamples
        quality.offsamples = 0  # the context reads it once, when made
        try:
            self.renderer = mujoco.Renderer(model, height=size[1], width=size[0])
        finally:
            quality.offsamples = samples
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self.camera.trackbodyid = body
        self.camera.distance = 2.6
        self.camera.azimuth = 120.0
        self.camera.elevation = -15.0
        self.fps = fps
        self.period = 1.0 / fps
        self.next_time = 0.0
        self.model = model
        self.states: list[np.ndarray] = []  # qpos at each frame time

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if data.time + 1e-9 < self.next_time:
            return
        self.next_time += self.period
        self.states.append(data.qpos.copy())

    def frames(self) -> Iterator[np.ndarray]:
        """The recorded states as RGB frames (height, width, 3), one at a time."""
        import mujoco

        data = mujoco.MjData(self.model)
        for qpos in self.states:
            data.qpos[:] = qpos
            mujoco.mj_forward(self.model, data)
            self.renderer.update_scene(data, camera=self.camera)
            yield self.renderer.render()

    def write(self, path: Path) -> Path | None:
        """Render and write the video; the path written, or None without frames.

        ``path`` ending in ``.mp4``: an MP4 when imageio-ffmpeg is installed, else a
        GIF beside it (``.gif``); any other suffix: a GIF at ``path``. The
        renderer is closed afterwards: one write per recorder.
        """
        if not self.states:
            return None
        try:
            if path.suffix.lower() == ".mp4" and mp4_available():
                _encode(path, lambda tmp: write_mp4(tmp, self.frames(), self.fps))
                return path
            gif = path if path.suffix.lower() != ".mp4" else path.with_suffix(".gif")
            _encode(gif, lambda tmp: write_gif(tmp, self.frames(), self.fps))
            return gif
        finally:
            self.renderer.close()


def _encode(path: Path, write: Any) -> None:
    """``write(tmp)`` to a temporary file beside ``path``, then move it to ``path``."""
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    try:
        write(tmp)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def write_mp4(path: Path, frames: Iterator[np.ndarray], fps: float) -> None:
    """H.264 MP4 (yuv420p, plays in browsers), each frame piped to ffmpeg as it comes."""
    import imageio_ffmpeg

    first = next(frames)
    height, width = first.shape[:2]
    writer = imageio_ffmpeg.write_frames(
        str(path),
        (width, height),
        fps=fps,
        codec="libx264",
        quality=None,
        macro_block_size=2,
        ffmpeg_log_level="error",
        output_params=["-preset", "veryfast", "-crf", "23", "-movflags", "+faststart"],
    )
    writer.send(None)  # starts ffmpeg
    try:
        writer.send(np.ascontiguousarray(first))
        for frame in frames:
            writer.send(np.ascontiguousarray(frame))
    finally:
        writer.close()


def write_gif(path: Path, frames: Iterator[np.ndarray], fps: float) -> None:
    """Animated GIF, every frame mapped to one palette (made from the first frame)."""
    from PIL import Image

    first = Image.fromarray(next(frames))
    palette = first.quantize(colors=255, method=Image.Quantize.MEDIANCUT)

    def indexed(image: Image.Image) -> Image.Image:
        return image.quantize(palette=palette, dither=Image.Dither.NONE)

    images = [indexed(first), *(indexed(Image.fromarray(f)) for f in frames)]
    images[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=round(1000 / fps),
        loop=0,
    )


def make_recorder(model: mujoco.MjModel, body: int) -> tuple[VideoRecorder | None, str]:
    """A recorder, or None and the reason when offscreen rendering is unavailable."""
    problem = gl_backend_problem()
    if problem is not None:
        return None, problem
    backend = os.environ.get("MUJOCO_GL", "glfw")
    try:
        return VideoRecorder(model, body), backend
    except Exception as err:  # no GL context of this kind on this machine
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        return None, f"MUJOCO_GL={backend}: {first}"
