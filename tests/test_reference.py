"""ZMP reference, swing-foot trajectories, phases and support polygons."""

import math

import numpy as np
import pytest

from zmpwalk.exceptions import InvalidParameter
from zmpwalk.footsteps import StepTiming, arc, straight
from zmpwalk.footsteps.footstep import SoleShape
from zmpwalk.reference import (
    GaitConfig,
    SwingSegment,
    sample_gait,
    signed_distance_inside,
    support_polygon,
)


def test_zmp_reference_phases_and_values() -> None:
    timing = StepTiming(0.7, 0.1, 1.0, 1.0)
    plan = straight(4, 0.2, 0.2, timing)
    g = sample_gait(plan, 0.005)
    steps = plan.footsteps
    # standing at start: midpoint of the feet
    np.testing.assert_allclose(g.zmp_ref[g.t < 1.0], 0.0, atol=1e-12)
    # middle of the first single support: stance = footsteps[1]
    k = round((1.0 + 0.1 + 0.35) / 0.005)
    assert g.phase[k] == steps[1].side
    np.testing.assert_allclose(g.zmp_ref[k], [steps[1].x, steps[1].y])
    # middle of the first double support: halfway between midpoint and stance
    k = round(1.05 / 0.005)
    assert g.phase[k] == "double"
    np.testing.assert_allclose(g.zmp_ref[k], 0.5 * np.array([steps[1].x, steps[1].y]), atol=1e-9)
    # end: midpoint of the last two footprints
    end = 0.5 * (steps[-1].position_in_world + steps[-2].position_in_world)
    np.testing.assert_allclose(g.zmp_ref[-1], end)
    total = 1.0 + plan.n_steps * 0.8 + 0.1 + 1.0
    assert g.t[-1] == pytest.approx(total)
    # continuous ZMP reference: bounded jump between samples
    assert np.abs(np.diff(g.zmp_ref, axis=0)).max() <= 0.2 * 0.005 / 0.1 * 2 + 1e-9


def test_zmp_offset_in_sole_honours_yaw_and_side() -> None:
    plan = arc(3, 0.1, 0.2, math.radians(20))
    off = (0.02, 0.01)
    g = sample_gait(plan, 0.005, GaitConfig(zmp_offset_in_sole=off))
    # take the middle of the second single support
    k = round((1.0 + 0.8 + 0.1 + 0.35) / 0.005)
    stance = plan.footsteps[2]
    assert g.phase[k] == stance.side
    oy = off[1] if stance.side == "left" else -off[1]
    c, s = math.cos(stance.yaw), math.sin(stance.yaw)
    expected = [stance.x + c * off[0] - s * oy, stance.y + s * off[0] + c * oy]
    np.testing.assert_allclose(g.zmp_ref[k], expected)


def test_swing_segment_ends_and_apex() -> None:
    seg = SwingSegment((0.0, -0.1, 0.0), (0.4, -0.12, 0.3), 0.7, 0.06)
    tau = np.linspace(0, 0.7, 7001)
    pose, vel = seg.sample(tau)
    np.testing.assert_allclose(pose[0], [0.0, -0.1, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(pose[-1], [0.4, -0.12, 0.0, 0.3], atol=1e-15)
    assert pose[:, 2].max() == pytest.approx(0.06)
    h = tau[1] - tau[0]
    # velocity agrees with finite differences of the pose
    fd = (pose[2:] - pose[:-2]) / (2 * h)
    np.testing.assert_allclose(vel[1:-1], fd, atol=1e-5)
    # zero velocity and acceleration at both ends (finite differences)
    np.testing.assert_allclose(vel[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(vel[-1], 0.0, atol=1e-12)
    acc0 = (vel[1] - vel[0]) / h
    acc1 = (vel[-1] - vel[-2]) / h
    assert np.abs(acc0).max() < 1e-2 and np.abs(acc1).max() < 1e-2


def test_swing_yaw_takes_shortest_way() -> None:
    seg = SwingSegment((0, 0, math.radians(170)), (0, 0, math.radians(-170)), 1.0, 0.0)
    pose, _ = seg.sample(np.array([0.5]))
    assert abs(pose[0, 3]) == pytest.approx(math.radians(180))


def test_feet_stay_put_while_in_support() -> None:
    plan = straight(4, 0.2, 0.2)
    g = sample_gait(plan, 0.005)
    for side, pose in (("left", g.left_foot), ("right", g.right_foot)):
        support = g.phase == side
        assert np.all(pose[support, 2] == 0.0)
        # in its support phase the foot does not move
        moving = np.linalg.norm(np.diff(pose, axis=0), axis=1) > 0
        assert not np.any(moving & support[1:] & support[:-1])
    assert g.left_foot[:, 2].max() == pytest.approx(0.05, rel=1e-3)


def test_support_polygon() -> None:
    sole = SoleShape(0.2, 0.1)
    left = np.array([0.0, 0.1, 0.0, 0.0])
    right = np.array([0.0, -0.1, 0.0, 0.0])
    single = support_polygon(left, right, "left", sole)
    assert signed_distance_inside(np.array([0.0, 0.1]), single) == pytest.approx(0.05)
    assert signed_distance_inside(np.array([0.0, 0.0]), single) == pytest.approx(-0.05)
    double = support_polygon(left, right, "double", sole)
    assert signed_distance_inside(np.array([0.0, 0.0]), double) == pytest.approx(0.1)
    assert len(double) == 4


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"step_height": -0.01}, "step_height"),
        ({"step_height": math.nan}, "step_height"),
        ({"zmp_offset_in_sole": (0.0, math.inf)}, "zmp_offset_in_sole"),
        ({"zmp_offset_in_sole": (0.0,)}, "zmp_offset_in_sole"),
    ],
)
def test_gait_config_is_validated_when_built(kwargs: dict, field: str) -> None:
    with pytest.raises(InvalidParameter) as info:
        GaitConfig(**kwargs)
    assert info.value.field == field


def test_sample_gait_needs_a_positive_period() -> None:
    with pytest.raises(InvalidParameter) as info:
        sample_gait(straight(2, 0.2, 0.2), 0.0)
    assert info.value.field == "dt"
