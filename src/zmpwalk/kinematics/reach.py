"""Leg reach in double support: a sole the leg reaches only straightened is lifted instead.

With both feet on the ground the reference robot keeps the CoM at its height and
both soles on their prints. When the CoM moves far out over one foot (a recovery
step that landed wide, a hard push), the other leg can hold its print only by
straightening; near the straight knee its joint rates grow without bound (the leg's
length changes little per radian there), the servos extend it at their limits and
the leg pushes the robot off the ground. So, in double support, a sole whose hip
lies farther from it than the leg's hip-to-sole length at a given knee bend is
raised until it lies that far (at most ``MAX_LIFT``): the foot unloads and leaves the
ground rather than launching the robot. Frames: world; the hips from the reference
configuration.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from zmpwalk.constants import SIDES
from zmpwalk.kinematics.whole_body import SoleTarget
from zmpwalk.robots.model import RobotModel

MAX_LIFT = 0.05
"""[m] the highest a sole is lifted (a hip farther out than the leg reaches at any height)"""


class LegReach:
    """Each leg's hip joint and its reach: its hip-to-sole length [m] with the knee bent
    ``share`` of its bend in the configuration ``q0`` (the other leg joints at zero)."""

    def __init__(self, robot: RobotModel, share: float, q0: np.ndarray) -> None:
        from zmpwalk.robots.derive import leg_geometry  # (robots derive from kinematics)

        m = robot.model
        self.model = m
        self.data = m.createData()
        self.hip_joint: dict[str, int] = {}
        self.length: dict[str, float] = {}
        self.knee: dict[str, float] = {}
        """[rad] each leg's knee bend at its reach"""
        for side in SIDES:
            g = leg_geometry(robot, side)
            iq = m.joints[m.getJointId(g.knee)].idx_q
            self.knee[side] = share * abs(float(q0[iq]))
            q = pin.neutral(m)
            q[iq] = g.knee_sign * self.knee[side]
            self.hip_joint[side] = m.getJointId(g.joints[0])
            self.length[side] = leg_geometry(robot, side, q).length

    def lifts(self, q: np.ndarray, soles: dict[str, SoleTarget]) -> np.ndarray:
        """How far [m] to raise each sole target (rows left, right) so that its leg, hips at
        configuration ``q``, reaches it: 0 within reach, else z_hip - sqrt(L^2 - d^2) - z
        (d the hip's horizontal distance), at most ``MAX_LIFT``."""
        pin.forwardKinematics(self.model, self.data, q)
        out = np.zeros(2)
        for i, side in enumerate(SIDES):
            p = soles[side].position
            hip = self.data.oMi[self.hip_joint[side]].translation
            dx, dy, h = float(hip[0] - p[0]), float(hip[1] - p[1]), float(hip[2] - p[2])
            L2, d2 = self.length[side] ** 2, dx * dx + dy * dy
            if d2 + h * h > L2:
                out[i] = min(MAX_LIFT, h - math.sqrt(L2 - d2)) if d2 < L2 else MAX_LIFT
        return out

    @staticmethod
    def raised(soles: dict[str, SoleTarget], lifts: np.ndarray) -> dict[str, SoleTarget]:
        """The sole targets, each raised by its lift [m] (rows left, right)."""
        out = dict(soles)
        for side, dz in zip(SIDES, lifts.tolist(), strict=True):
            if dz:
                t = soles[side]
                p = t.position.copy()
                p[2] += dz
                out[side] = SoleTarget(p, t.rotation, t.linear_velocity, t.angular_velocity)
        return out


def highest_com(robot: RobotModel) -> float:
    """The highest CoM above the soles [m] the legs reach: the CoM's height over the
    higher sole in the nominal posture with both legs straight (their joints at
    pinocchio's neutral, the configuration their reach is measured in). A walk needs
    bent knees, so the practical height is lower still."""
    m = robot.model
    q = robot.q_nominal.copy()
    neutral = pin.neutral(m)
    for side in SIDES:
        for name in robot.description.leg(side).joints:
            j = m.joints[m.getJointId(name)]
            q[j.idx_q : j.idx_q + j.nq] = neutral[j.idx_q : j.idx_q + j.nq]
    data = m.createData()
    pin.centerOfMass(m, data, q)
    pin.framesForwardKinematics(m, data, q)
    soles = [data.oMf[robot.sole_frame_ids[s]].translation[2] for s in SIDES]
    return float(data.com[0][2] - max(soles))
