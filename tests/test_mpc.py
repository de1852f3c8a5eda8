"""MPC: prediction matrices, gains from a direct QP solve, stability check."""

import numpy as np
import pytest

from zmpwalk.exceptions import InvalidParameter, UnstableDesign
from zmpwalk.tracking import AugmentedModel, CartTable, MpcConfig, PreviewController, ZmpMpc
from zmpwalk.tracking.mpc import prediction_matrices, solve_mpc


@pytest.fixture(scope="module")
def model() -> AugmentedModel:
    return AugmentedModel.from_plant(CartTable(0.8).discretize(0.005))


def rollout(model: AugmentedModel, x0, dU, dPr, Np):
    """Brute-force simulation: e(k+1..k+Np) and x(k+Np)."""
    x = np.array(x0, dtype=float)
    E = []
    for i in range(Np):
        du = dU[i] if i < len(dU) else 0.0
        w = dPr[i] if i < len(dPr) else 0.0
        x = model.A @ x + model.B[:, 0] * du + model.B_p[:, 0] * w
        E.append(model.C[0] @ x)
    return np.array(E), x


@pytest.mark.parametrize(("Np", "Nc", "Nl"), [(12, 12, 12), (15, 6, 9), (20, 3, 20)])
def test_prediction_matrices_match_rollout(model, Np, Nc, Nl) -> None:
    rng = np.random.default_rng(1)
    pm = prediction_matrices(model, Np, Nc, Nl)
    for _ in range(3):
        x0, dU, dPr = rng.normal(size=4), rng.normal(size=Nc), rng.normal(size=Nl)
        E, xN = rollout(model, x0, dU, dPr, Np)
        np.testing.assert_allclose(
            pm.F @ x0 + pm.Phi @ dU + pm.Psi @ dPr, E, rtol=1e-10, atol=1e-12
        )
        np.testing.assert_allclose(
            pm.A_N @ x0 + pm.Phi_x @ dU + pm.Psi_x @ dPr, xN, rtol=1e-10, atol=1e-12
        )


@pytest.mark.parametrize("terminal", [False, True])
def test_gains_equal_direct_qp_solution(model, terminal) -> None:
    """Minimise the cost built from rollouts (a least-squares problem) and compare."""
    Np, Nc, Nl, rw = 30, 10, 20, 1e-3
    cfg = MpcConfig(Np=Np, Nc=Nc, Nl=Nl, r_w=rw, terminal_cost=terminal)
    sol = solve_mpc(model, cfg)
    q = 1.0 / np.log(np.arange(1, Np + 1) + 1.0)
    rng = np.random.default_rng(2)
    x0, dPr = rng.normal(size=4) * 1e-3, rng.normal(size=Nl) * 1e-3
    # Columns of the affine map dU -> residuals, by rollouts.
    base_E, base_x = rollout(model, x0, np.zeros(Nc), dPr, Np)
    cols_E, cols_x = [], []
    for j in range(Nc):
        e = np.zeros(Nc)
        e[j] = 1.0
        Ej, xj = rollout(model, x0, e, dPr, Np)
        cols_E.append(Ej - base_E)
        cols_x.append(xj - base_x)
    rows = [np.sqrt(q)[:, None] * np.array(cols_E).T, np.sqrt(rw) * np.eye(Nc)]
    rhs = [-np.sqrt(q) * base_E, np.zeros(Nc)]
    if terminal:
        from zmpwalk.tracking import solve_preview

        P = solve_preview(model, q[-1], rw, 1).P
        Pf = P - q[-1] * model.C.T @ model.C
        L = np.linalg.cholesky(Pf + 1e-15 * np.eye(4)).T
        rows.append(L @ np.array(cols_x).T)
        rhs.append(-L @ base_x)
    dU, *_ = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)
    expected = -(sol.K_mpc @ x0 + sol.K_preview @ dPr)
    np.testing.assert_allclose(dU, expected, rtol=1e-5, atol=1e-9 * np.abs(expected).max())


