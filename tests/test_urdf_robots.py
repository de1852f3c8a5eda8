"""`robot init` on real URDFs of example-robot-data: plan, then walk in MuJoCo.

Each robot's description is written by :func:`write_description` from the URDF
alone (unedited, package:// meshes, Collada converted) and walks four steps of its
own default length (docs/robots.md gives the ten-step figures); simple_humanoid's
limits admit no walk and it is refused.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.conftest import needs_robot_data
from zmpwalk.exceptions import RobotDescriptionError
from zmpwalk.footsteps import straight
from zmpwalk.kinematics.joint_trajectory import resolve_pattern
from zmpwalk.pattern import PatternConfig, generate_pattern
from zmpwalk.pipeline import RunSettings, simulate_run
from zmpwalk.robots import TALOS, RobotModel, load_description
from zmpwalk.robots.init import write_description
from zmpwalk.robots.model import ROOT_JOINT

pytestmark = needs_robot_data

URDFS = {
    "talos": "talos_data/robots/talos_reduced.urdf",
    "icub": "icub_description/robots/icub_reduced.urdf",
    "romeo": "romeo_description/urdf/romeo.urdf",
    "simple_humanoid": "simple_humanoid_description/urdf/simple_humanoid.urdf",
}


def _erd() -> Path:
    from zmpwalk.robots.description import example_robot_data_dir

    return example_robot_data_dir()


def _walk(robot: RobotModel, steps: int = 4, length: float | None = None):
    from zmpwalk.simulation.mujoco_model import SimulationConfig

    d = robot.description
    plan = straight(steps, d.step_length if length is None else length, d.step_width)
    settings = RunSettings(
        pattern=PatternConfig(com_height=d.com_height, sole=d.soles["left"].shape),
        simulation=SimulationConfig(kp=d.servo_kp, kd=d.servo_kd),
        video=False,
    )
    return simulate_run(plan, settings, robot)


@pytest.mark.parametrize("name", ["talos", "romeo"])
def test_init_description_walks(name: str, tmp_path: Path) -> None:
    result = write_description(_erd() / URDFS[name], tmp_path / f"{name}.yaml")
    assert result.description is not None, result.notes
    robot = RobotModel(load_description(tmp_path / f"{name}.yaml"))
    d = robot.description
    assert d.derived == frozenset()  # init wrote every setting
    assert d.step_length >= 0.04 and d.max_step_length >= 2 * d.step_length
    run = _walk(robot)
    assert not run.log.fell
    assert run.planned.joints is not None
    assert run.planned.joints.errors.joint_limit_violation == 0.0
    inside = run.log.inside_margin[np.isfinite(run.log.inside_margin)]
    assert np.mean(inside >= 0.0) > 0.9


def test_icub_walks_from_init_with_its_chest_imu(tmp_path: Path) -> None:
    """iCub's IMU frame is on the chest, behind the torso joints, a half turn from its
    joint's frame: init keeps it and the estimator mounts it through the measured torso
    angles (a fixed mounting with that placement would turn the estimated base a half
    turn). Its knees point along -x of base_link, which init notes. It walks forwards
    and backwards, the estimated CoM within 2 mm RMS of MuJoCo's."""
    result = write_description(_erd() / URDFS["icub"], tmp_path / "icub.yaml")
    assert result.description is not None
    assert result.description.imu_frame == "imu_frame"
    assert any("knees point along -x of 'base_link'" in n for n in result.notes)
    assert any("wider (y) than long (x)" in n for n in result.notes)  # turned foot meshes
    robot = RobotModel(load_description(tmp_path / "icub.yaml"))
    m, d = robot.model, robot.data
    robot.update(robot.q_nominal)
    knee = d.oMi[m.getJointId("l_knee")].translation[0]
    ankle = d.oMi[m.getJointId("l_ankle_pitch")].translation[0]
    assert knee < ankle - 0.05  # pinocchio FK: the bent knee lies on the root's -x side
    # the chest IMU frame's placement in its parent joint is a half turn from its
    # orientation in the root link (pinocchio FK at q = 0): no fixed mounting reads it
    import pinocchio as pin

    q0 = pin.neutral(m)
    pin.framesForwardKinematics(m, d, q0)
    fid = m.getFrameId("imu_frame")
    assert m.frames[fid].parentJoint != ROOT_JOINT
    error = m.frames[fid].placement.rotation.T @ d.oMf[fid].rotation
    assert abs(np.linalg.norm(pin.log3(error)) - np.pi) < 1e-3
    for length in (robot.description.step_length, -robot.description.step_length):
        run = _walk(robot, length=length)
        assert not run.log.fell
        assert run.planned.joints is not None
        assert run.planned.joints.errors.joint_limit_violation == 0.0
        inside = run.log.inside_margin[np.isfinite(run.log.inside_margin)]
        assert np.mean(inside >= 0.0) > 0.95
        walked = run.log.com_true[-1, 0] - run.log.com_true[0, 0]
        assert abs(walked - 4 * length) < 0.3 * abs(length)
        error = run.log.com_estimate - run.log.com_true
        assert np.sqrt(np.mean(error**2, axis=0)).max() < 2e-3


