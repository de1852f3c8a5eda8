"""Push recovery with the live online walker: largest survivable push, with and without steps.

Standing (zero command, 4 s, push over 0.1 s on the pelvis at t = 1 s) and walking
(0.2 m/s, 8 s, pushes at three phases of one step), bisection on the impulse per
direction ('survived': the robot did not fall), and standing a scan of every whole
N s from 24 to 46 (``scan``: survival is not monotone in J), and the pinned standing
pushes of the tests at 16 push times (``times``). Then the capture-point
prediction (xi = J / (m omega) beyond the sole edge less the trigger margin: a step
is needed) against what the simulation did, and the capture bound of a sideways push
towards the loaded foot (``bounds``: the push-side foot must step out, after the other
foot has stepped beside it; the ankle holds the capture point at the loaded sole's
outer edge meanwhile; two-stage: the ZMP on the inward sole during the outward swing).
Run by hand:
``.venv/bin/python bench/bench_recovery.py [standing] [scan] [times] [walking] [grid] [theory]
[bounds] [FIELD=VALUE ...] [shift=S] [robot=NAME]`` (RecoveryConfig overrides, and
``stance_heading=false`` for the estimator's; ``shift``: the grid's pushes S seconds
later; ``robot``: another robot than the bundled one, its servo gains)
(a few minutes on one core).
"""

from __future__ import annotations

import math
import sys

import numpy as np

from zmpwalk.balance.controller import ControllerConfig
from zmpwalk.balance.state_estimation import EstimatorConfig
from zmpwalk.online.commands import CommandSchedule
from zmpwalk.online.config import QpMpcConfig, RecoveryConfig
from zmpwalk.online.live import WalkerTargets
from zmpwalk.online.walker import OnlineWalker
from zmpwalk.robots import load_robot
from zmpwalk.simulation.closed_loop import Push, simulate_source
from zmpwalk.simulation.mujoco_model import SimulationConfig, build_mujoco

LIFT = 0.6 + 3 * 0.8
"""[s] a lift-off of the walk at 0.2 m/s: 0.6 s transfer, steps every 0.8 s (0.7 + 0.1)"""
PHASES = {"early SS": LIFT + 0.1, "late SS": LIFT + 0.5, "DS": LIFT + 0.75}
"""[s] the pushes' times: 0.1 and 0.5 s after that lift-off, and in the double support"""


def capture_bound(mass: float, omega: float, xi0: float, p: float, reach: float, T: float) -> float:
    """Largest impulse [N s] a step can capture that lands after ``T`` [s] with its sole's
    outer edge at most at ``reach`` [m], the ankle holding the capture point at ``p``
    [m] until then, from a capture point ``xi0`` [m]; all along the push (Koolen 2012,
    eq. 11: xi(T) = p + (xi - p) exp(omega T) <= reach)."""
    return mass * omega * (p + (reach - p) * math.exp(-omega * T) - xi0)


def capture_bound_two_stage(
    mass: float, omega: float, xi0: float, p: float, p_in: float, reach: float, T1: float,
    T2: float,
) -> float:  # fmt: skip
    """Largest impulse [N s] the loaded foot's outward step captures, the ankle holding
    the capture point at ``p`` (the loaded sole's outer edge) for ``T1`` [s], then, while
    that foot swings out for ``T2`` [s], the ZMP on the other sole at ``p_in`` [m] (its
    edge on the push's side) until the outward sole lands with its outer edge at
    ``reach`` [m]: :func:`capture_bound` of the swing carried back through the hold."""
    r1 = p_in + (reach - p_in) * math.exp(-omega * T2)
    return capture_bound(mass, omega, xi0, p, r1, T1)


def capture_time(mass: float, omega: float, xi0: float, p: float, reach: float, J: float) -> float:
    """Latest landing [s] after the push of a step that captures ``J`` [N s]: the inverse
    of :func:`capture_bound` in T (NaN when the ankle alone holds it, or when no step
    within ``reach`` can)."""
    r = (J / (mass * omega) + xi0 - p) / (reach - p)
    return -math.log(r) / omega if 0.0 < r <= 1.0 else math.nan


