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
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin

from zmpwalk.balance.controller import BalanceController, ControllerConfig, Measurement
from zmpwalk.balance.estimation import FootSensor
from zmpwalk.balance.targets import PatternTargets, TargetSource
from zmpwalk.constants import CONTACT_FORCE, SIDES
from zmpwalk.pattern import WalkingPattern
from zmpwalk.planar import yaw_of
from zmpwalk.reference.support_polygon import signed_distance_inside, support_polygon
from zmpwalk.robots.model import RobotModel
from zmpwalk.simulation.log import Push, SimulationLog, check_pushes, upright_tilt
from zmpwalk.simulation.mujoco_model import (
    MujocoRobot,
    SimulationConfig,
    build_mujoco,
    physics_steps,
)
from zmpwalk.simulation.sensors import SensorConfig, SensorModel

__all__ = ["ClosedLoop", "Push", "SimulationLog", "TickRecord", "simulate", "simulate_source"]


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


@dataclass(frozen=True)
class TickRecord:
    """What one controller tick measured and commanded (world frame, SI units)."""

    t: float
    base_position: np.ndarray
    base_quaternion: np.ndarray
    """(x, y, z, w)"""
    com_true: np.ndarray
    com_estimate: np.ndarray
    zmp_measured: np.ndarray
    cop_contact: np.ndarray
    normal_force: np.ndarray
    foot_tilt: np.ndarray
    com_ref: np.ndarray
    """(2,) horizontal CoM reference [m]"""
    zmp_ref: np.ndarray
    com_vel_true: np.ndarray
    com_vel_estimate: np.ndarray
    margin: float
    """signed distance of the measured ZMP inside the loaded feet's polygon [m] (NaN: none)"""
    feet: dict[str, np.ndarray]
    """each sole's (x, y, yaw) in MuJoCo"""
    joints: np.ndarray
    """measured joint angles, pinocchio order [rad]"""
    fell: bool


class ClosedLoop:
    """The MuJoCo closed loop, one controller tick per :meth:`step`.

    :func:`simulate_source` runs it to the end of its source; live driving steps
    it against the wall clock and pushes the robot as it goes.
    """

    def __init__(
        self,
        source: TargetSource,
        robot: RobotModel,
        controller_config: ControllerConfig | None = None,
        sim_config: SimulationConfig | None = None,
        mj: MujocoRobot | None = None,
        sensors: SensorConfig | None = None,
    ) -> None:
        self.source = source
        self.sensor_config = sensors or SensorConfig()
        self.mj = mj or build_mujoco(robot, sim_config or SimulationConfig())
        m = self.mj.model
        self.dt = source.dt
        self.n_sub = physics_steps(self.dt, m.opt.timestep)
        self.sensor_model = SensorModel(self.sensor_config, self.dt)
        sc = self.sensor_config
        self.controller = BalanceController(
            robot, source, foot_sensors(self.mj), controller_config, sc.latency, sc.imu_noise
        )
        self.data = mujoco.MjData(m)
        q0 = self.controller.q_ref
        self.data.qpos[:3] = q0[:3]
        self.data.qpos[3:7] = q0[[6, 3, 4, 5]]  # pinocchio (x, y, z, w) -> MuJoCo (w, x, y, z)
        self.data.qpos[self.mj.qpos_of_joint] = q0[7:]
        self.data.ctrl[self.mj.actuator_of_joint] = self.mj.servo_control(
            q0[7:], np.zeros(q0.shape[0] - 7)
        )
        mujoco.mj_forward(m, self.data)
        self.base_z0 = float(self.data.qpos[2])
        self._v_prev = np.zeros(q0.shape[0] - 7)

    @property
    def t(self) -> float:
        """Simulated time [s]."""
        return float(self.data.time)

    def step(self, k: int, pushes: tuple[Push, ...] = ()) -> TickRecord:
        """Controller tick ``k``, then the physics until the next one (unless the robot fell).

        ``pushes`` act on the base: each physics step applies their mean force over
        it (:func:`push_force`), so every push delivers its impulse in full, however
        short and wherever it falls between controller ticks.
        """
        mj, data = self.mj, self.data
        meas = self.sensor_model.read(read_measurement(mj, data))
        q_prev = self.controller.q_ref[7:].copy()
        out = self.controller.update(k, meas)
        record = self._record(out)
        if not record.fell:
            self._advance(q_prev, out.joint_targets, out.joint_velocities, pushes)
        return record

    def _record(self, out: Any) -> TickRecord:
        mj, data = self.mj, self.data
        mujoco.mj_subtreeVel(mj.model, data)
        tilt = np.empty(2)
        for j, s in enumerate(SIDES):
            zaxis = data.site_xmat[mj.sole_site[s]].reshape(3, 3)[:, 2]
            tilt[j] = math.acos(max(-1.0, min(1.0, float(zaxis[2]))))
        feet: dict[str, np.ndarray] = {
            s: np.array(
                [
                    *data.site_xpos[mj.sole_site[s]][:2],
                    yaw_of(data.site_xmat[mj.sole_site[s]].reshape(3, 3)),
                ]
            )
            for s in SIDES
        }
        margin = math.nan
        loaded = [s for j, s in enumerate(SIDES) if out.normal_force[j] > CONTACT_FORCE]
        if loaded and np.all(np.isfinite(out.zmp_measured)):
            # the support polygon of the feet actually in contact (loaded)
            phase = loaded[0] if len(loaded) == 1 else "double"
            poly = support_polygon(feet["left"], feet["right"], phase, self.source.sole)
            margin = signed_distance_inside(out.zmp_measured, poly)
        quaternion = data.qpos[[4, 5, 6, 3]]  # (x, y, z, w)
        fell = data.qpos[2] < FALL_HEIGHT * self.base_z0 or upright_tilt(quaternion) > FALL_TILT
        return TickRecord(
            t=float(data.time),
            base_position=data.qpos[:3].copy(),
            base_quaternion=quaternion,
            com_true=data.subtree_com[0].copy(),
            com_estimate=out.com_estimate,
            zmp_measured=out.zmp_measured,
            cop_contact=contact_cop(mj, data)[0],
            normal_force=out.normal_force,
            foot_tilt=tilt,
            com_ref=out.reference.com,
            zmp_ref=out.reference.zmp_ref,
            com_vel_true=data.subtree_linvel[0, :2].copy(),
            com_vel_estimate=out.com_velocity_estimate,
            margin=margin,
            feet=feet,
            joints=data.qpos[mj.qpos_of_joint],
            fell=bool(fell),
        )

    def _advance(
        self, q_prev: np.ndarray, q_next: np.ndarray, v_next: np.ndarray, pushes: tuple[Push, ...]
    ) -> None:
        # Cubic Hermite reference over the tick: C1 in position, velocity continuous
        # from the previous tick's rate to this one's (no torque steps from kd q'_d).
        mj, data = self.mj, self.data
        h = mj.model.opt.timestep
        for i in range(1, self.n_sub + 1):
            q_d, qd_d = _hermite(q_prev, self._v_prev, q_next, v_next, self.dt, i / self.n_sub)
            data.ctrl[mj.actuator_of_joint] = mj.kp * q_d + mj.kd * qd_d
            data.xfrc_applied[mj.base_body, :3] = push_force(pushes, float(data.time), h)
            mujoco.mj_step(mj.model, data)
        self._v_prev = v_next


