"""Leg reach in double support (kinematics/reach.py): its geometry against pinocchio's
kinematics and the law of cosines, and its effect (none) on the nominal walk."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from zmpwalk.balance.controller import ControllerConfig
from zmpwalk.footsteps import straight
from zmpwalk.kinematics.reach import MAX_LIFT, LegReach
from zmpwalk.kinematics.whole_body import SoleTarget
from zmpwalk.pattern import PatternConfig, generate_pattern
from zmpwalk.simulation.closed_loop import simulate

SHARE = 0.65
KNEE = 0.9
"""[rad] the knee bend of the test's configuration q0"""


@pytest.fixture(scope="module")
def bent(bundled):
    """The bundled robot with both knees bent KNEE, every other joint at 0."""
    m = bundled.model
    q = pin.neutral(m)
    for name in ("left_knee", "right_knee"):
        q[m.joints[m.getJointId(name)].idx_q] = KNEE
    return q


def _points(bundled, q, side: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The hip (hip yaw joint), knee and sole positions of one leg at ``q``, world."""
    m = bundled.model
    d = m.createData()
    pin.framesForwardKinematics(m, d, q)
    hip = d.oMi[m.getJointId(f"{side}_hip_yaw")].translation.copy()
    knee = d.oMi[m.getJointId(f"{side}_knee")].translation.copy()
    return hip, knee, d.oMf[bundled.sole_frame_ids[side]].translation.copy()


def _soles(bundled, q) -> dict[str, SoleTarget]:
    return {side: SoleTarget(_points(bundled, q, side)[2], np.eye(3)) for side in ("left", "right")}


def test_reach_is_the_leg_length_at_the_share_of_the_knee_bend(bundled, bent) -> None:
    """Straight leg (all joints 0): hip, knee and sole in a line; bent by kappa at the
    knee, the hip-to-sole length is sqrt(a^2 + b^2 + 2 a b cos kappa) (a = hip-knee,
    b = knee-sole)."""
    reach = LegReach(bundled, SHARE, bent)
    hip, knee, sole = _points(bundled, pin.neutral(bundled.model), "left")
    a, b = np.linalg.norm(knee - hip), np.linalg.norm(sole - knee)
    assert a + b == pytest.approx(np.linalg.norm(sole - hip), abs=1e-9)  # in a line
    kappa = SHARE * KNEE
    assert reach.knee["left"] == pytest.approx(kappa)
    expected = math.sqrt(a * a + b * b + 2 * a * b * math.cos(kappa))
    assert reach.length["left"] == pytest.approx(expected, abs=1e-9)


def test_soles_within_reach_are_not_lifted(bundled, bent) -> None:
    reach = LegReach(bundled, SHARE, bent)
    assert not reach.lifts(bent, _soles(bundled, bent)).any()


@pytest.mark.parametrize("out", [0.26, 0.28, 0.3])
def test_a_sole_out_of_reach_is_lifted_straight_up_to_the_reach(bundled, bent, out) -> None:
    """A right sole moved ``out`` [m] to the right of where the bent leg holds it: raised,
    it keeps (x, y) and lies at the leg's reach from the hip (pinocchio FK here); the left
    sole, within reach, stays; farther out, higher."""
    reach = LegReach(bundled, SHARE, bent)
    soles = _soles(bundled, bent)
    p = soles["right"].position + np.array([0.0, -out, 0.0])
    soles["right"] = SoleTarget(p, np.eye(3))
    hip = _points(bundled, bent, "right")[0]
    assert np.linalg.norm(p - hip) > reach.length["right"]  # out of reach
    lifts = reach.lifts(bent, soles)
    assert lifts[0] == 0.0 and 0.0 < lifts[1] < MAX_LIFT
    raised = LegReach.raised(soles, lifts)
    new = raised["right"].position
    np.testing.assert_array_equal(new[:2], p[:2])
    assert np.linalg.norm(new - hip) == pytest.approx(reach.length["right"], abs=1e-12)
    assert raised["left"] is soles["left"]
    soles["right"] = SoleTarget(p + np.array([0.0, -0.02, 0.0]), np.eye(3))
    assert reach.lifts(bent, soles)[1] > lifts[1]


def test_a_sole_no_height_brings_within_reach_is_lifted_at_most_max_lift(bundled, bent) -> None:
    reach = LegReach(bundled, SHARE, bent)
    soles = _soles(bundled, bent)
    soles["right"] = SoleTarget(soles["right"].position + np.array([0.0, -1.0, 0.0]), np.eye(3))
    assert reach.lifts(bent, soles)[1] == MAX_LIFT


def test_the_nominal_walk_never_needs_it(bundled) -> None:
    """The standard walk (10 steps of 0.2 m) in MuJoCo with and without the reach lift:
    identical runs (no double support of it stretches a leg that far)."""
    d = bundled.description
    pattern = generate_pattern(
        straight(10, 0.2, 0.2), PatternConfig(com_height=d.com_height, sole=d.soles["left"].shape)
    )
    on = simulate(pattern, bundled, ControllerConfig())
    off = simulate(pattern, bundled, ControllerConfig(reach_knee=0.0))
    assert not on.fell
    np.testing.assert_array_equal(on.com_true, off.com_true)
    np.testing.assert_array_equal(on.normal_force, off.normal_force)
