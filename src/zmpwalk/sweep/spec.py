"""A sweep spec: which run, its fixed options, what varies and how, how many runs, the seed.

A spec is data (YAML read with PyYAML's safe loader, ``config.load_yaml``)::

    run: walk                  # or stand
    options: {steps: 4}        # any option of the run, fixed for every run
    runs: 50                   # sampled runs (per grid point when a parameter has values)
    seed: 1
    vary:
      k_c: {values: [3, 5, 8]}           # a grid: every value, each with `runs` runs
      friction: {uniform: [0.5, 1.0]}    # sampled for each run
      mass_scale: {normal: [1.0, 0.03]}  # mean, sd; truncated at 3 sd
      push_direction: {choice: [x, -x, y, -y]}

Every run draws its random numbers from its own seed, a function of the spec's
seed and the run's index only (:func:`run_seed`): the results do not depend on
how many workers run them, nor in which order.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from zmpwalk.cli import settings as cli_settings
from zmpwalk.cli.options import SetBy
from zmpwalk.config import load_yaml, yaml_problem
from zmpwalk.exceptions import InvalidParameter
from zmpwalk.robots.description import RobotDescription, load_description
from zmpwalk.sweep.parameters import (
    NOTHING_SET,
    RUNS,
    Parameter,
    build_run,
    option_default,
    parameters,
    spec_key,
)

KINDS = ("values", "uniform", "normal", "choice")
"""the ways a parameter varies"""
TOP_KEYS = ("run", "options", "runs", "seed", "vary")
NORMAL_TRUNCATION = 3.0
"""normal samples beyond this many standard deviations are drawn again"""
MAX_RUNS = 10_000_000


class SpecError(InvalidParameter):
    """A sweep spec is malformed: the field is the spec key (``vary.friction``, ``seed``);
    ``spec_key`` False: a field of the sweep command (``out``, ``workers``, ``address``),
    which the command line names by its flag."""

    def __init__(self, field: str, message: str, spec_key: bool = True) -> None:
        super().__init__(field, message)
        self.spec_key = spec_key


@dataclass(frozen=True)
class Distribution:
    """How one parameter varies: a grid of ``values``, or sampled per run."""

    kind: str
    args: tuple[Any, ...]

    @property
    def grid(self) -> bool:
        return self.kind == "values"

    def sample(self, rng: np.random.Generator) -> Any:
        """One value drawn with ``rng`` (not for a grid)."""
        if self.kind == "uniform":
            lo, hi = self.args
            return float(lo + (hi - lo) * rng.random())
        if self.kind == "normal":
            mean, sd = self.args
            while True:
                z = float(rng.standard_normal())
                if abs(z) <= NORMAL_TRUNCATION:
                    return float(mean + sd * z)
        if self.kind == "choice":
            return self.args[int(rng.integers(len(self.args)))]
        raise ValueError(f"a grid ({self.kind}) is not sampled")

    def extremes(self) -> tuple[tuple[str, Any], ...]:
        """(what, value) pairs covering the range: each value, or the interval's ends."""
        if self.kind in ("values", "choice"):
            return tuple((f"{self.kind} value", v) for v in self.args)
        if self.kind == "uniform":
            return (("uniform lo", self.args[0]), ("uniform hi", self.args[1]))
        mean, sd = self.args
        k = NORMAL_TRUNCATION
        return (
            (f"normal mean - {k:g} sd", mean - k * sd),
            (f"normal mean + {k:g} sd", mean + k * sd),
        )

    def representative(self) -> Any:
        """A value inside the range (the first value, the interval's middle, the mean)."""
        if self.kind == "uniform":
            return 0.5 * (self.args[0] + self.args[1])
        return self.args[0]

    def representative_label(self) -> str:
        """What :meth:`representative` is, for messages."""
        return {"uniform": "uniform middle", "normal": "normal mean"}.get(
            self.kind, f"{self.kind} value"
        )

    def to_data(self) -> dict[str, list[Any]]:
        return {self.kind: list(self.args)}


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: its index, its seed and the values of the varied parameters."""

    index: int
    seed: int
    params: dict[str, Any]


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep spec (see the module's docstring)."""

    run: str
    options: dict[str, Any] = field(default_factory=dict)
    runs: int = 1
    seed: int = 0
    vary: dict[str, Distribution] = field(default_factory=dict)

    @property
    def grid(self) -> dict[str, Distribution]:
        return {k: d for k, d in self.vary.items() if d.grid}

    @property
    def sampled(self) -> dict[str, Distribution]:
        return {k: d for k, d in self.vary.items() if not d.grid}

    @property
    def grid_points(self) -> int:
        return math.prod(len(d.args) for d in self.grid.values())

    @property
    def size(self) -> int:
        """How many runs: ``runs`` per grid point."""
        return self.grid_points * self.runs

    @property
    def robot(self) -> str:
        return str(self.options.get("robot", "bundled"))

    def to_data(self) -> dict[str, Any]:
        """The spec as plain data; ``vary`` keeps its order (it orders the grid and the draws)."""
        return {
            "run": self.run,
            "options": dict(self.options),
            "runs": self.runs,
            "seed": self.seed,
            "vary": [[k, d.to_data()] for k, d in self.vary.items()],
        }

    @property
    def digest(self) -> str:
        """SHA-256 of the spec's data: equal for equal specs, whatever their layout or comments."""
        text = json.dumps(self.to_data(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def run_spec(self, index: int) -> RunSpec:
        """Run ``index``: grid values from its index, sampled values from its own seed."""
        if not 0 <= index < self.size:
            raise IndexError(f"run {index} of a sweep of {self.size}")
        seed = run_seed(self.seed, index)
        grid = self.grid
        point = index // self.runs
        values: dict[str, Any] = {}
        sizes = [len(d.args) for d in grid.values()]
        for (name, dist), i in zip(
            grid.items(), np.unravel_index(point, sizes) if sizes else (), strict=True
        ):
            values[name] = dist.args[int(i)]
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0,)))
        for name, dist in self.vary.items():
            if not dist.grid:
                values[name] = dist.sample(rng)
        return RunSpec(index, seed, {k: values[k] for k in self.vary})

    def run_specs(self) -> list[RunSpec]:
        return [self.run_spec(i) for i in range(self.size)]


