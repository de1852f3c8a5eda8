"""Kinematic resolution (Choi et al. 2007) against independent computations."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from zmpwalk.kinematics.pseudo_inverse import Damping, damped_solve
from zmpwalk.kinematics.whole_body import (
    HandTarget,
    KinematicResolver,
    ResolverConfig,
    SoleTarget,
    WholeBodyTargets,
)
from zmpwalk.robots import RobotModel

# No feedback: the resolution must reproduce the commanded velocities exactly.
OPEN = ResolverConfig(
    gain_com=0.0, gain_body=0.0, gain_sole=0.0, gain_hand=0.0, respect_velocity_limits=False
)


def random_configuration(robot: RobotModel, rng: np.random.Generator) -> np.ndarray:
    """Nominal posture perturbed (away from singularities), base rotated and moved."""
    q = robot.q_nominal.copy()
    q[7:] += rng.uniform(-0.15, 0.15, size=robot.model.nq - 7)
    q[:3] = rng.uniform(-0.3, 0.3, size=3) + np.array([0.0, 0.0, 0.7])
    R = pin.rpy.rpyToMatrix(*rng.uniform(-0.3, 0.3, size=3))
    q[3:7] = pin.Quaternion(R).coeffs()
    return q


def random_targets(robot, q, rng, support) -> WholeBodyTargets:
    """Arbitrary commanded velocities (positions equal the current ones)."""
    robot.update(q)
    soles = {}
    for side, fid in robot.sole_frame_ids.items():
        p, R = robot.frame_pose(fid)
        moving = side != support and rng.random() < 0.8
        soles[side] = SoleTarget(
            p.copy(),
            R.copy(),
            rng.normal(size=3) * 0.3 if moving else np.zeros(3),
            rng.normal(size=3) * 0.3 if moving else np.zeros(3),
        )
    p_b, R_b = robot.base_pose()
    hands = {}
    for name, li in robot.limbs.items():
        if li.limb.task == "position":
            p = robot.frame_pose(li.frame_id)[0]
            hands[name] = HandTarget(R_b.T @ (p - p_b), rng.normal(size=3) * 0.2)
    return WholeBodyTargets(
        com=robot.com.copy(),
        com_velocity=rng.normal(size=3) * 0.2,
        body_rotation=R_b.copy(),
        body_angular_velocity=rng.normal(size=3) * 0.2,
        soles=soles,
        support=support,
        hands=hands,
    )


def world_velocity_of_frame(robot, q, v, fid) -> np.ndarray:
    """[linear; angular] velocity of a frame in world from pinocchio's full Jacobian."""
    robot.update(q)
    return robot.frame_jacobian(fid) @ v


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("support", ["left", "right"])
def test_resolution_reproduces_commanded_velocities(bundled, seed, support) -> None:
    rng = np.random.default_rng(seed)
    robot = bundled
    res = KinematicResolver(robot, OPEN)
    q = random_configuration(robot, rng)
    tgt = random_targets(robot, q, rng, support)
    w = res.compute(q, tgt)
    robot.update(q)
    # CoM velocity from pinocchio's full CoM Jacobian (free-flyer columns included)
    Jcom_full = pin.jacobianCenterOfMass(robot.model, robot.data, q)
    np.testing.assert_allclose(Jcom_full @ w.v, tgt.com_velocity, atol=1e-8)
    # body angular velocity in world
    _, R_b = robot.base_pose()
    np.testing.assert_allclose(R_b @ w.v[3:6], tgt.body_angular_velocity, atol=1e-8)
    for side, fid in robot.sole_frame_ids.items():
        t = tgt.soles[side]
        vel = world_velocity_of_frame(robot, q, w.v, fid)
        np.testing.assert_allclose(
            vel, np.concatenate([t.linear_velocity, t.angular_velocity]), atol=1e-8
        )
    # hands move relative to the body as commanded (body frame)
    robot.update(q)
    for name, ht in tgt.hands.items():
        li = robot.limbs[name]
        J = robot.frame_jacobian(li.frame_id)[:3]
        v_only_arm = np.zeros_like(w.v)
        v_only_arm[li.idx_v] = w.v[li.idx_v]
        np.testing.assert_allclose(R_b.T @ (J @ v_only_arm), ht.velocity_in_body, atol=1e-8)


