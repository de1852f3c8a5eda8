"""MuJoCo model generated from the robot's URDF and description (no second model by hand).

:func:`build_mujoco` runs these steps on an ``MjSpec``, each a function below:

1. import the URDF without its visual geoms, ``package://`` paths resolved
   (:mod:`zmpwalk.robots.packages`) and meshes MuJoCo cannot read converted
   (:mod:`zmpwalk.robots.meshes`), with the options: the ``implicitfast``
   integrator at the configured step (1 ms);
2. a free joint on the root link (MuJoCo's URDF import would otherwise fuse the
   root into the world); robot geoms collide with the ground but not with each other
   (step 4 makes the two soles collide with each other);
3. a ground plane with a checker texture (motion shows in the video) and a light;
4. on each foot, the URDF's collision geometry (that of links fixed to it included) replaced by a box matching the
   description's sole, its bottom face on the sole frame (a URDF frame, or one
   the description creates from a parent link and an offset: both are pinocchio
   frames, placed here on the MuJoCo body of their parent joint); the two sole boxes
   collide with each other (``sole_collision``: a swing foot that meets the other
   foot is stopped by it, as on a real robot);
5. sites at the soles, the ankle force/torque sensor frames and the IMU;
6. joint armature and damping, and a stiff PD servo per joint with the URDF's
   torque limit as force range;
7. force and torque sensors at the ankles; orientation, gyro and accelerometer at
   the IMU;
8. compile, then the index maps between the MuJoCo and pinocchio models.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from zmpwalk.config import Config, param
from zmpwalk.constants import SIDES, Side
from zmpwalk.exceptions import InvalidParameter, RobotDescriptionError
from zmpwalk.robots.model import ROOT_JOINT, RobotModel

GROUND_COLLISION = (1, 2)
"""(contype, conaffinity) of the ground: it touches the robot's geoms"""
ROBOT_COLLISION = (2, 1)
"""(contype, conaffinity) of every robot geom: it touches the ground, not the robot"""
SOLE_COLLISION = {"left": (2 | 4, 1), "right": (2, 1 | 4)}
"""(contype, conaffinity) of each sole box with ``sole_collision``: the ground's and
one bit more, which the left sole's contype and the right sole's conaffinity share, so
that the two soles touch each other and nothing else of the robot"""
FLOOR_CELL = 0.25
"""side of one square of the floor's checker [m]"""


def physics_steps(dt: float, timestep: float, owner: type | None = None) -> int:
    """Physics steps of ``timestep`` [s] per controller tick ``dt`` [s]; raises unless
    ``dt`` is a whole multiple of it (the servo targets change at the ticks); ``owner``:
    the config whose field ``dt`` is."""
    n = round(dt / timestep)
    if n < 1 or abs(n * timestep - dt) > 1e-9:
        raise InvalidParameter(
            "dt", f"must be a multiple of the physics step {timestep:g} s, got {dt:g}", owner
        )
    return n


@dataclass(frozen=True)
class SimulationConfig(Config):
    """Physics and servo settings (defaults: measured to walk, see docs/simulation.md)."""

    timestep: float = param(0.001, "physics step", "s", gt=0.0, le=0.01, cli=False)
    kp: float = param(3.0e4, "position-servo stiffness", "N m/rad", gt=0.0)
    kd: float = param(400.0, "position-servo damping", "N m s/rad", gt=0.0)
    armature: float = param(
        0.05, "joint armature (reflected rotor inertia)", "kg m^2", ge=0.0, cli=False
    )
    joint_damping: float = param(0.5, "passive joint damping", "N m s/rad", ge=0.0, cli=False)
    friction: float = param(
        1.0, "sliding friction coefficient of the soles and the ground (rubber on concrete: "
        "about 1; bounded at 5: at 20 MuJoCo's contact solver throws the robot)", gt=0.0,
        le=5.0,
    )  # fmt: skip
    sole_thickness: float = param(0.02, "thickness of the sole boxes", "m", gt=0.0, cli=False)
    sole_collision: bool = param(
        True, "the two sole boxes collide with each other (off: they pass through each "
        "other, as the rest of the robot's geoms do)", cli=False,
    )  # fmt: skip
    contact_timeconst: float = param(
        0.005,
        "time constant of the sole-ground contact (MuJoCo solref[0], >= 2 physics steps); "
        "small is a stiff floor: at 0.02 s the feet sink and bounce at touch-down",
        "s",
        gt=0.0,
    )

    def check(self) -> None:
        # MuJoCo silently raises a smaller time constant to two steps (refsafe)
        if self.contact_timeconst < 2 * self.timestep:
            raise InvalidParameter(
                "contact_timeconst",
                f"must be >= 2 physics steps ({2 * self.timestep:g} s), "
                f"got {self.contact_timeconst:g}",
            )


