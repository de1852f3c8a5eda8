"""CoM/ZMP stabilizer (Choi 2007): gain bounds, Lyapunov decrease, ISS on the simplified model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from zmpwalk.balance.stabilizer import (
    CoMZmpStabilizer,
    StabilizerGains,
    critical_zmp_gain,
    delay_scaled_gains,
    error_dynamics,
    lyapunov_matrix,
)
from zmpwalk.exceptions import InvalidParameter

Z_C = 0.68
OMEGA = math.sqrt(9.81 / Z_C)


@pytest.mark.parametrize(
    ("k_c", "k_p", "field"),
    [
        (OMEGA - 0.1, 1.0, "k_c"),
        (OMEGA, 1.0, "k_c"),
        (8.0, 0.0, "k_p"),
        (8.0, -1.0, "k_p"),
        (8.0, OMEGA, "k_p"),
        (8.0, math.nan, "k_p"),
    ],
)
def test_gains_outside_iss_bounds_are_refused(k_c, k_p, field) -> None:
    with pytest.raises(InvalidParameter) as info:
        StabilizerGains(k_c, k_p).check_iss(Z_C)
    assert info.value.field == field
    if math.isfinite(k_p):
        assert f"{OMEGA:.3f}" in str(info.value)


def test_control_law() -> None:
    s = CoMZmpStabilizer(StabilizerGains(6.0, 2.0), Z_C)
    u = s.update(
        np.array([0.1, 0.0]),
        np.array([0.2, 0.0]),
        np.array([0.05, 0.0]),
        np.array([0.08, 0.01]),
        np.array([0.07, -0.02]),
    )
    np.testing.assert_allclose(
        u, [0.2 + 6 * 0.02 - 2 * (0.05 - 0.07), 6 * -0.01 - 2 * (0.0 + 0.02)]
    )


def _simulate(k_c, k_p, x0, d, t_end=4.0):
    A, B = error_dynamics(k_c, k_p, OMEGA)
    sol = solve_ivp(
        lambda t, x: A @ x + B * d(t),
        (0, t_end),
        x0,
        max_step=1e-3,
        dense_output=True,
        rtol=1e-9,
        atol=1e-12,
    )
    return sol


def test_error_dynamics_match_the_simplified_model() -> None:
    """Along a solution: e_c' = -k_c e_c + k_p e_p - d (velocity tracking with disturbance d)
    and e_p = e_c - e_c''/omega^2 (the LIPM ZMP), checked by finite differences."""
    k_c, k_p, d0 = 6.0, 2.0, 0.05
    sol = _simulate(k_c, k_p, np.array([0.02, -0.03]), lambda t: d0)
    t = np.linspace(0.5, 3.0, 2001)
    h = t[1] - t[0]
    e_c, e_p = sol.sol(t)
    de = np.gradient(e_c, h)
    dde = np.gradient(de, h)
    np.testing.assert_allclose(de[2:-2], (-k_c * e_c + k_p * e_p - d0)[2:-2], atol=1e-6)
    np.testing.assert_allclose((e_c - dde / OMEGA**2)[5:-5], e_p[5:-5], atol=1e-5)


@pytest.mark.parametrize(("k_c", "k_p"), [(OMEGA + 0.2, 0.5), (6.0, 2.0), (10.0, OMEGA - 0.1)])
def test_lyapunov_function_decreases_without_disturbance(k_c, k_p) -> None:
    P = lyapunov_matrix(k_c, k_p, OMEGA)
    assert np.all(np.linalg.eigvalsh(P) > 0)
    rng = np.random.default_rng(4)
    for _ in range(5):
        sol = _simulate(k_c, k_p, rng.normal(size=2) * 0.05, lambda t: 0.0)
        x = sol.sol(np.linspace(0, 4, 801))
        V = np.einsum("it,ij,jt->t", x, P, x)
        assert np.all(np.diff(V) < 0)
        assert V[-1] < 1e-4 * V[0]


def test_errors_bounded_under_bounded_disturbance() -> None:
    """ISS: with |d| <= D the errors stay within D times the system's L-infinity gain
    (the integral of |e^{At} B|), and scale with D."""
    from scipy.linalg import expm

    k_c, k_p = 6.0, 2.0
    A, B = error_dynamics(k_c, k_p, OMEGA)
    h = 1e-3
    Ad = expm(A * h)
    Bd = np.linalg.solve(A, (Ad - np.eye(2)) @ B)  # zero-order hold of d
    s = np.arange(0, 20, h)
    gain = float(np.sum([np.abs(expm(A * si) @ B).max() for si in s[::10]]) * h * 10)
    peaks = []
    for D in (0.01, 0.05):
        t = np.arange(0, 10, h)
        d = D * np.clip(np.sin(7 * t) + 0.5 * np.cos(2.3 * t), -1, 1)
        x = np.zeros(2)
        peak = 0.0
        for dk in d:
            x = Ad @ x + Bd * dk
            peak = max(peak, float(np.abs(x).max()))
        assert 0 < peak <= D * gain
        peaks.append(peak)
    assert peaks[1] == pytest.approx(5 * peaks[0], rel=1e-6)  # linear in the disturbance
    # an unstable choice (k_c < k_p) diverges: the bound is not vacuous
    A_bad, _ = error_dynamics(1.0, 2.0, OMEGA)
    assert np.max(np.linalg.eigvals(A_bad).real) > 0


def _pade_loop_roots(k_c, k_p, delay, tau_s, tau_f, order=8):
    """Roots of (1 + tau_f s)(tau_s s^2 + s + k_c) Q(s) - k_p (1 - s^2/omega^2) P(s), with
    P/Q the (order, order) Pade approximant of exp(-s delay), built here from its formula."""
    n = order
    a = [
        math.factorial(2 * n - i) * math.factorial(n)
        / (math.factorial(2 * n) * math.factorial(i) * math.factorial(n - i))
        for i in range(n + 1)
    ]  # fmt: skip
    # coefficients in s, highest power first
    P = np.poly1d([a[i] * (-delay) ** i for i in range(n, -1, -1)])
    Q = np.poly1d([a[i] * delay**i for i in range(n, -1, -1)])
    plant = np.poly1d([tau_f, 1.0]) * np.poly1d([tau_s, 1.0, k_c])
    zmp = np.poly1d([-1.0 / OMEGA**2, 0.0, 1.0])
    return (plant * Q - k_p * zmp * P).roots


@pytest.mark.parametrize("delay", [0.005, 0.015, 0.025, 0.045])
def test_critical_zmp_gain_is_the_stability_boundary_of_the_pade_loop(delay) -> None:
    """Just below the critical k_p every root of the Pade-approximated delayed loop lies in
    the left half plane, just above it one crosses over."""
    k_c, tau_s, tau_f = 5.0, 0.015, 0.02
    k = critical_zmp_gain(k_c, OMEGA, delay, tau_s, tau_f)
    assert 0.0 < k < k_c
    assert _pade_loop_roots(k_c, 0.99 * k, delay, tau_s, tau_f).real.max() < 0.0
    assert _pade_loop_roots(k_c, 1.01 * k, delay, tau_s, tau_f).real.max() > 0.0


def test_delay_scaled_gains_keep_the_no_delay_gain_margin() -> None:
    """k_p' / k*(delay + dt) = k_p / k*(dt), k* the boundary found from the Pade roots (by
    bisection here); k_c unchanged, k_p never raised, lower for a longer delay."""
    k_c, tau_s, tau_f, dt = 5.0, 0.015, 0.02, 0.005

    def boundary(delay):
        lo, hi = 1e-3, k_c
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            stable = _pade_loop_roots(k_c, mid, delay, tau_s, tau_f).real.max() < 0.0
            lo, hi = (mid, hi) if stable else (lo, mid)
        return lo

    gains = StabilizerGains(5.0, 1.0)
    assert delay_scaled_gains(gains, OMEGA, 0.0, dt, tau_s, tau_f).k_p == pytest.approx(1.0)
    previous = 1.0
    for delay in (0.01, 0.02, 0.04):
        g = delay_scaled_gains(gains, OMEGA, delay, dt, tau_s, tau_f)
        assert g.k_c == gains.k_c
        expected = gains.k_p * boundary(delay + dt) / boundary(dt)
        assert g.k_p == pytest.approx(expected, rel=1e-3)
        assert g.k_p < previous
        previous = g.k_p
