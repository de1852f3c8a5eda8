"""Campaigns: thousands of walks or stands, each with its own parameters, on Ray.

A spec (YAML, :mod:`zmpwalk.sweep.spec`) names the run, its fixed options, the
parameters that vary and how; :func:`run_sweep` checks every run, then runs them
(in this process, or as Ray tasks on a local Ray or a cluster) and writes
``results.csv`` (a row per run, as each finishes; a rerun resumes),
``summary.json`` and a figure per varied parameter. See docs/sweep.md.
"""

from zmpwalk.sweep.parameters import ModelVariation, parameters
from zmpwalk.sweep.runner import SweepResult, run_sweep
from zmpwalk.sweep.spec import RunSpec, SpecError, SweepSpec, check_runs, load_spec, parse_spec

__all__ = [
    "ModelVariation",
    "RunSpec",
    "SpecError",
    "SweepResult",
    "SweepSpec",
    "check_runs",
    "load_spec",
    "parameters",
    "parse_spec",
    "run_sweep",
]
