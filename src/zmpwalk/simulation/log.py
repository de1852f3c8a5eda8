"""What a closed-loop run records, and the pushes it applies: plain data, no simulator.

Reading or plotting results needs these types but not MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from zmpwalk.config import Config, param
from zmpwalk.exceptions import InvalidParameter

DIRECTIONS = {"x": (1.0, 0.0), "-x": (-1.0, 0.0), "y": (0.0, 1.0), "-y": (0.0, -1.0)}
"""push directions in world and their unit vectors"""


@dataclass(frozen=True)
class Push(Config):
    """A horizontal push on the body: ``impulse`` [N s] along ``direction`` (world), over ``duration`` [s]."""

    time: float = param(flag="push-time", help="time of the push", unit="s", ge=0.0)
    impulse: float = param(flag="push-impulse", help="impulse of the push", unit="N s", ge=0.0)
    direction: str = param(
        "x", "direction of the push (world)", choices=tuple(DIRECTIONS), flag="push-direction"
    )
    duration: float = param(0.1, "duration of each push", "s", gt=0.0, flag="push-duration")

    def force(self) -> np.ndarray:
        """The constant force applied during the push, world (3,) [N]."""
        d = DIRECTIONS[self.direction]
        f = self.impulse / self.duration
        return np.array([f * d[0], f * d[1], 0.0])


def check_pushes(pushes: tuple[Push, ...], run_duration: float) -> None:
    """Refuse a push that would start, or go on, after the run ends (``run_duration``
    [s]): its impulse would not be delivered in full."""
    for p in pushes:
        if p.time >= run_duration:
            raise InvalidParameter(
                "time",
                f"a push at {p.time:g} s lies past the end of the run ({run_duration:.2f} s)",
                owner=Push,
            )
        if p.time + p.duration > run_duration + 1e-9:
            longest = math.floor((run_duration - p.time) * 1e3 + 1e-6) / 1e3  # (rounded down)
            raise InvalidParameter(
                "duration",
                f"a push from {p.time:g} s over {p.duration:g} s ends past the end of the run "
                f"({run_duration:.2f} s): at most {longest:g} s",
                owner=Push,
            )


def upright_tilt(quaternion_xyzw: np.ndarray) -> float:
    """Angle [rad] between a body's z axis, turned by the unit quaternion (x, y, z, w),
    and the world's."""
    x, y = quaternion_xyzw[0], quaternion_xyzw[1]
    return math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (x * x + y * y))))


@dataclass(frozen=True)
class SimulationLog:
    """Recorded closed-loop run, one row per controller tick (world frame, SI units)."""

    t: np.ndarray
    """time [s], (K,)"""
    base_position: np.ndarray
    """base (root link) position [m], (K, 3)"""
    base_quaternion: np.ndarray
    """base orientation, unit quaternion (x, y, z, w), (K, 4)"""
    com_true: np.ndarray
    """MuJoCo's CoM [m], (K, 3)"""
    com_estimate: np.ndarray
    """the controller's CoM estimate [m], (K, 3), in the plan's frame: the stance sole at
    its planned print and yaw (off the world by any yaw the robot turned on its soles)"""
    zmp_measured: np.ndarray
    """ZMP from the ankle F/T sensors [m], (K, 2); NaN with no loaded foot"""
    cop_contact: np.ndarray
    """centre of pressure of MuJoCo's contact forces [m], (K, 2)"""
    zmp_ref: np.ndarray
    """ZMP reference [m], (K, 2)"""
    com_ref: np.ndarray
    """CoM reference [m], (K, 3)"""
    normal_force: np.ndarray
    """ground normal force on the left and right foot [N], (K, 2)"""
    foot_tilt: np.ndarray
    """tilt of each sole from horizontal [rad], (K, 2)"""
    inside_margin: np.ndarray
    """signed distance of the measured ZMP inside the support polygon [m], (K,)"""
    fell: bool
    fall_time: float | None
    wall_time: float
    """seconds of controller and physics (rendering excluded)"""
    pushes: tuple[Push, ...] = field(default_factory=tuple)
    com_vel_true: np.ndarray | None = None
    """MuJoCo's CoM velocity (x, y) [m/s], (K, 2)"""
    com_vel_estimate: np.ndarray | None = None
    """the controller's CoM velocity estimate (x, y) [m/s], (K, 2); zero without the filter"""
    sensors: Any = None
    """the :class:`~zmpwalk.simulation.sensors.SensorConfig` the run read its sensors through"""
    gains: Any = None
    """the :class:`~zmpwalk.balance.stabilizer.StabilizerGains` the stabilizer applied (the
    configured ones, k_p lowered for a measurement delay)"""
    soles: np.ndarray | None = None
    """MuJoCo's sole poses (x [m], y [m], yaw [rad]) in world, (K, 2, 3), rows left, right"""
    falling_at_end: bool = False
    """the run ended with the base tilted past ``closed_loop.END_TILT``, not yet down: a
    fall under way, counted in ``fell`` (``fall_time`` the run's last tick)"""
    joints: np.ndarray | None = None
    """MuJoCo's joint angles [rad], (K, n) in the order of ``RobotModel.joint_names``"""
    kinematic_noise: float | None = None
    """[m] the kinematic CoM noise the CoM filter weighed by (None: no CoM filter)"""

    @property
    def final_tilt(self) -> float:
        """Tilt of the base from upright at the last tick [rad]."""
        return upright_tilt(self.base_quaternion[-1])

    @property
    def real_time_factor(self) -> float:
        dt = self.t[1] - self.t[0] if len(self.t) > 1 else 0.0
        return float(self.t[-1] + dt) / max(self.wall_time, 1e-9)