@pytest.mark.parametrize("seed", range(3))
def test_fsem_equation_against_finite_differences(bundled, seed) -> None:
    """c' = J_fsem q_1' + c'_fsem with the other limbs moving as commanded (FD of the CoM)."""
    rng = np.random.default_rng(10 + seed)
    robot = bundled
    res = KinematicResolver(robot, OPEN)
    q = random_configuration(robot, rng)
    tgt = random_targets(robot, q, rng, "left")
    w = res.compute(q, tgt)
    r = w.resolution
    eps = 1e-6
    robot.update(pin.integrate(robot.model, q, w.v * eps))
    c_plus = robot.com.copy()
    robot.update(pin.integrate(robot.model, q, -w.v * eps))
    c_minus = robot.com.copy()
    cdot_fd = (c_plus - c_minus) / (2 * eps)
    np.testing.assert_allclose(r.J_fsem @ r.base_qdot + r.cdot_fsem, cdot_fd, atol=1e-7)
    np.testing.assert_allclose(cdot_fd, tgt.com_velocity, atol=1e-7)
    # J_fsem itself: for any base-limb rate q_1' (others following their commands),
    # the CoM rate from finite differences is J_fsem q_1' + c'_fsem.
    for _ in range(3):
        q1 = rng.normal(size=r.base_qdot.shape[0]) * 0.3
        v = motion_from_base_rate(robot, res, q, tgt, q1)
        robot.update(pin.integrate(robot.model, q, v * eps))
        c_plus = robot.com.copy()
        robot.update(pin.integrate(robot.model, q, -v * eps))
        c_minus = robot.com.copy()
        np.testing.assert_allclose(
            (c_plus - c_minus) / (2 * eps), r.J_fsem @ q1 + r.cdot_fsem, atol=1e-7
        )


def motion_from_base_rate(robot, res, q, tgt, q1) -> np.ndarray:
    """Pinocchio velocity v when the base limb moves at q1 and every other limb follows
    its command, built directly from pinocchio's frame Jacobians (6x6 / 3x3 solves)."""
    robot.update(q)
    p_b, R_b = robot.base_pose()
    base, other = res.legs[tgt.support], res.legs["right" if tgt.support == "left" else "left"]

    def X(r):
        out = np.eye(6)
        out[:3, 3:] = -pin.skew(r)
        return out

    t1 = tgt.soles[tgt.support]
    p1 = robot.frame_pose(base.frame_id)[0]
    J1 = robot.frame_jacobian(base.frame_id)[:, base.idx_v]
    xo = np.linalg.solve(
        X(p1 - p_b), np.concatenate([t1.linear_velocity, t1.angular_velocity]) - J1 @ q1
    )
    t2 = tgt.soles["right" if tgt.support == "left" else "left"]
    p2 = robot.frame_pose(other.frame_id)[0]
    J2 = robot.frame_jacobian(other.frame_id)[:, other.idx_v]
    q2 = np.linalg.solve(
        J2, np.concatenate([t2.linear_velocity, t2.angular_velocity]) - X(p2 - p_b) @ xo
    )
    v = np.zeros(robot.model.nv)
    v[:3], v[3:6] = R_b.T @ xo[:3], R_b.T @ xo[3:]
    v[base.idx_v], v[other.idx_v] = q1, q2
    for name, ht in tgt.hands.items():
        li = robot.limbs[name]
        J = robot.frame_jacobian(li.frame_id)[:3, li.idx_v]
        v[li.idx_v] = np.linalg.solve(J, R_b @ ht.velocity_in_body)
    return v


def test_compatibility_condition(bundled) -> None:
    """Every limb implies the same body twist: x_o = X_i^-1 (x_i' - J_i q_i')."""
    from zmpwalk.kinematics.resolution import transfer_inverse

    rng = np.random.default_rng(3)
    robot = bundled
    res = KinematicResolver(robot, OPEN)
    q = random_configuration(robot, rng)
    tgt = random_targets(robot, q, rng, "right")
    w = res.compute(q, tgt)
    robot.update(q)
    p_b, _ = robot.base_pose()
    twists = []
    for side in ("left", "right"):
        li = res.legs[side]
        p, _ = robot.frame_pose(li.frame_id)
        J = robot.frame_jacobian(li.frame_id)[:, li.idx_v]
        t = tgt.soles[side]
        x_i = np.concatenate([t.linear_velocity, t.angular_velocity])
        twists.append(transfer_inverse(p - p_b) @ (x_i - J @ w.v[li.idx_v]))
    np.testing.assert_allclose(twists[0], twists[1], atol=1e-9)
    np.testing.assert_allclose(twists[0], w.body_twist_in_world, atol=1e-9)