FALL_HEIGHT = 0.6
"""a run stops as a fall when the base drops below this share of its initial height"""
FALL_TILT = 0.8
"""[rad] or when the base tilts this far from upright"""
END_TILT = 0.5
"""[rad] a base tilted this far at the run's end is a fall under way (counted as one)"""

_RECORDED = (
    "base_position", "base_quaternion", "com_true", "com_estimate", "zmp_measured",
    "cop_contact", "normal_force", "foot_tilt", "com_ref", "zmp_ref", "com_vel_true",
    "com_vel_estimate", "joints",
)  # fmt: skip


def push_force(pushes: tuple[Push, ...], t: float, h: float) -> np.ndarray:
    """The pushes' mean force over the physics step [t, t + h) [s], world (3,) [N]."""
    total = np.zeros(3)
    for p in pushes:
        overlap = min(t + h, p.time + p.duration) - max(t, p.time)
        if overlap > 0.0:
            total += p.force() * (overlap / h)
    return total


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
    check_pushes(pushes, float(source.t[-1]))
    loop = ClosedLoop(source, robot, controller_config, sim_config, mj, sensors)
    K = source.t.shape[0]
    rows: list[TickRecord] = []
    start = time.perf_counter()
    render_time = 0.0
    for k in range(K):
        record = loop.step(k, pushes)
        rows.append(record)
        if frame_callback is not None:
            r0 = time.perf_counter()
            frame_callback(loop.mj.model, loop.data)
            render_time += time.perf_counter() - r0
        if on_tick is not None:
            on_tick(k, K)
        if record.fell:
            break
    wall = time.perf_counter() - start - render_time  # rendering is not the closed loop
    n = len(rows)
    arrays = {name: np.array([getattr(r, name) for r in rows]) for name in _RECORDED}
    soles = np.array([[r.feet[s] for s in SIDES] for r in rows])
    com_ref = arrays.pop("com_ref")
    falling = not rows[-1].fell and upright_tilt(rows[-1].base_quaternion) > END_TILT
    fell = rows[-1].fell or falling
    return SimulationLog(
        t=source.t[:n],
        com_ref=np.column_stack([com_ref, np.full(n, source.com_height)]),
        inside_margin=np.array([r.margin for r in rows]),
        fell=fell,
        fall_time=float(source.t[n - 1]) if fell else None,  # (the tick's time, as t)
        falling_at_end=falling,
        wall_time=wall,
        pushes=tuple(pushes),
        sensors=loop.sensor_config,
        gains=loop.controller.stabilizer.gains,
        kinematic_noise=loop.controller.kinematic_noise,
        soles=soles,
        **arrays,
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
