"""The walking QP: prediction matrices, the solution against other solvers and the cost
built from rollouts, infeasibility, and the fixed-plan mode against preview control."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers
from geometry import margin_inside, sole_corners

from zmpwalk.exceptions import InvalidParameter
from zmpwalk.footsteps import SoleShape, StepLimits, straight
from zmpwalk.online import CoMState, OnlineWalker, QpInfeasible, QpMpcConfig
from zmpwalk.online.fixed_plan import fixed_plan_trajectory
from zmpwalk.online.qp import Prediction, QpWeights, WalkingQp, ds, ss
from zmpwalk.pattern import generate_pattern

H, G = 0.8, 9.81


def rollout(x0: np.ndarray, U: np.ndarray, T: float) -> np.ndarray:
    """Brute force: exact integration of the jerk held over T, states after each period."""
    x = np.array(x0, dtype=float)
    out = []
    for u in U:
        c, v, a = x
        x = np.array([c + v * T + a * T**2 / 2 + u * T**3 / 6, v + a * T + u * T**2 / 2, a + u * T])
        out.append(x)
    return np.array(out)


def test_prediction_matches_rollout() -> None:
    P = Prediction(0.1, 16, H, G, 0.005)
    rng = np.random.default_rng(3)
    for _ in range(3):
        x0, U = rng.normal(size=3), rng.normal(size=16)
        X = rollout(x0, U, 0.1)
        np.testing.assert_allclose(P.Pps @ x0 + P.Ppu @ U, X[:, 0], atol=1e-12)
        np.testing.assert_allclose(P.Pvs @ x0 + P.Pvu @ U, X[:, 1], atol=1e-12)
        np.testing.assert_allclose(P.Pzs @ x0 + P.Pzu @ U, X[:, 0] - H / G * X[:, 2], atol=1e-12)


def test_intra_period_zmp_terms_match_fine_rollout() -> None:
    """z(tau) = sub_free x + sub_gain u at every tick of the first period."""
    P = Prediction(0.1, 16, H, G, 0.005)
    x0, u = np.array([0.1, 0.3, -0.5]), 2.0
    fine = rollout(x0, np.full(19, u), 0.005)
    np.testing.assert_allclose(P.sub_free @ x0 + P.sub_gain * u, fine[:, 0] - H / G * fine[:, 2])


@pytest.fixture(scope="module")
def walking_problem() -> tuple[OnlineWalker, object, np.ndarray]:
    """A QP from a single support at 0.3 m/s with a weak ZMP-centring term, so that the
    ZMP rests on sole edges (active constraints)."""
    w = OnlineWalker(QpMpcConfig(zmp_weight=1e-2))
    w.set_command(0.3, 0.0, 0.0)
    for _ in range(int(3.5 / 0.005)):
        w.update()
    while not w.update().replanned:
        pass
    assert w.last_result is not None
    p, x = w.last_result.problem, w.last_result.x
    assert np.sum(p.G @ x - p.h >= -1e-7) >= 1
    return w, p, x


@pytest.mark.parametrize("backend", ["quadprog", "proxqp"])
def test_solution_equals_other_backend(walking_problem, backend) -> None:
    """daqp (the walker's) against quadprog (Goldfarb-Idnani) and proxqp (proximal ALM)."""
    _, problem, x = walking_problem
    tol = {"eps_abs": 1e-10, "eps_rel": 0.0} if backend == "proxqp" else {}
    other = qpsolvers.solve_problem(problem, solver=backend, **tol)
    assert other.found
    P, q = problem.P, problem.q

    def f(z: np.ndarray) -> float:
        return float(0.5 * z @ P @ z + q @ z)

    assert abs(f(x) - f(other.x)) <= 1e-7 * max(1.0, abs(f(x)))
    # jerks [m/s^3]: 1e-4 moves the ZMP by ~2e-8 m over a period
    np.testing.assert_allclose(x, other.x, atol=1e-6 if backend == "quadprog" else 1e-4)
    assert np.max(problem.G @ x - problem.h) <= 1e-6


def test_solution_satisfies_kkt(walking_problem) -> None:
    """Stationarity with nonnegative multipliers on the active rows (scipy lsq_linear)."""
    from scipy.optimize import lsq_linear

    _, problem, x = walking_problem
    G, h = problem.G, problem.h
    grad = problem.P @ x + problem.q
    active = np.flatnonzero(G @ x - h >= -1e-7)
    fit = lsq_linear(G[active].T, -grad, bounds=(0.0, np.inf), tol=1e-12)
    lam = fit.x
    residual = np.linalg.norm(G[active].T @ lam + grad)
    assert residual <= 1e-5 * max(1.0, np.linalg.norm(grad))
    assert np.all(lam >= 0.0) and len(active) > 0


def test_cost_equals_cost_from_rollout() -> None:
    """Objective differences equal those of the cost written out from a brute-force rollout:
    mean velocity over two-step windows, ZMP to the support centre, jerk, steps to their
    nominal placement, capture point at the horizon's end."""
    T, N, win = 0.1, 16, 16
    P = Prediction(T, N, H, G, 0.005, window=win)
    wts = QpWeights(1.0, 0.3, 1e-4, 0.7, 0.5)
    qp = WalkingQp(P, wts, SoleShape(), StepLimits(), 1e-3, "quadprog")
    iv = [ss(1)] * 7 + [ds(1, 2, ((1, 1.0),), ((2, 1.0),), 0.0, 1.0)] + [ss(2)] * 7
    iv += [ds(2, 3, ((2, 1.0),), ((3, 1.0),), 0.0, 1.0)]
    st = qp.structure(iv, 2, 2)
    x0 = np.array([[0.05, 0.02], [0.3, -0.1], [0.2, 0.4]])
    known = np.array([[-0.1, -0.1], [0.0, 0.1]])
    yaw = np.array([0.0, 0.05, 0.15, 0.25])
    side = np.array([-1.0, 1.0, -1.0, 1.0])
    v_ref = np.tile([0.3, 0.05], (P.Vs.shape[0], 1))
    nominal = np.array([[0.24, -0.2], [0.24, 0.2]])
    problem, _, _ = qp.build(st, x0, known, yaw, side, v_ref, nominal)
    omega = np.sqrt(G / H)

    def f(z: np.ndarray) -> float:
        return float(0.5 * z @ problem.P @ z + problem.q @ z)

    def direct(z: np.ndarray) -> float:
        n = N + 2
        J = 0.0
        feet = np.stack([z[N:n], z[n + N :]], axis=1)  # prints 2, 3
        prints = np.vstack([known, feet])
        support = [1] * 7 + [2] * 8 + [3]  # where the ZMP target is at samples 1..N
        for a in range(2):
            U = z[a * n : a * n + N]
            X = rollout(x0[:, a], U, T)
            c = np.concatenate([[x0[0, a]], X[:, 0]])
            vbar = (c[win:] - c[:-win]) / (win * T)
            J += 0.5 * wts.velocity * np.sum((vbar - v_ref[:, a]) ** 2)
            zmp = X[:, 0] - H / G * X[:, 2]
            J += 0.5 * wts.zmp * np.sum((zmp - prints[support, a]) ** 2)
            J += 0.5 * wts.jerk * np.sum(U**2)
            xi = X[-1, 0] + X[-1, 1] / omega
            J += 0.5 * wts.terminal * (xi - prints[3, a]) ** 2
        for m, p in enumerate((2, 3)):
            cy, sy = np.cos(yaw[p - 1]), np.sin(yaw[p - 1])
            nom = prints[p - 1] + np.array([[cy, -sy], [sy, cy]]) @ nominal[m]
            J += 0.5 * wts.footstep * np.sum((prints[p] - nom) ** 2)
        return J

    rng = np.random.default_rng(7)
    z0 = rng.normal(size=2 * (N + 2))
    for _ in range(3):
        z1 = rng.normal(size=z0.shape)
        assert f(z1) - f(z0) == pytest.approx(direct(z1) - direct(z0), rel=1e-9, abs=1e-9)


def test_zmp_rows_equal_the_rotated_soles_from_rollout() -> None:
    """The horizon ZMP rows, on random variables, equal the ZMP's excess over each edge of
    the rotated sole, from a rollout and the sole rectangle in its own frame."""
    T, N = 0.1, 16
    P = Prediction(T, N, H, G, 0.005, window=16)
    qp = WalkingQp(P, QpWeights(1, 1e-2, 1e-6, 1, 0), SoleShape(), StepLimits(), 0.0, "daqp")
    iv = [ss(1)] * 7 + [ds(1, 2, ((1, 1.0),), ((2, 1.0),), 0.0, 1.0)] + [ss(2)] * 8
    st = qp.structure(iv, 2, 1)
    x0 = np.array([[0.0, 0.05], [0.2, 0.0], [0.0, 0.0]])
    known = np.array([[-0.1, -0.1], [0.0, 0.1]])
    yaw = np.array([0.0, 0.3, 0.5])
    side = np.array([-1.0, 1.0, -1.0])
    v_ref = np.zeros((P.Vs.shape[0], 2))
    problem, _, counts = qp.build(st, x0, known, yaw, side, v_ref, np.array([[0.2, -0.2]]))
    rng = np.random.default_rng(2)
    n = N + 1
    z = rng.normal(size=2 * n)
    prints = np.vstack([known, [z[N], z[n + N]]])
    zmp = np.empty((N, 2))
    for a in range(2):
        X = rollout(x0[:, a], z[a * n : a * n + N], T)
        zmp[:, a] = X[:, 0] - H / G * X[:, 2]
    rows = problem.G[: counts[0]] @ z - problem.h[: counts[0]]
    support = [1] * 7 + [2] * 9  # the landing sample's ZMP must already be on the new sole
    expect = []
    for j, m in enumerate(support):
        c, s = np.cos(yaw[m]), np.sin(yaw[m])
        local = np.array([[c, s], [-s, c]]) @ (zmp[j] - prints[m])
        expect += [local[0] - 0.11, -local[0] - 0.11, local[1] - 0.06, -local[1] - 0.06]
    np.testing.assert_allclose(rows, expect, atol=1e-10)


def test_infeasible_problem_raises_with_the_problem() -> None:
    """A measured state whose ZMP is at the sole centre but accelerating too hard for any
    jerk to keep it on the sole over the next period."""
    w = OnlineWalker()
    w.set_command(0.3, 0.0, 0.0)
    for _ in range(int(2.0 / 0.005)):
        w.update()
    while w.phase == "double" or (w._pk % w._s) != 0:
        w.update()
    foot = w.feet()[w.phase].position_in_world
    acc = np.array([1000.0, 0.0])
    com = foot + H / G * acc  # ZMP c - (z_c/g) c'' at the sole centre
    with pytest.raises(QpInfeasible) as info:
        w.update(measured=CoMState(com, np.zeros(2), acc))
    err = info.value
    assert isinstance(err.problem, qpsolvers.Problem)
    assert err.constraint_set == "zmp_first_interval"
    assert err.t == pytest.approx(w.t)
    assert err.state[2, 0] == pytest.approx(1000.0)
    assert "zmp_first_interval" in str(err) and "t = " in str(err)
    assert not qpsolvers.solve_problem(err.problem, solver="quadprog").found


def test_fixed_plan_matches_preview_and_keeps_zmp_inside() -> None:
    plan = straight(10, 0.2, 0.2)
    traj = fixed_plan_trajectory(plan, dt=0.005, com_height=0.8)
    pattern = generate_pattern(plan)
    assert traj.state.shape == (pattern.t.shape[0], 3, 2)
    diff = np.linalg.norm(traj.state[:, 0] - pattern.com[:, :2], axis=1)
    # exact integration: each state follows from the previous one and the held jerk
    dt = 0.005
    nxt = rollout(traj.state[0, :, 0], traj.jerk[:200, 0], dt)
    np.testing.assert_allclose(nxt[:, 0], traj.state[1:201, 0, 0], atol=1e-12)
    margins = []
    gait = pattern.gait
    for k in range(traj.t.shape[0]):
        ph = str(gait.phase[k])
        if ph == "left":
            corners = sole_corners(gait.left_foot[k])
        elif ph == "right":
            corners = sole_corners(gait.right_foot[k])
        else:
            corners = np.vstack([sole_corners(gait.left_foot[k]), sole_corners(gait.right_foot[k])])
        margins.append(margin_inside(traj.zmp[k], corners))
    print(f"fixed-plan QP vs preview: max CoM distance {diff.max() * 1e3:.2f} mm; "
          f"least ZMP margin {min(margins) * 1e3:.1f} mm")  # fmt: skip
    assert diff.max() < 3e-3
    assert min(margins) >= -1e-6


@pytest.mark.parametrize("backend", ["daqp", "quadprog", "proxqp", "osqp"])
def test_a_backend_that_is_not_installed_is_refused_when_configured(backend: str) -> None:
    import importlib.util

    from zmpwalk.exceptions import InvalidParameter
    from zmpwalk.online import FixedPlanConfig

    package = {"proxqp": "proxsuite"}.get(backend, backend)
    for config in (QpMpcConfig, FixedPlanConfig):
        if importlib.util.find_spec(package) is not None:
            assert config(backend=backend).backend == backend
            continue
        with pytest.raises(InvalidParameter) as err:
            config(backend=backend)
        assert err.value.field == "backend" and f"pip install {package}" in err.value.message


def test_a_sampling_period_whose_zmp_turns_between_ticks_is_refused() -> None:
    """From rest, a jerk u > 0 held over a sample moves the ZMP z = c - (z_c/g) c'' back
    (z < 0) while tau^2 < 6 z_c/g; the in-period bound needs that at every tick up to
    T - dt. Here c(tau) = u tau^3 / 6 and c'' by central differences."""
    z_c, g, dt = 0.4, 9.81, 0.005
    for T in (0.49, 0.495, 0.5, 0.55):
        tau = dt * np.arange(1, round(T / dt))
        h = 1e-4
        c = lambda s: s**3 / 6.0  # noqa: E731
        zmp = c(tau) - z_c / g * (c(tau + h) - 2 * c(tau) + c(tau - h)) / h**2
        if np.all(zmp < 0.0):
            Prediction(T, 16, z_c, g, dt)
        else:
            with pytest.raises(InvalidParameter, match=r"\(T - dt\)\^2 < 6 z_c/g") as info:
                Prediction(T, 16, z_c, g, dt)
            assert info.value.field == "sampling_period"
