"""Descriptions from a URDF: created sole frames, derived settings, joint limits, init and check."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

from zmpwalk.exceptions import KinematicsError, RobotDescriptionError
from zmpwalk.footsteps import sideways, straight
from zmpwalk.footsteps.footstep import StepLimits
from zmpwalk.kinematics.joint_trajectory import resolve_pattern
from zmpwalk.pattern import PatternConfig, generate_pattern
from zmpwalk.robots import BUNDLED, RobotModel, derive, load_description
from zmpwalk.robots.check import check_robot
from zmpwalk.robots.init import init_description, write_description
from zmpwalk.robots.packages import resolve_uri

URDF = BUNDLED.parent / "humanoid.urdf"


def _edited_urdf(tmp_path: Path, edit) -> Path:
    tree = ET.parse(URDF)
    edit(tree.getroot())
    out = tmp_path / "robot.urdf"
    tree.write(out)
    return out


def _description(tmp_path: Path, urdf: Path, name: str = "robot.yaml", **changes) -> Path:
    data = yaml.safe_load(BUNDLED.read_text())
    data["urdf"] = str(urdf)
    for key, value in changes.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = value
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def _plan(robot: RobotModel, length: float = 0.2, steps: int = 2):
    d = robot.description
    cfg = PatternConfig(com_height=d.com_height, sole=d.soles["left"].shape)
    return resolve_pattern(generate_pattern(straight(steps, length, 0.2), cfg), robot)


def _without_soles(root: ET.Element) -> None:
    for tag in ("joint", "link"):
        for e in list(root.findall(tag)):
            if e.get("name") in ("left_sole_joint", "right_sole_joint", "left_sole", "right_sole"):
                root.remove(e)


def test_parent_offset_soles_equal_the_urdf_frames(tmp_path: Path) -> None:
    """An URDF without sole links + parent/offset soles plans as the URDF with them (1e-9 m)."""
    root = ET.parse(URDF).getroot()
    joint = next(j for j in root.iter("joint") if j.get("name") == "left_sole_joint")
    offset = [float(x) for x in joint.find("origin").get("xyz").split()]
    bare = _edited_urdf(tmp_path, _without_soles)
    soles = {
        side: {"parent": f"{side}_foot", "offset": offset, "rpy": [0, 0, 0], "length": 0.22,
               "width": 0.12, "ankle_ft_frame": f"{side}_ankle_ft"}
        for side in ("left", "right")
    }  # fmt: skip
    limbs = yaml.safe_load(BUNDLED.read_text())["limbs"]
    for limb in limbs:
        limb["end_frame"] = limb["end_frame"].replace("left_sole", "left_sole")
    made = RobotModel(load_description(_description(tmp_path, bare, soles=soles, limbs=limbs)))
    given = RobotModel(load_description(BUNDLED))
    assert made.model.frames[made.sole_frame_ids["left"]].type.name == "OP_FRAME"
    for robot in (made, given):
        robot.update(robot.q_nominal)
    for side in ("left", "right"):
        np.testing.assert_allclose(
            made.frame_pose(made.sole_frame_ids[side])[0],
            given.frame_pose(given.sole_frame_ids[side])[0],
            atol=1e-12,
        )
    a, b = _plan(made), _plan(given)
    assert np.max(np.abs(a.q - b.q)) < 1e-9


def test_sole_schema_errors_name_the_field(tmp_path: Path) -> None:
    bad = {"left": {"parent": "left_foot", "offset": [0, 0], "length": 0.2, "width": 0.1},
           "right": {"frame": "right_sole", "length": 0.22, "width": 0.12}}  # fmt: skip
    with pytest.raises(RobotDescriptionError, match=r"soles\.left\.offset: expected three numbers"):
        load_description(_description(tmp_path, URDF, soles=bad))
    bad["left"] = {"parent": "left_fot", "offset": [0, 0, -0.06], "length": 0.2, "width": 0.1}
    limbs = yaml.safe_load(BUNDLED.read_text())["limbs"]
    with pytest.raises(
        RobotDescriptionError, match=r"soles\.left\.parent: .*did you mean 'left_foot'"
    ):
        RobotModel(load_description(_description(tmp_path, URDF, soles=bad, limbs=limbs)))
    with pytest.raises(RobotDescriptionError, match=r"servo\.kp: must be in \[1, 1e\+07\], got -1"):
        load_description(_description(tmp_path, URDF, servo={"kp": -1.0}))


def test_derived_settings_of_the_bundled_robot(tmp_path: Path, bundled: RobotModel) -> None:
    """Without settings in the file: CoM height and sole distance of the nominal posture
    (pinocchio), a reach between the step it walks (0.30 m) and the one it falls at (0.35 m),
    and the servo gains of its own description (bundled/humanoid.yaml)."""
    path = _description(
        tmp_path, URDF, com_height=None, step_width=None, step_length=None,
        max_step_length=None, max_step_width=None, servo=None,
    )  # fmt: skip
    d = load_description(path)
    assert set(d.derived) == {"com_height", "step_width", "step_length", "max_step_length",
                              "max_step_width", "servo_kp", "servo_kd"}  # fmt: skip
    bundled.update(bundled.q_nominal)
    sole = bundled.frame_pose(bundled.sole_frame_ids["left"])[0]
    assert d.com_height == pytest.approx(bundled.com[2] - sole[2], abs=1e-3)
    assert d.step_width == pytest.approx(0.18, abs=1e-3)  # hips 0.18 m apart, legs vertical
    assert 0.30 <= d.max_step_length < 0.35
    assert d.step_length == pytest.approx(np.floor(50 * d.max_step_length) / 100)
    # the gains are scaled from the bundled robot's: its URDF derives the ones it walks with
    assert d.servo_kp == pytest.approx(bundled.description.servo_kp, rel=0.01)
    assert d.servo_kd == pytest.approx(bundled.description.servo_kd, rel=0.01)


def test_derived_servo_gains_scale_with_mass_times_leg_length(talos: RobotModel) -> None:
    """Talos's derived gains are the bundled robot's times (mass x leg) / (45.8 kg x
    0.71 m): the mass is pinocchio's total, the leg the distance from its first leg
    joint to the sole at the neutral posture (forward kinematics here), kd / kp kept."""
    import pinocchio as pin

    from zmpwalk.robots.derive import servo_gains

    m = talos.model
    data = m.createData()
    q = pin.neutral(m)
    pin.framesForwardKinematics(m, data, q)
    hip = data.oMi[m.getJointId(talos.description.leg("left").joints[0])].translation
    leg = float(np.linalg.norm(data.oMf[talos.sole_frame_ids["left"]].translation - hip))
    scale = pin.computeTotalMass(m) * leg / (45.8 * 0.71)
    kp, kd = servo_gains(talos)
    assert kp == pytest.approx(3.0e4 * scale, rel=1e-3)
    assert kd == pytest.approx(400.0 * scale, rel=1e-3)
    assert scale > 2.0  # (Talos: about twice the mass, longer legs)


def _sidestep(robot: RobotModel, stance: float, width: float, to_left: bool):
    """Resolve a sidestep out to ``stance`` [m] between the sole centres and back to ``width``."""
    d = robot.description
    shift = (stance - width) * (1.0 if to_left else -1.0)
    cfg = PatternConfig(
        com_height=d.com_height, sole=d.soles["left"].shape, limits=StepLimits(max_step_width=3.0)
    )
    return resolve_pattern(generate_pattern(sideways(1, shift, width), cfg), robot)


def test_derived_max_step_width_is_the_widest_sidestep_the_legs_resolve(tmp_path: Path) -> None:
    """Derived without the setting: a sidestep out to it resolves to both sides inside the
    joint limits, knees bent >= 0.2 rad; 2 cm wider (past the bisection's 1 cm and the
    floor to the centimetre) a hip roll or an ankle reaches its limit (the resolver refuses)."""
    d = load_description(_description(tmp_path, URDF, max_step_width=None))
    assert d.derived == {"max_step_width"}
    robot = RobotModel(d)
    assert d.step_width < d.max_step_width < d.step_width + 0.6  # no wider than a leg
    for to_left in (True, False):
        traj = _sidestep(robot, d.max_step_width, d.step_width, to_left)
        assert traj.errors.joint_limit_violation == 0.0
        for knee in ("left_knee", "right_knee"):
            iq = robot.model.joints[robot.model.getJointId(knee)].idx_q
            assert traj.q[:, iq].min() >= derive.KNEE_MARGIN
    refused = 0
    for to_left in (True, False):
        try:
            _sidestep(robot, d.max_step_width + 0.02, d.step_width, to_left)
        except KinematicsError as e:
            assert "joint limits" in str(e) or "cannot follow" in str(e)
            refused += 1
    assert refused >= 1


def test_a_max_step_width_narrower_than_a_stance_is_refused(tmp_path: Path) -> None:
    """Narrower than the robot's step width, given or derived (0.18 m, the nominal
    posture's), or than two soles side by side (0.12 m wide): refused at load, naming
    the file's field."""
    cases = (
        ({"step_width": 0.35, "max_step_width": 0.3}, r"0\.35 m .*got 0\.3 \(given\)"),
        ({"step_width": None, "max_step_width": 0.15}, r"0\.18 m .*got 0\.15 \(given\)"),
        ({"step_width": 0.1, "max_step_width": 0.11}, r"0\.12 m .*got 0\.11 \(given\)"),
    )
    for changes, bound in cases:
        with pytest.raises(
            RobotDescriptionError, match=r"robot\.yaml: max_step_width: must be >= " + bound
        ):
            load_description(_description(tmp_path, URDF, **changes))


