"""Benchmark: one kinematic-resolution tick (``KinematicResolver.compute``).

A tick is: forward kinematics, Jacobians and CoM Jacobian (pinocchio), the
task-space feedback, the Choi 2007 resolution with its damped solves, for a
single-support instant of the standard walk; then the same instant with both
hands moving in the body frame (two more damped solves, the arms embedded in the
CoM motion: the worst case). Reported as medians; Talos where example-robot-data
is installed. Run by hand: ``make bench``.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import replace

import numpy as np

from zmpwalk.exceptions import RobotDescriptionError
from zmpwalk.footsteps import straight
from zmpwalk.kinematics.joint_trajectory import base_limb_sides, resolve_pattern, targets_at
from zmpwalk.kinematics.whole_body import HandTarget, KinematicResolver
from zmpwalk.pattern import PatternConfig, generate_pattern
from zmpwalk.robots import load_robot


def bench_robot(name: str, repeat: int = 3000) -> None:
    try:
        robot = load_robot(name)
    except RobotDescriptionError as err:
        print(f"{name:8s} skipped: {err}")
        return
    z_c = robot.description.com_height
    pattern = generate_pattern(
        straight(4, 0.2, 0.2),
        PatternConfig(com_height=z_c, sole=robot.description.soles["left"].shape),
    )
    t0 = time.perf_counter()
    traj = resolve_pattern(pattern, robot)
    whole = time.perf_counter() - t0
    resolver = KinematicResolver(robot)
    sides = base_limb_sides(pattern.phase)
    k = int(next(i for i, p in enumerate(pattern.phase) if p != "double")) + 40
    q = traj.q[k]
    targets = targets_at(pattern, k, sides[k], z_c)
    moving = replace(
        targets,
        hands={
            name: HandTarget(p, np.array([0.1, 0.0, 0.05]))
            for name, p in resolver.nominal_hands.items()
        },
    )
    n = pattern.t.shape[0]
    line = f"{name:8s} {robot.model.nv - 6:2d} joints"
    for label, tgt in (("tick", targets), ("hands moving", moving)):
        median, p10 = time_ticks(resolver, q, tgt, repeat)
        line += f"  {label} median {median:6.1f} us (p10 {p10:6.1f})"
    print(f"{line}   whole pattern {n} samples {whole:.2f} s")


def time_ticks(resolver: KinematicResolver, q, targets, repeat: int) -> tuple[float, float]:
    """Median and 10th percentile [us] of ``repeat`` ticks after a warm-up."""
    for _ in range(200):
        resolver.compute(q, targets)
    samples = []
    for _ in range(repeat):
        t = time.perf_counter()
        resolver.compute(q, targets)
        samples.append(time.perf_counter() - t)
    return statistics.median(samples) * 1e6, sorted(samples)[repeat // 10] * 1e6


def main() -> None:
    for name in ("bundled", "talos"):
        bench_robot(name)


if __name__ == "__main__":
    main()
