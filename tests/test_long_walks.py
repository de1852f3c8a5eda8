"""Long walks: the gait sampling and the offline tracker stay exact at any length.

The gait is checked against a per-sample evaluation of its definition (phase
boundaries accumulated as in the module docstring, each sample classified on its
own); the tracker against its per-sample reference ``track_loop`` and against the
plant and control-law equations re-evaluated independently on the whole result.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from zmpwalk.footsteps import StepTiming, arc, straight
from zmpwalk.footsteps.footstep import FootstepPlan
from zmpwalk.reference import GaitConfig, SwingSegment, sample_gait, zmp_point
from zmpwalk.tracking import PreviewController
from zmpwalk.tracking.tracker import TrackedTrajectory

DT = 0.005


def gait_by_sample(plan: FootstepPlan, dt: float, cfg: GaitConfig) -> dict[str, np.ndarray]:
    """The gait, one sample at a time: find the phase holding t_k, evaluate it at t_k."""
    timing = plan.timing
    steps = plan.footsteps
    t_ss, t_ds = timing.single_support, timing.double_support
    total = timing.initial_standing + plan.n_steps * (t_ds + t_ss) + t_ds + timing.final_standing
    n = round(total / dt) + 1
    feet = {steps[0].side: steps[0], steps[1].side: steps[1]}

    def mid() -> np.ndarray:
        return 0.5 * (zmp_point(feet["left"], cfg) + zmp_point(feet["right"], cfg))

    # phases: (start, end, kind, data); [start, end) in time
    t0 = timing.initial_standing
    phases: list[tuple[float, float, str, tuple]] = [(-math.inf, t0, "stand", (mid(),))]
    landings: dict[str, list[tuple[float, object]]] = {s: [(-math.inf, f)] for s, f in feet.items()}
    zmp_now = mid()
    for new in steps[2:]:
        stance = feet["left" if new.side == "right" else "right"]
        target = zmp_point(stance, cfg)
        phases.append((t0, t0 + t_ds, "transfer", (zmp_now, target)))
        t0 += t_ds
        old = feet[new.side]
        seg = SwingSegment((old.x, old.y, old.yaw), (new.x, new.y, new.yaw), t_ss, cfg.step_height)
        phases.append((t0, t0 + t_ss, "single", (target, stance.side, new.side, seg)))
        landings[new.side].append((t0 + t_ss, new))
        feet[new.side] = new
        zmp_now = target
        t0 += t_ss
    end = mid()
    phases.append((t0, t0 + t_ds, "transfer", (zmp_now, end)))
    phases.append((t0 + t_ds, math.inf, "stand", (end,)))

    out = {
        "t": np.empty(n),
        "zmp_ref": np.empty((n, 2)),
        "phase": np.empty(n, dtype="<U6"),
        "left_foot": np.empty((n, 4)),
        "right_foot": np.empty((n, 4)),
        "left_foot_vel": np.zeros((n, 4)),
        "right_foot_vel": np.zeros((n, 4)),
    }
    for k in range(n):
        tk = k * dt
        out["t"][k] = tk
        start, _, kind, data = next(p for p in phases if p[0] <= tk < p[1])
        out["phase"][k] = "double"
        swing = None
        if kind == "stand":
            out["zmp_ref"][k] = data[0]
        elif kind == "transfer":
            a = (tk - start) / t_ds
            out["zmp_ref"][k] = (1.0 - a) * data[0] + a * data[1]
        else:
            target, support, swing, seg = data
            out["zmp_ref"][k] = target
            out["phase"][k] = support
            p, v = seg.sample(np.array([tk - start]))
            out[f"{swing}_foot"][k] = p[0]
            out[f"{swing}_foot_vel"][k] = v[0]
        for side in ("left", "right"):
            if side != swing:  # resting on its last footprint landed by t_k
                f = [f for t_land, f in landings[side] if t_land <= tk][-1]
                out[f"{side}_foot"][k] = (f.x, f.y, 0.0, f.yaw)
    return out


@pytest.mark.parametrize(
    ("plan", "dt", "cfg"),
    [
        (straight(40, 0.2, 0.2), DT, GaitConfig()),
        (arc(9, 0.15, 0.2, math.radians(25)), 0.003, GaitConfig(0.07, (0.02, 0.013))),
        (straight(6, 0.2, 0.2, StepTiming(0.613, 0.117, 0.731, 0.333)), 0.0071, GaitConfig()),
    ],
)
def test_gait_equals_per_sample_definition(plan: FootstepPlan, dt: float, cfg: GaitConfig) -> None:
    g = sample_gait(plan, dt, cfg)
    ref = gait_by_sample(plan, dt, cfg)
    np.testing.assert_array_equal(g.t, ref["t"])
    np.testing.assert_array_equal(g.zmp_ref, ref["zmp_ref"])
    assert g.phase.dtype == ref["phase"].dtype
    np.testing.assert_array_equal(g.phase, ref["phase"])
    for name in ("left_foot", "right_foot", "left_foot_vel", "right_foot_vel"):
        np.testing.assert_allclose(getattr(g, name), ref[name], rtol=1e-15, atol=1e-15)


@pytest.fixture(scope="module")
def controller() -> PreviewController:
    return PreviewController()


def test_offline_tracking_equals_loop_on_a_long_walk(controller: PreviewController) -> None:
    """1000 steps (160,581 samples): the open-loop integration drifted by 0.1 m here."""
    ref = sample_gait(straight(1000, 0.2, 0.2), DT).zmp_ref
    com0 = ref[0] + np.array([0.02, -0.01])
    fast = controller.track(ref, com0)
    slow = controller.track_loop(ref, com0)
    np.testing.assert_allclose(fast.state, slow.state, rtol=0, atol=1e-8)
    np.testing.assert_allclose(fast.jerk, slow.jerk, rtol=0, atol=1e-6)
    np.testing.assert_allclose(fast.zmp, slow.zmp, rtol=0, atol=1e-8)


@pytest.fixture(scope="module")
def long_walk(controller: PreviewController) -> tuple[np.ndarray, TrackedTrajectory]:
    """3000 steps (481,581 samples) and their offline tracking."""
    ref = sample_gait(straight(3000, 0.2, 0.2), DT).zmp_ref
    return ref, controller.track(ref)


def test_long_walk_tracks_as_well_as_a_short_one(
    controller: PreviewController, long_walk: tuple[np.ndarray, TrackedTrajectory]
) -> None:
    """The steady gait repeats: every fifth of a long walk has the short walk's error."""
    short = sample_gait(straight(10, 0.2, 0.2), DT).zmp_ref
    e_short = np.abs(controller.track(short).zmp - short).max()
    ref, tr = long_walk
    e_long = np.abs(tr.zmp - ref).max(axis=1)
    for part in np.array_split(e_long, 5):
        assert part.max() == pytest.approx(e_short, abs=1e-9)