def test_a_step_the_legs_cannot_reach_is_refused(bundled: RobotModel) -> None:
    """0.35 m at z_c 0.68 m straightens the knee (it fell in MuJoCo): refused, not walked."""
    with pytest.raises(KinematicsError, match=r"cannot follow the pattern at t = \d+\.\d+ s"):
        _plan(bundled, 0.35, 4)
    assert not derive.walk_reaches(bundled, 0.35, 0.68, 0.2)
    assert derive.walk_reaches(bundled, 0.30, 0.68, 0.2)


def test_joint_limit_refuses_the_pattern_naming_joint_time_bound(tmp_path: Path) -> None:
    def knee_limit(root: ET.Element) -> None:
        for j in root.iter("joint"):
            if j.get("name") == "left_knee":
                j.find("limit").set("upper", "1.0")

    robot = RobotModel(load_description(_description(tmp_path, _edited_urdf(tmp_path, knee_limit))))
    with pytest.raises(
        KinematicsError,
        match=r"'left_knee' reaches 1\.\d+ rad at t = \d+\.\d+ s, beyond its upper limit 1 rad",
    ):
        _plan(robot)


def test_no_nominal_posture_finds_bent_knees_inside_the_limits(tmp_path: Path) -> None:
    d = load_description(_description(tmp_path, URDF, nominal_posture=None))
    robot = RobotModel(d)
    q = robot.q_nominal[7:]
    assert np.all(q >= robot.lower[7:]) and np.all(q <= robot.upper[7:])
    assert d.nominal_posture["left_knee"] > 0.3 and d.nominal_posture["right_knee"] > 0.3
    robot.update(robot.q_nominal)  # soles flat and level (pinocchio FK)
    for side in ("left", "right"):
        R = robot.frame_pose(robot.sole_frame_ids[side])[1]
        np.testing.assert_allclose(R, np.eye(3), atol=1e-7)
    traj = _plan(robot)
    assert traj.errors.joint_limit_violation == 0.0


