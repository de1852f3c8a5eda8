"""Sensor noise and latency on the bundled robot: the figures of docs/simulation.md.

``walk``: the standard walk (10 x 0.2 m, footstep plan) under each sensor condition,
the RMS distance of MuJoCo's contact CoP from the ZMP reference and the share of
ticks with the F/T ZMP inside the support polygon. ``stand``: a 5 s stand with
recovery steps on (the default) under IMU noise, over four noise seeds: the
recovery steps the noise alone set off (no push) and falls. ``online``: the same for
a 6 s online walk at 0.2 m/s.
``factor=F``: the stands and walks with the kinematic CoM noise's IMU factor F
(``state_estimation.IMU_TILT_FACTOR``, default 2; 0: 3 mm whatever the IMU).
Run by hand: ``.venv/bin/python bench/bench_sensors.py [walk] [stand] [online] [factor=F]``
(about three minutes on one core).
"""

from __future__ import annotations

import sys

import numpy as np

from zmpwalk.balance.controller import ControllerConfig
from zmpwalk.balance.state_estimation import EstimatorConfig
from zmpwalk.footsteps import standing, straight
from zmpwalk.online.commands import CommandSchedule
from zmpwalk.online.source import OnlineWalk
from zmpwalk.pattern import PatternConfig, generate_pattern
from zmpwalk.pipeline import RunSettings, simulate_run
from zmpwalk.robots import load_robot
from zmpwalk.simulation.closed_loop import simulate
from zmpwalk.simulation.mujoco_model import build_mujoco
from zmpwalk.simulation.sensors import SensorConfig

RAW = ControllerConfig(estimator=EstimatorConfig(orientation_crossover=0.0, com_filter=False))
FILTERS = ControllerConfig()
AS_GIVEN = ControllerConfig(delay_gain_scaling=False)
FT = {"ft_force_noise": 2.0, "ft_torque_noise": 0.2}
WALK_ROWS = (
    ("no noise", "raw IMU, kinematic CoM", RAW, SensorConfig()),
    ("no noise", "filters (default)", FILTERS, SensorConfig()),
    ("IMU 0.5 deg", "raw", RAW, SensorConfig(imu_noise=0.5)),
    ("IMU 0.5 deg, F/T 2 N / 0.2 N m", "filters", FILTERS, SensorConfig(imu_noise=0.5, **FT)),
    ("IMU 2 deg, F/T 2 N / 0.2 N m", "filters", FILTERS, SensorConfig(imu_noise=2.0, **FT)),
    ("latency 10 ms", "filters, k_p 1 as configured", AS_GIVEN, SensorConfig(latency=0.01)),
    ("latency 10 ms", "filters, k_p scaled (default)", FILTERS, SensorConfig(latency=0.01)),
    ("latency 20 ms", "filters, k_p 1 as configured", AS_GIVEN, SensorConfig(latency=0.02)),
    ("latency 20 ms", "filters, k_p scaled (default)", FILTERS, SensorConfig(latency=0.02)),
    ("latency 40 ms", "filters, k_p 1 as configured", AS_GIVEN, SensorConfig(latency=0.04)),
    ("latency 40 ms", "filters, k_p scaled (default)", FILTERS, SensorConfig(latency=0.04)),
)
SEEDS = (0, 1, 2, 3)


def cop_rms(log) -> float:
    """RMS distance [m] of MuJoCo's contact CoP from the ZMP reference."""
    e = np.linalg.norm(log.cop_contact - log.zmp_ref, axis=1)
    return float(np.sqrt(np.nanmean(e**2)))


def walk(robot, mj, cfg: PatternConfig) -> None:
    pattern = generate_pattern(straight(10, 0.2, 0.2), cfg)
    print("| condition | estimator | ZMP error | inside support |\n|---|---|---|---|")
    for condition, estimator, controller, sensors in WALK_ROWS:
        log = simulate(pattern, robot, controller, mj=mj, sensors=sensors.replace(seed=1))
        inside = log.inside_margin[np.isfinite(log.inside_margin)]
        error = f"{1000 * cop_rms(log):.1f} mm" + (", fall" if log.fell else "")
        print(f"| {condition} | {estimator} | {error} | {100 * np.mean(inside > 0):.1f} % |")


def unpushed(robot, cfg: PatternConfig, source, label: str) -> None:
    """Recovery steps and falls of ``source`` under IMU noise alone, per seed."""
    for imu in (0.5, 1.0, 2.0):
        steps, falls = [], 0
        for seed in SEEDS:
            sensors = SensorConfig(imu_noise=imu, seed=seed, **FT)
            s = RunSettings(pattern=cfg, video=False, sensors=sensors)
            run = simulate_run(source, s, robot)
            steps.append(len(run.recovery.steps) if run.recovery else 0)
            falls += run.log.fell
        print(f"{label}, IMU {imu:g} deg + F/T: recovery steps per seed {steps}, falls {falls}")


def main(args: list[str]) -> None:
    from zmpwalk.balance import state_estimation

    for a in [a for a in args if a.startswith("factor=")]:
        state_estimation.IMU_TILT_FACTOR = float(a.split("=", 1)[1])
        args.remove(a)
    robot = load_robot("bundled")
    d = robot.description
    cfg = PatternConfig(com_height=d.com_height, sole=d.soles["left"].shape)
    todo = args or ["walk", "stand", "online"]
    if "walk" in todo:
        walk(robot, build_mujoco(robot), cfg)
    if "stand" in todo:
        unpushed(robot, cfg, standing(d.step_width, 5.0), "stand 5 s")
    if "online" in todo:
        online = OnlineWalk(CommandSchedule.constant(0.2, 0.0, 0.0), 6.0)
        unpushed(robot, cfg, online, "online walk 0.2 m/s 6 s")


if __name__ == "__main__":
    main(sys.argv[1:])
