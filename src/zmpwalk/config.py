"""Configuration dataclasses: each field holds its default, unit, bounds and help once.

Every zmpwalk configuration is a frozen dataclass deriving from :class:`Config`,
with its fields declared through :func:`param`::

    @dataclass(frozen=True)
    class StabilizerGains(Config):
        k_c: float = param(5.0, "CoM gain k_c", "1/s", gt=0.0)
        k_p: float = param(1.0, "ZMP gain k_p", "1/s", gt=0.0)

A config validates itself once, when it is built (``__post_init__``): first the
bounds of each field, then :meth:`Config.check`, where a class states the
relations between its fields. An error is an :class:`InvalidParameter` naming the
Python field (``r_w``, not a command-line flag); the command line maps fields to
its flags in one place. The command line builds its options, defaults, help and
choices from this metadata.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, ClassVar

import yaml

from zmpwalk.exceptions import InvalidParameter

META_KEY = "zmpwalk"


@dataclass(frozen=True)
class Param:
    """Metadata of one configuration field (see :func:`param`)."""

    help: str
    unit: str = ""
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple[Any, ...] | None = None
    integer: bool = False
    flag: str | None = None
    """command-line flag when it is not ``--field-name`` (e.g. ``--rw`` for ``r_w``)"""
    cli: bool = True
    """offered on the command line"""

    def bounds_text(self) -> str:
        """The bounds in words, e.g. ``> 0`` or ``in [0, 0.2]``."""
        lo = (
            f"[{self.ge:g}"
            if self.ge is not None
            else f"({self.gt:g}"
            if self.gt is not None
            else None
        )
        hi = (
            f"{self.le:g}]"
            if self.le is not None
            else f"{self.lt:g})"
            if self.lt is not None
            else None
        )
        if lo and hi:
            return f"in {lo}, {hi}"
        if self.ge is not None:
            return f">= {self.ge:g}"
        if self.gt is not None:
            return f"> {self.gt:g}"
        if self.le is not None:
            return f"<= {self.le:g}"
        if self.lt is not None:
            return f"< {self.lt:g}"
        return ""

    def check(
        self, name: str, value: Any, error: type[InvalidParameter] = InvalidParameter
    ) -> None:
        """Raise ``error`` (an :class:`InvalidParameter`) unless ``value`` meets the bounds."""
        if self.choices is not None:
            if value not in self.choices:
                raise error(
                    name, f"must be one of {', '.join(map(str, self.choices))}; got {value!r}"
                )
            return
        if (
            value is None
            or isinstance(value, (str, tuple, list, dict))
            or dataclasses.is_dataclass(value)
        ):
            return
        if isinstance(value, bool):
            return
        if self.integer and not isinstance(value, int) and not float(value).is_integer():
            raise error(name, f"must be an integer, got {value!r}")
        if not isinstance(value, (int, float)):
            return
        if not math.isfinite(value):
            raise error(name, f"must be a finite number, got {value!r}")
        unit = f" [{self.unit}]" if self.unit else ""
        broken = (
            (self.gt is not None and not value > self.gt)
            or (self.ge is not None and not value >= self.ge)
            or (self.lt is not None and not value < self.lt)
            or (self.le is not None and not value <= self.le)
        )
        if broken:
            raise error(name, f"must be {self.bounds_text()}{unit}, got {value:g}")


def param(
    default: Any = dataclasses.MISSING,
    help: str = "",
    unit: str = "",
    *,
    default_factory: Any = dataclasses.MISSING,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    choices: tuple[Any, ...] | None = None,
    integer: bool = False,
    flag: str | None = None,
    cli: bool = True,
) -> Any:
    """A dataclass field with its help, unit [SI] and bounds (checked by :class:`Config`)."""
    meta = {
        META_KEY: Param(
            help=help, unit=unit, gt=gt, ge=ge, lt=lt, le=le, choices=choices,
            integer=integer, flag=flag, cli=cli,
        )
    }  # fmt: skip
    if default_factory is not dataclasses.MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def field_param(f: dataclasses.Field[Any]) -> Param | None:
    """The :class:`Param` of a dataclass field, or None for a plain field."""
    meta = f.metadata.get(META_KEY)
    return meta if isinstance(meta, Param) else None


def params(cls: type) -> Iterator[tuple[dataclasses.Field[Any], Param]]:
    """The fields of a config class that carry a :class:`Param`, in declaration order."""
    for f in dataclasses.fields(cls):
        p = field_param(f)
        if p is not None:
            yield f, p


def default_of(cls: type, name: str) -> Any:
    """The default value of field ``name`` of config class ``cls``."""
    for f in dataclasses.fields(cls):
        if f.name == name:
            if f.default is not dataclasses.MISSING:
                return f.default
            if f.default_factory is not dataclasses.MISSING:
                return f.default_factory()
            break
    raise KeyError(f"{cls.__name__} has no field {name!r} with a default")


@dataclass(frozen=True)
class Config:
    """Base of zmpwalk's configuration dataclasses: validated once, when built."""

    error: ClassVar[type[InvalidParameter]] = InvalidParameter
    """the exception raised for a field out of bounds"""

    def __post_init__(self) -> None:
        try:
            for f, p in params(type(self)):
                p.check(f.name, getattr(self, f.name), self.error)
            self.check()
        except InvalidParameter as err:
            if err.owner is None:
                err.owner = type(self)
            raise

    def check(self) -> None:
        """Relations between fields (override); raise :class:`InvalidParameter`."""

    def replace(self, **changes: Any) -> Any:
        """A copy with ``changes`` applied, validated again."""
        return dataclasses.replace(self, **changes)