def two_stage(m: float, omega: float, xi0: float, p: float, inward: float, reach: float,
              T1: float, T2: float) -> None:  # fmt: skip
    """Print :func:`capture_bound_two_stage` for an inward step beside the loaded foot
    (``inward`` [m] centre to centre, its edge on the push's side ``inward`` inside ``p``)
    and for one landing in line with it (behind or ahead: no crossing, the outward step
    reaching ``inward`` further)."""
    beside = capture_bound_two_stage(m, omega, xi0, p, p - inward, reach, T1, T2)
    in_line = capture_bound_two_stage(m, omega, xi0, p, p, reach + inward, T1, T2)
    print(f"  two-stage (the ZMP on the inward sole during the {T2:.2f} s outward swing): "
          f"{beside:.1f} N s; the inward step in line with the loaded foot: {in_line:.1f} N s")  # fmt: skip


def bounds(robot, omega: float, sole, limits, rec: RecoveryConfig, qp: QpMpcConfig) -> None:
    """Sideways pushes towards the loaded foot: the capture bound of the recovery timing."""
    w, m, step_width = sole.width, robot.mass, qp.step_width
    # the soles side by side: the walker's least step width (sole_margin included)
    planner = OnlineWalker(qp, sole=sole, limits=limits).qp
    inward = float(planner.min_step_width(np.zeros(1))[0])
    p = 0.5 * step_width + 0.5 * w  # the loaded sole's outer edge, from the feet midpoint
    reach = 0.5 * step_width - inward + limits.max_step_width + 0.5 * w
    # the unloaded foot lifts at the trigger and steps in (inner single support), then
    # the loaded one steps out after the inner double support (0: one control tick)
    inner_ds = max(rec.inner_double_support, qp.dt)
    T = rec.inner_single_support + inner_ds + rec.single_support
    J = capture_bound(m, omega, 0.0, p, reach, T)
    print(f"standing y: two steps in {T:.2f} s, outer edge {reach:.3f} m: bound {J:.1f} N s")
    two_stage(m, omega, 0.0, p, inward, reach, T - rec.single_support, rec.single_support)
    t40 = capture_time(m, omega, 0.0, p, reach, 40.0)
    print(f"  40 N s needs the outward step within {t40:.2f} s of the push")
    T2 = 2 * (rec.double_support + rec.single_support)
    J2 = capture_bound(m, omega, 0.0, p, reach, T2)
    print(
        f"  with a double support before the first and two equal steps ({T2:.2f} s): {J2:.1f} N s"
    )
    for T in (0.3, 0.5):
        print(
            f"  with both steps in {T:.2f} s: {capture_bound(m, omega, 0.0, p, reach, T):.1f} N s"
        )
    # walking at 0.2 m/s, pushes of bench 'walking' towards the stance side; the capture
    # point of the plan at the push from the walker alone (no simulation)
    cases = {"early SS -y": (PHASES["early SS"], "-y"), "late SS -y": (PHASES["late SS"], "-y"),
             "DS y": (PHASES["DS"], "y")}  # fmt: skip
    for name, (t, direction) in cases.items():
        walker = OnlineWalker(QpMpcConfig(com_height=robot.description.com_height),
                              sole=sole, limits=limits)  # fmt: skip
        walker.set_command(0.2, 0.0, 0.0)
        while walker.t < t - 1e-9:
            walker.update()
        sign = 1.0 if direction == "y" else -1.0
        stance = walker.feet()["left" if sign > 0 else "right"]
        xi0 = sign * float(walker.capture_point()[1])
        edge = sign * stance.y + 0.5 * w
        reach_w = sign * stance.y - inward + limits.max_step_width + 0.5 * w
        # a push out past the stance foot: the swing lands at the cut (<= the quick
        # single_support from lift-off, >= 1 sample after the trigger one sample after
        # the push), then double support and a quick step out; with the walking
        # recovery timing (walking_single_support, >= min_landing_time after the
        # trigger) instead, for comparison
        lift = LIFT if name != "DS y" else LIFT + 0.8
        for label, ss, lead, ds in (
            ("quick steps", rec.single_support, 0.1, inner_ds),
            ("walking recovery timing", rec.walking_single_support, rec.min_landing_time,
             rec.double_support),
        ):  # fmt: skip
            land = max(min(lift + 0.7, lift + ss), t + 0.1 + lead)
            T = land + ds + ss - t
            J = capture_bound(m, omega, xi0, edge, reach_w, T)
            print(f"walking {name}: outward step {T:.2f} s after the push ({label}): "
                  f"bound {J:.1f} N s")  # fmt: skip
            two_stage(m, omega, xi0, edge, inward, reach_w, T - ss, ss)
        # how soon the outward step must land to catch 25 N s
        t25 = capture_time(m, omega, xi0, edge, reach_w, 25.0)
        print(f"walking {name}: 25 N s needs the outward step within {t25:.2f} s of the push")


