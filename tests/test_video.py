"""The video: the OpenGL backend check, recording at the frame rate, MP4 and GIF files."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import mujoco
import numpy as np
import pytest

from zmpwalk.simulation import video

BOX = """
<mujoco>
  <worldbody>
    <light pos="0 0 3"/>
    <geom type="plane" size="2 2 0.1" rgba="0.8 0.8 0.8 1"/>
    <body name="box" pos="0 0 1">
      <freejoint/>
      <geom type="box" size="0.1 0.1 0.1" rgba="0.8 0.2 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
"""


def run_python(code: str, gl: str | None) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    if gl is not None:
        env["MUJOCO_GL"] = gl
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_an_unknown_backend_breaks_the_mujoco_import() -> None:
    """Why gl_backend_problem exists: MuJoCo's import raises on MUJOCO_GL=foo."""
    result = run_python("import mujoco", "foo")
    assert result.returncode != 0
    assert "MUJOCO_GL" in result.stderr


def test_unknown_backend_gives_a_note_and_mujoco_still_simulates() -> None:
    code = f"""
        import os
        from zmpwalk.simulation.video import gl_backend_problem, make_recorder
        note = gl_backend_problem()
        import mujoco
        m = mujoco.MjModel.from_xml_string({BOX!r})
        d = mujoco.MjData(m)
        for _ in range(100):
            mujoco.mj_step(m, d)
        recorder, why = make_recorder(m, 1)
        print(repr(note))
        print(repr(why))
        print(os.environ["MUJOCO_GL"], recorder is None, d.qpos[2] < 1.0)
    """
    result = run_python(code, "foo")
    assert result.returncode == 0, result.stderr
    note, why, last = result.stdout.splitlines()
    assert "MUJOCO_GL=foo" in note and "\\n" not in note
    assert why == note  # make_recorder gives the same one-line reason
    assert last == "disable True True"  # no recorder; the box fell


@pytest.mark.parametrize(("gl", "expected"), [("egl", "None"), ("disable", "disabled")])
def test_known_backends(gl, expected) -> None:
    code = """
        from zmpwalk.simulation.video import gl_backend_problem
        print(gl_backend_problem())
    """
    result = run_python(code, gl)
    assert result.returncode == 0, result.stderr
    assert expected in result.stdout


@pytest.fixture
def box():
    model = mujoco.MjModel.from_xml_string(BOX)
    return model, mujoco.MjData(model)


@pytest.fixture
def recorder(box):
    model, _ = box
    made, why = video.make_recorder(model, model.body("box").id)
    if made is None:
        pytest.skip(f"offscreen rendering unavailable: {why}")
    return made


def run_box(recorder, box, duration: float, dt: float = 0.005) -> list[float]:
    """Call the recorder at every tick of ``dt``; the times at which it kept a state."""
    model, data = box
    kept = []
    while data.time < duration - 1e-12:
        before = len(recorder.states)
        recorder(model, data)
        if len(recorder.states) > before:
            kept.append(data.time)
        for _ in range(round(dt / model.opt.timestep)):
            mujoco.mj_step(model, data)
    return kept


def test_recorder_keeps_one_state_per_frame_period(recorder, box) -> None:
    kept = run_box(recorder, box, 0.5, dt=0.006)
    # ticks every 6 ms, a frame every 1/FPS: the first tick at or after each k / FPS
    period = 1.0 / video.FPS
    ticks = 0.006 * np.arange(84)  # the ticks before 0.5 s
    expected = [ticks[ticks >= k * period - 1e-9][0] for k in range(int(0.498 / period) + 1)]
    np.testing.assert_allclose(kept, expected, atol=1e-9)
    assert (
        box[0].vis.quality.offsamples == mujoco.MjModel.from_xml_string(BOX).vis.quality.offsamples
    )


def test_mp4_holds_every_frame(recorder, box, tmp_path) -> None:
    if not video.mp4_available():
        pytest.skip("imageio-ffmpeg is not installed")
    import imageio_ffmpeg

    run_box(recorder, box, 0.4)
    n = len(recorder.states)
    first = next(recorder.frames())
    path = recorder.write(tmp_path / "walk.mp4")
    assert path == tmp_path / "walk.mp4"
    assert [p.name for p in tmp_path.iterdir()] == ["walk.mp4"]  # no temporary left
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = reader.__next__()
    assert tuple(meta["size"]) == video.SIZE
    assert meta["fps"] == pytest.approx(video.FPS)
    frames = [np.frombuffer(f, np.uint8).reshape(video.SIZE[1], video.SIZE[0], 3) for f in reader]
    assert len(frames) == n
    # lossy, but the same picture: mean error of a few grey levels
    assert np.abs(frames[0].astype(float) - first).mean() < 4.0


def test_gif_holds_every_frame(recorder, box, tmp_path) -> None:
    from PIL import Image

    run_box(recorder, box, 0.3)
    n = len(recorder.states)
    first = next(recorder.frames())
    path = recorder.write(tmp_path / "walk.gif")
    assert path == tmp_path / "walk.gif"
    with Image.open(path) as gif:
        assert gif.n_frames == n
        assert gif.info["duration"] == round(1000 / video.FPS)
        assert gif.size == video.SIZE
        decoded = np.asarray(gif.convert("RGB"), dtype=float)
    assert np.abs(decoded - first).mean() < 4.0  # 255 colours, no dithering


def test_gif_beside_when_mp4_cannot_be_written(recorder, box, tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(video, "mp4_available", lambda: False)
    run_box(recorder, box, 0.1)
    assert recorder.write(tmp_path / "walk.mp4") == tmp_path / "walk.gif"
    assert (tmp_path / "walk.gif").stat().st_size > 0


def test_nothing_written_without_frames(recorder, tmp_path) -> None:
    assert recorder.write(tmp_path / "walk.mp4") is None
    assert not any(tmp_path.iterdir())
