"""One run of a sweep, start to finish, in whichever process runs it."""

from __future__ import annotations

import math
import time
from typing import Any

from zmpwalk.exceptions import ZmpwalkError
from zmpwalk.sweep.model import worker_models
from zmpwalk.sweep.parameters import build_run
from zmpwalk.sweep.spec import RunSpec, SweepSpec, model_rng, sensor_seed

METRICS = (
    "fell", "fall_time", "distance_ratio", "zmp_rms", "zmp_max", "inside_share",
    "recovery_steps", "wall_time", "error", "falling_at_end", "final_tilt",
)  # fmt: skip
"""the result columns of a run, after its index, its seed and its varied parameters
(``fell`` counts a run that ends with the base tilted past ``closed_loop.END_TILT``;
``falling_at_end`` marks those, ``final_tilt`` [rad] is the base's tilt at the end)"""


def execute_run(spec: SweepSpec, run: RunSpec) -> dict[str, Any]:
    """Plan and simulate ``run`` of ``spec``; its row (index, seed, parameters, figures).

    The robot's models are built once per process (:func:`worker_models`). A run
    that fails midway (a pose the kinematics cannot reach, a design that is not
    stable, any exception) is a row with its error and no figures, not a failed
    sweep.
    """
    from zmpwalk.results.sim_files import simulation_summary

    start = time.perf_counter()
    row: dict[str, Any] = {"run": run.index, "seed": run.seed, **run.params}
    models = worker_models(spec.robot)
    desc = models.robot.description
    try:
        built = build_run(spec.run, {**spec.options, **run.params}, desc, sensor_seed(run.seed))
        s = built.settings
        mj = models.simulated(s.simulation, built.variation, s.pattern.sole, model_rng(run.seed))
        pattern, log, recovery_steps = closed_loop(built.plan, s, models.robot, mj)
        summary = simulation_summary(log, pattern)
        row.update(
            fell=summary.fell,
            fall_time=summary.fall_time,
            distance_ratio=summary.distance_ratio,
            zmp_rms=summary.zmp_error.rms,
            zmp_max=summary.zmp_error.max,
            inside_share=summary.zmp_inside_support_share,
            recovery_steps=recovery_steps,
            error=None,
            falling_at_end=summary.falling_at_end,
            final_tilt=summary.final_tilt,
        )
    except Exception as err:  # one run's failure is its row, the campaign goes on
        text = (str(err).strip().splitlines() or [""])[0]
        if not isinstance(err, ZmpwalkError):
            text = f"{type(err).__name__}: {text}"
        row.update({k: None for k in METRICS}, error=text)
    row["wall_time"] = time.perf_counter() - start
    return {k: _plain(v) for k, v in row.items()}


def _plain(value: Any) -> Any:
    """Python scalars (no numpy types) for the CSV and for Ray's transport."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def closed_loop(plan: Any, settings: Any, robot: Any, mj: Any) -> tuple[Any, Any, int]:
    """The pattern, the log and the recovery steps of ``plan``, as ``simulate_run`` runs it,
    on the simulated robot ``mj`` (``simulate_run`` builds its own model).

    A walk plays its pattern; a stand with ``settings.recovery.stepping`` runs the live
    walker, which steps when a push calls for it (``zmpwalk stand``'s default).
    """
    from zmpwalk.online.source import standing_walk, walker_targets
    from zmpwalk.pipeline import plan_run, recovery_report
    from zmpwalk.simulation.closed_loop import simulate, simulate_source

    s = settings
    planned = plan_run(plan, s.pattern, robot, s.multibody_correction)
    common = {"mj": mj, "sensors": s.sensors}
    if len(plan.footsteps) == 2 and s.recovery.stepping:  # a stand (pipeline._is_standing)
        live = walker_targets(standing_walk(plan, s.pattern), s.pattern, s.recovery)
        log = simulate_source(live, robot, s.controller, s.simulation, s.pushes, **common)
        steps = len(recovery_report(live, log.t.shape[0]).steps)
    else:
        log = simulate(planned.pattern, robot, s.controller, s.simulation, s.pushes, **common)
        steps = 0
    return planned.pattern, log, steps
