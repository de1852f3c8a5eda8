"""Planar (ground-plane) geometry: yaw rotations and angle wrapping, written once."""

from __future__ import annotations

import math

import numpy as np


def wrap_angle(angle: float) -> float:
    """``angle`` [rad] wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def yaw_rotation(yaw: float) -> np.ndarray:
    """Rotation by ``yaw`` [rad] about z in the plane, shape (2, 2)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def yaw_of(rotation: np.ndarray) -> float:
    """Yaw [rad] of a rotation matrix (3, 3): the heading of its x axis about z."""
    return math.atan2(rotation[1, 0], rotation[0, 0])


def yaw_rotation_3d(yaw: float) -> np.ndarray:
    """Rotation by ``yaw`` [rad] about z, shape (3, 3)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