@dataclass(frozen=True)
class MujocoRobot:
    """The compiled MuJoCo model and the maps between it and the pinocchio model."""

    model: mujoco.MjModel
    qpos_of_joint: np.ndarray  # (n,) MuJoCo qpos address of each pinocchio joint (pinocchio order)
    dof_of_joint: np.ndarray  # (n,) MuJoCo dof address of each pinocchio joint
    actuator_of_joint: np.ndarray  # (n,) actuator id per pinocchio joint
    base_body: int
    foot_body: dict[str, int]
    sole_geom: dict[str, int]
    sole_site: dict[str, int]
    force_sensor: dict[str, int]  # sensor address (3 values)
    torque_sensor: dict[str, int]
    imu_quat_sensor: int
    imu_gyro_sensor: int
    ft_site_in_sole: dict[str, pin.SE3]  # placement of the F/T site in the sole frame
    foot_mass: dict[str, float]
    foot_com_in_sole: dict[str, np.ndarray]  # foot body CoM in the sole frame [m]
    kp: float
    kd: float

    def servo_control(self, q_des: np.ndarray, qdot_des: np.ndarray) -> np.ndarray:
        """Actuator controls for joint targets (pinocchio order) [rad], [rad/s]."""
        return self.kp * q_des + self.kd * qdot_des


@dataclass(frozen=True)
class _Frames:
    """Where the description's frames lie in the MuJoCo bodies."""

    foot_body: dict[Side, str]
    sites: dict[str, tuple[str, pin.SE3]]  # site name -> (body name, placement in it)

    def placement(self, site: str) -> pin.SE3:
        return self.sites[site][1]


def build_mujoco(robot: RobotModel, config: SimulationConfig | None = None) -> MujocoRobot:
    """Generate and compile the MuJoCo model of ``robot``."""
    cfg = config or SimulationConfig()
    urdf = Path(robot.description.urdf)
    spec = _import_urdf(urdf, cfg, robot.description.package_dirs)
    _free_base(spec, robot.description.base_frame)
    _add_floor_and_light(spec, cfg)
    frames = _robot_frames(robot, _child_links(urdf))
    _add_soles(spec, robot, frames, cfg)
    _add_sites(spec, frames)
    _add_servos(spec, robot, cfg)
    _add_sensors(spec)
    model = _compile(spec, urdf)
    _check_servo_stiffness(model, cfg)
    return _index_maps(model, robot, frames, cfg)


def _import_urdf(
    urdf: Path, cfg: SimulationConfig, package_dirs: tuple[Path, ...] = ()
) -> mujoco.MjSpec:
    """The URDF as an ``MjSpec`` (paths resolved, meshes readable), with the physics options."""
    from zmpwalk.robots.meshes import mujoco_urdf_text

    try:
        text = mujoco_urdf_text(urdf, package_dirs).text
    except ET.ParseError as err:
        raise RobotDescriptionError(f"urdf: {urdf} is not valid XML ({err})") from err
    try:
        spec = mujoco.MjSpec.from_string(text)
    except Exception as err:  # mujoco raises ValueError with its parser message
        raise RobotDescriptionError(
            f"urdf: MuJoCo cannot import {urdf} ({_first_line(err)})"
        ) from err
    # the URDF's visual geoms go now, at compile time they would take the floor's material
    spec.discard_visual()
    spec.compiler.discardvisual = False
    spec.option.timestep = cfg.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.compiler.autolimits = True
    # URDFs with zero or non-physical inertias (iCub's ankles, Romeo's fingers): bounded
    # and balanced at compile time; a valid inertia is left as it is
    spec.compiler.boundmass = 1e-4
    spec.compiler.boundinertia = 1e-7
    spec.compiler.balanceinertia = True
    spec.visual.global_.offwidth = 960
    spec.visual.global_.offheight = 720
    return spec


