"""Benchmark: online walking with the walking QP (run by hand: ``make bench``).

Times, on a 0.3 m/s forward walk (T = 0.1 s, N = 16, 0.7 s single and 0.1 s double
support, z_c = 0.8 m, dt = 5 ms):

- one replan: building the QP (``WalkingQp.build``) and solving it, per backend
  (daqp, quadprog, proxqp, osqp through qpsolvers), on the QPs recorded over one
  walk (every phase of the step); median and p99;
- one whole online tick of ``OnlineWalker.update`` (replan amortised over the 20
  ticks of a period, swing feet, interpolation): median over whole periods;
- the fixed-plan mode on the standard plan (10 steps of 0.2 m), against
  ``generate_pattern`` (preview control): generation time and max CoM distance.

Reports medians, p99 and ratios measured in the same run.
"""

from __future__ import annotations

import platform
import time

import numpy as np
import qpsolvers

from zmpwalk.footsteps import straight
from zmpwalk.online import BACKENDS, OnlineWalker
from zmpwalk.online.fixed_plan import fixed_plan_trajectory
from zmpwalk.pattern import generate_pattern


def record_replans(seconds: float = 8.0) -> list[tuple[object, ...]]:
    """The arguments of every replan over a walk (to rebuild and re-solve them)."""
    w = OnlineWalker()
    w.set_command(0.3, 0.0, 0.0)
    calls: list[tuple[object, ...]] = []
    solve = w.qp.solve

    def spy(*args: object, **kw: object) -> object:
        calls.append((args, kw))
        return solve(*args, **kw)  # type: ignore[arg-type]

    w.qp.solve = spy  # type: ignore[method-assign]
    for _ in range(round(seconds / w.config.dt)):
        w.update()
    return [(w, a, k) for a, k in calls[round(2.0 / w.config.sampling_period) :]]


def percentile(x: list[float], p: float) -> float:
    return float(np.percentile(np.array(x), p))


def time_replans(calls: list[tuple[object, ...]], backend: str, rounds: int) -> dict[str, float]:
    build, solve, total = [], [], []
    for _ in range(rounds):
        for w, args, kw in calls:
            qp = w.qp  # type: ignore[attr-defined]
            t0 = time.perf_counter()
            problem, _, _ = qp.build(*args)
            t1 = time.perf_counter()
            init = kw.get("initvals") if backend in ("proxqp", "osqp") else None  # type: ignore[attr-defined]
            if init is not None and init.shape[0] != problem.P.shape[0]:
                init = None
            extra = {"eps_abs": 1e-6, "eps_rel": 1e-6} if backend in ("proxqp", "osqp") else {}
            sol = qpsolvers.solve_problem(problem, solver=backend, initvals=init, **extra)
            t2 = time.perf_counter()
            assert sol.found, backend
            build.append(t1 - t0)
            solve.append(t2 - t1)
            total.append(t2 - t0)
    return {
        "build_median": float(np.median(build)),
        "solve_median": float(np.median(solve)),
        "median": float(np.median(total)),
        "p99": percentile(total, 99),
        "max": float(np.max(total)),
        "n": len(total),
    }


def time_ticks(seconds: float = 12.0) -> dict[str, float]:
    w = OnlineWalker()
    w.set_command(0.3, 0.0, 0.0)
    for _ in range(round(3.0 / w.config.dt)):
        w.update()
    per_period = []
    s = w.config.ticks_per_sample
    n_periods = round(seconds / w.config.sampling_period)
    ticks = []
    for _ in range(n_periods):
        t0 = time.perf_counter()
        for _ in range(s):
            a = time.perf_counter()
            w.update()
            ticks.append(time.perf_counter() - a)
        per_period.append((time.perf_counter() - t0) / s)
    return {
        "tick_amortised_median": float(np.median(per_period)),
        "tick_amortised_p99": percentile(per_period, 99),
        "tick_without_replan_median": float(np.median([t for i, t in enumerate(ticks) if i % s])),
    }


def main() -> None:
    print(f"machine: {platform.node()} {platform.processor() or platform.machine()}, "
          f"python {platform.python_version()}, qpsolvers {qpsolvers.__version__}")  # fmt: skip
    calls = record_replans()
    n_var = [c[1][0].n * 2 for c in calls]  # type: ignore[index, union-attr]
    n_rows = []
    for w, args, _ in calls:
        problem, _, _ = w.qp.build(*args)  # type: ignore[attr-defined]
        n_rows.append(problem.G.shape[0])
    print(f"replans recorded: {len(calls)}; variables {min(n_var)}-{max(n_var)}, "
          f"inequalities {min(n_rows)}-{max(n_rows)}")  # fmt: skip
    results = {}
    for backend in BACKENDS:
        rounds = 20 if backend in ("daqp", "quadprog") else 3
        time_replans(calls, backend, 1)  # warm-up
        results[backend] = time_replans(calls, backend, rounds)
    base = results["daqp"]["median"]
    print("one replan (build + solve), us:")
    print(
        f"  {'backend':9s} {'build':>7s} {'solve':>7s} {'median':>7s} {'p99':>7s} {'max':>7s} {'x daqp':>7s}"
    )
    for backend, r in results.items():
        print(f"  {backend:9s} {r['build_median'] * 1e6:7.1f} {r['solve_median'] * 1e6:7.1f} "
              f"{r['median'] * 1e6:7.1f} {r['p99'] * 1e6:7.1f} {r['max'] * 1e6:7.1f} "
              f"{r['median'] / base:7.2f}")  # fmt: skip
    ticks = time_ticks()
    print(f"online tick (replan amortised over a period): median "
          f"{ticks['tick_amortised_median'] * 1e6:.1f} us, p99 {ticks['tick_amortised_p99'] * 1e6:.1f} us; "
          f"a tick without replan: {ticks['tick_without_replan_median'] * 1e6:.1f} us")  # fmt: skip
    plan = straight(10, 0.2, 0.2)
    gen, qp_t = [], []
    for _ in range(5):
        t0 = time.perf_counter()
        pattern = generate_pattern(plan)
        t1 = time.perf_counter()
        traj = fixed_plan_trajectory(plan)
        t2 = time.perf_counter()
        gen.append(t1 - t0)
        qp_t.append(t2 - t1)
    d = np.linalg.norm(traj.state[:, 0] - pattern.com[:, :2], axis=1)
    print(f"fixed plan (10 steps, {traj.t.shape[0]} samples): QP {np.median(qp_t) * 1e3:.1f} ms, "
          f"preview generate_pattern {np.median(gen) * 1e3:.1f} ms "
          f"(x {np.median(qp_t) / np.median(gen):.2f}); max CoM distance {d.max() * 1e3:.2f} mm")  # fmt: skip


if __name__ == "__main__":
    main()
