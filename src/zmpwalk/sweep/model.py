"""The simulated robot of one run: the nominal MuJoCo model, copied and changed.

A worker builds the robot's models once (:func:`worker_models`: pinocchio, and
the compiled MuJoCo model for each sole size it meets, the robot's own at first)
and keeps them for every run it is given. A run copies the compiled model and sets
on the copy what it varies:

- the physics of :class:`~zmpwalk.simulation.mujoco_model.SimulationConfig` that a
  spec may set (friction and contact time constant of the ground and the soles,
  the servo gains), the very arrays :func:`build_mujoco` fills at compile time;
- the bodies' masses and inertias (:class:`ModelVariation`), then ``mj_setConst``
  for the constants MuJoCo derives from them.

The soles' size shapes the collision volumes MuJoCo builds at compile time: a run
with other soles uses a model compiled with them (kept for later runs).

The controller keeps the nominal pinocchio model and the nominal foot masses: it
does not know how the simulated robot differs.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field

import mujoco
import numpy as np

from zmpwalk.config import default_of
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
    """A robot's pinocchio model and its compiled MuJoCo models, built once per process."""

    robot: RobotModel
    compiled: dict[tuple[SoleShape, SimulationConfig], MujocoRobot] = field(default_factory=dict)
    """nominal MuJoCo models by sole and physics (the fields a run sets on a copy at default)"""

    def nominal(self, config: SimulationConfig, sole: SoleShape) -> MujocoRobot:
        """The compiled model with ``sole``; ``config``'s :data:`SET_ON_COPY` fields aside."""
        base = dataclasses.replace(
            config, **{k: default_of(SimulationConfig, k) for k in SET_ON_COPY}
        )
        key = (sole, base)
        mj = self.compiled.get(key)
        if mj is None:
            robot = self.robot
            if sole != robot.description.soles["left"].shape:
                robot = copy.copy(robot)  # the same pinocchio model, other soles in its description
                robot.description = dataclasses.replace(
                    robot.description,
                    soles={
                        side: dataclasses.replace(s, shape=sole)
                        for side, s in robot.description.soles.items()
                    },
                )
            mj = build_mujoco(robot, base)
            if len(self.compiled) >= MAX_COMPILED:
                self.compiled.pop(next(iter(self.compiled)))
            self.compiled[key] = mj
        return mj

    def simulated(
        self,
        config: SimulationConfig,
        variation: ModelVariation,
        sole: SoleShape,
        rng: np.random.Generator,
    ) -> MujocoRobot:
        """The simulated robot of a run: ``config``'s physics, ``sole``, and ``variation``."""
        return vary_model(self.nominal(config, sole), config, variation, rng)


MAX_COMPILED = 16
"""compiled models a process keeps (soles of a grid; sampled soles compile each run)"""
_MODELS: dict[str, WorkerModels] = {}
"""this process's models, by robot name"""


def worker_models(robot: str) -> WorkerModels:
    """The models of ``robot`` for this process, built on the first call only."""
    models = _MODELS.get(robot)
    if models is None:
        models = WorkerModels(load_robot(robot))
        _MODELS[robot] = models
    return models


def vary_model(
    nominal: MujocoRobot,
    config: SimulationConfig,
    variation: ModelVariation,
    rng: np.random.Generator,
) -> MujocoRobot:
    """A copy of ``nominal`` (left unchanged) with ``config``'s physics and ``variation``'s masses.

    Sets the arrays :func:`build_mujoco` fills from :data:`SET_ON_COPY`: the
    friction and contact time constant of the ground and the soles, the servos'
    bias gains. Masses and inertias: the bodies' arrays, then ``mj_setConst``.
    """
    m = copy.copy(nominal.model)
    contact = [m.geom("ground").id, *(nominal.sole_geom[s] for s in SIDES)]
    m.geom_friction[contact, 0] = config.friction
    m.geom_solref[contact, 0] = config.contact_timeconst
    acts = nominal.actuator_of_joint
    m.actuator_biasprm[acts, 1] = -config.kp
    m.actuator_biasprm[acts, 2] = -config.kd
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
