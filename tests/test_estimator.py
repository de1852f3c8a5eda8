"""State estimator: the pendulum Kalman filter and the orientation filter against the model
they assume, with noise of known statistics; prediction across a delay; the kinematic
estimate against pinocchio's forward kinematics, IMU on the root link or behind joints."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from zmpwalk.balance.estimation import KinematicEstimator
from zmpwalk.balance.state_estimation import CoMKalman, OrientationFilter, exp3, log3

DT, ZC, G = 0.005, 0.68, 9.81


def pendulum(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A linear inverted pendulum (x, y) swaying under a ZMP that switches feet every 0.4 s,
    integrated finely (RK4 at dt / 10), independently of the filter's discretisation."""
    w2 = G / ZC
    c, v = np.zeros(2), np.zeros(2)
    C, V, P = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    for k in range(n):
        p = np.array([0.02 * k * DT, 0.05 if (k * DT) % 0.8 < 0.4 else -0.05])
        C[k], V[k], P[k] = c, v, p
        h = DT / 10
        for _ in range(10):

            def f(cc, vv, p=p):
                return vv, w2 * (cc - p)

            k1 = f(c, v)
            k2 = f(c + h / 2 * k1[0], v + h / 2 * k1[1])
            k3 = f(c + h / 2 * k2[0], v + h / 2 * k2[1])
            k4 = f(c + h * k3[0], v + h * k3[1])
            c = c + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            v = v + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return C, V, P


def test_kalman_velocity_beats_finite_differences_under_noise() -> None:
    rng = np.random.default_rng(0)
    n = 400
    C, V, P = pendulum(n, rng)
    # keep the sway bounded: a short run (2 s); the test compares estimators on it
    noise = 0.003
    y = C + rng.normal(0.0, noise, C.shape)
    kf = CoMKalman(DT, ZC, G, kinematic_noise=noise, force_noise=20.0)
    est = np.array([kf.update(y[k], P[k]) for k in range(n)])
    fd = np.vstack([np.zeros(2), np.diff(y, axis=0) / DT])
    sl = slice(50, n)
    err_kf = np.sqrt(np.mean((est[sl, 1] - V[sl]) ** 2))
    err_fd = np.sqrt(np.mean((fd[sl] - V[sl]) ** 2))
    assert err_kf < 0.2 * err_fd
    assert np.sqrt(np.mean((est[sl, 0] - C[sl]) ** 2)) < noise  # position better than the reading


def test_prediction_across_a_delay_matches_the_pendulum() -> None:
    rng = np.random.default_rng(1)
    C, V, P = pendulum(120, rng)
    kf = CoMKalman(DT, ZC, G)
    d = 4
    x = kf.predict(np.vstack([C[100], V[100]]), [P[100 + i] for i in range(d)])
    np.testing.assert_allclose(x[0], C[100 + d], atol=1e-6)
    np.testing.assert_allclose(x[1], V[100 + d], atol=1e-4)


def test_orientation_filter_attenuates_white_noise_as_a_first_order_low_pass() -> None:
    """Still IMU, orientation noise s, perfect gyro: the estimate's noise is s sqrt(k dt / 2)
    (variance of a first-order low-pass x+ = (1 - k dt) x + k dt n for white n)."""
    rng = np.random.default_rng(2)
    s = math.radians(1.0)
    f = OrientationFilter(2.0, DT)
    err = []
    for k in range(6000):
        f.update(pin.exp3(rng.normal(0.0, s, 3)), np.zeros(3))
        if k > 500:
            err.append(pin.log3(f.R))
    k_gain = 2 * math.pi * 2.0
    expected = s * math.sqrt(k_gain * DT / (2.0 - k_gain * DT))
    np.testing.assert_allclose(np.std(err, axis=0), expected, rtol=0.1)


