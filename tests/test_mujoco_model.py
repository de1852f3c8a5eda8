"""The generated MuJoCo model: its configuration, collision filter, frames and floor."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from zmpwalk.config import params
from zmpwalk.constants import SIDES
from zmpwalk.exceptions import InvalidParameter
from zmpwalk.simulation.mujoco_model import FLOOR_CELL, SimulationConfig, build_mujoco


@pytest.fixture(scope="module")
def mj(bundled):
    return build_mujoco(bundled)


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"kp": 0.0}, "kp"),
        ({"kd": -1.0}, "kd"),
        ({"friction": math.nan}, "friction"),
        ({"friction": 5.01}, "friction"),  # (<= 5; the bundled robot falls standing at 20)
        ({"timestep": 0.0}, "timestep"),
        ({"armature": -0.01}, "armature"),
        ({"sole_thickness": 0.0}, "sole_thickness"),
        ({"contact_timeconst": 0.0015}, "contact_timeconst"),  # < 2 steps of 1 ms
    ],
)
def test_config_is_checked_when_built(changes, field) -> None:
    with pytest.raises(InvalidParameter) as err:
        SimulationConfig(**changes)
    assert field in str(err.value)
    assert SimulationConfig(friction=5.0).friction == 5.0  # the bound itself holds


def test_config_fields_carry_units_and_the_tuned_ones_are_on_the_command_line() -> None:
    fields = dict((f.name, p) for f, p in params(SimulationConfig))
    assert set(fields) == {f.name for f in dataclasses.fields(SimulationConfig)}
    assert {n for n, p in fields.items() if p.cli} == {"kp", "kd", "friction", "contact_timeconst"}
    assert all(p.help for p in fields.values())
    unitless = {"friction", "sole_collision"}  # a coefficient and a switch
    assert all(p.unit for n, p in fields.items() if n not in unitless)
    assert SimulationConfig(contact_timeconst=0.002).contact_timeconst == 0.002  # 2 steps: fine


def test_config_reaches_the_model(bundled) -> None:
    cfg = SimulationConfig(kp=2.0e4, kd=300.0, friction=0.7, contact_timeconst=0.01)
    mj = build_mujoco(bundled, cfg)
    m = mj.model
    ground = m.geom("ground").id
    for g in (ground, *mj.sole_geom.values()):
        assert m.geom_friction[g][0] == 0.7
        assert m.geom_solref[g][0] == 0.01
    a = mj.actuator_of_joint[0]
    np.testing.assert_array_equal(m.actuator_biasprm[a][:3], [0.0, -2.0e4, -300.0])
    assert (mj.kp, mj.kd) == (2.0e4, 300.0)


def test_robot_geoms_collide_with_the_ground_and_the_soles_with_each_other(mj) -> None:
    m = mj.model
    ground = m.geom("ground").id
    robot = [g for g in range(m.ngeom) if g != ground]
    soles = set(mj.sole_geom.values())

    def collide(a: int, b: int) -> bool:  # MuJoCo's contype/conaffinity rule
        return bool(
            m.geom_contype[a] & m.geom_conaffinity[b] or m.geom_contype[b] & m.geom_conaffinity[a]
        )

    assert all(collide(ground, g) for g in robot)
    pairs = {(a, b) for i, a in enumerate(robot) for b in robot[i + 1 :] if collide(a, b)}
    assert pairs == {tuple(sorted(soles))}


def _soles_pressed_together(bundled, mj, roll: float) -> tuple[float, mujoco.MjData]:
    """The robot in the air, both hip rolls turned ``roll`` [rad] inwards: the lateral
    gap [m] between the soles' inner edges by pinocchio, and MuJoCo's data there."""
    q = pin.neutral(bundled.model)
    for side, sign in (("left", -1.0), ("right", 1.0)):
        j = bundled.model.getJointId(f"{side}_hip_roll")
        q[bundled.model.joints[j].idx_q] = sign * roll
    pin.framesForwardKinematics(bundled.model, bundled.data, q)
    y = {s: bundled.data.oMf[bundled.sole_frame_ids[s]].translation[1] for s in SIDES}
    width = bundled.description.soles["left"].shape.width
    gap = y["left"] - y["right"] - width
    data = mujoco.MjData(mj.model)
    data.qpos[:7] = (0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0)  # base 1 m up: no ground contact
    data.qpos[mj.qpos_of_joint] = q[7:]
    mujoco.mj_forward(mj.model, data)
    return gap, data


def test_soles_pressed_together_touch_in_mujoco(bundled, mj) -> None:
    """Hip rolls turned in until pinocchio puts the soles' inner edges 1 cm into each
    other: MuJoCo reports a contact between the two sole boxes (of about that depth),
    and none without ``sole_collision``; turned in less, a gap: no contact."""
    roll = 0.0
    gap, data = _soles_pressed_together(bundled, mj, roll)
    while gap > -0.01 and roll < 0.5:
        roll += 0.002
        gap, data = _soles_pressed_together(bundled, mj, roll)
    pair = {mj.sole_geom["left"], mj.sole_geom["right"]}
    touching = [c for c in data.contact[: data.ncon] if {c.geom1, c.geom2} == pair]
    assert touching and min(c.dist for c in touching) == pytest.approx(gap, abs=3e-3)
    apart = build_mujoco(bundled, SimulationConfig(sole_collision=False))
    _, data = _soles_pressed_together(bundled, apart, roll)
    assert data.ncon == 0
    gap, data = _soles_pressed_together(bundled, mj, 0.5 * roll)
    assert gap > 0.0 and data.ncon == 0


def test_sites_and_soles_sit_on_the_description_frames(bundled, mj) -> None:
    m = mj.model
    data = mujoco.MjData(m)
    mujoco.mj_kinematics(m, data)  # qpos0: base at the origin, joints at zero
    q = pin.neutral(bundled.model)
    pin.framesForwardKinematics(bundled.model, bundled.data, q)
    for side in SIDES:
        sole = bundled.data.oMf[bundled.sole_frame_ids[side]]
        site = mj.sole_site[side]
        np.testing.assert_allclose(data.site_xpos[site], sole.translation, atol=1e-9)
        np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3), sole.rotation, atol=1e-9)
        # the box's bottom face: its centre half a thickness above the sole frame
        g = mj.sole_geom[side]
        half = m.geom_size[g][2]
        np.testing.assert_allclose(
            data.geom_xpos[g], sole.translation + half * sole.rotation[:, 2], atol=1e-9
        )
    assert m.geom_size[mj.sole_geom["left"]][2] == pytest.approx(
        0.5 * SimulationConfig().sole_thickness
    )


def test_no_mesh_is_left_unused(talos) -> None:
    m = build_mujoco(talos).model
    used = {
        int(m.geom_dataid[g])
        for g in range(m.ngeom)
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH
    }
    assert used == set(range(m.nmesh))


def test_floor_has_a_two_colour_checker(mj) -> None:
    m = mj.model
    mat = m.geom_matid[m.geom("ground").id]
    assert mat >= 0
    tex = m.mat_texid[mat][mujoco.mjtTextureRole.mjTEXROLE_RGB]
    w, h, c = m.tex_width[tex], m.tex_height[tex], m.tex_nchannel[tex]
    image = m.tex_data[m.tex_adr[tex] : m.tex_adr[tex] + w * h * c].reshape(h, w, c)
    colours = {tuple(px) for px in image.reshape(-1, c)}
    assert len(colours) == 2
    # 2 x 2 squares: opposite quadrants equal, neighbours different
    q = [image[0, 0], image[0, w - 1], image[h - 1, 0], image[h - 1, w - 1]]
    assert tuple(q[0]) == tuple(q[3]) != tuple(q[1]) == tuple(q[2])


def test_floor_squares_measure_floor_cell_from_above(bundled) -> None:
    """A top-down render: the squares' period in pixels, through the pinhole model."""
    m = build_mujoco(bundled).model
    m.mat_specular[:] = 0.0  # no highlight from the lights straight above
    try:
        renderer = mujoco.Renderer(m, height=240, width=240)
    except Exception as err:  # no offscreen OpenGL here
        pytest.skip(f"offscreen rendering unavailable: {err}")
    data = mujoco.MjData(m)
    data.qpos[2] = -10.0  # the robot out of sight, below the floor
    mujoco.mj_forward(m, data)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [0.05, 0.05, 0.0]
    cam.distance, cam.elevation, cam.azimuth = 2.0, -90.0, 90.0
    renderer.update_scene(data, camera=cam)
    image = renderer.render().astype(float).mean(axis=2)
    renderer.close()
    metres_per_pixel = 2 * cam.distance * math.tan(math.radians(m.vis.global_.fovy / 2)) / 240
    for line in (image[120], image[:, 120]):
        edges = np.flatnonzero(np.abs(np.diff(line)) > 20)
        edges = edges[np.diff(edges, prepend=-10) > 2]  # one index per edge
        cell = np.mean(np.diff(edges)) * metres_per_pixel
        assert cell == pytest.approx(FLOOR_CELL, rel=0.03)
