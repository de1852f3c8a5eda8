"""Leg reach in double support (kinematics/reach.py) against pinocchio's kinematics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from zmpwalk.kinematics.reach import LegReach
from zmpwalk.kinematics.whole_body import SoleTarget

SHARE = 0.65


@pytest.fixture(scope="module")
def standing(bundled):
    """The bundled robot with both knees bent 0.9 rad (its nominal posture), the rest at 0."""
    m = bundled.model
    q = pin.neutral(m)
    for name in ("left_knee", "right_knee"):
        q[m.joints[m.getJointId(name)].idx_q] = 0.9
    return q


def _positions(bundled, q, side: str) -> tuple[np.ndarray, np.ndarray]:
    """The hip (first leg joint, hip yaw) and sole positions of one leg at ``q``, world."""
    m = bundled.model
    d = m.createData()
    pin.framesForwardKinematics(m, d, q)
    hip = d.oMi[m.getJointId(f"{side}_hip_yaw")].translation.copy()
    return hip, d.oMf[bundled.sole_frame_ids[side]].translation.copy()


def test_reach_is_the_hip_to_sole_length_at_the_share_of_the_knee_bend(bundled, standing):
    reach = LegReach(bundled, SHARE, standing)
    q = pin.neutral(bundled.model)
    q[bundled.model.joints[bundled.model.getJointId("left_knee")].idx_q] = SHARE * 0.9
    hip, sole = _positions(bundled, q, "left")
    assert reach.knee["left"] == pytest.approx(SHARE * 0.9)
    assert reach.length["left"] == pytest.approx(np.linalg.norm(sole - hip), abs=1e-12)
    # a straighter knee reaches farther; the standing legs are within it
    hip0, sole0 = _positions(bundled, standing, "left")
    assert np.linalg.norm(sole0 - hip0) < reach.length["left"]


def _targets(bundled, q) -> dict[str, SoleTarget]:
    m = bundled.model
    d = m.createData()
    pin.framesForwardKinematics(m, d, q)
    return {
        side: SoleTarget(d.oMf[bundled.sole_frame_ids[side]].translation.copy(), np.eye(3))
        for side in ("left", "right")
    }


def test_soles_within_reach_are_unchanged(bundled, standing):
    reach = LegReach(bundled, SHARE, standing)
    soles = _targets(bundled, standing)
    assert reach.lift_stretched(standing, soles) is soles


@pytest.mark.parametrize("out", [0.25, 0.3, 0.35])
def test_a_sole_out_of_reach_is_lifted_straight_up_to_the_reach(bundled, standing, out):
    """A right sole moved ``out`` [m] to the right of where the standing leg holds it: its
    target keeps (x, y), rises, and lies at the leg's reach from the hip (pinocchio FK
    here); the left sole, within reach, is unchanged; farther out, higher."""
    reach = LegReach(bundled, SHARE, standing)
    soles = _targets(bundled, standing)
    moved = dict(soles)
    p = soles["right"].position + np.array([0.0, -out, 0.0])
    moved["right"] = SoleTarget(p, np.eye(3))
    hip, _ = _positions(bundled, standing, "right")
    assert np.linalg.norm(p - hip) > reach.length["right"]  # out of reach
    lifted = reach.lift_stretched(standing, moved)
    new = lifted["right"].position
    np.testing.assert_allclose(new[:2], p[:2], atol=0.0)
    assert new[2] > p[2]
    assert np.linalg.norm(new - hip) == pytest.approx(reach.length["right"], abs=1e-12)
    assert lifted["left"] is moved["left"]
    farther = dict(moved)
    farther["right"] = SoleTarget(p + np.array([0.0, -0.02, 0.0]), np.eye(3))
    assert reach.lift_stretched(standing, farther)["right"].position[2] > new[2]