def test_no_nominal_posture_and_no_bent_knee_inside_the_limits_is_refused(tmp_path: Path) -> None:
    def straight_knee(root: ET.Element) -> None:
        for j in root.iter("joint"):
            if j.get("name") == "right_knee":
                j.find("limit").set("lower", "-0.01")
                j.find("limit").set("upper", "0.01")

    urdf = _edited_urdf(tmp_path, straight_knee)
    with pytest.raises(RobotDescriptionError, match=r"nominal_posture: .*right leg.*'right_knee'"):
        load_description(_description(tmp_path, urdf, nominal_posture=None))


def test_nominal_posture_outside_a_limit_is_refused(tmp_path: Path) -> None:
    posture = yaml.safe_load(BUNDLED.read_text())["nominal_posture"] | {"left_knee": 2.5}
    with pytest.raises(
        RobotDescriptionError, match=r"nominal_posture\.left_knee: 2\.5 rad .*\[0, 2\.3\]"
    ):
        RobotModel(load_description(_description(tmp_path, URDF, nominal_posture=posture)))


def test_init_on_the_bundled_urdf_finds_its_soles_legs_and_arms(tmp_path: Path) -> None:
    """The footprint of the foot box gives the sole the URDF places by hand (pinocchio FK)."""
    result = write_description(URDF, tmp_path / "bundled.yaml")
    assert result.description is not None and not result.notes
    import zmpwalk

    assert f"(zmpwalk {zmpwalk.__version__})." in result.text.splitlines()[0]  # who wrote it
    data = yaml.safe_load((tmp_path / "bundled.yaml").read_text())
    assert data["soles"]["left"]["parent"] == "left_foot"
    made = RobotModel(load_description(tmp_path / "bundled.yaml"))
    given = RobotModel(load_description(BUNDLED))
    for r in (made, given):
        r.update(r.q_nominal)
    for side in ("left", "right"):
        p_made = made.frame_pose(made.sole_frame_ids[side])[0] - made.base_pose()[0]
        p_given = given.frame_pose(given.sole_frame_ids[side])[0] - given.base_pose()[0]
        np.testing.assert_allclose(p_made[:2], p_given[:2], atol=0.02)  # postures differ
        assert made.description.soles[side].shape == given.description.soles[side].shape
    legs = [lb for lb in made.description.limbs if lb.task == "pose"]
    assert [len(lb.joints) for lb in legs] == [6, 6]
    assert {lb.name for lb in made.description.limbs} == {
        "left_leg",
        "right_leg",
        "left_arm",
        "right_arm",
    }
    assert made.description.imu_frame == "imu"
    assert _plan(made, made.description.step_length).errors.joint_limit_violation == 0.0