def test_equals_generic_least_squares_on_full_model(bundled) -> None:
    """Stack every task with pinocchio's full floating-base Jacobians; solve; compare."""
    rng = np.random.default_rng(7)
    robot = bundled
    res = KinematicResolver(robot, OPEN)
    q = random_configuration(robot, rng)
    tgt = random_targets(robot, q, rng, "left")
    w = res.compute(q, tgt)
    m, d = robot.model, robot.data
    robot.update(q)
    _, R_b = robot.base_pose()
    rows, rhs = [], []
    rows.append(pin.jacobianCenterOfMass(m, d, q))
    rhs.append(tgt.com_velocity)
    Jb = np.zeros((3, m.nv))
    Jb[:, 3:6] = R_b  # body angular velocity in world
    rows.append(Jb)
    rhs.append(tgt.body_angular_velocity)
    for side, fid in robot.sole_frame_ids.items():
        rows.append(robot.frame_jacobian(fid))
        t = tgt.soles[side]
        rhs.append(np.concatenate([t.linear_velocity, t.angular_velocity]))
    for name, ht in tgt.hands.items():
        li = robot.limbs[name]
        J = np.zeros((3, m.nv))
        J[:, li.idx_v] = R_b.T @ robot.frame_jacobian(li.frame_id)[:3, li.idx_v]
        rows.append(J)
        rhs.append(ht.velocity_in_body)
    held = [
        j
        for j in range(6, m.nv)
        if not any(np.isin(j, np.r_[li.idx_v]) for li in robot.limbs.values())
    ]
    for j in held:
        row = np.zeros((1, m.nv))
        row[0, j] = 1.0
        rows.append(row)
        rhs.append(np.zeros(1))
    A = np.vstack(rows)
    b = np.concatenate(rhs)
    assert A.shape == (m.nv, m.nv)  # fully determined
    v = np.linalg.solve(A, b)
    np.testing.assert_allclose(w.v, v, atol=1e-8)


def test_damped_solve_near_singularity_is_bounded() -> None:
    J = np.diag([1.0, 1.0, 1e-9])
    b = np.array([0.1, 0.1, 0.1])
    x, info = damped_solve(J, b, Damping(threshold=0.02, max_damping=0.02))
    assert np.all(np.isfinite(x))
    assert abs(x[2]) <= 0.1 / (2 * 0.02) + 1e-12
    assert info.damping > 0
    x_exact, info = damped_solve(np.eye(3), b, Damping())
    np.testing.assert_allclose(x_exact, b)
    assert info.damping == 0.0


@pytest.mark.parametrize(
    ("shape", "s_min"),
    [((6, 6), 0.5), ((6, 6), 1e-3), ((6, 6), 0.0), ((3, 5), 0.3), ((3, 5), 1e-4), ((6, 4), 0.2)],
)
def test_damped_solve_matches_the_svd_formula(shape, s_min) -> None:
    """x = sum_i s_i / (s_i^2 + lambda^2) v_i u_i' b with numpy's SVD, lambda from Damping."""
    rng = np.random.default_rng(int(1e4 * s_min) + shape[1])
    m, n = shape
    r = min(m, n)
    U = np.linalg.qr(rng.normal(size=(m, m)))[0][:, :r]
    V = np.linalg.qr(rng.normal(size=(n, n)))[0][:, :r]
    s = np.concatenate([np.linspace(1.5, 0.6, r - 1), [s_min]])
    J = U @ np.diag(s) @ V.T
    b = rng.normal(size=(m, 2))
    damping = Damping(threshold=0.02, max_damping=0.02)
    x, info = damped_solve(J, b, damping)
    u, sv, vt = np.linalg.svd(J, full_matrices=False)
    sigma = sv[-1]
    lam2 = 0.0 if sigma >= 0.02 else (1 - (sigma / 0.02) ** 2) * 0.02**2
    expected = vt.T @ np.diag(sv / (sv**2 + lam2)) @ u.T @ b
    np.testing.assert_allclose(x, expected, atol=1e-9)
    assert info.sigma_min == pytest.approx(s_min, abs=1e-7)
    assert info.damping == pytest.approx(np.sqrt(lam2), abs=1e-12)


