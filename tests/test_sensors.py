"""Simulated sensors: noise of the configured scale, reproducible given the seed, latency in ticks."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from zmpwalk.balance.controller import Measurement
from zmpwalk.exceptions import InvalidParameter
from zmpwalk.simulation.sensors import SensorConfig, SensorModel


def exact(t: float) -> Measurement:
    return Measurement(
        t=t,
        joints=np.zeros(12),
        imu_rotation=np.eye(3),
        forces=np.tile([0.0, 0.0, 225.0], (2, 1)),
        torques=np.zeros((2, 3)),
        gyro=np.zeros(3),
        accelerometer=np.array([0.0, 0.0, 9.81]),
    )


def readings(cfg: SensorConfig, n: int = 4000) -> list[Measurement]:
    model = SensorModel(cfg, 0.005)
    return [model.read(exact(k * 0.005)) for k in range(n)]


def test_noise_has_the_configured_standard_deviations() -> None:
    cfg = SensorConfig(imu_noise=0.5, ft_force_noise=2.0, ft_torque_noise=0.2, seed=3)
    out = readings(cfg)
    rot = np.array([pin.log3(m.imu_rotation) for m in out])
    np.testing.assert_allclose(rot.std(axis=0), math.radians(0.5), rtol=0.05)
    gyro = np.array([m.gyro for m in out])
    np.testing.assert_allclose(gyro.std(axis=0), math.radians(0.5) / 0.1, rtol=0.05)
    acc = np.array([m.accelerometer for m in out])
    np.testing.assert_allclose(acc.std(axis=0), 9.81 * math.radians(0.5), rtol=0.05)
    f = np.array([m.forces for m in out]).reshape(-1, 6)
    np.testing.assert_allclose(f.std(axis=0), 2.0, rtol=0.05)
    np.testing.assert_allclose(f.mean(axis=0), np.tile([0.0, 0.0, 225.0], 2), atol=0.1)
    tq = np.array([m.torques for m in out]).reshape(-1, 6)
    np.testing.assert_allclose(tq.std(axis=0), 0.2, rtol=0.05)


def test_same_seed_same_readings_other_seed_other_readings() -> None:
    a = readings(SensorConfig(imu_noise=1.0, ft_force_noise=1.0, seed=7), 50)
    b = readings(SensorConfig(imu_noise=1.0, ft_force_noise=1.0, seed=7), 50)
    c = readings(SensorConfig(imu_noise=1.0, ft_force_noise=1.0, seed=8), 50)
    assert all(np.array_equal(x.imu_rotation, y.imu_rotation) for x, y in zip(a, b, strict=True))
    assert all(np.array_equal(x.forces, y.forces) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[10].forces, c[10].forces)


def test_latency_hands_over_the_reading_of_d_ticks_ago() -> None:
    out = readings(SensorConfig(latency=0.02), 20)
    assert [m.t for m in out[4:]] == pytest.approx([k * 0.005 for k in range(16)])
    assert [m.t for m in out[:4]] == [0.0] * 4  # before the first reading arrives: the first
    with pytest.raises(InvalidParameter, match="latency"):
        SensorModel(SensorConfig(latency=0.012), 0.005)