ACCEPTANCE = (("x", 32.0), ("-x", 32.0), ("y", 34.0), ("-y", 34.0), ("y", 40.0), ("-y", 40.0))
"""[N s] standing pushes: those tests/test_recovery.py pins at t = 1 s (32 along x, 34
along y) and 40 N s along y (0.88 of the two-step capture bound)"""


def acceptance_over_push_times(run) -> None:
    """The standing acceptance pushes at 16 times from 0.80 to 1.25 s (7 s runs): a
    survival is no fall and the walker standing again at the end."""
    times = [round(0.8 + 0.03 * i, 2) for i in range(16)]
    for direction, J in ACCEPTANCE:
        row = ""
        for t in times:
            log, src = run(0.0, 7.0, Push(t, J, direction), True)
            row += "+" if not log.fell and src.walker.mode == "standing" else "."
        print(f"standing {direction:>2s} {J:g} N s at t = 0.80...1.25 s (+ survived): {row} "
              f"{row.count('+')} of {len(times)}", flush=True)  # fmt: skip


def main() -> None:
    # robot=NAME (default bundled): the robot whose pushes to measure, with its servo gains
    name = next((a.split("=", 1)[1] for a in sys.argv[1:] if a.startswith("robot=")), "bundled")
    args = [a for a in sys.argv[1:] if not a.startswith("robot=")]
    robot = load_robot(name)
    d = robot.description
    physics = SimulationConfig(kp=d.servo_kp, kd=d.servo_kd)
    mj = build_mujoco(robot, physics)
    qp = QpMpcConfig(com_height=d.com_height)
    sole = d.soles["left"].shape
    omega = math.sqrt(9.81 / d.com_height)

    # RecoveryConfig overrides on the command line, e.g. walking_single_support=0.4
    # min_landing_time=0.1 (the comparison columns of docs/simulation.md)
    overrides = {
        k: (v.lower() == "true") if v.lower() in ("true", "false") else float(v)
        for k, v in (a.split("=", 1) for a in args if "=" in a)
    }
    # grid: every push later by shift [s] (the count's spread between shifted grids is
    # its noise: compare settings on several)
    shift = float(overrides.pop("shift", 0.0))
    # stance_heading=false: the estimate's heading from the IMU (EstimatorConfig)
    heading = EstimatorConfig(stance_heading=bool(overrides.pop("stance_heading", True)))
    controller = ControllerConfig(estimator=heading)

    def run(vx, duration, push, stepping):
        src = WalkerTargets(
            CommandSchedule.constant(vx, 0.0, 0.0), duration, qp, sole=sole,
            limits=d.step_limits(), recovery=RecoveryConfig(stepping=stepping, **overrides),
        )  # fmt: skip
        log = simulate_source(src, robot, controller, physics, pushes=(push,), mj=mj)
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

    only = [a for a in args if "=" not in a] or [
        "standing", "scan", "times", "walking", "grid", "theory", "bounds"
    ]  # fmt: skip
    if "times" in only:
        acceptance_over_push_times(run)
    if "bounds" in only:
        rec = RecoveryConfig(**overrides)
        bounds(robot, omega, sole, d.step_limits(), rec, qp)
        # the widest stance the bundled legs hold with the pelvis over one foot
        # (docs/simulation.md: hip 0.534 m above the ankle, straight leg 0.60 m)
        reach = d.step_limits().replace(max_step_width=0.09 + math.sqrt(0.60**2 - 0.534**2))
        print(f"with max_step_width {reach.max_step_width:.2f} m:")
        bounds(robot, omega, sole, reach, rec, qp)
    if "standing" in only:
        for direction in ("x", "-x", "y", "-y"):
            on = largest(0.0, 4.0, 1.0, direction, True)
            off = largest(0.0, 4.0, 1.0, direction, False)
            print(f"standing {direction:>2s}: with steps {on:5.1f} N s, ankle only {off:5.1f} N s",
                  flush=True)  # fmt: skip
    if "scan" in only:
        # survival at every whole N s from 24 to 46 (bisection assumes a monotone outcome)
        for direction in ("x", "-x", "y", "-y"):
            row = "".join(
                "." if run(0.0, 4.0, Push(1.0, float(J), direction), True)[0].fell else "+"
                for J in range(24, 47)
            )
            print(f"standing {direction:>2s}, 24...46 N s (+ survived): {row}", flush=True)
    if "walking" in only:
        for name, t in PHASES.items():
            row = [
                f"{dr}: {largest(0.2, 8.0, t, dr, True, 40.0):4.1f}"
                for dr in ("x", "-x", "y", "-y")
            ]
            print(f"walking {name:8s} (t = {t:.2f} s): " + ", ".join(row) + " N s", flush=True)
    if "grid" in only:
        # less sensitive to single outcomes: 15 / 20 / 25 / 30 N s at each phase and
        # 0.05 s before and after it (144 runs), survivals of 3 per impulse
        total = 0
        for name, t in PHASES.items():
            row = []
            for dr in ("x", "-x", "y", "-y"):
                n = [
                    sum(not run(0.2, 8.0, Push(t + o + shift, J, dr), True)[0].fell
                        for o in (-0.05, 0.0, 0.05))
                    for J in (15.0, 20.0, 25.0, 30.0)
                ]  # fmt: skip
                total += sum(n)
                row.append(f"{dr}: {'/'.join(map(str, n))}")
            print(f"grid {name:8s}: " + ", ".join(row), flush=True)
        print(f"grid: {total} of 144 survived")
    if "theory" in only:
        margin = OnlineWalker(qp, sole=sole, recovery=RecoveryConfig(**overrides)).capture_margin
        edge = sole.length / 2
        print(f"capture point xi = J / (m omega), omega {omega:.2f} 1/s; step predicted when "
              f"xi > {edge:.3f} - {margin:.3f} m")  # fmt: skip
        print("where: the capture point at the first landing, predicted from the push "
              "(impulse at its middle, the ankle at the sole's front edge: xi(t) = p + "
              "(xi_0 - p) exp(omega t)) and simulated (MuJoCo's c + c'/omega)")  # fmt: skip
        for J in (5.0, 10.0, 12.0, 14.0, 16.0, 20.0, 25.0, 30.0):
            log, src = run(0.0, 3.0, Push(1.0, J, "x"), True)
            xi = J / (robot.mass * omega)
            steps = src.walker.recovery_steps
            first = "no step"
            if steps:
                t = steps[0].t_land
                k = round(t / (log.t[1] - log.t[0]))
                sim = log.com_true[k, 0] + log.com_vel_true[k, 0] / omega
                pred = "inside the sole"  # the ankle alone could hold it there
                if xi > edge:
                    pred = f"{edge + (xi - edge) * math.exp(omega * (t - 1.05)):.3f}"
                first = (f"first step x {steps[0].x:.3f} m at {t:.2f} s, xi there predicted "
                         f"{pred}, simulated {sim:.3f} m")  # fmt: skip
            print(f"J {J:5.1f} N s: xi {xi:.3f} m, predicted {'step' if xi > edge - margin else 'no step'}, "
                  f"simulated {len(steps)} steps ({first}), fell={log.fell}", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
