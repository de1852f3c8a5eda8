"""Peak memory per sample of a pattern, its joints and its closed loop (zmpwalk.memory).

Each stage runs in a fresh process on two walk lengths; the difference of the peak
resident sizes over the difference of the sample counts is the cost per sample,
free of the fixed cost of imports and models. Run: python bench/bench_memory.py
"""

from __future__ import annotations

import subprocess
import sys

STAGE = """
import resource, sys
from zmpwalk import PatternConfig, generate_pattern
from zmpwalk.footsteps import straight
stage, steps = sys.argv[1], int(sys.argv[2])
plan = straight(steps, 0.2, 0.2)
if stage == "pattern":
    p = generate_pattern(plan, PatternConfig(com_height=0.68))
else:
    from zmpwalk.robots import load_robot
    from zmpwalk.kinematics.joint_trajectory import resolve_pattern
    robot = load_robot("bundled")
    p = generate_pattern(plan, PatternConfig(com_height=0.68, sole=robot.description.soles["left"].shape))
    j = resolve_pattern(p, robot)
    if stage == "walk":
        from zmpwalk.simulation.closed_loop import simulate
        log = simulate(p, robot)
print(p.t.shape[0], resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)
"""


def peak(stage: str, steps: int) -> tuple[int, int]:
    out = subprocess.run(
        [sys.executable, "-c", STAGE, stage, str(steps)], capture_output=True, text=True, check=True
    ).stdout.split()
    return int(out[0]), int(out[1])


def main() -> None:
    for stage, (short, long) in {
        "pattern": (10, 2000),
        "joints": (4, 60),
        "walk": (4, 40),
    }.items():
        (n0, b0), (n1, b1) = peak(stage, short), peak(stage, long)
        print(f"{stage:8s} {(b1 - b0) / (n1 - n0):8.0f} bytes per sample ({n0} -> {n1} samples)")


if __name__ == "__main__":
    main()
