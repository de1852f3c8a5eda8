"""Foot damping control law (Kajita et al. 2010 style), against its closed forms."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from zmpwalk.balance.foot_damping import FootDamping, FootDampingGains
from zmpwalk.exceptions import InvalidParameter


def yaw(angle: float) -> np.ndarray:
    return pin.rpy.rpyToMatrix(0.0, 0.0, angle)


def run(control: FootDamping, stance, error_world, fz, sole_yaw, ticks) -> np.ndarray:
    cop = np.zeros((2, 2))
    cop[0] = -np.asarray(error_world)  # left foot's CoP; the reference at the origin
    rotations = np.array([yaw(sole_yaw), yaw(sole_yaw)])
    for _ in range(ticks):
        out = control.update(stance, np.zeros(2), cop, np.array([fz, 0.0]), rotations)
    return out


@pytest.mark.parametrize("sole_yaw", [0.0, 0.5, math.pi / 2])
def test_constant_cop_error_settles_at_leak_times_rate(sole_yaw) -> None:
    """theta' = f_z S e / D - theta / T with e constant: theta -> T f_z S e / D, where
    S e = (-e_y, e_x) in the sole's axes (toe down for a CoP behind the reference)."""
    gains = FootDampingGains(damping=1200.0, leak_time=0.2)
    control = FootDamping(gains, dt=0.005)
    e_world = np.array([0.02, -0.01])
    theta = run(control, "left", e_world, 400.0, sole_yaw, ticks=2000)
    e_sole = yaw(sole_yaw)[:2, :2].T @ e_world
    expected = gains.leak_time * 400.0 / gains.damping * np.array([-e_sole[1], e_sole[0]])
    np.testing.assert_allclose(theta[0], expected, rtol=1e-9)
    np.testing.assert_allclose(theta[1], 0.0)


def test_offsets_return_to_zero_in_double_support() -> None:
    gains = FootDampingGains(damping=1200.0, leak_time=0.5)
    control = FootDamping(gains, dt=0.005)
    start = run(control, "left", [0.02, 0.0], 400.0, 0.0, ticks=100).copy()
    after = run(control, None, [0.02, 0.0], 400.0, 0.0, ticks=100)  # T = 0.5 s, 0.5 s later
    np.testing.assert_allclose(after, start * (1.0 - 0.005 / 0.5) ** 100, rtol=1e-12)
    assert abs(after[0, 1]) < 0.4 * abs(start[0, 1])  # ~ exp(-1)


def test_off_and_unloaded_feet_give_no_offsets() -> None:
    off = FootDamping(FootDampingGains(damping=0.0), dt=0.005)
    assert not np.any(run(off, "left", [0.02, 0.01], 400.0, 0.0, ticks=50))
    control = FootDamping(FootDampingGains(), dt=0.005)
    cop = np.full((2, 2), np.nan)  # no foot loaded
    rot = np.array([np.eye(3), np.eye(3)])
    out = control.update("left", np.zeros(2), cop, np.zeros(2), rot)
    assert not np.any(out)


def test_tilt_is_roll_then_pitch_about_the_sole_axes() -> None:
    R = yaw(0.3)
    tilted = FootDamping.tilt(R, 0.01, -0.02)
    expected = R @ pin.exp3(np.array([0.01, 0.0, 0.0])) @ pin.exp3(np.array([0.0, -0.02, 0.0]))
    np.testing.assert_allclose(tilted, expected, atol=1e-15)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"damping": -1.0}, "damping"),
        ({"damping": math.nan}, "damping"),
        ({"leak_time": 0.0}, "leak_time"),
    ],
)
def test_bad_gains_name_the_field(kwargs, field) -> None:
    with pytest.raises(InvalidParameter) as info:
        FootDampingGains(**kwargs)
    assert info.value.field == field
