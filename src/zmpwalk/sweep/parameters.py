"""The parameters a sweep spec may set or vary, and one run's settings built from them.

A spec names an option the way the command line does, in snake case (``k_c``,
``servo_kp``, ``push_impulse``). The options of ``walk`` and ``stand`` come from
the command line's own tables (:mod:`zmpwalk.cli.settings`), so each name maps to
the config class and field it sets, with that field's bounds; the settings of a
run are then built by the same functions as the command line's. Three groups are
declared here: the few plain options of the commands (``standing``, ``duration``,
``controller``, ``dance``, ``robot``), the model parameters a campaign varies on the
simulated robot (:class:`ModelVariation`), and the sensors' noise and latency
(:class:`~zmpwalk.simulation.sensors.SensorConfig`, its seed each run's own).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from zmpwalk.cli import settings as cli_settings
from zmpwalk.cli.options import FieldOption, SetBy, Values
from zmpwalk.config import Config, Param, default_of, field_param, param, params
from zmpwalk.exceptions import InvalidParameter
from zmpwalk.footsteps import FootstepPlan, SoleShape, StepLimits
from zmpwalk.footsteps import standing as standing_plan
from zmpwalk.pattern import CONTROLLERS
from zmpwalk.pipeline import RunSettings, check_correction
from zmpwalk.robots.description import RobotDescription
from zmpwalk.simulation.log import check_pushes
from zmpwalk.simulation.sensors import SensorConfig

RUNS = ("walk", "stand")
"""the kinds of run a sweep repeats"""


@dataclass(frozen=True)
class ModelVariation(Config):
    """How the simulated robot differs from the nominal model the controller keeps.

    ``mass_scale`` multiplies every body's mass and inertia. ``mass_noise`` and
    ``inertia_noise`` are relative standard deviations: each body's mass is
    multiplied by ``1 + mass_noise z`` and its inertia by ``1 + inertia_noise z'``
    (z, z' independent standard normals truncated at 3, drawn from the run's seed).
    The soles (``sole_length``, ``sole_width``) are part of the robot's design: the
    planner's support polygon and the simulated feet change together.
    """

    mass_scale: float = param(
        1.0, "mass and inertia factor of every body (simulated robot)", ge=0.5, le=2.0
    )
    mass_noise: float = param(
        0.0, "relative standard deviation of each body's mass (simulated robot)", ge=0.0, le=0.3
    )
    inertia_noise: float = param(
        0.0, "relative standard deviation of each body's inertia (simulated robot)", ge=0.0, le=0.3
    )
    sole_length: float | None = param(
        None, "sole length (the robot's when unset)", "m", gt=0.05, le=0.5
    )
    sole_width: float | None = param(
        None, "sole width (the robot's when unset)", "m", gt=0.03, le=0.3
    )

    @property
    def nominal_masses(self) -> bool:
        """True when the simulated masses and inertias are the nominal ones."""
        return self.mass_scale == 1.0 and self.mass_noise == 0.0 and self.inertia_noise == 0.0


@dataclass(frozen=True)
class CommandOptions(Config):
    """The options of ``walk`` and ``stand`` that are no config field."""

    standing: float = param(1.0, "standing time at the start and at the end of a walk", "s", ge=0.0)
    duration: float = param(5.0, "standing time of a stand", "s", gt=0.0)
    controller: str = param("preview", "ZMP tracker of a walk", choices=tuple(CONTROLLERS))
    dance: bool = param(False, "move the arms to a rhythm while balancing")
    robot: str = param("bundled", "'bundled', 'talos' or a robot description YAML")


@dataclass(frozen=True)
class Parameter:
    """A name a spec may use: the config class and field it sets."""

    name: str
    cls: type
    field: str
    option: FieldOption | None = None
    """the command line's option, for the options of walk and stand"""

    @property
    def meta(self) -> Param:
        f = next(f for f in dataclasses.fields(self.cls) if f.name == self.field)
        p = field_param(f)
        assert p is not None, f"{self.cls.__name__}.{self.field} has no param()"
        return p

    @property
    def kind(self) -> type:
        """bool, int, float or str."""
        p = self.meta
        if p.choices is not None:
            return str
        f = next(f for f in dataclasses.fields(self.cls) if f.name == self.field)
        text = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", "str")
        names = [t.strip() for t in text.split("|") if t.strip() != "None"]
        kind = {"int": int, "float": float, "bool": bool}.get(names[0] if names else "", str)
        return int if p.integer else kind

    @property
    def numeric(self) -> bool:
        """A number taking any value in an interval (may be sampled uniformly or normally)."""
        return self.kind is float

    @property
    def multiple(self) -> bool:
        return self.option is not None and self.option.multiple

    @property
    def variable(self) -> bool:
        """May be varied: the robot is one per sweep (its models are built once per worker)."""
        return self.name != "robot"


_STAND_PATTERN = tuple(o for o in cli_settings.PATTERN if o.name != "step_height")
_STAND_WIDTH = tuple(o for o in cli_settings.WALK if o.name == "step_width")
_NOT_IN_SWEEPS = ("video", "seed")
"""options a sweep sets itself: no video of thousands of runs; the sensor-noise seed
is each run's own"""
_SENSORS: tuple[FieldOption, ...] = cli_settings.SENSORS
"""the command line's sensor and recovery options"""
OPTIONS: dict[str, tuple[FieldOption, ...]] = {
    "walk": (
        *cli_settings.WALK, *cli_settings.PATTERN, *cli_settings.CONTROLLER,
        *cli_settings.STABILIZER, *cli_settings.PHYSICS, *_SENSORS, *cli_settings.PUSHES,
    ),
    "stand": (
        *_STAND_WIDTH, *_STAND_PATTERN, *cli_settings.STABILIZER, *cli_settings.PHYSICS,
        *_SENSORS, *cli_settings.PUSHES,
    ),
}  # fmt: skip
"""the command line's options of each run (as ``zmpwalk walk`` and ``zmpwalk stand``)"""
_PLAIN = {
    "walk": ("standing", "controller", "dance", "robot"),
    "stand": ("duration", "dance", "robot"),
}