def test_package_uris_resolve_through_package_dirs_and_ros_package_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pkg = tmp_path / "share" / "my_robot" / "meshes"
    pkg.mkdir(parents=True)
    (pkg / "foot.stl").write_bytes(b"solid x\nendsolid x\n")
    urdf = tmp_path / "elsewhere" / "r.urdf"
    uri = "package://my_robot/meshes/foot.stl"
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    with pytest.raises(
        RobotDescriptionError, match=r"package://my_robot/meshes/foot\.stl not found; add"
    ):
        resolve_uri(uri, urdf)
    assert resolve_uri(uri, urdf, [tmp_path / "share"]) == pkg / "foot.stl"
    assert resolve_uri(uri, urdf, [tmp_path / "share" / "my_robot"]) == pkg / "foot.stl"
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "share"))
    assert resolve_uri(uri, urdf) == pkg / "foot.stl"


def test_check_reports_measures_and_warnings(tmp_path: Path) -> None:
    report = check_robot(BUNDLED)
    assert report.mass == pytest.approx(45.8, abs=0.01)
    assert report.hip_width == pytest.approx(0.18, abs=1e-9)  # hip joints at y = +-0.09 (URDF)
    assert report.warnings == ()
    assert re.search(r"links \(28\): pelvis", report.text)
    assert "joint frames (20)" in report.text and "--full" in report.text
    assert "--full" not in check_robot(BUNDLED, full=True).text
    posture = yaml.safe_load(BUNDLED.read_text())["nominal_posture"] | {"left_elbow": -0.01}
    warned = check_robot(_description(tmp_path, URDF, nominal_posture=posture))
    assert any(re.match(r"nominal_posture\.left_elbow: -0\.0100 rad is within .* limit 0", w)
               for w in warned.warnings)  # fmt: skip


