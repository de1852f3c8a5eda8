"""Files of ``zmpwalk walk`` / ``stand``: sim.csv, and the figures of a closed-loop run."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from zmpwalk.constants import SIDES
from zmpwalk.pattern import WalkingPattern
from zmpwalk.results.files import atomic_write, write_csv
from zmpwalk.simulation.log import SimulationLog

SIM_COLUMNS = (
    "t",
    "base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw",
    "com_x", "com_y", "com_z",
    "com_est_x", "com_est_y", "com_est_z",
    "zmp_x", "zmp_y",
    "cop_contact_x", "cop_contact_y",
    "zmp_ref_x", "zmp_ref_y",
    "com_ref_x", "com_ref_y", "com_ref_z",
    "fz_left", "fz_right",
    "tilt_left", "tilt_right",
    "zmp_margin",
    "sole_left_x", "sole_left_y", "sole_left_yaw",
    "sole_right_x", "sole_right_y", "sole_right_yaw",
)  # fmt: skip
"""sim.csv: world frame, SI units. com_* is MuJoCo's true CoM, com_est_* the controller's
estimate, zmp_* the ZMP measured by the ankle F/T sensors, cop_contact_* the centre of
pressure of MuJoCo's contact forces, tilt_* each sole's tilt [rad], zmp_margin the
signed distance of the measured ZMP inside the support polygon [m], sole_* MuJoCo's
sole poses (x, y [m], yaw [rad])."""


def write_sim_csv(path: Path, log: SimulationLog) -> None:
    data = np.column_stack(
        [
            log.t,
            log.base_position,
            log.base_quaternion,
            log.com_true,
            log.com_estimate,
            log.zmp_measured,
            log.cop_contact,
            log.zmp_ref,
            log.com_ref,
            log.normal_force,
            log.foot_tilt,
            log.inside_margin,
            (log.soles if log.soles is not None else np.full((len(log.t), 2, 3), np.nan)).reshape(
                len(log.t), 6
            ),
        ]
    )
    write_csv(path, SIM_COLUMNS, data)


def zmp_errors(log: SimulationLog) -> np.ndarray:
    """|measured ZMP - reference| per tick [m] (NaN where no foot is loaded)."""
    return np.linalg.norm(log.zmp_measured - log.zmp_ref, axis=1)


def low_frequency_zmp_error(log: SimulationLog, cutoff: float = 3.0) -> np.ndarray:
    """|ZMP - reference| per tick after a zero-phase low-pass at ``cutoff`` [Hz] of both [m].

    The raw error is dominated by touch-down impacts and servo ringing above the
    gait frequencies; this one shows how well the motion itself follows the plan.
    Samples with no loaded foot take the reference value before filtering.
    """
    from scipy.signal import butter, filtfilt

    z = log.zmp_measured.copy()
    bad = ~np.isfinite(z[:, 0])
    z[bad] = log.zmp_ref[bad]
    if log.t.shape[0] < 2:
        return np.linalg.norm(z - log.zmp_ref, axis=1)
    dt = float(log.t[1] - log.t[0])
    b, a = butter(2, cutoff * 2.0 * dt)
    if log.t.shape[0] <= 3 * max(len(a), len(b)):
        return np.linalg.norm(z - log.zmp_ref, axis=1)
    return np.linalg.norm(filtfilt(b, a, z, axis=0) - filtfilt(b, a, log.zmp_ref, axis=0), axis=1)


@dataclass(frozen=True)
class PushResponse:
    """What a push did (world frame, SI units)."""

    time: float
    impulse: float
    direction: str
    duration: float
    peak_zmp_excursion: float
    """largest |measured ZMP - reference| from the push to ``window`` after it [m]"""
    peak_com_deviation: float
    """largest horizontal distance of the CoM from its reference [m]"""
    max_foot_tilt: float
    """[rad]"""
    settle_time: float | None
    """from the push until the ZMP stays within the tolerance [s]; None if never"""


PUSH_WINDOW = 2.0
"""[s] a push's figures (settling among them) run this long past its end at most"""