def test_compiled_exp_and_log_agree_with_pinocchio() -> None:
    """The filter's kernels against pinocchio's exp3/log3, from tiny angles to near pi."""
    rng = np.random.default_rng(3)
    for scale in (1e-9, 1e-5, 1e-3, 1e-1, 1.0):
        for _ in range(200):
            v = rng.normal(0.0, scale, 3)
            np.testing.assert_array_equal(exp3(v), pin.exp3(v))
            R = pin.exp3(v)
            np.testing.assert_allclose(log3(R), pin.log3(R), rtol=0, atol=1e-15 + 1e-9 * scale)
    for angle in (math.pi - 1e-2, math.pi - 1e-6, math.pi):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = pin.exp3(angle * axis)
        np.testing.assert_allclose(pin.exp3(log3(R)), R, atol=1e-9)


def test_orientation_filter_tick_is_the_complementary_filter_formula() -> None:
    """One tick R exp(dt [gyro + k_n log(R' R_imu)]x), recomputed with pinocchio, with
    the start's gain k_n = max(k, 1 / ((n + 1) dt)) at the n-th reading after the first."""
    rng = np.random.default_rng(4)
    f = OrientationFilter(2.0, DT)
    R = pin.exp3(rng.normal(size=3))
    f.update(R, np.zeros(3))
    for n in range(1, 101):
        R_imu = f.R @ pin.exp3(rng.normal(0.0, 0.02, 3))
        gyro = rng.normal(0.0, 0.5, 3)
        k = max(2.0 * math.pi * 2.0, 1.0 / ((n + 1) * DT))
        expected = f.R @ pin.exp3((gyro + k * pin.log3(f.R.T @ R_imu)) * DT)
        np.testing.assert_allclose(f.update(R_imu, gyro), expected, rtol=0, atol=1e-15)
        assert f.settling == (k > 2.0 * math.pi * 2.0)


def test_the_orientation_filter_starts_from_the_mean_of_its_readings() -> None:
    """Still (gyro 0), small reading errors: for the first 1 / (k dt) readings the
    estimate is their mean (numpy's, of the rotation vectors), not the first one; then
    the readings' weight settles to k dt."""
    rng = np.random.default_rng(7)
    true = pin.exp3(np.array([0.02, -0.01, 0.3]))
    f = OrientationFilter(2.0, DT)
    errors = rng.normal(0.0, math.radians(2.0), (12, 3))
    for e in errors:
        f.update(true @ pin.exp3(e), np.zeros(3))
    mean = errors.mean(axis=0)
    np.testing.assert_allclose(pin.log3(true.T @ f.R), mean, atol=2e-4)
    assert f.settling
    for _ in range(10):
        f.update(true, np.zeros(3))
    assert not f.settling


def test_kalman_tick_is_the_filter_formula() -> None:
    """x+ = A x + B p' then + K (y - x+[0]); the held ZMP only takes finite readings."""
    rng = np.random.default_rng(5)
    kf = CoMKalman(DT, ZC, G)
    kf.update(np.array([0.01, -0.02, 0.7]), np.array([0.0, 0.0]))
    x, p = kf.x.copy(), np.array([0.01, -0.02])  # the first reading holds as the ZMP
    for k in range(50):
        y = rng.normal(0.0, 0.05, 3)
        zmp = np.full(2, np.nan) if k % 7 == 3 else rng.normal(0.0, 0.05, 2)
        x = kf.A @ x + np.outer(kf.B, p)
        x += np.outer(kf.gain, y[:2] - x[0])
        if np.all(np.isfinite(zmp)):
            p = zmp
        np.testing.assert_allclose(kf.update(y, zmp), x, rtol=0, atol=1e-15)