def _head_mesh(kind: str, filename: str, footless: bool = False):
    """An edit of the URDF: the head's ``kind`` geometry a mesh ``filename``; with
    ``footless`` the left foot loses its collision."""

    def edit(root: ET.Element) -> None:
        for link in root.iter("link"):
            if link.get("name") == "head":
                geom = link.find(f"{kind}/geometry")
                assert geom is not None
                geom.clear()
                ET.SubElement(geom, "mesh", filename=filename)
            if footless and link.get("name") == "left_foot":
                link.remove(link.find("collision"))  # type: ignore[arg-type]

    return edit


def test_check_warns_of_a_missing_mesh_and_a_foot_that_cannot_touch(tmp_path: Path) -> None:
    """The head's collision a mesh no package holds (a stand then failed in the
    simulation stage), the left foot without collision geometry (it fell through); a
    walk or stand refuses the mesh before its first stage."""
    from zmpwalk.footsteps import standing
    from zmpwalk.pipeline import RunSettings, simulate_run

    edit = _head_mesh("collision", "package://nopkg/meshes/head.stl", footless=True)
    description = _description(tmp_path, _edited_urdf(tmp_path, edit))
    report = check_robot(description)
    assert any(
        w.startswith("urdf: link 'head' collision mesh package://nopkg/meshes/head.stl: ")
        and "nopkg" in w
        for w in report.warnings
    ), report.warnings
    assert any(w.startswith("soles.left: no collision geometry") for w in report.warnings)
    assert not any(w.startswith("soles.right") for w in report.warnings)
    robot = RobotModel(load_description(description))
    stages: list[str] = []
    with pytest.raises(RobotDescriptionError, match=r"head\.stl"):
        simulate_run(standing(0.2, 1.0), RunSettings(video=False), robot, stages.append)
    assert stages == []


def test_a_missing_visual_mesh_is_a_warning_only(tmp_path: Path) -> None:
    """MuJoCo is not handed visuals: robot check warns, the simulation's check passes."""
    from zmpwalk.pipeline import check_meshes

    urdf = _edited_urdf(tmp_path, _head_mesh("visual", "meshes/gone.dae"))
    description = _description(tmp_path, urdf)
    seen = check_robot(description).warnings
    assert any("visual mesh meshes/gone.dae" in w and "a stand-in" in w for w in seen), seen
    check_meshes(RobotModel(load_description(description)))


def test_init_asks_for_what_it_cannot_decide(tmp_path: Path) -> None:
    """A leg of five joints: the file asks for six, says so, and does not load."""

    def five_joints(root: ET.Element) -> None:
        for j in root.iter("joint"):
            if j.get("name") == "left_hip_yaw":
                j.set("type", "fixed")

    result = init_description(_edited_urdf(tmp_path, five_joints))
    assert result.description is None
    assert any("ASK: the left leg has 5 joints; zmpwalk needs six" in n for n in result.notes)
    assert "# NOTE: ASK: the left leg has 5 joints" in result.text


