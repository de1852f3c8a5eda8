"""Multibody ZMP and the two-stage preview correction (Kajita 2003)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from zmpwalk.dynamics.correction import correct_multibody_zmp, error_stats
from zmpwalk.dynamics.multibody_zmp import differentiate, multibody_zmp
from zmpwalk.footsteps import StepTiming, straight
from zmpwalk.kinematics.joint_trajectory import resolve_pattern
from zmpwalk.pattern import PatternConfig, generate_pattern
from zmpwalk.reference.gait import GaitConfig


@pytest.fixture(scope="module")
def walk(bundled):
    pattern = generate_pattern(
        straight(4, 0.2, 0.2),
        PatternConfig(com_height=0.68, sole=bundled.description.soles["left"].shape),
    )
    traj = resolve_pattern(pattern, bundled)
    motion = differentiate(bundled, traj.q, pattern.dt)
    return pattern, traj, motion


def zmp_from_wrench(f, n):
    """ZMP on z = 0 of a ground wrench (force f, moment n about the world origin)."""
    return np.array([-n[1] / f[2], n[0] / f[2]])


def test_multibody_zmp_against_rnea_base_wrench(bundled, walk) -> None:
    pattern, _, motion = walk
    p = multibody_zmp(bundled, motion)
    m, d = bundled.model, bundled.model.createData()
    for k in range(2, len(pattern.t) - 2, 37):
        tau = pin.rnea(m, d, motion.q[k], motion.v[k], motion.a[k])
        pin.forwardKinematics(m, d, motion.q[k])
        w = d.oMi[1].act(pin.Force(tau[:6]))  # wrench the ground must supply, world frame at origin
        np.testing.assert_allclose(p[k], zmp_from_wrench(w.linear, w.angular), atol=1e-9)


def test_multibody_zmp_against_finite_differences_of_momentum(bundled, walk) -> None:
    pattern, _, motion = walk
    p = multibody_zmp(bundled, motion)
    m, d = bundled.model, bundled.model.createData()
    dt = pattern.dt
    # total linear momentum and angular momentum about the world origin
    L, H = [], []
    for k in range(len(pattern.t)):
        hg = pin.computeCentroidalMomentum(m, d, motion.q[k], motion.v[k])
        c = d.com[0]
        L.append(hg.linear.copy())
        H.append(hg.angular + np.cross(c, hg.linear))
    L, H = np.array(L), np.array(H)
    M, g = bundled.mass, 9.81
    for k in range(3, len(pattern.t) - 3, 23):
        dL = (L[k + 1] - L[k - 1]) / (2 * dt)
        dH = (H[k + 1] - H[k - 1]) / (2 * dt)
        pin.centerOfMass(m, d, motion.q[k])
        c = d.com[0]
        f = dL + np.array([0, 0, M * g])
        n = dH + np.cross(c, np.array([0, 0, M * g]))
        # finite differences of momentum from finite-difference velocities: a few mm
        np.testing.assert_allclose(p[k], zmp_from_wrench(f, n), atol=5e-3)


def test_point_mass_motion_gives_cart_table_zmp(bundled) -> None:
    """A rigid robot translating (no rotation, no joint motion): the cart-table ZMP exactly."""
    dt = 0.005
    t = np.arange(0, 1, dt)
    q = np.repeat(bundled.q_nominal[None], len(t), axis=0)
    q[:, 0] += 0.05 * np.sin(3 * t)
    q[:, 1] += 0.02 * np.sin(5 * t)
    motion = differentiate(bundled, q, dt)
    p = multibody_zmp(bundled, motion)
    d = bundled.model.createData()
    c = pin.centerOfMass(bundled.model, d, q[0])
    acc = np.stack([-9 * 0.05 * np.sin(3 * t), -25 * 0.02 * np.sin(5 * t)], axis=1)
    com_xy = c[:2] + (q[:, :2] - q[0, :2])
    expected = com_xy - c[2] / 9.81 * acc
    np.testing.assert_allclose(p[2:-2], expected[2:-2], atol=2e-4)


def test_correction_halves_the_standard_walk_error(bundled) -> None:
    pattern = generate_pattern(
        straight(10, 0.2, 0.2),
        PatternConfig(com_height=0.68, sole=bundled.description.soles["left"].shape),
    )
    c = correct_multibody_zmp(pattern, bundled, passes=2)
    # independent re-evaluation of the corrected joints
    p_after = multibody_zmp(bundled, differentiate(bundled, c.trajectory.q, pattern.dt))
    after = error_stats(p_after, pattern.zmp_ref)
    assert after.rms <= 0.5 * c.before.rms
    assert after.max <= 0.010
    assert c.before.max > 0.02  # the uncorrected pattern really misses
    assert all(b.rms >= a.rms for b, a in zip(c.history, c.history[1:], strict=False))
    # the corrected pattern still ends at rest where the walk ends
    np.testing.assert_allclose(c.pattern.com[-1, :2], pattern.com[-1, :2], atol=5e-3)


def test_demanding_walk_gains_more(bundled) -> None:
    """Fast 0.4 s steps of 0.25 m with 8 cm foot lift (12 cm turns the knees past their
    8 rad/s URDF limit): the leg dynamics matter more."""
    pattern = generate_pattern(
        straight(6, 0.25, 0.2, StepTiming(0.4, 0.1, 1.0, 1.0)),
        PatternConfig(
            com_height=0.68,
            gait=GaitConfig(step_height=0.08),
            sole=bundled.description.soles["left"].shape,
        ),
    )
    c = correct_multibody_zmp(pattern, bundled, passes=2)
    assert c.before.rms / c.after.rms >= 3.0
