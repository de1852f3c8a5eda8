"""`robot init` on real URDFs of example-robot-data: plan, then walk in MuJoCo.

Each robot's description is written by :func:`write_description` from the URDF
alone (unedited, package:// meshes, Collada converted) and walks four steps of its
own default length (docs/robots.md gives the ten-step figures).
"""

from __future__ import annotations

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


def _walk(robot: RobotModel, steps: int = 4):
    from zmpwalk.simulation.mujoco_model import SimulationConfig

    d = robot.description
    plan = straight(steps, d.step_length, d.step_width)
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


def test_icub_plans_but_its_mujoco_walk_is_not_solved(tmp_path: Path) -> None:
    """iCub's description plans within its limits; in MuJoCo it falls while standing
    (known: the URDF's right leg has zero inertias; not solved here)."""
    result = write_description(_erd() / URDFS["icub"], tmp_path / "icub.yaml")
    assert result.description is not None
    assert any("wider (y) than long (x)" in n for n in result.notes)  # turned foot meshes
    robot = RobotModel(load_description(tmp_path / "icub.yaml"))
    d = robot.description
    cfg = PatternConfig(com_height=d.com_height, sole=d.soles["left"].shape)
    traj = resolve_pattern(generate_pattern(straight(2, d.step_length, d.step_width), cfg), robot)
    assert traj.errors.joint_limit_violation == 0.0


def test_simple_humanoid_is_refused_naming_the_knee(tmp_path: Path) -> None:
    """Its URDF limits forbid a bent right knee with a level foot: init asks, load refuses."""
    path = tmp_path / "simple.yaml"
    result = write_description(_erd() / URDFS["simple_humanoid"], path)
    assert result.description is None
    assert any(
        "ASK: nominal_posture: no bent-knee posture of the right leg" in n for n in result.notes
    )
    assert any("has no collision geometry" in n for n in result.notes)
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