def test_an_imu_behind_a_turned_joint_frame_is_kept_and_read_through_the_joints(
    tmp_path: Path,
) -> None:
    """The bundled robot's IMU moved onto the head, behind torso_yaw, whose frame is yawed
    a quarter turn: the IMU's placement on its joint is then a quarter turn from its
    orientation in the pelvis (a fixed mounting would turn the estimated base). init
    keeps it, the description loads, and standing in MuJoCo the estimated CoM follows
    MuJoCo's within 1 mm RMS."""
    from zmpwalk.online.commands import CommandSchedule
    from zmpwalk.online.config import QpMpcConfig
    from zmpwalk.online.live import WalkerTargets
    from zmpwalk.simulation.closed_loop import simulate_source

    def imu_on_head(root: ET.Element) -> None:
        joint = next(j for j in root.findall("joint") if j.get("name") == "imu_joint")
        joint.find("parent").set("link", "head")  # type: ignore[union-attr]
        torso = next(j for j in root.findall("joint") if j.get("name") == "torso_yaw")
        torso.find("origin").set("rpy", "0 0 1.5707963")  # type: ignore[union-attr]

    turned = _edited_urdf(tmp_path, imu_on_head)
    result = init_description(turned)
    assert result.description is not None and result.description.imu_frame == "imu"
    robot = RobotModel(load_description(_description(tmp_path, turned)))
    m = robot.model
    imu = m.frames[robot.imu_frame_id]
    assert m.names[imu.parentJoint] == "torso_yaw"  # (head_joint is fixed: merged)
    # the estimate at random torso yaws and root poses is the configuration whose IMU
    # frame (pinocchio FK) reads so
    import pinocchio as pin

    from zmpwalk.balance.estimation import KinematicEstimator

    est, data, rng = KinematicEstimator(robot), m.createData(), np.random.default_rng(1)
    yaw = m.joints[imu.parentJoint].idx_q
    for _ in range(5):
        q = robot.q_nominal.copy()
        q[:3] = rng.uniform(-1.0, 1.0, 3)
        q[3:7] = pin.Quaternion(pin.exp3(rng.normal(0.0, 0.3, 3))).coeffs()
        q[yaw] = rng.uniform(-0.5, 0.5)
        pin.framesForwardKinematics(m, data, q)
        left = data.oMf[robot.sole_frame_ids["left"]].translation.copy()
        out = est.estimate(q[7:], data.oMf[robot.imu_frame_id].rotation, "left", left)
        np.testing.assert_allclose(pin.Quaternion(out.q[3:7]).matrix(), data.oMi[1].rotation,
                                   atol=1e-12)  # fmt: skip
        np.testing.assert_allclose(out.com, pin.centerOfMass(m, data, q), atol=1e-12)
    d = robot.description
    stand = WalkerTargets(
        CommandSchedule.constant(0.0, 0.0, 0.0), 1.5, QpMpcConfig(com_height=d.com_height),
        sole=d.soles["left"].shape, limits=d.step_limits(),
    )  # fmt: skip
    log = simulate_source(stand, robot)
    assert not log.fell
    error = log.com_estimate - log.com_true
    assert np.sqrt(np.mean(error**2, axis=0)).max() < 1e-3


def test_a_joint_rate_past_the_urdf_velocity_limit_is_refused(tmp_path: Path) -> None:
    """The 2-step walk turns the knees at about 2.8 rad/s: with the URDF's knee velocity
    limit at 2 rad/s it is refused naming the knee; at 4 rad/s it resolves and the knee's
    finite-difference rate stays below 4."""

    def knee_velocity(limit: float):
        def edit(root: ET.Element) -> None:
            for j in root.iter("joint"):
                if j.get("name") in ("left_knee", "right_knee"):
                    j.find("limit").set("velocity", str(limit))

        return edit

    slow = RobotModel(
        load_description(_description(tmp_path, _edited_urdf(tmp_path, knee_velocity(2.0))))
    )
    with pytest.raises(
        KinematicsError, match=r"velocity limits: '(left|right)_knee' .* limit 2 rad/s"
    ):
        _plan(slow)
    fast = RobotModel(
        load_description(_description(tmp_path, _edited_urdf(tmp_path, knee_velocity(4.0))))
    )
    traj = _plan(fast)
    iq = fast.model.joints[fast.model.getJointId("left_knee")].idx_q
    rate = np.abs(np.diff(traj.q[:, iq])) / np.diff(traj.t)
    assert 2.0 < rate.max() < 4.0