def _posture(robot, rng: np.random.Generator, chain_angle: float) -> np.ndarray:
    """A configuration off the nominal one: the root anywhere, turned up to ~0.5 rad, each
    joint moved within its limits; the joints that carry the IMU frame (torso joints)
    set ``chain_angle`` [rad] from the nominal (inside the limits)."""
    m = robot.model
    q = robot.q_nominal.copy()
    q[:3] = rng.uniform(-1.0, 1.0, 3)
    q[3:7] = pin.Quaternion(pin.exp3(rng.normal(0.0, 0.3, 3))).coeffs()
    lo, hi = m.lowerPositionLimit[7:], m.upperPositionLimit[7:]
    q[7:] = np.clip(q[7:] + rng.uniform(-0.2, 0.2, m.nq - 7), lo, hi)
    for j in m.supports[m.frames[robot.imu_frame_id].parentJoint][2:]:  # past universe, root
        i = m.joints[j].idx_q
        q[i] = np.clip(robot.q_nominal[i] + chain_angle, lo[i - 7], hi[i - 7])
    return q


@pytest.mark.parametrize("name", ["bundled", "talos"])
def test_kinematic_estimate_is_the_pose_whose_imu_reads_so(request, name: str) -> None:
    """The bundled robot's IMU is on the root link, Talos's on the torso after two joints:
    for random configurations q, given the encoders, the IMU frame's world rotation and
    the left sole's world position (pinocchio FK at q), the estimate is q itself: root
    pose, CoM and both sole poses. On Talos the torso joints turn the IMU 0.3 rad or more
    in the root link, which a fixed mounting would read as a turned base."""
    robot = request.getfixturevalue(name)
    m, d = robot.model, robot.model.createData()
    est = KinematicEstimator(robot)
    rng = np.random.default_rng(7)
    imu, left = robot.imu_frame_id, robot.sole_frame_ids["left"]
    for _ in range(5):
        q = _posture(robot, rng, 0.25)
        pin.framesForwardKinematics(m, d, q)
        R_imu = d.oMf[imu].rotation.copy()
        in_root = d.oMi[1].rotation.T @ R_imu
        turn = np.linalg.norm(pin.log3(m.frames[imu].placement.rotation.T @ in_root))
        assert (turn > 0.3) if name == "talos" else (turn < 1e-12)
        com = pin.centerOfMass(m, d, q)
        soles = [d.oMf[robot.sole_frame_ids[s]] for s in ("left", "right")]
        out = est.estimate(q[7:], R_imu, "left", d.oMf[left].translation.copy())
        R_root = pin.Quaternion(out.q[3:7]).matrix()
        np.testing.assert_allclose(R_root, d.oMi[1].rotation, atol=1e-12)
        np.testing.assert_allclose(out.q[:3], q[:3], atol=1e-12)
        np.testing.assert_allclose(out.com, com, atol=1e-12)
        for i, M in enumerate(soles):
            np.testing.assert_allclose(out.sole_positions[i], M.translation, atol=1e-12)
            np.testing.assert_allclose(out.sole_rotations[i], M.rotation, atol=1e-12)


def _turned(q: np.ndarray, about: np.ndarray, angle: float) -> np.ndarray:
    """``q`` with the whole robot turned by ``angle`` [rad] about the vertical through
    the world point ``about`` (pinocchio's SE3 composed here)."""
    c, s = math.cos(angle), math.sin(angle)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    root = pin.XYZQUATToSE3(q[:7])
    turned = pin.SE3(Rz @ root.rotation, about + Rz @ (root.translation - about))
    out = q.copy()
    out[:7] = pin.SE3ToXYZQUAT(turned)
    return out


