"""The 3D scene of a walking robot in a viser server, updated one :class:`SceneFrame` at a time.

The scene does not know where frames come from: :class:`~zmpwalk.viewer.replay.ReplayViewer`
feeds it from a recorded run, and a live loop can call :meth:`Scene.update` with
frames of its own.

Drawings (world frame, z up, metres):

- the robot from its URDF (``viser.extras.ViserUrdf``, meshes included), its
  root placed at the base pose of the frame; without yourdfpy, or when the
  URDF's meshes cannot be loaded, the link shapes of
  :mod:`zmpwalk.viewer.geometry` placed by pinocchio;
- the planned footprints (outlines, blue left, red right) and the support polygon
  of the moment (green, the soles in contact);
- the ZMP reference (green sphere) and the measured ZMP (red sphere) on the ground;
- the CoM (orange sphere), a line down to its ground projection (small orange sphere);
- the normal force on each foot as an upward grey arrow from the sole, 0.5 m for
  the robot's weight; a push as a magenta arrow into the CoM, 0.03 m per N s.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from zmpwalk.constants import GRAVITY
from zmpwalk.footsteps.footstep import SoleShape
from zmpwalk.reference.support_polygon import sole_corners_in_world
from zmpwalk.viewer.geometry import ShapePoser, matrix_to_wxyz, robot_shapes
from zmpwalk.viewer.recording import SIDES, Footstep, SceneFrame

LEFT, RIGHT = (31, 119, 180), (214, 39, 40)
RED_ZMP = (214, 39, 40)
GREEN, ORANGE, GREY, MAGENTA = (44, 160, 44), (255, 127, 14), (90, 90, 90), (227, 119, 194)
FORCE_LENGTH = 0.5
"""arrow length [m] of a normal force equal to the robot's weight"""
PUSH_LENGTH = 0.03
"""arrow length [m] per N s of push impulse"""


def _loop_segments(poly: np.ndarray, z: float) -> np.ndarray:
    """(m, 2, 3) segments of a closed planar polygon at height ``z``."""
    p = np.column_stack([poly, np.full(len(poly), z)])
    return np.stack([p, np.roll(p, -1, axis=0)], axis=1)


