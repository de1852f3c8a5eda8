"""Push recovery with the live online walker: largest survivable push, with and without steps.

Standing (zero command, 4 s, push over 0.1 s on the pelvis at t = 1 s) and walking
(0.2 m/s, 8 s, pushes at three phases of one step), bisection on the impulse per
direction; 'survived' means the robot did not fall. Then the capture-point
prediction (xi = J / (m omega) beyond the sole edge less the trigger margin: a step
is needed) against what the simulation did. Run by hand:
``.venv/bin/python bench/bench_recovery.py`` (a few minutes on one core).
"""

from __future__ import annotations

import math
import sys

from zmpwalk.balance.controller import ControllerConfig
from zmpwalk.online.commands import CommandSchedule
from zmpwalk.online.config import QpMpcConfig, RecoveryConfig
from zmpwalk.online.live import WalkerTargets
from zmpwalk.robots import load_robot
from zmpwalk.simulation.closed_loop import Push, simulate_source
from zmpwalk.simulation.mujoco_model import build_mujoco


def main() -> None:
    robot = load_robot("bundled")
    mj = build_mujoco(robot)
    d = robot.description
    qp = QpMpcConfig(com_height=d.com_height)
    sole = d.soles["left"].shape
    omega = math.sqrt(9.81 / d.com_height)

    def run(vx, duration, push, stepping):
        src = WalkerTargets(
            CommandSchedule.constant(vx, 0.0, 0.0), duration, qp, sole=sole,
            recovery=RecoveryConfig(stepping=stepping),
        )  # fmt: skip
        log = simulate_source(src, robot, ControllerConfig(), pushes=(push,), mj=mj)
        return log, src

    def largest(vx, duration, t, direction, stepping, hi=60.0):
        lo = 0.0
        for _ in range(7):
            mid = 0.5 * (lo + hi)
            if run(vx, duration, Push(t, mid, direction), stepping)[0].fell:
                hi = mid
            else:
                lo = mid
        return lo

    only = sys.argv[1:] or ["standing", "walking", "theory"]
    if "standing" in only:
        for direction in ("x", "-x", "y", "-y"):
            on = largest(0.0, 4.0, 1.0, direction, True)
            off = largest(0.0, 4.0, 1.0, direction, False)
            print(f"standing {direction:>2s}: with steps {on:5.1f} N s, ankle only {off:5.1f} N s",
                  flush=True)  # fmt: skip
    if "walking" in only:
        # first landing of the walk at 0.2 m/s: 0.6 s transfer + 0.7 s single support;
        # the steps repeat every 0.8 s: early SS 0.1 s after lift-off, late 0.5 s, DS
        base = 0.6 + 3 * 0.8
        phases = {"early SS": base + 0.1, "late SS": base + 0.5, "DS": base + 0.75}
        for name, t in phases.items():
            row = [
                f"{dr}: {largest(0.2, 8.0, t, dr, True, 40.0):4.1f}"
                for dr in ("x", "-x", "y", "-y")
            ]
            print(f"walking {name:8s} (t = {t:.2f} s): " + ", ".join(row) + " N s", flush=True)
    if "theory" in only:
        margin = RecoveryConfig().capture_margin
        edge = sole.length / 2
        print(f"capture point xi = J / (m omega), omega {omega:.2f} 1/s; step predicted when "
              f"xi > {edge:.3f} - {margin:.3f} m")  # fmt: skip
        for J in (5.0, 10.0, 12.0, 14.0, 16.0, 20.0, 25.0):
            log, src = run(0.0, 3.0, Push(1.0, J, "x"), True)
            xi = J / (robot.mass * omega)
            steps = src.walker.recovery_steps
            first = f"first step x {steps[0].x:.3f} m" if steps else "no step"
            print(f"J {J:5.1f} N s: xi {xi:.3f} m, predicted {'step' if xi > edge - margin else 'no step'}, "
                  f"simulated {len(steps)} steps ({first}), fell={log.fell}", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
