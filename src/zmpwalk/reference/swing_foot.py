"""Swing-foot trajectories: lift-off to touch-down with zero end velocity and acceleration."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from zmpwalk.planar import wrap_angle


def min_jerk(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic blend b(s) = 10s^3 - 15s^4 + 6s^5 and its first two derivatives in s.

    b(0) = 0, b(1) = 1, b' = b'' = 0 at both ends.
    """
    s = np.clip(s, 0.0, 1.0)
    b = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
    db = 30.0 * s**2 * (1.0 - s) ** 2
    ddb = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)
    return b, db, ddb


def lift_profile(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Height profile h(s) = 64 s^3 (1 - s)^3 (peak 1 at s = 0.5) and dh/ds.

    Zero value, velocity and acceleration at both ends.
    """
    s = np.clip(s, 0.0, 1.0)
    h = 64.0 * s**3 * (1.0 - s) ** 3
    dh = 192.0 * s**2 * (1.0 - s) ** 2 * (1.0 - 2.0 * s)
    return h, dh


@dataclass(frozen=True)
class SwingSegment:
    """One swing: start and end sole poses ``(x, y, yaw)`` in world, duration [s], height [m]."""

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    duration: float
    height: float

    def sample(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pose ``(x, y, z, yaw)`` in world and its time derivative at times ``tau`` [s] since lift-off.

        Returns two arrays of shape (n, 4): pose [m, rad] and velocity [m/s, rad/s].
        """
        s = np.asarray(tau, dtype=float) / self.duration
        b, db, _ = min_jerk(s)
        h, dh = lift_profile(s)
        x0, y0, yaw0 = self.start
        x1, y1, yaw1 = self.end
        dyaw = wrap_angle(yaw1 - yaw0)
        delta = np.array([x1 - x0, y1 - y0, 0.0, dyaw])
        pose = np.array([x0, y0, 0.0, yaw0]) + b[:, None] * delta
        pose[:, 2] = self.height * h
        vel = (db[:, None] * delta) / self.duration
        vel[:, 2] = self.height * dh / self.duration
        inside = (s >= 0.0) & (s <= 1.0)
        vel[~inside] = 0.0
        return pose, vel