def run_seed(spec_seed: int, index: int) -> int:
    """The seed of run ``index``: from the spec's seed and the index alone (64 bits)."""
    ss = np.random.SeedSequence(spec_seed, spawn_key=(index,))
    return int(ss.generate_state(1, np.uint64)[0])


def sensor_seed(seed: int) -> int:
    """The sensor-noise seed of run ``seed`` (a stream apart from its draws and its robot)."""
    return int(np.random.SeedSequence(seed, spawn_key=(2,)).generate_state(1, np.uint32)[0])


def model_rng(seed: int) -> np.random.Generator:
    """The random numbers of run ``seed``'s simulated robot (a stream apart from its draws)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))


# --------------------------------------------------------------------------- parsing


def load_spec(path: str | Path) -> SweepSpec:
    """Read and check the spec file ``path`` (YAML data; nothing in it is evaluated)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise SpecError("spec", f"{p} is not a UTF-8 text file (byte {err.start})") from None
    except OSError as err:
        raise SpecError("spec", f"cannot read {p} ({err.strerror or err})") from None
    try:
        data = load_yaml(text)
    except yaml.YAMLError as err:
        raise SpecError("spec", f"{p} is not valid YAML ({yaml_problem(err)})") from None
    return parse_spec(data)


def parse_spec(data: Any) -> SweepSpec:
    """Check the structure and the types of a spec's data; raise :class:`SpecError`."""
    if not isinstance(data, Mapping):
        raise SpecError("spec", f"must be a mapping with keys {', '.join(TOP_KEYS)}")
    for key in data:
        if key not in TOP_KEYS:
            raise SpecError(str(key), f"unknown key; a spec has {', '.join(TOP_KEYS)}")
    run = data.get("run")
    if run not in RUNS:
        raise SpecError("run", f"must be one of {', '.join(RUNS)}, got {run!r}")
    table = parameters(run)
    runs = _integer(data.get("runs", 1), "runs", 1, MAX_RUNS)
    seed = _integer(data.get("seed", 0), "seed", 0, 2**63 - 1)
    raw_options = data.get("options") or {}
    if not isinstance(raw_options, Mapping):
        raise SpecError("options", "must be a mapping of option names to values")
    options = {}
    for name, value in raw_options.items():
        p = _known(table, str(name), "options", run)
        options[p.name] = _option_value(p, value, f"options.{name}")
    raw_vary = data.get("vary") or {}
    if not isinstance(raw_vary, Mapping):
        raise SpecError("vary", "must be a mapping of parameter names to distributions")
    vary = {}
    for name, dist in raw_vary.items():
        key = f"vary.{name}"
        p = _known(table, str(name), "vary", run)
        if not p.variable:
            raise SpecError(key, "is one per sweep (its models are built once per worker)")
        if p.name in options:
            raise SpecError(key, "is also set in options: set it in one place")
        vary[p.name] = _distribution(p, dist, key)
    spec = SweepSpec(run=run, options=options, runs=runs, seed=seed, vary=vary)
    if spec.size > MAX_RUNS:
        raise SpecError("runs", f"the sweep has {spec.size} runs, more than {MAX_RUNS}")
    return spec


