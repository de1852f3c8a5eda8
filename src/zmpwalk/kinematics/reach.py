"""Leg reach in double support: a sole the leg reaches only straightened is lifted instead.

With both feet on the ground the reference robot keeps the CoM at its height and
both soles on their prints. When the CoM moves far out over one foot (a recovery
step that landed wide, a hard push), the other leg can hold its print only by
straightening; near the straight knee its joint rates grow without bound (the leg's
length changes little per radian there), the servos extend it at their limits and
the leg pushes the robot off the ground. A leg stretched that far carries little
weight. So, in double support, a sole whose hip lies farther from it than the leg's
hip-to-sole length at the knee bend ``knee`` has its target raised until it lies
that far: the foot unloads and leaves the ground rather than launching the robot.
Frames: world; the hips from the reference configuration.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from zmpwalk.constants import SIDES
from zmpwalk.kinematics.whole_body import SoleTarget
from zmpwalk.robots.derive import leg_geometry
from zmpwalk.robots.model import RobotModel


class LegReach:
    """Each leg's hip joint and its reach: its hip-to-sole length [m] with the knee bent
    ``share`` of its bend in the configuration ``q0`` (the other joints at zero)."""

    def __init__(self, robot: RobotModel, share: float, q0: np.ndarray) -> None:
        m = robot.model
        self.model = m
        self.data = m.createData()
        self.hip_joint: dict[str, int] = {}
        self.length: dict[str, float] = {}
        self.knee: dict[str, float] = {}
        """[rad] each leg's knee bend at its reach: ``share`` of its bend in ``q0``"""
        for side in SIDES:
            g = leg_geometry(robot, side)
            iq = m.joints[m.getJointId(g.knee)].idx_q
            self.knee[side] = knee = share * abs(float(q0[iq]))
            q = pin.neutral(m)
            q[iq] = g.knee_sign * knee
            pin.framesForwardKinematics(m, self.data, q)
            hip = m.getJointId(g.joints[0])
            sole = self.data.oMf[robot.sole_frame_ids[side]].translation
            self.hip_joint[side] = hip
            self.length[side] = float(np.linalg.norm(sole - self.data.oMi[hip].translation))

    def lift_stretched(self, q: np.ndarray, soles: dict[str, SoleTarget]) -> dict[str, SoleTarget]:
        """The sole targets with each one its leg does not reach (hips at configuration
        ``q``) raised to the point at that leg's length above it; the others unchanged."""
        pin.forwardKinematics(self.model, self.data, q)
        out = soles
        for side in SIDES:
            t = soles[side]
            hip = self.data.oMi[self.hip_joint[side]].translation
            dx, dy = float(hip[0] - t.position[0]), float(hip[1] - t.position[1])
            h = float(hip[2] - t.position[2])
            L = self.length[side]
            horizontal = dx * dx + dy * dy
            if horizontal + h * h <= L * L:
                continue
            p = t.position.copy()
            p[2] += h - math.sqrt(max(0.0, L * L - horizontal))
            if out is soles:
                out = dict(soles)
            out[side] = SoleTarget(p, t.rotation, t.linear_velocity, t.angular_velocity)
        return out
