"""The simulated robot of one run: the nominal MuJoCo model, copied and changed.

A worker builds the robot's models once (:func:`worker_models`: pinocchio and
the compiled MuJoCo model) and keeps them for every run it is given. A run then
copies the compiled model and sets on the copy what it varies:

- the physics of :class:`~zmpwalk.simulation.mujoco_model.SimulationConfig` that a
  spec may set (friction and contact time constant of the ground and the soles,
  the servo gains), the very arrays :func:`build_mujoco` fills at compile time;
- the soles' size (box half-sizes and bounding volumes);
- the bodies' masses and inertias (:class:`ModelVariation`), then ``mj_setConst``
  for the constants MuJoCo derives from them at compile time.

The controller keeps the nominal pinocchio model and the nominal foot masses: it
does not know how the simulated robot differs.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np

from zmpwalk.constants import SIDES
from zmpwalk.footsteps import SoleShape
from zmpwalk.robots.model import RobotModel, load_robot
from zmpwalk.simulation.mujoco_model import MujocoRobot, SimulationConfig, build_mujoco
from zmpwalk.sweep.parameters import ModelVariation

NOISE_TRUNCATION = 3.0
"""mass and inertia noise: standard normals beyond this are drawn again"""
SET_ON_COPY = ("kp", "kd", "friction", "contact_timeconst")
"""the SimulationConfig fields a run sets on its copy of the compiled model"""


@dataclass
class WorkerModels:
    """A robot's pinocchio model and its nominal compiled MuJoCo model, built once."""

    robot: RobotModel
    nominal: MujocoRobot
    config: SimulationConfig
    """the configuration the nominal model was compiled with"""

    def simulated(
        self,
        config: SimulationConfig,
        variation: ModelVariation,
        sole: SoleShape,
        rng: np.random.Generator,
    ) -> MujocoRobot:
        """A copy of the nominal model with ``config``'s physics, ``sole`` and ``variation``."""
        base = dataclasses.replace(config, **{k: getattr(self.config, k) for k in SET_ON_COPY})
        if base != self.config:  # a field no spec sets (timestep, armature...): compile anew
            return vary_model(build_mujoco(self.robot, config), config, variation, sole, rng)
        return vary_model(self.nominal, config, variation, sole, rng)


_MODELS: dict[str, WorkerModels] = {}
"""this process's models, by robot name"""


def worker_models(robot: str) -> WorkerModels:
    """The models of ``robot`` for this process, built on the first call only."""
    models = _MODELS.get(robot)
    if models is None:
        model = load_robot(robot)
        config = SimulationConfig()
        models = WorkerModels(model, build_mujoco(model, config), config)
        _MODELS[robot] = models
    return models


def vary_model(
    nominal: MujocoRobot,
    config: SimulationConfig,
    variation: ModelVariation,
    sole: SoleShape,
    rng: np.random.Generator,
) -> MujocoRobot:
    """A copy of ``nominal`` (never changed) with ``config``, ``sole`` and ``variation``."""
    m = copy.copy(nominal.model)
    ground = m.geom("ground").id
    soles = [nominal.sole_geom[s] for s in SIDES]
    contact = [ground, *soles]
    m.geom_friction[contact, 0] = config.friction
    m.geom_solref[contact, 0] = config.contact_timeconst
    acts = nominal.actuator_of_joint
    m.actuator_biasprm[acts, 1] = -config.kp
    m.actuator_biasprm[acts, 2] = -config.kd
    half = np.array([0.5 * sole.length, 0.5 * sole.width, 0.5 * config.sole_thickness])
    for g in soles:
        m.geom_size[g] = half
        m.geom_rbound[g] = float(np.linalg.norm(half))
        m.geom_aabb[g, 3:] = half
    if not variation.nominal_masses:
        bodies = np.arange(1, m.nbody)  # not the world
        mass = variation.mass_scale * _factors(rng, variation.mass_noise, bodies.size)
        inertia = variation.mass_scale * _factors(rng, variation.inertia_noise, bodies.size)
        m.body_mass[bodies] *= mass
        m.body_inertia[bodies] *= inertia[:, None]
        mujoco.mj_setConst(m, mujoco.MjData(m))
    return dataclasses.replace(nominal, model=m, kp=config.kp, kd=config.kd)


def _factors(rng: np.random.Generator, sd: float, n: int) -> np.ndarray:
    """``n`` factors ``1 + sd z``, z standard normal truncated at :data:`NOISE_TRUNCATION`."""
    z = rng.standard_normal(n)
    while np.any(bad := np.abs(z) > NOISE_TRUNCATION):
        z[bad] = rng.standard_normal(int(bad.sum()))
    return 1.0 + sd * z
