"""Simulated sensors: noise on the IMU and the ankle F/T sensors, and a measurement latency.

The noise is white and Gaussian, drawn per controller tick from ``numpy.random.default_rng(seed)``,
so a run is reproducible given its seed:

- IMU orientation: the reading is ``R_true exp([n]x)``, n ~ N(0, s^2 I) in the IMU frame,
  s = ``imu_noise`` [deg per axis];
- gyro of matching scale: s_gyro = s / ``IMU_NOISE_TIME`` [rad/s per axis]
  (0.5 deg -> 5 deg/s), white per tick of dt: integrated over a time tau it errs by
  s_gyro sqrt(dt tau), 0.22 s over 0.1 s at dt = 5 ms (a rate noise density of
  s_gyro sqrt(dt), 0.35 deg/s/sqrt(Hz) for 0.5 deg at 5 ms: it scales with dt);
- accelerometer of matching scale: s_acc = g s [m/s^2 per axis], the specific-force
  noise whose tilt reading errs by s;
- F/T: ``ft_force_noise`` [N] and ``ft_torque_noise`` [N m] per axis, in the sensor frame.

A latency of d ticks (``latency`` [s], a whole multiple of the controller period)
hands the controller, at tick k, the reading of tick k - d (d = 0: the current one).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from zmpwalk.balance.controller import Measurement
from zmpwalk.config import Config, param
from zmpwalk.constants import GRAVITY
from zmpwalk.exceptions import InvalidParameter

IMU_NOISE_TIME = 0.1
"""[s]: the gyro's noise is the orientation noise per this time"""


@dataclass(frozen=True)
class SensorConfig(Config):
    """Noise of the IMU and the ankle F/T sensors, a measurement latency, and the noise seed."""

    imu_noise: float = param(
        0.0, "IMU orientation noise per axis (gyro and accelerometer noise scale with it)", "deg",
        ge=0.0, le=20.0,
    )  # fmt: skip
    ft_force_noise: float = param(0.0, "ankle F/T force noise per axis", "N", ge=0.0, cli=False)
    ft_torque_noise: float = param(0.0, "ankle F/T moment noise per axis", "N m", ge=0.0, cli=False)
    latency: float = param(
        0.0, "age of every measurement the controller receives (whole controller ticks)", "s",
        ge=0.0, le=0.2,
    )  # fmt: skip
    seed: int = param(0, "seed of the sensor noise", "", ge=0, integer=True)

    @property
    def ideal(self) -> bool:
        return self.imu_noise == 0 and self.ft_force_noise == 0 and self.ft_torque_noise == 0

    @property
    def gyro_noise(self) -> float:
        """Gyro noise per axis [rad/s]."""
        return math.radians(self.imu_noise) / IMU_NOISE_TIME

    @property
    def accelerometer_noise(self) -> float:
        """Accelerometer noise per axis [m/s^2]."""
        return GRAVITY * math.radians(self.imu_noise)

    def delay_ticks(self, dt: float) -> int:
        """The latency in controller ticks of ``dt`` [s]; raises unless a whole multiple."""
        d = round(self.latency / dt)
        if abs(d * dt - self.latency) > 1e-9:
            raise InvalidParameter(
                "latency",
                f"must be a whole multiple of the controller period {dt:g} s, got {self.latency:g}",
                owner=SensorConfig,
            )
        return d


class SensorModel:
    """Turns the simulator's exact readings into noisy, delayed ones."""

    def __init__(self, config: SensorConfig, dt: float) -> None:
        self.config = config
        self.delay = config.delay_ticks(dt)
        self.rng = np.random.default_rng(config.seed)
        self._queue: deque[Measurement] = deque()
        self._s_rot = math.radians(config.imu_noise)

    def read(self, exact: Measurement) -> Measurement:
        """The reading the controller receives this tick."""
        c, rng = self.config, self.rng
        m = exact
        if not c.ideal:
            R = exact.imu_rotation
            gyro, acc = exact.gyro, exact.accelerometer
            if self._s_rot > 0:
                R = R @ pin.exp3(rng.normal(0.0, self._s_rot, 3))
                if gyro is not None:
                    gyro = gyro + rng.normal(0.0, c.gyro_noise, 3)
                if acc is not None:
                    acc = acc + rng.normal(0.0, c.accelerometer_noise, 3)
            forces = exact.forces + rng.normal(0.0, c.ft_force_noise, (2, 3))
            torques = exact.torques + rng.normal(0.0, c.ft_torque_noise, (2, 3))
            m = replace(
                exact, imu_rotation=R, gyro=gyro, accelerometer=acc, forces=forces, torques=torques
            )
        if self.delay == 0:
            return m
        self._queue.append(m)
        while len(self._queue) > self.delay + 1:
            self._queue.popleft()
        return self._queue[0]