def test_stretched_knee_gives_finite_bounded_velocities(bundled) -> None:
    """Ask the CoM to rise beyond the legs' reach: no NaN, velocities bounded."""
    robot = bundled
    res = KinematicResolver(robot, ResolverConfig())
    q = robot.q_nominal.copy()
    robot.update(q)
    soles = {
        s: SoleTarget(*[a.copy() for a in robot.frame_pose(f)])
        for s, f in robot.sole_frame_ids.items()
    }
    tgt = WholeBodyTargets(
        com=robot.com + np.array([0.0, 0.0, 0.3]),
        com_velocity=np.array([0.0, 0.0, 0.5]),
        body_rotation=np.eye(3),
        body_angular_velocity=np.zeros(3),
        soles=soles,
        support="left",
    )
    peak = 0.0
    for _ in range(300):
        w = res.compute(q, tgt)
        assert np.all(np.isfinite(w.v))
        peak = max(peak, float(np.abs(w.v[6:]).max()))
        q = res.integrate(q, w.v, 0.005)
    knee = q[robot.model.joints[robot.model.getJointId("left_knee")].idx_q]
    assert knee < 0.2  # the knee has stretched
    assert peak <= 8.0 + 1e-9  # rad/s: the URDF velocity limit holds through the singularity
    assert w.resolution.info.damping > 0.0


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-5, 0.3, 2.0, np.pi - 1e-2, np.pi - 1e-6, np.pi])
def test_log3_matches_pinocchio(angle) -> None:
    """The compiled rotation logarithm against pinocchio's, small angles to pi."""
    from zmpwalk.kinematics.whole_body import log3

    rng = np.random.default_rng(int(angle * 1e3))
    for _ in range(5):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = pin.exp3(angle * axis)
        w = log3(R)
        if angle < np.pi - 1e-3:
            np.testing.assert_allclose(w, pin.log3(R), atol=1e-10)
        # at pi, w and -w are the same rotation: compare the rotations
        np.testing.assert_allclose(pin.exp3(w), R, atol=1e-9)
        assert np.linalg.norm(w) == pytest.approx(angle, abs=1e-9)


def test_resolve_with_two_world_limbs_and_a_body_limb() -> None:
    """The generic resolution (random Jacobians: a pose limb, a position limb and a
    body-relative limb) reproduces every command through the kinematic relations
    x_i' = X_i x_o + J_i q_i' and c' = X_c x_o + sum_i J_ci q_i' (eq. 166-171)."""
    from zmpwalk.kinematics.resolution import (
        BodyLimbTask,
        ResolutionProblem,
        WorldLimbTask,
        resolve,
        transfer,
    )

    rng = np.random.default_rng(5)

    def well_conditioned(m, n):
        return np.linalg.qr(rng.normal(size=(max(m, n), max(m, n))))[0][:m, :n] * 0.5

    J1, J2, J3, J4 = (
        well_conditioned(6, 6),
        well_conditioned(6, 6),
        well_conditioned(3, 3),
        well_conditioned(3, 3),
    )
    Jc = [rng.normal(size=(3, n)) * 0.05 for n in (6, 6, 3, 3)]
    r1, r2, r3, rc = (rng.normal(size=3) * 0.3 for _ in range(4))
    x1, x2, x3, u4 = rng.normal(size=6), rng.normal(size=6), rng.normal(size=3), rng.normal(size=3)
    cdot, omega = rng.normal(size=3), rng.normal(size=3)
    problem = ResolutionProblem(
        base_jacobian=J1,
        base_com_jacobian=Jc[0],
        base_offset=r1,
        base_velocity=x1,
        com_offset=rc,
        com_velocity=cdot,
        body_angular_velocity=omega,
        world_limbs=(WorldLimbTask(J2, Jc[1], r2, x2), WorldLimbTask(J3, Jc[2], r3, x3)),
        body_limbs=(BodyLimbTask(J4, Jc[3], u4),),
    )
    res = resolve(problem)
    xo = res.body_twist
    q2, q3 = res.world_qdots
    (q4,) = res.body_qdots
    np.testing.assert_allclose(transfer(r1) @ xo + J1 @ res.base_qdot, x1, atol=1e-10)
    np.testing.assert_allclose(transfer(r2) @ xo + J2 @ q2, x2, atol=1e-10)
    np.testing.assert_allclose((transfer(r3) @ xo)[:3] + J3 @ q3, x3, atol=1e-10)
    np.testing.assert_allclose(J4 @ q4, u4, atol=1e-10)
    com_rate = (transfer(rc) @ xo)[:3] + Jc[0] @ res.base_qdot + Jc[1] @ q2 + Jc[2] @ q3
    np.testing.assert_allclose(com_rate + Jc[3] @ q4, cdot, atol=1e-10)
    np.testing.assert_allclose(xo[3:], omega, atol=1e-10)
    assert res.info.damping == 0.0


def test_non_finite_configuration_is_a_kinematics_error(bundled) -> None:
    from zmpwalk.exceptions import KinematicsError

    res = KinematicResolver(bundled, OPEN)
    q = bundled.q_nominal.copy()
    tgt = random_targets(bundled, q, np.random.default_rng(0), "left")
    q[10] = np.nan
    with pytest.raises(KinematicsError, match="jacobian"):
        res.compute(q, tgt)


@pytest.mark.parametrize("field", ["gain_com", "gain_body", "gain_sole", "gain_hand"])
@pytest.mark.parametrize("value", [-1.0, float("nan"), float("inf")])
def test_resolver_config_refuses_bad_gains_when_built(field, value) -> None:
    from zmpwalk.exceptions import InvalidParameter

    with pytest.raises(InvalidParameter) as info:
        ResolverConfig(**{field: value})
    assert info.value.field == field