_YAML11_EXPONENT = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


class _UniqueKeys(yaml.SafeLoader):
    """PyYAML's safe loader refusing a key given twice in one mapping."""


def _mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> Any:
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":  # '<<: *anchor', merged below
            continue
        key = loader.construct_object(key_node)
        try:
            first = seen.get(key)
        except TypeError:  # an unhashable key: the safe loader's own error follows
            break
        if first is not None:
            raise yaml.constructor.ConstructorError(
                None, None,
                f"key {key!r} given twice in one mapping (first at line {first + 1})",
                key_node.start_mark,
            )  # fmt: skip
        seen[key] = key_node.start_mark.line
    return loader.construct_mapping(node)


_UniqueKeys.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)


def unique_pairs(pairs: list[tuple[Any, Any]]) -> dict[Any, Any]:
    """``json.loads``'s object_pairs_hook refusing a key given twice (``ValueError``)."""
    out: dict[Any, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"key {key!r} given twice in one object")
        out[key] = value
    return out


def load_yaml(text: str) -> Any:
    """A user's YAML as data: PyYAML's safe loader (no tags that build objects), and a key
    given twice in one mapping refused (``yaml.YAMLError`` naming its line)."""
    return yaml.load(text, Loader=_UniqueKeys)  # a SafeLoader: data only


def yaml_problem(err: Exception) -> str:
    """A YAML (or JSON) parse error in one line: where and what (``line 2, column 7:
    expected ',' or ']'``), for messages about users' files."""
    mark = getattr(err, "problem_mark", None)
    problem = getattr(err, "problem", None)
    if mark is not None:
        return f"line {mark.line + 1}, column {mark.column + 1}: {problem or type(err).__name__}"
    text = str(err).splitlines()
    return text[0] if text and text[0] else type(err).__name__


def yaml_number(value: Any) -> Any:
    """``value``, or the float of a string YAML 1.1 left unparsed: an exponent without a
    dot (``1e9``, ``5e-3``; PyYAML's safe loader reads those as strings)."""
    if isinstance(value, str) and _YAML11_EXPONENT.fullmatch(value.strip()):
        return float(value)
    return value