def _planar_sole_x(robot_model, data, joints, hip_pitch: float, knee: float) -> tuple[float, float]:
    """Sole x ahead of the hip and the level-sole ankle pitch (hip roll, yaw 0): pinocchio FK."""
    import pinocchio as pin

    q = pin.neutral(robot_model)
    ankle = -(hip_pitch + knee)  # parallel y axes: the pitches of a level sole sum to 0
    for j, v in zip(joints, (0.0, hip_pitch, 0.0, knee, ankle, 0.0), strict=True):
        q[robot_model.joints[robot_model.getJointId(j)].idx_q] = v
    pin.framesForwardKinematics(robot_model, data, q)
    sole = data.oMf[robot_model.getFrameId("r_ankle")].translation
    hip = data.oMi[robot_model.getJointId(joints[0])].translation
    return float(sole[0] - hip[0]), ankle


def test_simple_humanoid_is_refused_naming_the_knee_and_the_ankle(tmp_path: Path) -> None:
    """Its URDF's right knee and right ankle pitch both allow only >= 0 about +y: a level
    right sole under the hip needs the ankle < 0 (pinocchio FK here), so init asks and
    load refuses; the message names the ankle value."""
    import pinocchio as pin

    path = tmp_path / "simple.yaml"
    result = write_description(_erd() / URDFS["simple_humanoid"], path)
    assert result.description is None
    assert any("has no collision geometry" in n for n in result.notes)
    ask = next(n for n in result.notes if "no bent-knee posture of the right leg" in n)
    found = re.search(r"'RLEG_ANKLE_P' at (-?[0-9.]+) rad, below its lower limit 0", ask)
    assert found, ask
    model = pin.buildModelFromUrdf(str(_erd() / URDFS["simple_humanoid"]))
    data = model.createData()
    joints = [f"RLEG_{n}" for n in ("HIP_R", "HIP_P", "HIP_Y", "KNEE", "ANKLE_P", "ANKLE_R")]
    lo, hi = -0.5, 0.5  # the hip pitch that puts the sole under the hip, knee 0.4 rad
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        x, _ = _planar_sole_x(model, data, joints, mid, 0.4)
        lo, hi = (mid, hi) if x > 0 else (lo, mid)  # x falls as the hip pitch grows
    x, ankle = _planar_sole_x(model, data, joints, lo, 0.4)
    assert abs(x) < 1e-9 and ankle < 0.0
    assert abs(ankle - float(found.group(1))) < 0.01
    with pytest.raises(RobotDescriptionError, match=r"right leg .*'RLEG_KNEE' in \[0, 2\.618\]"):
        load_description(path)