def test_long_walk_obeys_plant_and_control_law(
    controller: PreviewController, long_walk: tuple[np.ndarray, TrackedTrajectory]
) -> None:
    """Every sample of a 3000-step walk satisfies the cart-table ZOH step and the law.

    Plant: x(k+1) = A x(k) + B u(k), A and B the exact ZOH of the triple integrator.
    Law: u(k) - u(k-1) = -K_dx (x(k) - x(k-1)) - K_e (C x(k) - p_r(k))
    - sum_j G_j (p_r(k+j) - p_r(k+j-1)), with direct (not FFT) correlation.
    """
    ref, tr = long_walk
    x, u = tr.state, tr.jerk  # (n, 3, 2), (n, 2)
    h = DT
    A = np.array([[1.0, h, h * h / 2], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
    B = np.array([h**3 / 6, h * h / 2, h])
    pred = np.einsum("ij,kja->kia", A, x[:-1]) + B[None, :, None] * u[:-1, None, :]
    scale = np.abs(x).max(axis=(0, 2))  # per component [m, m/s, m/s^2]
    assert np.all(np.abs(pred - x[1:]).max(axis=(0, 2)) <= 1e-13 * scale + 1e-15)
    assert np.array_equal(x[0, 1:], np.zeros((2, 2)))
    np.testing.assert_array_equal(x[0, 0], ref[0])

    K, G = controller.gains.K, controller.gains.G
    nl = G.shape[0]
    n = ref.shape[0]
    ext = np.vstack([ref, np.repeat(ref[-1:], nl, axis=0)])
    dp = np.diff(ext, axis=0)  # dp[i] = p_r(i+1) - p_r(i)
    z_c_over_g = -controller.model.plant.C[0, 2]
    e = x[:, 0] - z_c_over_g * x[:, 2] - ref
    dx = np.diff(x, axis=0, prepend=x[:1])  # dx(0) = 0: at rest
    du = np.diff(u, axis=0, prepend=np.zeros((1, 2)))  # u(-1) = 0
    for a in range(2):
        preview = np.correlate(dp[:, a], G, mode="valid")[:n]  # sum_j G_j dp_r(k+j)
        law = -dx[:, :, a] @ K[:3] - K[3] * e[:, a] - preview
        assert np.abs(law - du[:, a]).max() <= 1e-9 * (1.0 + np.abs(du[:, a]).max())
