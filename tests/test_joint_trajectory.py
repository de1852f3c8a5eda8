"""Pattern to joints: forward kinematics of the result reproduces the plan."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest
from click.testing import CliRunner

from zmpwalk.cli import app
from zmpwalk.footsteps import arc, straight
from zmpwalk.kinematics.joint_trajectory import base_limb_sides, resolve_pattern
from zmpwalk.pattern import PatternConfig, generate_pattern
from zmpwalk.results.files import read_csv


def fk_errors(robot, pattern, trajectory, z_c):
    """Max CoM and sole position errors [m] and sole orientation error [rad], by plain FK."""
    m, d = robot.model, robot.data
    e_com = e_sole = e_rot = 0.0
    for k in range(0, pattern.t.shape[0], 5):
        q = trajectory.q[k]
        pin.framesForwardKinematics(m, d, q)
        c = pin.centerOfMass(m, d, q)
        target = np.array([*pattern.com[k, :2], z_c])
        e_com = max(e_com, float(np.linalg.norm(c - target)))
        for side, pose in (("left", pattern.left_foot[k]), ("right", pattern.right_foot[k])):
            M = d.oMf[robot.sole_frame_ids[side]]
            e_sole = max(e_sole, float(np.linalg.norm(M.translation - pose[:3])))
            yaw = pose[3]
            Rz = np.array(
                [[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]]
            )
            e_rot = max(e_rot, float(np.linalg.norm(pin.log3(Rz.T @ M.rotation))))
    return e_com, e_sole, e_rot


@pytest.mark.parametrize("robot_fixture", ["bundled", "talos"])
def test_standard_walk_forward_kinematics_within_1mm(request, robot_fixture) -> None:
    robot = request.getfixturevalue(robot_fixture)
    z_c = robot.description.com_height
    pattern = generate_pattern(
        straight(10, 0.2, 0.2),
        PatternConfig(com_height=z_c, sole=robot.description.soles["left"].shape),
    )
    traj = resolve_pattern(pattern, robot)
    e_com, e_sole, e_rot = fk_errors(robot, pattern, traj, z_c)
    assert e_com < 1e-3
    assert e_sole < 1e-3
    assert e_rot < 1e-3
    assert traj.errors.joint_limit_violation == 0.0
    # no jump in joint positions, at base-limb switches in particular
    steps = np.abs(np.diff(traj.q[:, 7:], axis=0)).max(axis=1)
    switches = np.flatnonzero(traj.base_limb[1:] != traj.base_limb[:-1])
    assert switches.size >= 10
    assert steps.max() < 0.05
    assert steps[switches].max() <= 3 * np.median(steps[steps > 0]) + 0.01


def test_turning_walk_resolves(bundled) -> None:
    pattern = generate_pattern(arc(6, 0.15, 0.22, 0.2), PatternConfig(com_height=0.68))
    traj = resolve_pattern(pattern, bundled)
    e_com, e_sole, e_rot = fk_errors(bundled, pattern, traj, 0.68)
    assert max(e_com, e_sole, e_rot) < 1e-3


def test_base_limb_choice() -> None:
    phase = np.array(["double", "double", "left", "left", "double", "right", "double", "double"])
    assert list(base_limb_sides(phase)) == [
        "left",
        "left",
        "left",
        "left",
        "right",
        "right",
        "right",
        "right",
    ]


def test_plan_with_robot_writes_joints(tmp_path, bundled) -> None:
    out = tmp_path / "r"
    result = CliRunner().invoke(
        app, ["plan", "--robot", "bundled", "--steps", "3", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    names, data = read_csv(out / "joints.csv")
    assert names[:8] == [
        "t",
        "base_x",
        "base_y",
        "base_z",
        "base_qx",
        "base_qy",
        "base_qz",
        "base_qw",
    ]
    assert names[8:] == list(bundled.joint_names)
    _, traj = read_csv(out / "trajectory.csv")
    assert data.shape[0] == traj.shape[0]
    np.testing.assert_allclose(np.linalg.norm(data[:, 4:8], axis=1), 1.0, atol=1e-9)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["robot"]["name"] == "zmpwalk_humanoid"
    assert summary["robot"]["mass"] == pytest.approx(bundled.mass)
    assert summary["robot"]["urdf"].endswith("humanoid.urdf")
    assert summary["ik"]["max_com_error"] < 1e-3
    assert summary["inputs"]["com_height"] == 0.68


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--robot", "nosuchrobot"], "not a file"),
        (["--robot", "bundled", "--com-height", "0.85"], "--com-height: must be below"),
        (
            ["--robot", "bundled", "--com-height", "0.72"],
            "cannot follow",
        ),  # reached, knees straight
    ],
)
def test_robot_errors_exit_2_without_files(tmp_path, args, match) -> None:
    out = tmp_path / "bad"
    result = CliRunner().invoke(app, ["plan", *args, "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert match in result.output
    assert not (out / "trajectory.csv").exists()
    assert not (out / "joints.csv").exists()
