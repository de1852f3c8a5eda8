"""Preview controller: DARE, gains, tracking, online == offline."""

import numpy as np
import pytest

from zmpwalk.footsteps import straight
from zmpwalk.pattern import generate_pattern
from zmpwalk.reference import sample_gait
from zmpwalk.tracking import PreviewConfig, PreviewController


@pytest.fixture(scope="module")
def controller() -> PreviewController:
    return PreviewController()


def test_dare_residual(controller: PreviewController) -> None:
    m = controller.model
    P = controller.solution.P
    Q = m.C.T @ m.C
    R = np.array([[1e-6]])
    S = R + m.B.T @ P @ m.B
    residual = m.A.T @ P @ m.A - P - m.A.T @ P @ m.B @ np.linalg.solve(S, m.B.T @ P @ m.A) + Q
    assert np.abs(residual).max() < 1e-8 * np.abs(P).max()
    assert np.all(np.linalg.eigvalsh(0.5 * (P + P.T)) > -1e-9)


def test_closed_loop_is_stable(controller: PreviewController) -> None:
    m = controller.model
    eig = np.linalg.eigvals(m.A - m.B @ controller.gains.K[None, :])
    assert np.max(np.abs(eig)) < 1.0
    assert controller.gains.spectral_radius == pytest.approx(np.max(np.abs(eig)))


def test_preview_gains_decay(controller: PreviewController) -> None:
    G = np.abs(controller.gains.G)
    assert G[-1] < 0.01 * G[0]
    # monotone decay once past the first samples
    assert np.all(np.diff(G[20:]) < 0)


def test_feedback_equals_bruteforce_finite_horizon_limit(controller: PreviewController) -> None:
    """The DARE gain is the limit of the backward Riccati recursion."""
    m = controller.model
    Q = m.C.T @ m.C
    R = 1e-6
    P = Q.copy()
    for _ in range(20000):
        S = R + (m.B.T @ P @ m.B)[0, 0]
        P = Q + m.A.T @ P @ m.A - np.outer(m.A.T @ P @ m.B, m.B.T @ P @ m.A) / S
    K = (m.B.T @ P @ m.A)[0] / (R + (m.B.T @ P @ m.B)[0, 0])
    np.testing.assert_allclose(controller.gains.K, K, rtol=1e-6)


def test_zero_steady_state_error_on_step(controller: PreviewController) -> None:
    ref = np.zeros((1200, 2))
    ref[100:] = [0.1, -0.05]
    tr = controller.track(ref)
    np.testing.assert_allclose(tr.zmp[-1], [0.1, -0.05], atol=1e-9)
    np.testing.assert_allclose(tr.state[-1, 0], [0.1, -0.05], atol=1e-9)
    np.testing.assert_allclose(tr.state[-1, 1:], 0.0, atol=1e-8)


def test_offline_equals_online_loop(controller: PreviewController) -> None:
    g = sample_gait(straight(6, 0.25, 0.2), 0.005)
    for com0 in (None, np.array([0.02, -0.01])):
        fast = controller.track(g.zmp_ref, com0)
        slow = controller.track_loop(g.zmp_ref, com0)
        np.testing.assert_allclose(fast.state, slow.state, atol=1e-8)
        np.testing.assert_allclose(fast.jerk, slow.jerk, atol=1e-6)


def test_online_window_padding() -> None:
    c = PreviewController(PreviewConfig(preview_time=0.5))
    c.reset(np.zeros(2))
    a = c.update(np.array([[0.0, 0.0], [0.1, 0.0]]))
    c.reset(np.zeros(2))
    window = np.zeros((101, 2))
    window[1:] = [0.1, 0.0]
    b = c.update(window)
    np.testing.assert_allclose(a.com_acc, b.com_acc)


def test_standard_walk_tracking_and_model_zmp() -> None:
    pattern = generate_pattern(straight(10, 0.2, 0.2))
    err = np.abs(pattern.zmp - pattern.zmp_ref)
    assert err.max() <= 0.010
    # model ZMP against c - z_c/g c'' with c'' from finite differences of c
    dt = pattern.dt
    c = pattern.com[:, :2]
    acc_fd = (c[2:] - 2 * c[1:-1] + c[:-2]) / dt**2
    # the central difference differs from c''(k) by dt (u(k) - u(k-1)) / 6 under ZOH jerk
    jerk = np.diff(np.vstack([np.zeros((1, 2)), pattern.com_acc[:, :2]]), axis=0) / dt
    tol = dt * np.abs(jerk).max() / 3 + 1e-6
    np.testing.assert_allclose(acc_fd, pattern.com_acc[1:-1, :2], atol=tol)
    p_fd = c[1:-1] - 0.8 / 9.81 * acc_fd
    np.testing.assert_allclose(p_fd, pattern.zmp[1:-1], atol=0.8 / 9.81 * tol)
    vel_fd = (c[2:] - c[:-2]) / (2 * dt)
    np.testing.assert_allclose(vel_fd, pattern.com_vel[1:-1, :2], atol=1e-4)
    # starts at rest at the first ZMP reference point and ends at rest
    np.testing.assert_allclose(pattern.com[0, :2], pattern.zmp_ref[0])
    np.testing.assert_allclose(pattern.com_vel[0], 0.0)
    assert np.abs(pattern.com_vel[-1]).max() < 5e-3