@pytest.mark.parametrize("name", ["bundled", "talos"])
def test_kinematic_estimate_anchored_on_the_stance_soles_planned_yaw(request, name) -> None:
    """Given the stance sole's planned yaw 0.3 rad off the one the IMU and encoders give
    it, the estimate is the robot turned about the vertical through that sole until the
    sole has the planned yaw (pinocchio FK of the turned configuration): CoM and both
    soles, tilts kept. ``com_at`` with the other sole as anchor, at a position and yaw of
    its own, is the CoM of the robot turned and moved onto that anchor."""
    robot = request.getfixturevalue(name)
    m, d = robot.model, robot.model.createData()
    est = KinematicEstimator(robot)
    rng = np.random.default_rng(3)
    imu, ids = robot.imu_frame_id, robot.sole_frame_ids
    for _ in range(4):
        q = _posture(robot, rng, 0.25)
        pin.framesForwardKinematics(m, d, q)
        R_imu = d.oMf[imu].rotation.copy()
        left, right = d.oMf[ids["left"]].copy(), d.oMf[ids["right"]].copy()
        yaw = math.atan2(left.rotation[1, 0], left.rotation[0, 0])
        out = est.estimate(q[7:], R_imu, "left", left.translation.copy(), yaw + 0.3)
        q2 = _turned(q, left.translation, 0.3)
        pin.framesForwardKinematics(m, d, q2)
        np.testing.assert_allclose(out.com, pin.centerOfMass(m, d, q2), atol=1e-9)
        for i, side in enumerate(("left", "right")):
            M = d.oMf[ids[side]]
            np.testing.assert_allclose(out.sole_positions[i], M.translation, atol=1e-9)
            np.testing.assert_allclose(out.sole_rotations[i], M.rotation, atol=1e-9)
        assert abs(M.rotation[2, 2] - right.rotation[2, 2]) < 1e-9  # the tilt kept
        # the right sole as anchor, placed at p with the yaw its own + 0.2 rad
        p = right.translation + np.array([0.05, -0.02, 0.0])
        ryaw = math.atan2(right.rotation[1, 0], right.rotation[0, 0])
        q3 = _turned(q, right.translation, 0.2)
        q3[:3] += p - right.translation
        pin.framesForwardKinematics(m, d, q3)
        np.testing.assert_allclose(
            est.com_at("right", p, ryaw + 0.2), pin.centerOfMass(m, d, q3), atol=1e-9
        )


def test_orientation_crossover_beyond_one_tick_correction_is_refused() -> None:
    """With the gyro still, a small error obeys e <- (1 - 2 pi f_c dt) e (computed here,
    pinocchio's exp/log): at f_c = 1 / (2 pi dt) the filter lands on the reading in one
    tick; above, it overshoots (and diverges past twice that), so it is refused."""
    from zmpwalk.exceptions import InvalidParameter

    bound = 1.0 / (2.0 * math.pi * DT)
    e0 = np.array([0.01, -0.004, 0.002])
    for share in (0.5, 1.0):
        f = OrientationFilter(share * bound, DT)
        f.update(np.eye(3), np.zeros(3))
        f.R = pin.exp3(e0)  # the estimate off the reading (identity) by e0
        f.update(np.eye(3), np.zeros(3))
        np.testing.assert_allclose(pin.log3(f.R), (1.0 - share) * e0, atol=1e-6)
    with pytest.raises(InvalidParameter, match="orientation_crossover") as info:
        OrientationFilter(1.01 * bound, DT)
    assert f"{bound:.3g} Hz" in str(info.value)


def test_the_start_ends_without_a_gyro_and_within_its_time_at_a_low_crossover() -> None:
    """Without a gyro the readings pass as they are and nothing settles (the controller
    would withhold its estimate for the whole run); at 0.05 Hz the running mean would
    last 3.2 s, it stops after START_TIME."""
    from zmpwalk.balance.state_estimation import START_TIME

    f = OrientationFilter(2.0, DT)
    R = pin.exp3(np.array([0.1, 0.0, 0.0]))
    for _ in range(5):
        np.testing.assert_array_equal(f.update(R, None), R)
        assert not f.settling
    slow = OrientationFilter(0.05, DT)
    ticks = 0
    slow.update(np.eye(3), np.zeros(3))
    while slow.settling:
        slow.update(np.eye(3), np.zeros(3))
        ticks += 1
    assert ticks * DT == pytest.approx(START_TIME - DT, abs=DT)