def test_unstable_design_is_refused_with_radius() -> None:
    with pytest.raises(UnstableDesign) as info:
        ZmpMpc(MpcConfig(Np=320, Nc=320, Nl=320, r_w=1e-6))
    omega = np.sqrt(9.81 / 0.8)
    assert info.value.spectral_radius == pytest.approx(np.exp(omega * 0.005), abs=2e-3)
    assert "r_w" in str(info.value)
    stable = ZmpMpc(MpcConfig(Np=320, Nc=320, Nl=320, r_w=1e-3))
    assert stable.gains.spectral_radius < 1.0


def test_the_refusals_advice_is_a_stable_design() -> None:
    """Each refusal names a remedy; the designs it names are stable."""
    with pytest.raises(UnstableDesign) as plain:
        ZmpMpc(MpcConfig(Np=320, Nc=320, Nl=320, r_w=1e-6))
    assert "1e-3 is stable" in str(plain.value) and "add the DARE terminal cost" in str(plain.value)
    with pytest.raises(UnstableDesign) as terminal:
        ZmpMpc(MpcConfig(Np=320, Nc=320, Nl=320, r_w=1e-6, terminal_cost=True))
    assert "3e-5 is stable" in str(terminal.value) and "add the DARE" not in str(terminal.value)
    assert set(terminal.value.fields) <= set(MpcConfig.__dataclass_fields__)
    for r_w, with_terminal in ((1e-3, False), (3e-5, True)):
        design = MpcConfig(Np=320, Nc=320, Nl=320, r_w=r_w, terminal_cost=with_terminal)
        assert ZmpMpc(design).gains.spectral_radius < 1.0


def test_terminal_cost_stabilises() -> None:
    with pytest.raises(UnstableDesign):
        ZmpMpc(MpcConfig(r_w=1e-4))
    assert ZmpMpc(MpcConfig(r_w=1e-4, terminal_cost=True)).gains.spectral_radius < 1.0
    q = np.ones(320)
    with pytest.raises(UnstableDesign):
        ZmpMpc(MpcConfig(r_w=1e-6, q=q))
    assert ZmpMpc(MpcConfig(r_w=1e-6, q=q, terminal_cost=True)).gains.spectral_radius < 1.0


def test_uniform_weights_with_terminal_cost_equal_preview_gains() -> None:
    preview = PreviewController()
    mpc = ZmpMpc(MpcConfig(Np=320, Nc=320, Nl=320, r_w=1e-6, q=np.ones(320), terminal_cost=True))
    K_p, G_p = preview.gains.K, preview.gains.G
    assert np.abs(mpc.gains.K - K_p).max() / np.abs(K_p).max() < 1e-6
    assert np.abs(mpc.gains.G - G_p).max() / np.abs(G_p).max() < 1e-6


def test_mpc_offline_equals_online() -> None:
    mpc = ZmpMpc(MpcConfig(Np=320, Nc=80, Nl=200, r_w=1e-4))
    ref = np.zeros((600, 2))
    ref[50:300] = [0.1, 0.08]
    ref[300:] = [0.2, -0.08]
    np.testing.assert_allclose(mpc.track(ref).state, mpc.track_loop(ref).state, atol=1e-8)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"Np": 10, "Nc": 11, "Nl": 10}, "Nc"),
        ({"Np": 10, "Nc": 10, "Nl": 11}, "Nl"),
        ({"r_w": 0.0}, "r_w"),
        ({"r_w": float("nan")}, "r_w"),
        ({"Np": 0}, "Np"),
        ({"Np": 3, "Nc": 3, "Nl": 3, "q": [1.0, -1.0, 1.0]}, "q"),
        ({"Np": 3, "Nc": 3, "Nl": 3, "q": [1.0]}, "q"),
    ],
)
def test_bad_config_names_field(kwargs, field) -> None:
    with pytest.raises(InvalidParameter) as info:
        ZmpMpc(MpcConfig(**kwargs))
    assert info.value.field == field
