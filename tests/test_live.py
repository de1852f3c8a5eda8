"""Live driving through the viewer's control API: the robot in MuJoCo follows the command."""

from __future__ import annotations

import urllib.request

import numpy as np
import pytest

from zmpwalk.exceptions import InvalidParameter
from zmpwalk.pattern import PatternConfig
from zmpwalk.pipeline import RunSettings

pytest.importorskip("viser")


@pytest.fixture(scope="module")
def drive(bundled):
    from zmpwalk.viewer.live import Drive

    desc = bundled.description
    cfg = PatternConfig(com_height=desc.com_height, sole=desc.soles["left"].shape)
    d = Drive(bundled, RunSettings(pattern=cfg, video=False))
    yield d
    d.close()


def measured_velocity(drive, command, settle=3.0, window=1.6):
    """Mean CoM velocity of the simulated robot over ``window`` [s] after ``settle`` [s]."""
    drive.reset()
    drive.set_command(*command)
    drive.run(duration=settle, realtime=False)
    start = drive.live.last.com_true[:2].copy()
    drive.run(duration=window, realtime=False)
    assert not drive.live.fell
    return (drive.live.last.com_true[:2] - start) / window


def test_the_viewer_answers_http(drive) -> None:
    with urllib.request.urlopen(drive.url, timeout=10) as page:
        assert page.status == 200


@pytest.mark.parametrize(
    ("command", "axis"), [((0.2, 0.0, 0.0), 0), ((-0.15, 0.0, 0.0), 0), ((0.0, 0.1, 0.0), 1)]
)
def test_the_robot_follows_the_commanded_velocity(drive, command, axis) -> None:
    v = measured_velocity(drive, command)
    wanted = command[axis]
    assert np.sign(v[axis]) == np.sign(wanted)
    assert abs(v[axis] - wanted) <= 0.2 * abs(wanted), v


def test_a_hard_push_is_a_fall_and_reset_stands_again(drive) -> None:
    drive.reset()
    drive.run(duration=0.5, realtime=False)
    drive.push(120.0, "x")
    drive.run(duration=3.0, realtime=False)
    assert drive.live.fell
    drive.reset()
    assert not drive.live.fell and drive.live.t == 0.0
    drive.run(duration=0.5, realtime=False)
    assert not drive.live.fell


def test_a_command_past_the_limits_is_refused(drive) -> None:
    vx_max = drive.live.limits()[0]
    with pytest.raises(InvalidParameter, match="vx"):
        drive.set_command(1.5 * vx_max, 0.0, 0.0)


def test_a_drive_stands_at_the_robots_step_width_inside_its_max_step_width(tmp_path) -> None:
    """A robot whose widest stance (0.18 m) is below the walker's default step width (0.2 m)
    drives: the walker stands at the robot's step width, and its vy limit is that of the
    robot's limits and the walker's sole_margin, (0.18 - 0.12 - 0.01) / (2 x 0.8 s)."""
    import yaml

    from zmpwalk.robots import BUNDLED, RobotModel, load_description
    from zmpwalk.viewer.live import LiveRun

    data = yaml.safe_load(BUNDLED.read_text())
    data["urdf"] = str(BUNDLED.parent / "humanoid.urdf")
    data.update(step_width=0.15, max_step_width=0.18)
    (tmp_path / "narrow.yaml").write_text(yaml.safe_dump(data))
    robot = RobotModel(load_description(tmp_path / "narrow.yaml"))
    d = robot.description
    cfg = PatternConfig(com_height=d.com_height, sole=d.soles["left"].shape, limits=d.step_limits())
    live = LiveRun(robot, RunSettings(pattern=cfg, video=False))
    feet = live.source.walker.feet()
    assert feet["left"].y - feet["right"].y == pytest.approx(0.15)
    assert live.limits()[1] == pytest.approx((0.18 - 0.12 - 0.01) / 1.6)
    for _ in range(100):
        live.step()
    assert not live.fell
