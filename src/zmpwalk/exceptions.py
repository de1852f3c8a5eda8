"""Exceptions raised by zmpwalk.

Every error derives from :class:`ZmpwalkError`; domain errors also derive from a
builtin (``ValueError``, ``FileNotFoundError``) so callers may catch either.
"""

from __future__ import annotations


class ZmpwalkError(Exception):
    """Root of every error raised by zmpwalk.

    Each pickles with its attributes (``field``, ``spectral_radius``, ...), whatever its
    constructor takes, so that an error raised in a worker process (multiprocessing,
    Ray) reaches the caller as itself.
    """

    def __reduce__(self) -> tuple:
        return _restore, (type(self), self.args, self.__dict__.copy())


def _restore(cls: type[ZmpwalkError], args: tuple, state: dict) -> ZmpwalkError:
    """An unpickled error: its message arguments and attributes, without its constructor."""
    err = cls.__new__(cls)
    err.args = args
    err.__dict__.update(state)
    return err


class ZmpwalkWarning(UserWarning):
    """What the library warns of and goes on without (a run's robot that cannot be
    loaded: replayed without it); the command line prints it as a note."""


class InvalidParameter(ZmpwalkError, ValueError):
    """A parameter is outside its valid range.

    The message names the field, the bound it broke and the value received.
    """

    def __init__(self, field: str, message: str, owner: type | None = None) -> None:
        self.field = field
        self.message = message
        self.owner = owner
        """the configuration class holding ``field``, when known"""
        super().__init__(f"{field}: {message}")


class InvalidFootstepPlan(InvalidParameter):
    """A footstep plan breaks a limit (step length, width, overlap, timing)."""


class PlanFileError(ZmpwalkError, ValueError):
    """A footstep plan file is missing, unreadable or malformed."""


class ResultFileError(ZmpwalkError, ValueError):
    """A run folder's file (CSV, summary.json) is missing, unreadable or malformed."""


class UnstableDesign(ZmpwalkError, ValueError):
    """A controller design whose closed loop is not asymptotically stable.

    ``fields`` are the settings of ``owner`` the message names (the command line writes
    their flags there)."""

    def __init__(
        self,
        message: str,
        spectral_radius: float,
        fields: tuple[str, ...] = (),
        owner: type | None = None,
    ) -> None:
        self.spectral_radius = spectral_radius
        self.fields = fields
        self.owner = owner
        super().__init__(message)


def check_finite(
    field: str, value: float, error: type[InvalidParameter] = InvalidParameter
) -> float:
    """Return ``value`` as float, or raise ``error`` (an :class:`InvalidParameter`) if not finite."""
    import math

    v = float(value)
    if not math.isfinite(v):
        raise error(field, f"must be a finite number, got {value!r}")
    return v


def check_positive(
    field: str, value: float, error: type[InvalidParameter] = InvalidParameter
) -> float:
    """Return ``value`` as float, or raise ``error`` unless it is finite and > 0."""
    v = check_finite(field, value, error)
    if v <= 0.0:
        raise error(field, f"must be > 0, got {v:g}")
    return v


def check_nonnegative(
    field: str, value: float, error: type[InvalidParameter] = InvalidParameter
) -> float:
    """Return ``value`` as float, or raise ``error`` unless it is finite and >= 0."""
    v = check_finite(field, value, error)
    if v < 0.0:
        raise error(field, f"must be >= 0, got {v:g}")
    return v


class RobotDescriptionError(ZmpwalkError, ValueError):
    """A robot description or its URDF is missing, malformed or inconsistent."""


class KinematicsError(ZmpwalkError, RuntimeError):
    """The kinematic resolution cannot follow the pattern (reach, singularity)."""
