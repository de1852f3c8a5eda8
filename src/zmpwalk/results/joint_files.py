"""joints.csv: the resolved joints, one row per sample; sim_joints.csv: the simulated
robot's, one row per controller tick, in the same columns."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from zmpwalk.kinematics.joint_trajectory import JointTrajectory
from zmpwalk.results.files import write_csv
from zmpwalk.simulation.log import SimulationLog

BASE_COLUMNS = ("t", "base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw")
"""Leading columns of joints.csv: time [s], base pose in world ([m], unit quaternion)."""


def write_joints_csv(path: Path, trajectory: JointTrajectory) -> None:
    """One row per sample: base pose in world, then every URDF joint [rad] by name."""
    data = np.column_stack([trajectory.t, trajectory.q])
    write_csv(path, BASE_COLUMNS + tuple(trajectory.joint_names), data)


def write_sim_joints_csv(path: Path, log: SimulationLog, joint_names: tuple[str, ...]) -> None:
    """The simulated robot, one row per tick: MuJoCo's base pose in world, then its
    joint angles [rad] by name (the columns of joints.csv)."""
    assert log.joints is not None and log.joints.shape[1] == len(joint_names)
    data = np.column_stack([log.t, log.base_position, log.base_quaternion, log.joints])
    write_csv(path, BASE_COLUMNS + tuple(joint_names), data)