def push_response(
    log: SimulationLog, window: float = PUSH_WINDOW, settle_tolerance: float = 0.01
) -> list[PushResponse]:
    """What each push did: peak ZMP excursion, peak CoM deviation, time to settle, feet tilt.

    A push's window runs ``window`` [s] past its end, or to the next push: the figures
    of one push do not take in what the next one did. Settling time: from the start of
    the push until the measured ZMP stays within ``settle_tolerance`` [m] of its
    reference for the rest of the window (None if it never does, or the robot fell
    inside the window). Meaningful standing: while walking the ZMP error rarely stays
    below 1 cm.
    """
    out = []
    err = zmp_errors(log)
    dev = np.linalg.norm(log.com_true[:, :2] - log.com_ref[:, :2], axis=1)
    starts = sorted(p.time for p in log.pushes)
    for p in log.pushes:
        nxt = [t for t in starts if t > p.time]
        bounded = bool(nxt) and nxt[0] < p.time + p.duration + window
        end = nxt[0] if bounded else p.time + p.duration + window
        m = (log.t >= p.time) & ((log.t < end) if bounded else (log.t <= end))
        if not np.any(m):
            continue
        fell_here = log.fell and log.fall_time is not None and log.fall_time <= end
        out.append(
            PushResponse(
                time=p.time,
                impulse=p.impulse,
                direction=p.direction,
                duration=p.duration,
                peak_zmp_excursion=float(np.nanmax(err[m])),
                peak_com_deviation=float(np.nanmax(dev[m])),
                max_foot_tilt=float(np.nanmax(log.foot_tilt[m])),
                settle_time=None
                if fell_here
                else _settle_time(log.t[m], err[m], p.time, settle_tolerance),
            )
        )
    return out


def _settle_time(t: np.ndarray, err: np.ndarray, start: float, tolerance: float) -> float | None:
    outside = np.flatnonzero(~(err <= tolerance))
    if outside.size == 0:
        return 0.0
    if outside[-1] + 1 < t.size:
        return float(t[outside[-1] + 1] - start)
    return None


@dataclass(frozen=True)
class ZmpErrorSummary:
    rms: float
    max: float
    rms_below_3hz: float
    unit: str = "m"
    of: str = (
        "ZMP from the ankle F/T sensors against the ZMP reference "
        "(rms_below_3hz: both low-passed at 3 Hz, zero phase)"
    )


@dataclass(frozen=True)
class EstimatorSummary:
    com_error_rms: float
    """[m] the CoM estimate against MuJoCo's CoM (the estimate lies in the plan's frame:
    a yaw the robot turned on its soles counts here)"""
    zmp_vs_contact_cop_rms: float
    """[m]"""


@dataclass(frozen=True)
class StandingSummary:
    """What matters standing: how far the ZMP strays, how the feet tilt [m, rad]."""

    zmp_excursion_max: float
    zmp_excursion_rms: float
    com_deviation_max: float
    max_foot_tilt: float
    settle_time: float | None
    """after the last push, as in ``pushes`` [s]; None without pushes or if never"""


@dataclass(frozen=True)
class SimulationSummary:
    fell: bool
    fall_time: float | None
    duration: float
    distance_walked: float
    planned_distance: float
    distance_ratio: float | None
    zmp_error: ZmpErrorSummary
    zmp_inside_support_share: float | None
    min_zmp_margin: float | None
    """smallest signed distance of the measured ZMP inside the support polygon [m]"""
    estimator: EstimatorSummary
    max_foot_tilt: float
    real_time_factor: float
    wall_time: float
    pushes: list[PushResponse]
    falling_at_end: bool
    """the run ended with the base tilted past ``closed_loop.END_TILT``, not yet down:
    counted in fell"""
    final_tilt: float
    """tilt of the base from upright at the run's end [rad]"""


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.nanmean(x**2)))


