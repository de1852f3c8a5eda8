"""The replay viewer: a real viser server on a free port, driven by a recorded walk."""

from __future__ import annotations

import csv
import json
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from browser import recorded_walk

pytest.importorskip("viser", reason="viser is not installed (pip install viser)")


def _rows(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, encoding="utf-8", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        rows = [[float(v) for v in row] for row in reader if row]
    return header, np.array(rows)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return recorded_walk(tmp_path_factory)


def test_viewer_serves_and_poses_the_robot_as_sim_joints_csv(run_dir: Path) -> None:
    from zmpwalk.viewer import serve_replay

    header, joints = _rows(run_dir / "sim_joints.csv")  # a simulated run: the robot as MuJoCo's
    sim_header, sim = _rows(run_dir / "sim.csv")
    viewer = serve_replay(run_dir, port=0, open_browser=False)
    try:
        assert viewer.port > 0 and viewer.host == "127.0.0.1"
        with urllib.request.urlopen(viewer.url, timeout=10) as resp:
            assert resp.status == 200
            assert b"<html" in resp.read(4096).lower()
        assert viewer.scene.urdf is not None  # the robot drawn from its URDF
        poses = []
        for k in (joints.shape[0] // 3, (2 * joints.shape[0]) // 3):
            row = dict(zip(header, joints[k], strict=True))
            shown = viewer.set_time(row["t"])
            assert shown == pytest.approx(row["t"])
            position, wxyz = viewer.scene.base_pose()
            np.testing.assert_allclose(
                position, [row["base_x"], row["base_y"], row["base_z"]], atol=1e-9
            )
            np.testing.assert_allclose(
                wxyz, [row["base_qw"], row["base_qx"], row["base_qy"], row["base_qz"]], atol=1e-9
            )
            values = viewer.scene.joint_values()
            names = header[8:]
            assert set(values) == set(names)
            np.testing.assert_allclose([values[n] for n in names], joints[k, 8:], atol=1e-9)
            # the ZMP reference marker sits at sim.csv's reference of the same instant
            s = dict(zip(sim_header, sim[int(np.searchsorted(sim[:, 0], row["t"]))], strict=True))
            np.testing.assert_allclose(
                viewer.scene._zmp_ref.position, [s["zmp_ref_x"], s["zmp_ref_y"], 0.0], atol=1e-9
            )
            poses.append(joints[k, 8:])
        assert np.max(np.abs(poses[0] - poses[1])) > 0.05  # the legs moved between the two
    finally:
        viewer.close()


def test_replay_without_simulation_or_robot(tmp_path: Path, run_dir: Path) -> None:
    """A plan without joints.csv: the scene draws the feet, CoM and ZMP, no robot."""
    from zmpwalk.viewer import RecordedRun, ReplayViewer

    for name in ("trajectory.csv", "summary.json"):
        (tmp_path / name).write_bytes((run_dir / name).read_bytes())
    summary = json.loads((tmp_path / "summary.json").read_text())
    summary.pop("simulation")
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    run = RecordedRun(tmp_path)
    assert run.robot is None and run.sim is None
    viewer = ReplayViewer(run, port=0)
    try:
        viewer.set_time(1.5)
        assert viewer.robot_configuration() is None
        frame = viewer.scene.last_frame
        assert frame is not None and frame.support is not None
        np.testing.assert_allclose(viewer.scene._com.position, frame.com, atol=1e-9)
    finally:
        viewer.close()


@pytest.fixture(scope="module")
def pushed_stand(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A stand pushed 25 N s forward at 1 s: it steps (the plan stands still)."""
    from click.testing import CliRunner

    from zmpwalk.cli import app

    out = tmp_path_factory.mktemp("pushed") / "stand"
    args = ["stand", "--duration", "3", "--push-time", "1", "--push-impulse", "25",
            "--push-direction", "x", "--no-video", "--no-report", "--out", str(out)]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    return out


def test_sim_joints_csv_is_the_simulated_robot(pushed_stand: Path) -> None:
    """Pinocchio's forward kinematics of sim_joints.csv puts the soles where MuJoCo's
    sites were (sim.csv), a recovery step away from where the plan keeps them. The two
    agree to 1e-5 m at rest; a moving sole differs by its travel over one 1 ms physics
    step (sim.csv's sites are computed before MuJoCo's last step integrates the joints)."""
    import pinocchio as pin

    from zmpwalk.robots import load_robot

    robot = load_robot("bundled")
    header, rows = _rows(pushed_stand / "sim_joints.csv")
    sim_header, sim = _rows(pushed_stand / "sim.csv")
    np.testing.assert_array_equal(rows[:, 0], sim[:, 0])
    m, d = robot.model, robot.model.createData()
    col = {n: j for j, n in enumerate(sim_header)}
    errors = []
    for k in range(rows.shape[0]):
        q = np.array(robot.q_nominal, dtype=float)
        q[:7] = rows[k, 1:8]
        for j, name in enumerate(header[8:]):
            q[m.joints[m.getJointId(name)].idx_q] = rows[k, 8 + j]
        pin.framesForwardKinematics(m, d, q)
        for side in ("left", "right"):
            p = d.oMf[robot.sole_frame_ids[side]].translation
            mujoco_xy = sim[k, [col[f"sole_{side}_x"], col[f"sole_{side}_y"]]]
            errors.append(float(np.linalg.norm(p[:2] - mujoco_xy)))
    assert np.median(errors) < 1e-5 and max(errors) < 2e-3
    _, plan = _rows(pushed_stand / "joints.csv")
    assert np.max(np.abs(rows[-1, 1:3] - plan[-1, 1:3])) > 0.05  # the base stepped away


def test_the_replay_shows_the_simulated_robot_and_soles(pushed_stand: Path, tmp_path) -> None:
    from zmpwalk.viewer import RecordedRun

    _, rows = _rows(pushed_stand / "sim_joints.csv")
    sim_header, sim = _rows(pushed_stand / "sim.csv")
    col = {n: j for j, n in enumerate(sim_header)}
    run = RecordedRun(pushed_stand)
    k = rows.shape[0] - 1
    frame = run.frame_at(rows[k, 0])
    np.testing.assert_allclose(frame.q[:7], rows[k, 1:8], atol=1e-9)
    for side in ("left", "right"):
        np.testing.assert_allclose(
            frame.feet[side][[0, 1, 3]],
            sim[k, [col[f"sole_{side}_x"], col[f"sole_{side}_y"], col[f"sole_{side}_yaw"]]],
            atol=1e-9,
        )
    # a folder without sim_joints.csv (written before it) replays the plan's robot, and
    # so does one whose sim_joints.csv records other ticks than its sim.csv
    for name in ("trajectory.csv", "joints.csv", "sim.csv", "summary.json"):
        (tmp_path / name).write_bytes((pushed_stand / name).read_bytes())
    _, plan = _rows(pushed_stand / "joints.csv")
    stale = (pushed_stand / "sim_joints.csv").read_text().splitlines()[:-10]
    for sim_joints in (None, "\n".join(stale) + "\n"):
        if sim_joints is not None:
            (tmp_path / "sim_joints.csv").write_text(sim_joints)
        old = RecordedRun(tmp_path)
        assert not old.simulated_pose
        np.testing.assert_allclose(old.frame_at(rows[k, 0]).q[:7], plan[-1, 1:8], atol=1e-9)


def test_a_report_whose_robot_moved_says_so_in_one_note_line(tmp_path: Path, run_dir: Path) -> None:
    """The run's description gone: the report is written without the robot, and the
    command line says so in a note, not a Python warning with its source line."""
    import shutil

    from click.testing import CliRunner

    from zmpwalk.cli import app

    shutil.copytree(run_dir, tmp_path / "run")
    path = tmp_path / "run" / "summary.json"
    summary = json.loads(path.read_text())
    summary["robot"]["description"] = str(tmp_path / "gone" / "robot.yaml")
    path.write_text(json.dumps(summary))
    result = CliRunner().invoke(app, ["report", str(tmp_path / "run")])
    assert result.exit_code == 0, result.output
    notes = [line for line in result.output.splitlines() if "note:" in line]
    assert len(notes) == 1 and "replaying without the robot" in notes[0]
    assert "UserWarning" not in result.output and "warnings.warn" not in result.output
    assert (tmp_path / "run" / "report.html").is_file()