def _free_base(spec: mujoco.MjSpec, base_frame: str) -> None:
    """A free joint on the root link; the URDF's geoms collide with the ground only."""
    base = spec.body(base_frame)
    if base is None:
        raise RobotDescriptionError(f"base_frame: MuJoCo has no body {base_frame!r}")
    base.add_freejoint(name="root")
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = ROBOT_COLLISION


def _add_floor_and_light(spec: mujoco.MjSpec, cfg: SimulationConfig) -> None:
    """The ground plane (a grey checker of :data:`FLOOR_CELL` squares) and a light above."""
    spec.add_texture(
        name="floor_checker",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.86, 0.86, 0.82],
        rgb2=[0.62, 0.64, 0.66],
        width=64,
        height=64,
    )
    material = spec.add_material(name="floor", texuniform=True)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "floor_checker"
    # texuniform: a plane shows one square of the 2 x 2 checker per 1/texrepeat metres
    # (measured from above in tests/test_mujoco_model.py)
    material.texrepeat = [1.0 / FLOOR_CELL, 1.0 / FLOOR_CELL]
    contype, conaffinity = GROUND_COLLISION
    spec.worldbody.add_geom(
        name="ground",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 0.05],
        material="floor",
        contype=contype,
        conaffinity=conaffinity,
        friction=[cfg.friction, 0.005, 0.0001],
        solref=[cfg.contact_timeconst, 1.0],
    )
    spec.worldbody.add_light(
        pos=[0.0, 0.0, 4.0], dir=[0.0, 0.0, -1.0], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )


def _robot_frames(robot: RobotModel, children: dict[str, str]) -> _Frames:
    """The foot bodies and the sole, ankle F/T and IMU frames in MuJoCo bodies."""
    foot_body: dict[Side, str] = {}
    sites: dict[str, tuple[str, pin.SE3]] = {}
    for side in SIDES:
        body, placement = _body_of_frame(robot, robot.sole_frame_ids[side], children)
        foot_body[side] = body
        sites[f"{side}_sole_site"] = (body, placement)
        ft_id = robot.ankle_ft_frame_ids.get(side)
        if ft_id is None:
            raise RobotDescriptionError(f"soles.{side}.ankle_ft_frame: needed by the simulation")
        ft_body, ft_place = _body_of_frame(robot, ft_id, children)
        if ft_body != body:
            raise RobotDescriptionError(
                f"soles.{side}.ankle_ft_frame: must be on the foot body {body!r}, is on {ft_body!r}"
            )
        sites[f"{side}_ankle_ft_site"] = (ft_body, ft_place)
    if robot.imu_frame_id is not None:
        sites["imu_site"] = _body_of_frame(robot, robot.imu_frame_id, children)
    else:
        sites["imu_site"] = (robot.description.base_frame, pin.SE3.Identity())
    return _Frames(foot_body, sites)


def _add_soles(
    spec: mujoco.MjSpec, robot: RobotModel, frames: _Frames, cfg: SimulationConfig
) -> None:
    """Each foot's geoms replaced by a box of the sole's size, bottom face on the sole
    frame; the two boxes collide with each other when ``cfg.sole_collision``."""
    meshes = set()
    for side in SIDES:
        contype, conaffinity = SOLE_COLLISION[side] if cfg.sole_collision else ROBOT_COLLISION
        body = spec.body(frames.foot_body[side])
        for geom in _rigid_geoms(body):  # the foot's and those of links fixed to it
            meshes.add(geom.meshname)
            spec.delete(geom)
        shape = robot.description.soles[side].shape
        placement = frames.placement(f"{side}_sole_site")
        body.add_geom(
            name=f"{side}_sole",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * shape.length, 0.5 * shape.width, 0.5 * cfg.sole_thickness],
            pos=placement.act(np.array([0.0, 0.0, 0.5 * cfg.sole_thickness])),
            quat=_wxyz(placement),
            rgba=[0.2, 0.2, 0.25, 1.0],
            contype=contype,
            conaffinity=conaffinity,
            friction=[cfg.friction, 0.005, 0.0001],
            condim=3,
            solref=[cfg.contact_timeconst, 1.0],
        )
    meshes -= {geom.meshname for geom in spec.geoms} | {""}
    for mesh in list(spec.meshes):
        if mesh.name in meshes:  # the feet's former meshes, used by no geom now
            spec.delete(mesh)


