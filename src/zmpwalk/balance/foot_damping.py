"""Foot damping control: the stance foot's CoP tracks the ZMP reference through the ankle.

Past the papers' stabilizer: Kajita et al. 2010 ("Biped walking stabilization based
on linear inverted pendulum tracking", IROS) close the ankle torque loop with a
damping controller, theta' = (tau_d - tau) / D - theta / T. Here, in single support,
the desired ankle moment is the one that puts the stance foot's CoP on the ZMP
reference, so with f_z the foot's normal force and e = p_ref - p_cop the CoP error
in the sole's axes (x forward, y left)::

    roll'  = -f_z e_y / D - roll / T
    pitch' = +f_z e_x / D - pitch / T

(a positive pitch about the sole's y axis presses the toe down and moves the CoP
forward). The (roll, pitch) offsets tilt the stance sole's target in the kinematic
reference; the foot stays flat on the ground, so the position servos turn the
offset into ankle torque. With servos of stiffness k_p the CoP error decays with
the time constant D / k_p (40 ms for D = 1200 N m s/rad and 3e4 N m/rad); the loop
rang from D = 600 (20 ms) on the bundled robot. In double support, and for a foot
in the air, the offsets return to zero with the time constant T.

The CoM/ZMP stabilizer (Choi 2007) acts on the ZMP through the CoM's acceleration,
slowly and with the delay of the measured-ZMP filter; this loop acts on it through
the ankle, fast: it damps the 30-100 Hz ringing of the ZMP feedback loop and the
CoP error within each single support.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from zmpwalk.config import Config, param
from zmpwalk.constants import SIDES
from zmpwalk.kinematics.whole_body import SoleTarget


@dataclass(frozen=True)
class FootDampingGains(Config):
    """Damping D [N m s/rad] (0: off) and the return time constant T [s] of the offsets."""

    damping: float = param(
        1200.0,
        "damping D of the stance ankle's CoP loop in single support, with the stabilizer (0: off)",
        "N m s/rad",
        ge=0.0,
        flag="foot-damping",
    )
    leak_time: float = param(
        1.0, "time constant T of the ankle offsets' return to zero", "s", gt=0.0,
        flag="foot-damping-leak",
    )  # fmt: skip

    @property
    def enabled(self) -> bool:
        return self.damping > 0


class FootDamping:
    """The (roll, pitch) offsets of both ankles [rad], integrated once per tick."""

    def __init__(self, gains: FootDampingGains, dt: float) -> None:
        gains.check()
        self.gains = gains
        self.dt = dt
        self.offsets = np.zeros((2, 2))  # rows left, right: (roll, pitch) [rad]

    def update(
        self,
        stance: str | None,
        zmp_ref: np.ndarray,
        cop: np.ndarray,
        normal_force: np.ndarray,
        sole_rotations: np.ndarray,
    ) -> np.ndarray:
        """Advance the offsets by one tick and return them, (2, 2).

        ``stance`` is the single-support foot ('left' or 'right'), None in double
        support; ``zmp_ref`` (2,) and the per-foot ``cop`` (2, 2) are world (x, y) [m],
        ``normal_force`` (2,) [N], ``sole_rotations`` (2, 3, 3) sole -> world.
        """
        g = self.gains
        j = -1 if stance is None or not g.enabled else SIDES.index(stance)
        _damping_step(
            self.offsets, j, normal_force, cop, zmp_ref, sole_rotations,
            g.damping, g.leak_time, self.dt,
        )  # fmt: skip
        return self.offsets

    def tilt_soles(self, soles: dict[str, SoleTarget]) -> dict[str, SoleTarget]:
        """The sole targets with the current offsets applied (feet at zero unchanged)."""
        out = dict(soles)
        for side, (roll, pitch) in zip(SIDES, self.offsets.tolist(), strict=True):
            if roll or pitch:
                t = soles[side]
                rotation = self.tilt(t.rotation, roll, pitch)
                out[side] = SoleTarget(t.position, rotation, t.linear_velocity, t.angular_velocity)
        return out

    @staticmethod
    def tilt(rotation: np.ndarray, roll: float, pitch: float) -> np.ndarray:
        """A sole rotation (sole -> world) turned by roll about its x, then pitch about its y."""
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        return _times_rx_ry(rotation, cr, sr, cp, sp)


@njit(cache=True)
def _times_rx_ry(rotation: np.ndarray, cr: float, sr: float, cp: float, sp: float) -> np.ndarray:
    """rotation Rx(roll) Ry(pitch) from the angles' cosines and sines (a BLAS product, as
    numpy's)."""
    Rx_Ry = np.array([[cp, 0.0, sp], [sr * sp, cr, -sr * cp], [-cr * sp, sr, cr * cp]])
    return np.ascontiguousarray(rotation) @ Rx_Ry


@njit(cache=True)
def _damping_step(
    offsets: np.ndarray,
    stance: int,
    normal_force: np.ndarray,
    cop: np.ndarray,
    zmp_ref: np.ndarray,
    sole_rotations: np.ndarray,
    damping: float,
    leak_time: float,
    dt: float,
) -> None:
    """One tick of :meth:`FootDamping.update` on ``offsets`` (2, 2), in place; ``stance``
    the single-support foot's row, -1 for none."""
    rate = -offsets / leak_time
    if stance >= 0:
        j = stance
        fz = normal_force[j]
        if fz > 0.0 and not math.isnan(cop[j, 0]):
            R = sole_rotations[j]
            e0, e1 = zmp_ref[0] - cop[j, 0], zmp_ref[1] - cop[j, 1]
            e_x = R[0, 0] * e0 + R[1, 0] * e1  # the error in the sole's axes
            e_y = R[0, 1] * e0 + R[1, 1] * e1
            rate[j, 0] += -fz * e_y / damping
            rate[j, 1] += fz * e_x / damping
    for i in range(2):
        for a in range(2):
            offsets[i, a] += rate[i, a] * dt