def test_talos_parent_offset_soles_plan_as_its_sole_links(tmp_path: Path) -> None:
    """Unedited talos_reduced.urdf + soles from leg_*_6_link and the URDF's sole-joint
    offset (read from the XML) = the description naming left_sole_link (1e-9 m)."""
    data = yaml.safe_load(TALOS.read_text())
    root = ET.parse(load_description(TALOS).urdf).getroot()
    for side in ("left", "right"):
        joint = next(
            j
            for j in root.findall("joint")
            if j.find("child") is not None and j.find("child").get("link") == f"{side}_sole_link"
        )
        s = data["soles"][side]
        data["soles"][side] = {
            "parent": joint.find("parent").get("link"),
            "offset": [float(x) for x in joint.find("origin").get("xyz").split()],
            "rpy": [float(x) for x in (joint.find("origin").get("rpy") or "0 0 0").split()],
            "length": s["length"], "width": s["width"], "ankle_ft_frame": s["ankle_ft_frame"],
        }  # fmt: skip
        for limb in data["limbs"]:
            if limb["end_frame"] == f"{side}_sole_link":
                limb["end_frame"] = f"{side}_sole"
    path = tmp_path / "talos.yaml"
    path.write_text(yaml.safe_dump(data))
    made, given = RobotModel(load_description(path)), RobotModel(load_description(TALOS))
    cfg = PatternConfig(com_height=0.875, sole=given.description.soles["left"].shape)
    pattern = generate_pattern(straight(2, 0.2, 0.2), cfg)
    a, b = resolve_pattern(pattern, made), resolve_pattern(pattern, given)
    assert np.max(np.abs(a.q[:, :3] - b.q[:, :3])) < 1e-9
    assert np.max(np.abs(a.q - b.q)) < 1e-9


def test_icub_sidesteps_within_its_derived_width_and_is_refused_past_it(tmp_path: Path) -> None:
    """iCub's legs (hip roll limit 0.30 rad) hold a far narrower stance than the default
    0.45 m plan limit: init derives max_step_width from a sidestep's resolution, the
    online walker's vy limit follows from it, and an online sidestep walk at that limit
    resolves inside the joint limits and walks; the default width lets a 0.15 m/s command
    through to a joint-limit refusal at resolution."""
    from zmpwalk.exceptions import KinematicsError
    from zmpwalk.footsteps.footstep import StepLimits
    from zmpwalk.online.commands import CommandSchedule
    from zmpwalk.online.config import QpMpcConfig
    from zmpwalk.online.source import OnlineWalk
    from zmpwalk.online.walker import OnlineWalker
    from zmpwalk.simulation.mujoco_model import SimulationConfig

    result = write_description(_erd() / URDFS["icub"], tmp_path / "icub.yaml")
    assert result.description is not None
    assert "max_step_width:" in (tmp_path / "icub.yaml").read_text()
    robot = RobotModel(load_description(tmp_path / "icub.yaml"))
    d = robot.description
    assert d.step_width < d.max_step_width < StepLimits().max_step_width
    sole = d.soles["left"].shape

    def settings(limits: StepLimits) -> RunSettings:
        return RunSettings(
            pattern=PatternConfig(com_height=d.com_height, sole=sole, limits=limits),
            simulation=SimulationConfig(kp=d.servo_kp, kd=d.servo_kd),
            video=False,
        )

    own = d.step_limits()
    qp = QpMpcConfig(com_height=d.com_height, step_width=d.step_width)
    vy_max = OnlineWalker(qp, sole=sole, limits=own).command_limits()[1]
    lo = max(own.min_step_width, sole.width + own.sole_clearance + qp.sole_margin)  # side by side
    assert vy_max == pytest.approx((d.max_step_width - lo) / (2 * 0.8))
    walk = OnlineWalk(CommandSchedule.constant(0.0, vy_max, 0.0), 6.0, qp=qp)
    run = simulate_run(walk, settings(own), robot)
    assert run.planned.joints is not None
    assert run.planned.joints.errors.joint_limit_violation == 0.0
    assert not run.log.fell
    assert run.log.com_true[-1, 1] - run.log.com_true[0, 1] > 0.1  # it walked sideways
    fast = OnlineWalk(CommandSchedule.constant(0.0, 0.15, 0.0), 6.0, qp=qp)
    with pytest.raises(KinematicsError, match="joint limits"):
        simulate_run(fast, settings(StepLimits(max_step_length=d.max_step_length)), robot)