def _rigid_geoms(body: mujoco.MjsBody) -> list[mujoco.MjsGeom]:
    """Geoms of ``body`` and of its descendants fixed to it (bodies without joints)."""
    out = list(body.geoms)
    for child in body.bodies:
        if not child.joints:
            out += _rigid_geoms(child)
    return out


def _add_sites(spec: mujoco.MjSpec, frames: _Frames) -> None:
    for name, (body, placement) in frames.sites.items():
        spec.body(body).add_site(
            name=name, pos=placement.translation, quat=_wxyz(placement), size=[0.01, 0.01, 0.01]
        )


def _add_servos(spec: mujoco.MjSpec, robot: RobotModel, cfg: SimulationConfig) -> None:
    """Joint armature and damping; a PD servo per joint, its force range the URDF's effort.

    PD servo with a velocity reference: force = ctrl - kp q - kd q', with
    ctrl = kp q_d + kd q'_d (:meth:`MujocoRobot.servo_control`); a plain position
    servo would damp towards zero velocity and lag a moving reference by kd/kp q'.
    """
    for name in robot.joint_names:
        joint = spec.joint(name)
        joint.armature = cfg.armature
        joint.damping = [cfg.joint_damping, 0.0, 0.0]  # MuJoCo 4: polynomial coefficients
        act = spec.add_actuator(
            name=f"{name}_servo", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.gainprm[0] = 1.0
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.biasprm[0] = 0.0
        act.biasprm[1] = -cfg.kp
        act.biasprm[2] = -cfg.kd
        act.ctrllimited = False
        jid = robot.model.getJointId(name)
        effort = float(robot.model.effortLimit[robot.model.joints[jid].idx_v])
        if effort > 0:
            act.forcelimited = True
            act.forcerange = [-effort, effort]


def _add_sensors(spec: mujoco.MjSpec) -> None:
    """Force and torque at each ankle F/T site; orientation, gyro, accelerometer at the IMU."""
    sensors = [
        (f"{side}_{kind}", sensor, f"{side}_ankle_ft_site")
        for side in SIDES
        for kind, sensor in (
            ("force", mujoco.mjtSensor.mjSENS_FORCE),
            ("torque", mujoco.mjtSensor.mjSENS_TORQUE),
        )
    ]
    sensors += [
        ("imu_quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT, "imu_site"),
        ("imu_gyro", mujoco.mjtSensor.mjSENS_GYRO, "imu_site"),
        ("imu_acc", mujoco.mjtSensor.mjSENS_ACCELEROMETER, "imu_site"),
    ]
    for name, sensor, site in sensors:
        spec.add_sensor(name=name, type=sensor, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)


def _compile(spec: mujoco.MjSpec, urdf: Path) -> mujoco.MjModel:
    try:
        return spec.compile()
    except Exception as err:
        raise RobotDescriptionError(
            f"urdf: MuJoCo cannot compile the model of {urdf} ({err})"
        ) from err


SERVO_MARGIN = 0.5
"""share of the physics step's stability bound on the servo stiffness that kp may take"""


def _check_servo_stiffness(model: mujoco.MjModel, cfg: SimulationConfig) -> None:
    """Refuse a kp the physics step cannot integrate: with the damping implicit
    (implicitfast) and the stiffness explicit, a joint of inertia M (the mass matrix's
    diagonal at the model's rest configuration, armature included) is stable for
    kp h^2 < 4 M + 2 kd h; kp may take :data:`SERVO_MARGIN` of that."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    h = model.opt.timestep
    joints = model.actuator_trnid[:, 0]
    inertia = np.diag(M)[model.jnt_dofadr[joints]]
    bound = SERVO_MARGIN * (4.0 * inertia + 2.0 * h * cfg.kd) / h**2
    i = int(np.argmin(bound))
    if cfg.kp > bound[i]:
        raise InvalidParameter(
            "kp",
            f"must be <= {bound[i]:.3g} N m/rad: joint {model.joint(joints[i]).name!r} "
            f"(inertia {inertia[i]:.3g} kg m^2) is unstable at the {h:g} s physics step past "
            f"(4 M + 2 kd h) / h^2 = {bound[i] / SERVO_MARGIN:.3g}; got {cfg.kp:g}",
            owner=SimulationConfig,
        )


def _index_maps(
    model: mujoco.MjModel, robot: RobotModel, frames: _Frames, cfg: SimulationConfig
) -> MujocoRobot:
    """The compiled model with its ids and addresses for the pinocchio joints and frames."""

    def sensor_adr(name: str) -> int:
        return int(model.sensor_adr[model.sensor(name).id])

    names = robot.joint_names
    ft_in_sole: dict[str, pin.SE3] = {}
    foot_mass: dict[str, float] = {}
    foot_com: dict[str, np.ndarray] = {}
    foot_body: dict[str, int] = {s: model.body(frames.foot_body[s]).id for s in SIDES}
    for side in SIDES:
        sole_place = frames.placement(f"{side}_sole_site")
        ft_in_sole[side] = sole_place.inverse() * frames.placement(f"{side}_ankle_ft_site")
        foot_mass[side] = float(model.body_mass[foot_body[side]])
        foot_com[side] = sole_place.inverse().act(model.body_ipos[foot_body[side]].copy())
    return MujocoRobot(
        model=model,
        qpos_of_joint=np.array([model.jnt_qposadr[model.joint(n).id] for n in names]),
        dof_of_joint=np.array([model.jnt_dofadr[model.joint(n).id] for n in names]),
        actuator_of_joint=np.array([model.actuator(f"{n}_servo").id for n in names]),
        base_body=model.body(robot.description.base_frame).id,
        foot_body=foot_body,
        sole_geom={s: model.geom(f"{s}_sole").id for s in SIDES},
        sole_site={s: model.site(f"{s}_sole_site").id for s in SIDES},
        force_sensor={s: sensor_adr(f"{s}_force") for s in SIDES},
        torque_sensor={s: sensor_adr(f"{s}_torque") for s in SIDES},
        imu_quat_sensor=sensor_adr("imu_quat"),
        imu_gyro_sensor=sensor_adr("imu_gyro"),
        ft_site_in_sole=ft_in_sole,
        foot_mass=foot_mass,
        foot_com_in_sole=foot_com,
        kp=cfg.kp,
        kd=cfg.kd,
    )


def _wxyz(placement: pin.SE3) -> np.ndarray:
    """The rotation of ``placement`` as MuJoCo's (w, x, y, z) quaternion."""
    return pin.Quaternion(placement.rotation).coeffs()[[3, 0, 1, 2]]


def _first_line(err: Exception) -> str:
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__


def _child_links(urdf: Path) -> dict[str, str]:
    """The child link of each URDF joint (MuJoCo names a body after its link)."""
    root = ET.parse(urdf).getroot()
    out = {}
    for j in root.iter("joint"):
        child = j.find("child")
        name, link = j.get("name"), child.get("link") if child is not None else None
        if name is not None and link is not None:
            out[name] = link
    return out


def _body_of_frame(
    robot: RobotModel, frame_id: int, children: dict[str, str]
) -> tuple[str, pin.SE3]:
    """MuJoCo body (the child link of the frame's parent joint) and the frame's placement in it."""
    m = robot.model
    f = m.frames[frame_id]
    joint = f.parentJoint
    if joint == ROOT_JOINT:
        return robot.description.base_frame, f.placement
    return children[m.names[joint]], f.placement
