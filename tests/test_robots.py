"""Bundled robot, descriptions and their error messages."""

from __future__ import annotations

import numpy as np
import pytest

from zmpwalk.exceptions import RobotDescriptionError
from zmpwalk.robots import BUNDLED, RobotModel, load_description, load_robot


def test_bundled_robot_is_a_plausible_humanoid(bundled: RobotModel) -> None:
    m = bundled.model
    assert 30.0 <= bundled.mass <= 50.0
    q = bundled.q_nominal.copy()
    q[7:] = 0.0  # stretched
    bundled.update(q)
    sole_z = bundled.frame_pose(bundled.sole_frame_ids["left"])[0][2]
    head = bundled.data.oMi[m.getJointId("torso_yaw")].translation[2] + 0.47 + 0.09
    assert 1.2 <= head - sole_z <= 1.5
    legs = [bundled.limbs["left_leg"], bundled.limbs["right_leg"]]
    for leg in legs:
        assert len(leg.limb.joints) == 6
    for arm in ("left_arm", "right_arm"):
        assert len(bundled.limbs[arm].limb.joints) >= 3
    # every joint has position, velocity and effort limits
    assert np.all(bundled.upper[7:] > bundled.lower[7:])
    assert np.all(bundled.velocity_limit[6:] > 0)
    assert np.all(bundled.effort_limit[6:] > 0)
    # every body has a positive mass and a positive-definite inertia
    for inertia in list(m.inertias)[1:]:
        assert inertia.mass > 0
        assert np.all(np.linalg.eigvalsh(inertia.inertia) > 0)


def test_nominal_posture_gives_default_com_height(bundled: RobotModel) -> None:
    bundled.update(bundled.q_nominal)
    c = bundled.com
    sole = bundled.frame_pose(bundled.sole_frame_ids["left"])[0]
    assert c[2] - sole[2] == pytest.approx(bundled.description.com_height, abs=0.01)
    # knees bent
    knee = bundled.q_nominal[bundled.model.joints[bundled.model.getJointId("left_knee")].idx_q]
    assert knee > 0.3


def test_sole_frame_is_centre_of_the_foot_bottom(bundled: RobotModel) -> None:
    import xml.etree.ElementTree as ET

    root = ET.parse(bundled.description.urdf).getroot()
    foot = next(link for link in root.iter("link") if link.get("name") == "left_foot")
    box = foot.find("collision/geometry/box")
    origin = foot.find("collision/origin")
    size = [float(x) for x in box.get("size").split()]
    centre = np.array([float(x) for x in origin.get("xyz").split()])
    bottom = centre[2] - size[2] / 2
    joint = next(j for j in root.iter("joint") if j.get("name") == "left_sole_joint")
    sole = np.array([float(x) for x in joint.find("origin").get("xyz").split()])
    np.testing.assert_allclose(sole, [centre[0], centre[1], bottom], atol=1e-12)
    assert size[0] == bundled.description.soles["left"].shape.length
    assert size[1] == bundled.description.soles["left"].shape.width


def _write_description(tmp_path, **changes):
    import yaml

    data = yaml.safe_load(BUNDLED.read_text())
    data["urdf"] = str(BUNDLED.parent / data["urdf"])
    for key, value in changes.items():
        data[key] = value
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_missing_frame_lists_existing_frames(tmp_path) -> None:
    path = _write_description(tmp_path, base_frame="chest")
    with pytest.raises(
        RobotDescriptionError, match=r"base_frame: frame 'chest' is not in .*pelvis"
    ):
        RobotModel(load_description(path))


def test_missing_joint_lists_existing_joints(tmp_path) -> None:
    import yaml

    data = yaml.safe_load(BUNDLED.read_text())
    data["limbs"][0]["joints"][3] = "left_knee_pitch"
    path = _write_description(tmp_path, limbs=data["limbs"])
    with pytest.raises(RobotDescriptionError, match=r"joint 'left_knee_pitch' .*left_knee"):
        RobotModel(load_description(path))


def test_an_imu_frame_off_the_robot_is_refused(tmp_path) -> None:
    """pinocchio's world frame 'universe' exists in every model but hangs on no link."""
    path = _write_description(tmp_path, imu_frame="universe")
    with pytest.raises(RobotDescriptionError, match=r"imu_frame: 'universe' is a world frame"):
        RobotModel(load_description(path))


def test_both_soles_on_one_frame_are_refused(tmp_path) -> None:
    import yaml

    data = yaml.safe_load(BUNDLED.read_text())
    soles = data["soles"]
    soles["right"] = dict(soles["right"], frame=soles["left"]["frame"])
    path = _write_description(tmp_path, soles=soles)
    with pytest.raises(
        RobotDescriptionError, match=r"soles.right.frame: the same frame as the left"
    ):
        load_description(path)


def test_urdf_that_does_not_parse(tmp_path) -> None:
    """Not XML: named with its line and column; XML pinocchio cannot build (a joint
    whose parent link is missing): pinocchio's reason."""
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    path = _write_description(tmp_path, urdf=str(bad))
    with pytest.raises(RobotDescriptionError, match=r"is not valid XML \(line 1, column 34\)"):
        RobotModel(load_description(path))
    bad.write_text(
        "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='nope'/>"
        "<child link='a'/><axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' "
        "velocity='1'/></joint></robot>"
    )
    with pytest.raises(RobotDescriptionError, match="does not parse"):
        RobotModel(load_description(path))


def test_missing_description_and_urdf(tmp_path) -> None:
    with pytest.raises(RobotDescriptionError, match="not a file"):
        load_description(tmp_path / "nope.yaml")
    path = _write_description(tmp_path, urdf="nope.urdf")
    with pytest.raises(RobotDescriptionError, match="does not exist"):
        load_description(path)


def test_talos_description_loads(talos: RobotModel) -> None:
    assert talos.mass > 80
    talos.update(talos.q_nominal)
    sole = talos.frame_pose(talos.sole_frame_ids["left"])[0]
    assert talos.com[2] - sole[2] == pytest.approx(talos.description.com_height, abs=0.01)
    assert repr(load_robot("bundled")).startswith("RobotModel('zmpwalk_humanoid'")


def test_a_urdf_in_an_xml_namespace_is_a_urdf(tmp_path) -> None:
    """<robot xmlns="..."> (Drake's files): pinocchio builds it, the XML check lets it by."""
    from zmpwalk.robots import BUNDLED

    urdf = (BUNDLED.parent / "humanoid.urdf").read_text()
    spaced = urdf.replace("<robot ", '<robot xmlns="http://drake.mit.edu" ', 1)
    assert spaced != urdf
    (tmp_path / "ns.urdf").write_text(spaced)
    path = _write_description(tmp_path, urdf=str(tmp_path / "ns.urdf"))
    assert RobotModel(load_description(path)).model.nq == 26
