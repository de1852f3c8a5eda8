"""Command-line options derived from the configuration dataclasses.

An option bound to a config field takes its flag, type, default, help, unit,
bounds and choices from the field's :class:`~zmpwalk.config.Param`. The library
validates; the command line only maps a field back to its flag, in
:func:`flag_of`, to say which option broke which bound.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import click

from zmpwalk.config import default_of, field_param
from zmpwalk.exceptions import InvalidParameter

GROUPS = ("walk", "pattern", "controller", "robot", "simulation", "sensors", "pushes", "output")
"""the help's option groups, in this order"""

_FLAGS: dict[tuple[type | None, str], str] = {}
"""(config class, field) -> flag, for the options of every command"""


class GroupedOption(click.Option):
    """A click option shown under ``group`` in the help."""

    def __init__(self, *args: Any, group: str = "output", **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.group = group


class GroupedCommand(click.Command):
    """A command whose help lists its options by group (its arguments: the usage line and
    the command's text)."""

    def format_options(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        groups: dict[str, list[tuple[str, str]]] = {}
        for p in self.get_params(ctx):
            record = None if isinstance(p, click.Argument) else p.get_help_record(ctx)
            if record is not None:
                groups.setdefault(getattr(p, "group", "other"), []).append(record)
        order = {g: i for i, g in enumerate(GROUPS)}
        for group in sorted(groups, key=lambda g: order.get(g, len(order))):
            title = "stand" if group == "walk" and ctx.info_name == "stand" else group
            with formatter.section(f"{title.capitalize()} options"):
                formatter.write_dl(groups[group])


def remember_flag(flag: str, field: str, owner: type | None = None) -> None:
    """Record that ``--flag`` sets ``field`` (of ``owner``), for error messages."""
    _FLAGS[(owner, field)] = flag
    _FLAGS.setdefault((None, field), flag)


def flag_of(err: InvalidParameter) -> str:
    """The flag that sets the field an error names (the field itself if no flag does)."""
    return flag_named(err.field, err.owner) or err.field


def flag_named(field: str, owner: type | None = None) -> str | None:
    """The flag that sets ``field`` (of ``owner``), if one does."""
    return _FLAGS.get((owner, field)) or _FLAGS.get((None, field))


def _value_type(f: dataclasses.Field[Any]) -> type:
    """int, float, bool or str from a field's annotation (``float | None`` -> float)."""
    text = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", "str")
    names = [t.strip() for t in text.split("|") if t.strip() != "None"]
    return {"int": int, "float": float, "bool": bool}.get(names[0] if names else "", str)


@dataclass(frozen=True)
class FieldOption:
    """A command-line option bound to field ``name`` of config class ``cls``."""

    cls: type
    name: str
    group: str
    default: Any = "<field default>"
    """overrides the field's default (None: decided later, see ``default_text``)"""
    default_text: str | None = None
    multiple: bool = False
    prefix: str = ""
    """put before the flag, e.g. ``servo-`` for ``--servo-kp``"""

    @property
    def flag(self) -> str:
        p = field_param(next(f for f in dataclasses.fields(self.cls) if f.name == self.name))
        return self.prefix + (p.flag if p and p.flag else self.name.replace("_", "-")).lower()

    @property
    def dest(self) -> str:
        return self.flag.replace("-", "_")

    def decorator(self) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
        f = next(f for f in dataclasses.fields(self.cls) if f.name == self.name)
        p = field_param(f)
        assert p is not None, f"{self.cls.__name__}.{self.name} has no param()"
        kind = _value_type(f)
        default = self.default
        if default == "<field default>":
            try:
                default = default_of(self.cls, self.name)
            except KeyError:
                default = None
        unit = f" [{p.unit}]" if p.unit else ""
        bounds = f" ({p.bounds_text()})" if p.bounds_text() else ""
        repeat = "; repeat for each push" if self.multiple else ""
        kwargs: dict[str, Any] = {"group": self.group, "help": f"{p.help}{unit}{bounds}{repeat}"}
        decls = [f"--{self.flag}", self.dest]
        if kind is bool and not self.multiple:
            decls = [f"--{self.flag}/--no-{self.flag}", self.dest]
        elif p.choices is not None:
            kwargs["type"] = click.Choice([str(c) for c in p.choices])
        else:
            kwargs["type"] = kind
        if self.multiple:
            kwargs["multiple"] = True
        else:
            kwargs["default"] = default
            kwargs["show_default"] = self.default_text or (default is not None)
        remember_flag(f"--{self.flag}", self.name, self.cls)
        return click.option(*decls, cls=GroupedOption, **kwargs)


def given(dest: str) -> bool:
    """Whether option ``dest`` of the running command was set (not left at its default)."""
    ctx = click.get_current_context(silent=True)
    source = ctx.get_parameter_source(dest) if ctx is not None else None
    return source is not None and source not in (
        click.core.ParameterSource.DEFAULT,
        click.core.ParameterSource.DEFAULT_MAP,
    )


@dataclass(frozen=True)
class SetBy:
    """The options a user set and how they write one: the running command's flags, or
    (``spec``) the keys of a sweep spec (``is_set``: the spec's keys)."""

    is_set: Callable[[str], bool] = given
    spec: bool = False

    def write(self, dest: str, value: bool | str | None = None) -> str:
        """Option ``dest`` (set to ``value``) as the user writes it: ``--k-c``,
        ``--controller mpc``, ``--no-stabilizer``; in a spec ``k_c``, ``controller:
        mpc``, ``stabilizer: false``."""
        if self.spec:
            if value is None:
                return dest
            return f"{dest}: {str(value).lower() if isinstance(value, bool) else value}"
        flag = dest.replace("_", "-")
        if isinstance(value, bool):
            return f"--{flag}" if value else f"--no-{flag}"
        return f"--{flag}" if value is None else f"--{flag} {value}"


COMMAND_LINE = SetBy()
"""the running command's flags"""


def option(*decls: str, group: str, sets: tuple[str, ...] = (), **kwargs: Any) -> Any:
    """A plain grouped option; ``sets`` names the fields it sets (for error messages)."""
    for name in sets:
        _FLAGS[(None, name)] = decls[0].split("/")[0]
    return click.option(*decls, cls=GroupedOption, group=group, **kwargs)


class Values(dict[str, Any]):
    """The parsed options of a command, by destination name."""

    def of(self, cls: type, specs: tuple[FieldOption, ...]) -> dict[str, Any]:
        """Keyword arguments of ``cls`` from the options bound to it (unset ones left out)."""
        return {
            s.name: self[s.dest]
            for s in specs
            if s.cls is cls and s.dest in self and self[s.dest] is not None
        }


def with_options(*specs: FieldOption) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Add the options of ``specs``; the command receives them as ``values: Values``."""
    dests = {s.dest for s in specs}

    def wrap(command: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(command)
        def wrapper(**kwargs: Any) -> Any:
            values = Values({k: kwargs.pop(k) for k in list(kwargs) if k in dests})
            return command(values=values, **kwargs)

        decorated: Callable[..., Any] = wrapper
        for spec in reversed(specs):
            decorated = spec.decorator()(decorated)
        return decorated

    return wrap
