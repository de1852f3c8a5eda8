"""MuJoCo closed loop: the robot walks (or stands) with the balance controller.

The physics steps at ``SimulationConfig.timestep`` (1 ms); the controller runs
once per pattern sample (``pattern.dt``, 5 ms by default). Between controller
ticks the servo targets follow a cubic Hermite curve from the reference of this
tick to the next, matching the resolved joint rates at both ends, which are also
the servos' velocity reference (a PD servo with velocity feed-forward).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import mujoco
import numpy as np
import pinocchio as pin

from zmpwalk.balance.controller import BalanceController, ControllerConfig, Measurement
from zmpwalk.balance.estimation import FootSensor
from zmpwalk.balance.targets import PatternTargets, TargetSource
from zmpwalk.constants import CONTACT_FORCE, SIDES
from zmpwalk.exceptions import InvalidParameter
from zmpwalk.pattern import WalkingPattern
from zmpwalk.reference.support_polygon import signed_distance_inside, support_polygon
from zmpwalk.robots.model import RobotModel
from zmpwalk.simulation.log import Push, SimulationLog, check_pushes
from zmpwalk.simulation.mujoco_model import MujocoRobot, SimulationConfig, build_mujoco
from zmpwalk.simulation.sensors import SensorConfig, SensorModel

__all__ = ["Push", "SimulationLog", "simulate", "simulate_source"]


def contact_cop(mj: MujocoRobot, data: mujoco.MjData) -> tuple[np.ndarray, float]:
    """Centre of pressure of the ground contact forces (world x, y) and the total normal force."""
    m = mj.model
    sole_geoms = set(mj.sole_geom.values())
    f6 = np.zeros(6)
    num = np.zeros(2)
    total = 0.0
    for i in range(data.ncon):
        c = data.contact[i]
        if c.geom1 not in sole_geoms and c.geom2 not in sole_geoms:
            continue
        mujoco.mj_contactForce(m, data, i, f6)
        normal_world = c.frame[:3] * f6[0]  # contact normal is the first row of the frame
        fz = abs(float(normal_world[2]))
        num += fz * c.pos[:2]
        total += fz
    cop = num / total if total > 0 else np.full(2, np.nan)
    return cop, total


def foot_sensors(mj: MujocoRobot) -> dict[str, FootSensor]:
    return {
        s: FootSensor(mj.ft_site_in_sole[s], mj.foot_mass[s], mj.foot_com_in_sole[s]) for s in SIDES
    }


def read_measurement(mj: MujocoRobot, data: mujoco.MjData) -> Measurement:
    """The exact readings of encoders, IMU (orientation, gyro, accelerometer) and F/T sensors."""
    sd = data.sensordata
    q = sd[mj.imu_quat_sensor : mj.imu_quat_sensor + 4]  # w, x, y, z
    R = pin.Quaternion(q[0], q[1], q[2], q[3]).toRotationMatrix()
    acc = int(mj.model.sensor("imu_acc").adr[0])
    return Measurement(
        t=float(data.time),
        joints=data.qpos[mj.qpos_of_joint].copy(),
        imu_rotation=R,
        forces=np.array([sd[mj.force_sensor[s] : mj.force_sensor[s] + 3] for s in SIDES]),
        torques=np.array([sd[mj.torque_sensor[s] : mj.torque_sensor[s] + 3] for s in SIDES]),
        gyro=sd[mj.imu_gyro_sensor : mj.imu_gyro_sensor + 3].copy(),
        accelerometer=sd[acc : acc + 3].copy(),
    )


def simulate(
    pattern: WalkingPattern,
    robot: RobotModel,
    controller_config: ControllerConfig | None = None,
    sim_config: SimulationConfig | None = None,
    pushes: tuple[Push, ...] = (),
    mj: MujocoRobot | None = None,
    on_tick: Callable[[int, int], None] | None = None,
    frame_callback: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None,
    sensors: SensorConfig | None = None,
) -> SimulationLog:
    """Run ``pattern`` on ``robot`` in MuJoCo; stop early when the robot falls."""
    return simulate_source(
        PatternTargets(pattern), robot, controller_config, sim_config, pushes, mj, on_tick,
        frame_callback, sensors,
    )  # fmt: skip


def simulate_source(
    source: TargetSource,
    robot: RobotModel,
    controller_config: ControllerConfig | None = None,
    sim_config: SimulationConfig | None = None,
    pushes: tuple[Push, ...] = (),
    mj: MujocoRobot | None = None,
    on_tick: Callable[[int, int], None] | None = None,
    frame_callback: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None,
    sensors: SensorConfig | None = None,
) -> SimulationLog:
    """Run the targets of ``source`` (a pattern, or the online walker tick by tick) on
    ``robot`` in MuJoCo through ``sensors``; stop early when the robot falls."""
    sim_cfg = sim_config or SimulationConfig()
    sensor_cfg = sensors or SensorConfig()
    check_pushes(pushes, float(source.t[-1]))
    mj = mj or build_mujoco(robot, sim_cfg)
    m = mj.model
    dt = source.dt
    n_sub = round(dt / m.opt.timestep)
    if n_sub < 1 or abs(n_sub * m.opt.timestep - dt) > 1e-9:
        raise InvalidParameter(
            "dt", f"must be a multiple of the physics step {m.opt.timestep:g} s, got {dt:g}"
        )
    sensor_model = SensorModel(sensor_cfg, dt)
    controller = BalanceController(
        robot, source, foot_sensors(mj), controller_config, sensor_cfg.latency
    )
    data = mujoco.MjData(m)
    q0 = controller.q_ref
    data.qpos[:3] = q0[:3]
    data.qpos[3:7] = q0[[6, 3, 4, 5]]  # pinocchio (x, y, z, w) -> MuJoCo (w, x, y, z)
    data.qpos[mj.qpos_of_joint] = q0[7:]
    data.ctrl[mj.actuator_of_joint] = mj.servo_control(q0[7:], np.zeros(q0.shape[0] - 7))
    mujoco.mj_forward(m, data)
    acts = mj.actuator_of_joint
    K = source.t.shape[0]
    rec = {name: np.full((K, dim), np.nan) for name, dim in (
        ("base_position", 3), ("base_quaternion", 4), ("com_true", 3), ("com_estimate", 3),
        ("zmp_measured", 2), ("cop_contact", 2), ("normal_force", 2), ("foot_tilt", 2),
        ("com_ref", 2), ("zmp_ref", 2), ("com_vel_true", 2), ("com_vel_estimate", 2),
    )}  # fmt: skip
    margin = np.full(K, np.nan)
    base_z0 = float(data.qpos[2])
    fell, fall_time = False, None
    forces = [(p.time, p.time + p.duration, p.force()) for p in pushes]
    v_prev = np.zeros(q0.shape[0] - 7)
    start = time.perf_counter()
    render_time = 0.0
    k_end = K
    for k in range(K):
        meas = sensor_model.read(read_measurement(mj, data))
        q_prev = controller.q_ref[7:].copy()
        out = controller.update(k, meas)
        t = float(data.time)
        push = np.zeros(3)
        for t0, t1, f in forces:
            if t0 <= t < t1:
                push += f
        data.xfrc_applied[mj.base_body, :3] = push
        rec["base_position"][k] = data.qpos[:3]
        rec["base_quaternion"][k] = data.qpos[[4, 5, 6, 3]]
        rec["com_true"][k] = data.subtree_com[0]
        rec["com_estimate"][k] = out.com_estimate
        rec["zmp_measured"][k] = out.zmp_measured
        rec["cop_contact"][k] = contact_cop(mj, data)[0]
        rec["normal_force"][k] = out.normal_force
        rec["com_ref"][k] = out.reference.com
        rec["zmp_ref"][k] = out.reference.zmp_ref
        mujoco.mj_subtreeVel(m, data)
        rec["com_vel_true"][k] = data.subtree_linvel[0, :2]
        rec["com_vel_estimate"][k] = out.com_velocity_estimate
        for j, s in enumerate(SIDES):
            zaxis = data.site_xmat[mj.sole_site[s]].reshape(3, 3)[:, 2]
            rec["foot_tilt"][k, j] = math.acos(max(-1.0, min(1.0, float(zaxis[2]))))
        feet = {
            s: np.array(
                [*data.site_xpos[mj.sole_site[s]][:2], _yaw(data.site_xmat[mj.sole_site[s]])]
            )
            for s in SIDES
        }
        loaded = [s for j, s in enumerate(SIDES) if out.normal_force[j] > CONTACT_FORCE]
        if loaded and np.all(np.isfinite(out.zmp_measured)):
            # the support polygon of the feet actually in contact (loaded)
            phase = loaded[0] if len(loaded) == 1 else "double"
            poly = support_polygon(feet["left"], feet["right"], phase, source.sole)
            margin[k] = signed_distance_inside(out.zmp_measured, poly)
        if frame_callback is not None:
            r0 = time.perf_counter()
            frame_callback(m, data)
            render_time += time.perf_counter() - r0
        if on_tick is not None:
            on_tick(k, K)
        tilt = _tilt(data.qpos[3:7])
        if data.qpos[2] < 0.6 * base_z0 or tilt > 0.8:
            fell, fall_time = True, t
            k_end = k + 1
            break
        # Cubic Hermite reference over the tick: C1 in position, velocity continuous
        # from the previous tick's rate to this one's (no torque steps from kd q'_d).
        q_next, v_next = out.joint_targets, out.joint_velocities
        for i in range(1, n_sub + 1):
            q_d, qd_d = _hermite(q_prev, v_prev, q_next, v_next, dt, i / n_sub)
            data.ctrl[acts] = mj.kp * q_d + mj.kd * qd_d
            mujoco.mj_step(m, data)
        v_prev = v_next
    wall = time.perf_counter() - start - render_time  # rendering is not the closed loop
    sl = slice(0, k_end)
    com_ref = rec.pop("com_ref")
    return SimulationLog(
        t=source.t[sl],
        com_ref=np.column_stack([com_ref[sl], np.full(k_end, source.com_height)]),
        inside_margin=margin[sl],
        fell=fell,
        fall_time=fall_time,
        wall_time=wall,
        pushes=tuple(pushes),
        sensors=sensor_cfg,
        **{name: arr[sl] for name, arr in rec.items()},
    )


def _hermite(
    q0: np.ndarray, v0: np.ndarray, q1: np.ndarray, v1: np.ndarray, h: float, s: float
) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Hermite position and velocity at fraction ``s`` of an interval of length ``h``."""
    s2, s3 = s * s, s * s * s
    q = (
        (2 * s3 - 3 * s2 + 1) * q0
        + (s3 - 2 * s2 + s) * h * v0
        + (3 * s2 - 2 * s3) * q1
        + (s3 - s2) * h * v1
    )
    qd = ((6 * s2 - 6 * s) * (q0 - q1)) / h + (3 * s2 - 4 * s + 1) * v0 + (3 * s2 - 2 * s) * v1
    return q, qd


def _yaw(xmat: np.ndarray) -> float:
    R = xmat.reshape(3, 3)
    return math.atan2(R[1, 0], R[0, 0])


def _tilt(quat_wxyz: np.ndarray) -> float:
    _, x, y, _ = quat_wxyz
    zz = 1.0 - 2.0 * (x * x + y * y)  # world z component of the body z axis
    return math.acos(max(-1.0, min(1.0, zz)))