@functools.cache
def parameters(run: str) -> dict[str, Parameter]:
    """Every name a spec of ``run`` may set, in the help's order (do not change the dict)."""
    out: dict[str, Parameter] = {}
    for o in OPTIONS[run]:
        if o.dest not in _NOT_IN_SWEEPS:
            out[o.dest] = Parameter(o.dest, o.cls, o.name, o)
    for name in _PLAIN[run]:
        out[name] = Parameter(name, CommandOptions, name)
    for f in dataclasses.fields(ModelVariation):
        out[f.name] = Parameter(f.name, ModelVariation, f.name)
    for f, _ in params(SensorConfig):  # those the command line does not offer one by one
        if f.name != "seed" and f.name not in out:  # the seed: each run's own
            out[f.name] = Parameter(f.name, SensorConfig, f.name)
    return out


def spec_key(err: InvalidParameter, run: str) -> str:
    """The spec name of the field an error names (the field itself when none sets it)."""
    for p in parameters(run).values():
        if p.field == err.field and (err.owner is None or p.cls is err.owner):
            return p.name
    return err.field


def _default(o: FieldOption) -> Any:
    """The command line's default of ``o``."""
    if o.multiple:
        return ()
    if o.default != "<field default>":
        return o.default
    try:
        return default_of(o.cls, o.name)
    except KeyError:
        return None


@functools.cache
def _option_defaults(run: str) -> tuple[tuple[str, Any], ...]:
    return tuple((o.dest, _default(o)) for o in OPTIONS[run])


def option_default(run: str, name: str) -> Any:
    """The command line's default of ``run``'s option ``name`` (``()``: a per-push list)."""
    return _defaults(run).get(name)


def _defaults(run: str) -> dict[str, Any]:
    """The command line's defaults of ``run``'s options, by destination name."""
    return dict(_option_defaults(run))


@functools.lru_cache(maxsize=1024)
def _validate_plan(plan: FootstepPlan, limits: StepLimits, sole: SoleShape) -> None:
    """Check a plan once (a sweep's runs share few plans)."""
    plan.validate(limits, sole)


@dataclass(frozen=True)
class BuiltRun:
    """What one run needs: its footsteps, its settings, the simulated robot's variation."""

    plan: FootstepPlan
    settings: RunSettings
    variation: ModelVariation
    robot: str


NOTHING_SET = SetBy(lambda _dest: False, spec=True)
"""a spec's keys as set by nobody: nothing refused as unused (a run of a checked spec)"""


def build_run(
    run: str,
    values: Mapping[str, Any],
    robot: RobotDescription,
    sensor_seed: int = 0,
    user: SetBy = NOTHING_SET,
) -> BuiltRun:
    """The footsteps and settings of a ``run`` with parameter ``values`` (names -> values).

    ``sensor_seed`` seeds the sensor noise (each run's own, see :func:`~zmpwalk.sweep.spec.sensor_seed`);
    the keys ``user`` set and the run would not use are refused (:func:`~zmpwalk.sweep.spec.check_runs`).

    Validates every value (bounds, relations, the footstep limits, the pushes
    within the run, the control period against the physics step); raises
    :class:`InvalidParameter` naming the config field.
    """
    table = parameters(run)
    opts = Values(_defaults(run))
    opts["video"] = False
    plain: dict[str, Any] = {}
    model: dict[str, Any] = {}
    sensors: dict[str, Any] = {}
    for name, value in values.items():
        p = table[name]
        if p.cls is CommandOptions:
            plain[name] = value
        elif p.cls is ModelVariation:
            model[name] = value
        elif p.cls is SensorConfig:
            sensors[name] = value
        elif p.multiple:
            opts[name] = tuple(value) if isinstance(value, (list, tuple)) else (value,)
        else:
            opts[name] = value
    command = CommandOptions(**plain)
    variation = ModelVariation(**model)
    if run == "walk":
        plan = cli_settings.footstep_plan(opts, None, command.standing, robot)
        cfg = cli_settings.pattern_config(opts, command.controller, robot)
    else:
        width = opts["step_width"] or robot.step_width
        plan = standing_plan(width, command.duration)
        cfg = cli_settings.pattern_config(opts, "preview", robot)
    if variation.sole_length is not None or variation.sole_width is not None:
        cfg = cfg.replace(
            sole=SoleShape(
                length=variation.sole_length or cfg.sole.length,
                width=variation.sole_width or cfg.sole.width,
            )
        )
    multibody = bool(opts["multibody_correction"]) if run == "walk" else False
    check_correction(multibody, plan, cfg)
    if run == "walk":
        cli_settings.refuse_other_trackers(command.controller, user=user)
    settings = cli_settings.run_settings(opts, cfg, robot, command.dance, multibody, None, user)
    sensor_config = settings.sensors.replace(**sensors, seed=sensor_seed)
    sensor_config.delay_ticks(cfg.dt)
    settings = settings.replace(sensors=sensor_config)
    _validate_plan(plan, cfg.limits, cfg.sole)
    check_pushes(settings.pushes, plan.duration)  # (dt against the physics step: RunSettings)
    return BuiltRun(plan, settings, variation, command.robot)


def is_finite_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
