"""Benchmark: walking-pattern generation (run by hand: ``make bench``).

Times, on the standard walk (10 steps of 0.2 m, width 0.2 m, 0.7 s single and
0.1 s double support, z_c = 0.8 m, dt = 5 ms, preview controller):

- offline generation: ``PreviewController.track`` (both axes, CoM position,
  velocity and acceleration at every sample);
- the same with a straightforward per-sample Python loop (``track_loop``);
- one online tick (``update``);
- Drake's ``ZmpPlanner`` (plan + sampling at 5 ms) where ``pydrake`` imports;
- long walks: the whole ``generate_pattern`` (plan checks, gait sampling, gains,
  tracking) for 10 and 1000 steps, the max |model ZMP - reference| per fifth of
  the walk and the time per sample (a long walk should be as exact, and as fast
  per sample, as a short one).

Reports medians and ratios measured in the same run.
"""

from __future__ import annotations

import platform
import statistics
import time
from collections.abc import Callable

import numpy as np

from zmpwalk.footsteps import straight
from zmpwalk.pattern import PatternConfig, generate_pattern
from zmpwalk.reference import sample_gait
from zmpwalk.tracking import PreviewController


def median_time(fn: Callable[[], object], repeat: int, warmup: int = 3) -> float:
    for _ in range(warmup):
        fn()
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples)


def drake_planner(zmp_ref: np.ndarray, dt: float, z_c: float) -> Callable[[], object] | None:
    try:
        from pydrake.trajectories import PiecewisePolynomial

        try:
            from pydrake.planning import ZmpPlanner
        except ImportError:  # older Drake
            from pydrake.systems.controllers import ZmpPlanner
    except ImportError:
        return None
    t = np.arange(zmp_ref.shape[0]) * dt
    # Drake plans from a piecewise-linear ZMP reference: give it the breakpoints.
    change = np.flatnonzero(np.any(np.abs(np.diff(zmp_ref, 2, axis=0)) > 1e-12, axis=1)) + 1
    idx = np.unique(np.concatenate([[0], change, [zmp_ref.shape[0] - 1]]))
    ref = PiecewisePolynomial.FirstOrderHold(t[idx], zmp_ref[idx].T)

    def run() -> object:
        planner = ZmpPlanner()
        x0 = np.array([zmp_ref[0, 0], zmp_ref[0, 1], 0.0, 0.0])  # CoM (x, y, vx, vy)
        planner.Plan(ref, x0, z_c, 9.81, np.eye(2), 1e-6 * np.eye(2))
        com = planner.get_nominal_com()
        comd = planner.get_nominal_comd()
        comdd = planner.get_nominal_comdd()
        return [com.vector_values(t), comd.vector_values(t), comdd.vector_values(t)]

    return run


def main() -> None:
    plan = straight(10, 0.2, 0.2)
    gait = sample_gait(plan, 0.005)
    ctrl = PreviewController()
    ref = gait.zmp_ref
    n = ref.shape[0]
    window = np.repeat(ref[:1], ctrl.gains.preview_length + 1, axis=0)

    t_offline = median_time(lambda: ctrl.track(ref), repeat=200)
    t_loop = median_time(lambda: ctrl.track_loop(ref), repeat=15)
    ctrl.reset(ref[0])
    t_tick = median_time(lambda: ctrl.update(window), repeat=5000, warmup=100)
    drake = drake_planner(ref, 0.005, 0.8)
    t_drake = median_time(drake, repeat=15) if drake else None

    print(
        f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}"
    )
    print(
        f"standard walk: {n} samples at 5 ms ({gait.t[-1]:.2f} s), preview {ctrl.gains.preview_length}"
    )
    print(f"offline track (zmpwalk)      median {t_offline * 1e3:8.3f} ms")
    print(
        f"per-sample Python loop       median {t_loop * 1e3:8.3f} ms   ratio {t_loop / t_offline:6.1f}x"
    )
    if t_drake is not None:
        print(
            f"Drake ZmpPlanner + sampling  median {t_drake * 1e3:8.3f} ms   ratio {t_drake / t_offline:6.1f}x"
        )
    else:
        print("Drake ZmpPlanner             not installed (pip install drake to compare)")
    print(f"online tick (update)         median {t_tick * 1e6:8.2f} us")
    long_walks()


def long_walks() -> None:
    """generate_pattern on 10 and 1000 steps: error per fifth, time per sample."""
    cfg = PatternConfig(com_height=0.8)
    per_sample = {}
    for n_steps, repeat in ((10, 41), (1000, 7)):
        plan = straight(n_steps, 0.2, 0.2)
        pattern = generate_pattern(plan, cfg)
        n = pattern.t.shape[0]
        err = np.abs(pattern.zmp - pattern.zmp_ref).max(axis=1)
        fifths = " ".join(f"{part.max() * 1e3:6.2f}" for part in np.array_split(err, 5))
        t = median_time(lambda plan=plan: generate_pattern(plan, cfg), repeat=repeat)
        per_sample[n_steps] = t / n
        print(
            f"generate_pattern {n_steps:4d} steps {n:6d} samples  median {t * 1e3:8.2f} ms"
            f"  {t / n * 1e6:5.2f} us/sample  max |zmp - ref| per fifth [mm] {fifths}"
        )
    print(f"time per sample, 1000 / 10 steps: {per_sample[1000] / per_sample[10]:.2f}x")


if __name__ == "__main__":
    main()