def _integer(value: Any, key: str, lo: int, hi: int) -> int:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not float(value).is_integer()
    ):
        raise SpecError(key, f"must be an integer, got {value!r}")
    if not lo <= value <= hi:
        raise SpecError(key, f"must be in [{lo}, {hi}], got {int(value)}")
    return int(value)


def _known(table: dict[str, Parameter], name: str, where: str, run: str) -> Parameter:
    if name not in table:
        raise SpecError(f"{where}.{name}", f"unknown parameter of {run}; known: {', '.join(table)}")
    return table[name]


def _option_value(p: Parameter, value: Any, key: str) -> Any:
    if p.multiple and isinstance(value, list):
        if not value:
            raise SpecError(key, "an empty list: give one value per push, or leave the option out")
        return [_scalar(p, v, key) for v in value]
    return _scalar(p, value, key)


def _scalar(p: Parameter, value: Any, key: str) -> Any:
    """``value`` as the parameter's type (bool, int, float, str), or a :class:`SpecError`."""
    kind = p.kind
    if kind is bool:
        if not isinstance(value, bool):
            raise SpecError(key, f"must be true or false, got {value!r}")
        return value
    if kind is str:
        if not isinstance(value, str):
            raise SpecError(key, f"must be a string, got {value!r}")
        choices = p.meta.choices
        if choices is not None and value not in choices:
            raise SpecError(key, f"must be one of {', '.join(map(str, choices))}; got {value!r}")
        return value
    number = value
    if isinstance(value, str):  # YAML 1.1 reads 5e-3 as a string
        try:
            number = float(value)
        except ValueError:
            raise SpecError(key, f"must be a number, got {value!r}") from None
    if isinstance(number, bool) or not isinstance(number, (int, float)):
        raise SpecError(key, f"must be a number, got {value!r}")
    if not math.isfinite(number):
        raise SpecError(key, f"must be a finite number, got {value!r}")
    if kind is int:
        if not float(number).is_integer():
            raise SpecError(key, f"must be an integer, got {value!r}")
        return int(number)
    return float(number)


def _distribution(p: Parameter, dist: Any, key: str) -> Distribution:
    forms = "{values: [...]}, {uniform: [lo, hi]}, {normal: [mean, sd]} or {choice: [...]}"
    if not isinstance(dist, Mapping) or len(dist) != 1:
        raise SpecError(key, f"must be one of {forms}, got {dist!r}")
    ((kind, args),) = dist.items()
    if kind not in KINDS:
        raise SpecError(key, f"unknown distribution {kind!r}; one of {forms}")
    key = f"{key}.{kind}"
    if not isinstance(args, list):
        raise SpecError(key, f"must be a list, got {args!r}")
    if kind in ("values", "choice"):
        if not args:
            raise SpecError(key, "an empty list: give at least one value")
        return Distribution(kind, tuple(_scalar(p, v, key) for v in args))
    if not p.numeric:
        raise SpecError(
            key, f"{p.name} takes {p.kind.__name__} values: vary it with values or choice"
        )
    if len(args) != 2:
        what = "[lo, hi]" if kind == "uniform" else "[mean, sd]"
        raise SpecError(key, f"must be {what}, got {args!r}")
    a, b = (_scalar(p, v, key) for v in args)
    if kind == "uniform" and not a < b:
        raise SpecError(key, f"empty range: lo must be < hi, got lo {a:g}, hi {b:g}")
    if kind == "normal" and not b > 0:
        raise SpecError(key, f"sd must be > 0, got {b:g}")
    return Distribution(kind, (a, b))


