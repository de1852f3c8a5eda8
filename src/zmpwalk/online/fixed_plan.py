"""The walking QP on a given footstep plan: a third offline ZMP controller.

The footsteps are known (no footstep variables); the cost tracks the gait's ZMP
reference at the MPC samples (support sole centre, linear transfers, feet midpoint
standing) with a small jerk term and a capture-point term at the horizon's end,
under the support-polygon constraints at every sample and at every control tick of
the applied period. The timeline is the gait's (:mod:`zmpwalk.reference.gait`):
initial standing, per step a double-support transfer then single support, a final
transfer and final standing; every phase must last a whole number of MPC periods.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from zmpwalk.constants import GRAVITY
from zmpwalk.exceptions import InvalidFootstepPlan, InvalidParameter, check_positive
from zmpwalk.footsteps.footstep import FootstepPlan, SoleShape, StepLimits, StepTiming
from zmpwalk.online.config import FixedPlanConfig
from zmpwalk.online.errors import QpInfeasible
from zmpwalk.online.qp import DS, SS, Prediction, QpWeights, WalkingQp, ds, ss


@dataclass(frozen=True)
class FixedPlanTrajectory:
    """CoM trajectory of the walking QP on a fixed plan, at ``t[k] = k dt`` (world)."""

    t: np.ndarray
    """(N,) [s]"""
    state: np.ndarray
    """[c, c', c''] per axis, (N, 3, 2) [m, m/s, m/s^2]"""
    jerk: np.ndarray
    """jerk applied over [t_k, t_k + dt), (N, 2) [m/s^3]"""
    zmp: np.ndarray
    """cart-table ZMP c - (z_c/g) c'', (N, 2) [m]"""
    solve_times: np.ndarray
    """build + solve time of each replan [s]"""


def _samples(name: str, value: float, T: float, allow_zero: bool = False) -> int:
    n = round(value / T)
    if (n < 1 and not (allow_zero and n == 0)) or abs(n * T - value) > 1e-9 * max(1.0, value):
        raise InvalidFootstepPlan(
            name,
            f"must be a whole multiple of sampling_period = {T:g} s, got {value:g} s",
            owner=StepTiming,
        )
    return n


def plan_intervals(plan: FootstepPlan, T: float) -> list[tuple[Any, ...]]:
    """One interval per MPC period of the plan's timeline, print indices into ``plan.footsteps``."""
    tm = plan.timing
    n_init = _samples("initial_standing", tm.initial_standing, T, allow_zero=True)
    n_ds = _samples("double_support", tm.double_support, T)
    n_ss = _samples("single_support", tm.single_support, T)
    n_fin = _samples("final_standing", tm.final_standing, T, allow_zero=True)
    steps = plan.footsteps
    feet = {steps[0].side: 0, steps[1].side: 1}
    mid = ((0, 0.5), (1, 0.5))
    out: list[tuple[Any, ...]] = [ds(0, 1, mid, mid, 0.0, 0.0)] * n_init
    zmp_now: tuple[tuple[int, float], ...] = mid
    for i in range(2, len(steps)):
        new = steps[i]
        s = feet["left" if new.side == "right" else "right"]
        o = feet[new.side]
        target = ((s, 1.0),)
        out += [ds(o, s, zmp_now, target, j / n_ds, (j + 1) / n_ds) for j in range(n_ds)]
        out += [ss(s)] * n_ss
        feet[new.side] = i
        zmp_now = target
    a, b = feet["left"], feet["right"]
    mid = ((a, 0.5), (b, 0.5))
    out += [ds(a, b, zmp_now, mid, j / n_ds, (j + 1) / n_ds) for j in range(n_ds)]
    out += [ds(a, b, mid, mid, 0.0, 0.0)] * n_fin
    return out


def _local(intervals: list[tuple[Any, ...]]) -> tuple[list[tuple[Any, ...]], int, int]:
    """Re-index prints from the smallest one referenced: (intervals, base, K)."""
    used: set[int] = set()
    for iv in intervals:
        if iv[0] == SS:
            used.add(iv[1])
        else:
            used.update((iv[1], iv[2]))
            used.update(i for i, _ in iv[3])
            used.update(i for i, _ in iv[4])
    base = min(used)

    def w(ws: tuple[tuple[int, float], ...]) -> tuple[tuple[int, float], ...]:
        return tuple((i - base, x) for i, x in ws)

    out = []
    for iv in intervals:
        if iv[0] == SS:
            out.append(ss(iv[1] - base))
        else:
            out.append((DS, iv[1] - base, iv[2] - base, w(iv[3]), w(iv[4]), iv[5], iv[6]))
    return out, base, max(used) - base + 1


def fixed_plan_trajectory(
    plan: FootstepPlan,
    dt: float = 0.005,
    com_height: float = 0.8,
    gravity: float = GRAVITY,
    sole: SoleShape | None = None,
    limits: StepLimits | None = None,
    config: FixedPlanConfig | None = None,
) -> FixedPlanTrajectory:
    """CoM state and jerk at every ``dt`` of ``plan`` by the walking QP (known footsteps).

    The time axis is the gait's: ``t[k] = k dt``, k = 0 .. round(total / dt), the CoM
    starting at rest above the initial feet midpoint. Raises :class:`QpInfeasible`
    when the plan cannot be walked inside its support polygons.
    """
    dt = check_positive("dt", dt)
    cfg = config or FixedPlanConfig()
    sole = sole or SoleShape()
    limits = limits or StepLimits()
    plan.validate(limits, sole)
    T, N = cfg.sampling_period, cfg.horizon
    s = round(T / dt)
    if s < 1 or abs(s * dt - T) > 1e-9:
        raise InvalidParameter(
            "sampling_period", f"must be a whole multiple of dt = {dt:g} s, got {T:g} s"
        )
    pred = Prediction(T, N, com_height, gravity, dt)
    qp = WalkingQp(
        pred,
        QpWeights(0.0, cfg.zmp_weight, cfg.jerk_weight, 1.0, cfg.terminal_weight),
        sole,
        limits,
        cfg.zmp_margin,
        cfg.backend,
    )
    timeline = plan_intervals(plan, T)
    tm = plan.timing
    total = tm.initial_standing + plan.n_steps * (tm.double_support + tm.single_support)
    total += tm.double_support + tm.final_standing
    n = round(total / dt) + 1
    pad = timeline[-1]
    xy = np.array([[f.x, f.y] for f in plan.footsteps])
    yaw_all = np.array([f.yaw for f in plan.footsteps])
    side_all = np.array([1.0 if f.side == "left" else -1.0 for f in plan.footsteps])
    x = np.zeros((3, 2))
    x[0] = 0.5 * (xy[0] + xy[1])
    A = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    B = np.array([[dt**3 / 6.0], [dt * dt / 2.0], [dt]])
    state = np.empty((n, 3, 2))
    jerk = np.empty((n, 2))
    times: list[float] = []
    v_ref = np.zeros((pred.Vs.shape[0], 2))
    nominal = np.zeros((0, 2))
    u = np.zeros(2)
    init = None
    for k in range(n):
        if k % s == 0:
            i = k // s
            window = timeline[i : i + N]
            window = window + [pad] * (N - len(window))
            local, base, K = _local(window)
            st = qp.structure(local, K, 0)
            try:
                res = qp.solve(
                    st, x, xy[base : base + K], yaw_all[base : base + K],
                    side_all[base : base + K], v_ref, nominal, t=k * dt, initvals=init,
                )  # fmt: skip
            except QpInfeasible as err:
                raise _short_horizon(err, N * T, tm.single_support) from None
            u = res.jerk[0].copy()
            times.append(res.build_time + res.solve_time)
        state[k] = x
        jerk[k] = u
        x = A @ x + B * u
    zmp = state[:, 0] - (com_height / gravity) * state[:, 2]
    return FixedPlanTrajectory(np.arange(n) * dt, state, jerk, zmp, np.array(times))


def _short_horizon(err: QpInfeasible, span: float, single_support: float) -> QpInfeasible:
    """``err``, with the likely cause when the horizon ``span`` [s] is shorter than a
    single support [s]: the CoM ran away unseen (measured: N T = 0.4 s with 1.1 s single
    supports; 0.5 s walks)."""
    if span >= single_support:
        return err
    why = (
        f"walking QP infeasible: its horizon, N T = {span:g} s, is shorter than the "
        f"{single_support:g} s single support and let the CoM run away; raise the horizon "
        "(--qp-horizon)"
    )
    return QpInfeasible(
        why, problem=err.problem, constraint_set=err.constraint_set, t=err.t, state=err.state,
        backend=err.backend,
    )  # fmt: skip