class Scene:
    """Robot, footprints, support polygon, ZMP, CoM, forces and pushes in a viser server."""

    def __init__(
        self,
        server: Any,
        robot: Any = None,
        sole: SoleShape | None = None,
        footsteps: list[Footstep] | None = None,
        use_urdf_meshes: bool = True,
    ) -> None:
        self.server = server
        self.robot = robot
        self.sole = sole or SoleShape(length=0.22, width=0.12)
        self.weight = GRAVITY * float(robot.mass) if robot is not None else 450.0
        self.last_frame: SceneFrame | None = None
        self.follow = True
        self.show_robot = True
        """False hides the robot (the markers at the feet and the CoM inside it show)"""
        self._target: np.ndarray | None = None
        sc = server.scene
        sc.set_up_direction("+z")
        sc.add_grid("/ground", width=20.0, height=20.0, cell_size=0.25, section_size=1.0)
        steps = footsteps or []
        for side, colour in (("left", LEFT), ("right", RIGHT)):
            segs = [
                _loop_segments(sole_corners_in_world(np.array([s.x, s.y, s.yaw]), self.sole), 0.002)
                for s in steps
                if s.side == side
            ]
            if segs:
                sc.add_line_segments(
                    f"/footprints/{side}", np.concatenate(segs), colour, thickness=0.004
                )
        self.urdf: Any = None
        self._urdf_q_index: np.ndarray | None = None
        self._shape_handles: list[Any] = []
        self._poser: ShapePoser | None = None
        self.robot_root = sc.add_frame("/robot", show_axes=False)
        if robot is not None:
            self._add_robot(use_urdf_meshes)
        self._zmp_ref = sc.add_icosphere("/zmp_ref", radius=0.018, color=GREEN)
        self._zmp = sc.add_icosphere("/zmp", radius=0.015, color=RED_ZMP)
        self._com = sc.add_icosphere("/com", radius=0.03, color=ORANGE)
        self._com_ground = sc.add_icosphere("/com_ground", radius=0.012, color=ORANGE)
        self._com_line: Any = None
        self._support: Any = None
        self._forces: Any = None
        self._push: Any = None

    # ------------------------------------------------------------------ robot
    def _add_robot(self, use_urdf_meshes: bool) -> None:
        urdf_path = Path(self.robot.description.urdf)
        m = self.robot.model
        if use_urdf_meshes:
            try:
                from viser.extras import ViserUrdf

                self.urdf = ViserUrdf(self.server, urdf_path, root_node_name="/robot")
                names = self.urdf.get_actuated_joint_names()
                self._urdf_q_index = np.array(
                    [m.joints[m.getJointId(n)].idx_q for n in names], dtype=int
                )
                return
            except Exception:  # yourdfpy missing, meshes not found: link shapes instead
                self.urdf = None
        shapes = robot_shapes(m, str(urdf_path))
        self._poser = ShapePoser(m, shapes)
        sc = self.server.scene
        for i, s in enumerate(shapes):
            colour = tuple(int(255 * c) for c in s.rgba[:3])
            name = f"/robot_shapes/{i}"
            if s.kind == "sphere":
                h = sc.add_icosphere(name, radius=s.size[0], color=colour)
            elif s.kind == "box":
                h = sc.add_box(name, color=colour, dimensions=s.size)
            else:  # cylinder, capsule: the box around it (its axis is local z)
                r, length = s.size[0], s.size[1] + (2 * s.size[0] if s.kind == "capsule" else 0.0)
                h = sc.add_box(name, color=colour, dimensions=(2 * r, 2 * r, length))
            self._shape_handles.append(h)

    def _pose_robot(self, q: np.ndarray) -> None:
        self.robot_root.position = q[:3]
        self.robot_root.wxyz = np.array([q[6], q[3], q[4], q[5]])
        if self.urdf is not None and self._urdf_q_index is not None:
            self.urdf.update_cfg(q[self._urdf_q_index])
        elif self._poser is not None:
            for h, T in zip(self._shape_handles, self._poser.poses(q), strict=True):
                h.position = T[:3, 3]
                h.wxyz = matrix_to_wxyz(T[:3, :3])

    # ------------------------------------------------------------------ update
    def update(self, frame: SceneFrame) -> None:
        """Show ``frame``: every drawing moves to its values at ``frame.t``."""
        sc = self.server.scene
        with self.server.atomic():
            if frame.q is not None:
                self._pose_robot(np.asarray(frame.q, dtype=float))
            self.robot_root.visible = frame.q is not None and self.show_robot
            for h in self._shape_handles:
                h.visible = frame.q is not None and self.show_robot
            if frame.support is not None and len(frame.support) >= 3:
                self._support = sc.add_line_segments(
                    "/support", _loop_segments(frame.support, 0.004), GREEN, thickness=0.008
                )
            elif self._support is not None:
                self._support.visible = False
            if frame.zmp_ref is not None:
                self._zmp_ref.position = (frame.zmp_ref[0], frame.zmp_ref[1], 0.0)
            zmp_ok = frame.zmp is not None and bool(np.all(np.isfinite(frame.zmp)))
            if zmp_ok:
                assert frame.zmp is not None
                self._zmp.position = (frame.zmp[0], frame.zmp[1], 0.0)
            self._zmp.visible = zmp_ok
            if frame.com is not None:
                c = np.asarray(frame.com, dtype=float)
                self._com.position = c
                self._com_ground.position = (c[0], c[1], 0.0)
                self._com_line = sc.add_line_segments(
                    "/com_line", np.array([[c, [c[0], c[1], 0.0]]]), ORANGE, thickness=0.004
                )
            arrows = []
            for s in SIDES:
                fz = frame.forces.get(s)
                if fz is not None and np.isfinite(fz) and fz > 1.0 and s in frame.feet:
                    p = frame.feet[s][:3]
                    arrows.append([p, p + np.array([0.0, 0.0, FORCE_LENGTH * fz / self.weight])])
            if arrows:
                self._forces = sc.add_arrows(
                    "/forces",
                    np.array(arrows),
                    GREY,
                    shaft_radius=0.006,
                    head_radius=0.015,
                    head_length=0.03,
                )
            elif self._forces is not None:
                self._forces.visible = False
            if frame.pushes and frame.com is not None:
                c = np.asarray(frame.com, dtype=float)
                pts = [
                    [c - PUSH_LENGTH * impulse * np.array([u[0], u[1], 0.0]), c]
                    for u, impulse in frame.pushes
                ]
                self._push = sc.add_arrows(
                    "/push",
                    np.array(pts),
                    MAGENTA,
                    shaft_radius=0.01,
                    head_radius=0.025,
                    head_length=0.05,
                )
            elif self._push is not None:
                self._push.visible = False
            self._follow(frame)
        self.last_frame = frame

    def _follow(self, frame: SceneFrame) -> None:
        """Move every client's camera by the CoM's horizontal displacement."""
        if frame.com is None:
            return
        target = np.array([frame.com[0], frame.com[1], 0.5 * frame.com[2]])
        if self._target is not None and self.follow:
            delta = target - self._target
            for client in self.server.get_clients().values():
                client.camera.position = client.camera.position + delta
                client.camera.look_at = client.camera.look_at + delta
        self._target = target

    def point_camera(self, client: Any) -> None:
        """Place a client's camera 3 m from the robot, looking at it from the front left."""
        target = self._target if self._target is not None else np.array([0.0, 0.0, 0.5])
        client.camera.up_direction = (0.0, 0.0, 1.0)
        client.camera.position = target + np.array([1.8, 2.2, 0.9])
        client.camera.look_at = target

    # ------------------------------------------------------------------ read back
    def robot_configuration(self) -> np.ndarray | None:
        """The pinocchio configuration last sent to the scene (None before any robot pose)."""
        f = self.last_frame
        return None if f is None or f.q is None else np.array(f.q, dtype=float)

    def base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Position and quaternion (w, x, y, z) of the robot's root node as the scene holds them."""
        return np.array(self.robot_root.position), np.array(self.robot_root.wxyz)

    def joint_values(self) -> dict[str, float]:
        """The joint angles the scene's URDF holds now, by joint name [rad]."""
        if self.urdf is None:
            cfg = self.robot_configuration()
            if cfg is None or self.robot is None:
                return {}
            m = self.robot.model
            return {n: float(cfg[m.joints[m.getJointId(n)].idx_q]) for n in self.robot.joint_names}
        names = self.urdf.get_actuated_joint_names()
        return {n: float(v) for n, v in zip(names, self.urdf._urdf.cfg, strict=True)}
