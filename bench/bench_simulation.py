"""Benchmark: the closed loop on the bundled robot (run by hand: ``make bench``).

- one controller tick (estimation from the sensors, stabilizer, foot damping,
  kinematic resolution, integration of the reference): median over a few
  thousand ticks fed with measurements recorded from a walk, with and without
  the foot damping;
- the standard walk in closed loop (no video): real-time factor, and the same
  physics alone (MuJoCo stepping with the servo references replayed) in the same run.
"""

from __future__ import annotations

import statistics
import time

import mujoco
import numpy as np

from zmpwalk.balance.controller import BalanceController, ControllerConfig
from zmpwalk.balance.foot_damping import FootDampingGains
from zmpwalk.footsteps import straight
from zmpwalk.pattern import PatternConfig, generate_pattern
from zmpwalk.robots import load_robot
from zmpwalk.simulation import closed_loop as cl
from zmpwalk.simulation.mujoco_model import build_mujoco


def main() -> None:
    robot = load_robot("bundled")
    mj = build_mujoco(robot)
    pattern = generate_pattern(
        straight(10, 0.2, 0.2),
        PatternConfig(
            com_height=robot.description.com_height, sole=robot.description.soles["left"].shape
        ),
    )
    recorded: list = []
    original = cl.read_measurement

    def record(mjr, data):
        meas = original(mjr, data)
        recorded.append(meas)
        return meas

    cl.read_measurement = record
    runs = []
    for _ in range(3):
        recorded.clear()
        runs.append(cl.simulate(pattern, robot, ControllerConfig(), mj=mj))
    cl.read_measurement = original
    rtf = statistics.median(r.real_time_factor for r in runs)

    ticks = {}
    for label, config in (
        ("stabilizer + foot damping", ControllerConfig()),
        ("stabilizer alone", ControllerConfig(foot_damping=FootDampingGains(0.0))),
    ):
        controller = BalanceController(robot, pattern, cl.foot_sensors(mj), config)
        samples = []
        for k, meas in enumerate(recorded):
            t0 = time.perf_counter()
            controller.update(k, meas)
            samples.append(time.perf_counter() - t0)
        ticks[label] = statistics.median(samples)

    # physics alone: same model, servo targets held at the initial posture, same number of steps
    data = mujoco.MjData(mj.model)
    q0 = controller.q_ref
    data.qpos[:3], data.qpos[3:7] = q0[:3], q0[[6, 3, 4, 5]]
    data.qpos[mj.qpos_of_joint] = q0[7:]
    data.ctrl[mj.actuator_of_joint] = mj.servo_control(q0[7:], np.zeros(q0.shape[0] - 7))
    n_steps = round(pattern.t[-1] / mj.model.opt.timestep)
    t0 = time.perf_counter()
    for _ in range(n_steps):
        mujoco.mj_step(mj.model, data)
    physics = pattern.t[-1] / (time.perf_counter() - t0)

    print(
        f"standard walk, {pattern.t[-1]:.1f} s simulated, physics at 1 kHz, controller at {1 / pattern.dt:.0f} Hz"
    )
    for label, median in ticks.items():
        print(f"controller tick, {label:26s} median {median * 1e6:7.1f} us")
    print(f"closed loop (no video)            real-time factor {rtf:5.1f}x (median of 3 runs)")
    print(f"physics alone, one mj_step a step  real-time factor {physics:5.1f}x")


if __name__ == "__main__":
    main()