def simulation_summary(log: SimulationLog, pattern: WalkingPattern) -> SimulationSummary:
    """The figures of a closed-loop run against its pattern."""
    err = zmp_errors(log)
    planned = float(np.linalg.norm(pattern.com[-1, :2] - pattern.com[0, :2]))
    walked = float(np.linalg.norm(log.com_true[-1, :2] - log.com_true[0, :2]))
    inside = log.inside_margin[np.isfinite(log.inside_margin)]
    return SimulationSummary(
        fell=bool(log.fell),
        fall_time=log.fall_time,
        duration=float(log.t[-1]),
        distance_walked=walked,
        planned_distance=planned,
        distance_ratio=walked / planned if planned > 1e-6 else None,
        zmp_error=ZmpErrorSummary(
            rms=_rms(err),
            max=float(np.nanmax(err)),
            rms_below_3hz=_rms(low_frequency_zmp_error(log)),
        ),
        zmp_inside_support_share=float(np.mean(inside > 0.0)) if inside.size else None,
        min_zmp_margin=float(inside.min()) if inside.size else None,
        estimator=EstimatorSummary(
            com_error_rms=_rms(np.linalg.norm(log.com_estimate - log.com_true, axis=1)),
            zmp_vs_contact_cop_rms=_rms(np.linalg.norm(log.zmp_measured - log.cop_contact, axis=1)),
        ),
        max_foot_tilt=float(np.nanmax(log.foot_tilt)),
        real_time_factor=log.real_time_factor,
        wall_time=log.wall_time,
        pushes=push_response(log),
        falling_at_end=bool(log.falling_at_end),
        final_tilt=log.final_tilt,
    )


def fall_state(simulation: dict[str, Any]) -> str:
    """'did not fall', 'FELL at T s' or 'FALLING at the run's end (...)' from summary.json's
    ``simulation`` block (a summary without ``falling_at_end`` reads as before)."""
    if not simulation["fell"]:
        return "did not fall"
    if simulation.get("falling_at_end"):
        deg = math.degrees(simulation["final_tilt"])
        return f"FALLING at the run's end ({deg:.0f} deg tilt at {simulation['fall_time']:.2f} s)"
    return f"FELL at {simulation['fall_time']:.2f} s"


def standing_summary(log: SimulationLog, pushes: list[PushResponse]) -> StandingSummary:
    """ZMP excursion, CoM deviation and foot tilt of a stand [m, rad]."""
    err = zmp_errors(log)
    dev = np.linalg.norm(log.com_true[:, :2] - log.com_ref[:, :2], axis=1)
    return StandingSummary(
        zmp_excursion_max=float(np.nanmax(err)),
        zmp_excursion_rms=_rms(err),
        com_deviation_max=float(np.nanmax(dev)),
        max_foot_tilt=float(np.nanmax(log.foot_tilt)),
        settle_time=pushes[-1].settle_time if pushes else None,
    )


LANDING_COLUMNS = ("t_land", "side", "x", "y", "yaw", "recovery", "x_sim", "y_sim", "yaw_sim")
"""landings.csv: the live walker's footprints as set down, with MuJoCo's sole there"""


def write_live_landings_csv(path: Path, recovery: Any, log: SimulationLog) -> None:
    """landings.csv of a live run (``recovery``: its
    :class:`~zmpwalk.pipeline.RecoveryReport`): every footprint the walker set down (its
    target, world), whether it was a recovery step, and MuJoCo's sole pose at that tick
    (NaN past the end of the log)."""
    steps = {(round(s[1], 9), s[2]) for s in recovery.steps}
    dt = float(log.t[1] - log.t[0]) if len(log.t) > 1 else 1.0
    rows = []
    for ln in recovery.landings:
        k = round((ln.t_land - float(log.t[0])) / dt)
        sim = (
            log.soles[k, SIDES.index(ln.side)] if log.soles is not None and k < len(log.t) else None
        )
        x, y, yaw = (float(v) for v in sim) if sim is not None else (math.nan,) * 3
        rec = int((round(ln.t_land, 9), ln.side) in steps)
        rows.append(
            f"{ln.t_land:.4f},{ln.side},{ln.x:.6f},{ln.y:.6f},{ln.yaw:.6f},{rec},"
            f"{x:.6f},{y:.6f},{yaw:.6f}\n"
        )
    atomic_write(path, lambda fh: fh.writelines([",".join(LANDING_COLUMNS) + "\n", *rows]))
