"""Push recovery study: largest survivable push while standing, with and without the stabilizer.

For each direction (x, -x, y, -y), bisection on the impulse of a 0.1 s push on
the pelvis at t = 1 s during 3 s of standing; 'survived' means the robot did not
fall. Then compares, for the same pushes (moderate ones and 90 % of the smaller
limit), the peak ZMP excursion, foot tilt and settling time. Run by hand:
``.venv/bin/python bench/bench_push.py`` (about 30 s on one core).
"""

from __future__ import annotations

import math

from zmpwalk.balance.controller import ControllerConfig
from zmpwalk.footsteps import FootstepPlan, StepTiming, straight
from zmpwalk.pattern import PatternConfig, generate_pattern
from zmpwalk.results.sim_files import push_response
from zmpwalk.robots import load_robot
from zmpwalk.simulation.closed_loop import Push, simulate
from zmpwalk.simulation.mujoco_model import build_mujoco


def main() -> None:
    robot = load_robot("bundled")
    mj = build_mujoco(robot)
    plan = FootstepPlan(straight(1, 0.0, 0.2).footsteps[:2], StepTiming(0.7, 0.1, 3.0, 0.0))
    pattern = generate_pattern(
        plan,
        PatternConfig(
            com_height=robot.description.com_height, sole=robot.description.soles["left"].shape
        ),
    )
    omega = math.sqrt(9.81 / pattern.config.com_height)
    half = robot.description.soles["left"].shape.length / 2
    print(f"robot mass {robot.mass:.1f} kg, omega_n {omega:.2f} 1/s, sole half-length {half} m")
    print(
        f"ankle-strategy bound a * omega_n = {half * omega:.3f} m/s -> {robot.mass * half * omega:.1f} N s"
    )

    def pushed(impulse: float, direction: str, stabilizer: bool):
        return simulate(
            pattern,
            robot,
            ControllerConfig(stabilizer=stabilizer),
            pushes=(Push(1.0, impulse, direction),),
            mj=mj,
        )

    def survives(impulse: float, direction: str, stabilizer: bool) -> bool:
        return not pushed(impulse, direction, stabilizer).fell

    results = {}
    for direction in ("x", "-x", "y", "-y"):
        for stabilizer in (True, False):
            lo, hi = 0.0, 40.0
            for _ in range(8):
                mid = 0.5 * (lo + hi)
                if survives(mid, direction, stabilizer):
                    lo = mid
                else:
                    hi = mid
            results[(direction, stabilizer)] = lo
            print(
                f"{direction:>2s} stabilizer={'on ' if stabilizer else 'off'} largest survivable impulse "
                f"{lo:5.2f} N s (delta v {lo / robot.mass:.3f} m/s)",
                flush=True,
            )
    print("same push, with and without the stabilizer:")
    for direction, impulse in [(d, j) for d in ("x", "y") for j in (6.9, 11.0, 13.0)] + [
        (d, 0.9 * min(results[(d, True)], results[(d, False)])) for d in ("x", "y")
    ]:
        for stabilizer in (True, False):
            log = pushed(impulse, direction, stabilizer)
            r = push_response(log)[0]
            settle = "n/a" if r.settle_time is None else f"{r.settle_time:.2f} s"
            print(
                f"{direction:>2s} {impulse:5.2f} N s stabilizer={'on ' if stabilizer else 'off'}: peak ZMP excursion "
                f"{r.peak_zmp_excursion * 1e3:5.1f} mm, max foot tilt {math.degrees(r.max_foot_tilt):5.2f} deg, "
                f"settle {settle}, fell={log.fell}",
                flush=True,
            )


if __name__ == "__main__":
    main()