# --------------------------------------------------------------------------- checking the runs


def check_runs(
    spec: SweepSpec, runs: list[RunSpec] | None = None, robot: RobotDescription | None = None
) -> list[RunSpec]:
    """Build the settings of every run before any starts; return the runs.

    First the options with each varied parameter at a value of its range, then
    each parameter at the ends of its range (each value of a grid or a choice),
    then every run (``runs``, all of the spec's by default). The first error is a
    :class:`SpecError` naming the key.
    """
    desc = robot or load_description(spec.robot)
    base = {**spec.options, **{k: d.representative() for k, d in spec.vary.items()}}
    try:
        _build(spec, base, desc, lambda key: _where(spec, key), "", user=_set_by(spec))
    except SpecError as err:  # at a varied key: say which of its values, not a bare number
        name = err.field.removeprefix("vary.")
        if not err.field.startswith("vary.") or name not in spec.vary:
            raise
        dist = spec.vary[name]
        raise SpecError(
            err.field, f"{dist.representative_label()} {_text(base[name])}: {err.message}"
        ) from None
    _refuse_stepping(spec)
    for name, dist in spec.vary.items():
        for what, value in dist.extremes():
            _build(
                spec, {**base, name: value}, desc, lambda _key, n=name: f"vary.{n}",
                f"{what} {_text(value)}: ",
            )  # fmt: skip
    todo = spec.run_specs() if runs is None else runs
    for r in todo:
        values = {**spec.options, **r.params}
        what = ", ".join(f"{k}={_text(v)}" for k, v in r.params.items())
        _build(
            spec, values, desc, lambda key: _where(spec, key), f"run {r.index} ({what}): ",
            sensor_seed(r.seed),
        )  # fmt: skip
    return todo


def _refuse_stepping(spec: SweepSpec) -> None:
    """Recovery steps asked of a walk (a plan tracked by preview control) anywhere in the
    spec, refused: ``stepping: true`` in its options or among any varied values, whatever
    else varies (the live walker's stands take them)."""
    if spec.run != "walk":
        return
    dist = spec.vary.get("stepping")
    keys = ["options.stepping"] if spec.options.get("stepping") is True else []
    keys += ["vary.stepping"] if dist is not None and any(v is True for v in dist.args) else []
    for key in keys:
        try:
            cli_settings.refuse_unused_stepping(False, True, SetBy(lambda _: True, spec=True))
        except InvalidParameter as err:
            raise SpecError(key, err.message) from None


SWITCHES = ("controller", "stabilizer", "dance")
"""the keys that decide which other keys a run uses"""


def _set_by(spec: SweepSpec) -> SetBy:
    """The spec's keys, refused where no run would use them: with every switch fixed
    (``np`` under ``controller: preview``); a varied switch leaves its keys to the runs
    that use them."""
    if any(k in spec.vary for k in SWITCHES):
        return NOTHING_SET
    return SetBy({*spec.options, *spec.vary}.__contains__, spec=True)


def _build(
    spec: SweepSpec,
    values: dict[str, Any],
    desc: RobotDescription,
    where: Any,
    prefix: str,
    seed: int = 0,
    user: SetBy = NOTHING_SET,
) -> None:
    try:
        build_run(spec.run, values, desc, seed, user)
    except SpecError:
        raise
    except InvalidParameter as err:
        key = spec_key(err, spec.run)
        place = where(key)
        named = "" if place == key or place.endswith(f".{key}") else f"{key}: "
        message = f"{prefix}{named}{err.message}"
        if place == key and key in parameters(spec.run):  # a key the spec leaves out
            place = f"options.{key}"
            if option_default(spec.run, key) == ():  # (a list the runs need, none given)
                message += " (the spec gives none: add it)"
        raise SpecError(place, message) from None


def _where(spec: SweepSpec, key: str) -> str:
    if key in spec.vary:
        return f"vary.{key}"
    if key in spec.options:
        return f"options.{key}"
    return key


def _text(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def grid_product(spec: SweepSpec) -> list[dict[str, Any]]:
    """The grid points, in run order."""
    grid = spec.grid
    return [
        dict(zip(grid, combo, strict=True))
        for combo in itertools.product(*(d.args for d in grid.values()))
    ]
