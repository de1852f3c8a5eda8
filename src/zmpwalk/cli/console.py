"""What the command line prints: stage progress, the files written, a run's figures."""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TaskID, TextColumn, TimeRemainingColumn

err_console = Console(stderr=True, highlight=False, soft_wrap=True)
out_console = Console(highlight=False, soft_wrap=True)


class StageProgress:
    """One bar for the whole run on a terminal; plain stage lines otherwise."""

    def __init__(self, progress: Progress | None) -> None:
        self.progress = progress
        self.task: TaskID | None = None

    def stage(self, name: str) -> None:
        if self.progress is None:
            err_console.print(f"zmpwalk: {name}")
            return
        if self.task is None:
            self.task = self.progress.add_task(name, total=None)
        self.progress.update(self.task, description=name, total=None, completed=0)

    def tick(self, k: int, n: int) -> None:
        if self.progress is not None and self.task is not None and k % 20 == 0:
            self.progress.update(self.task, total=n, completed=k + 1)

    def wrote(self, path: Path) -> None:
        out_console.print(f"  wrote {escape(str(path))}")


@contextmanager
def stage_progress() -> Iterator[StageProgress]:
    """A :class:`StageProgress` on stderr, transient on a terminal."""
    if not err_console.is_terminal:
        yield StageProgress(None)
        return
    columns = (
        TextColumn("{task.description:<22}"), BarColumn(),
        TextColumn("{task.percentage:>3.0f}%"), TimeRemainingColumn(),
    )  # fmt: skip
    with Progress(*columns, console=err_console, transient=True) as progress:
        yield StageProgress(progress)


def report_plan(summary: dict[str, Any]) -> None:
    err = summary["zmp_tracking_error"]
    ctrl = summary["inputs"]["controller"]["name"]
    rho = summary["spectral_radius"]
    stability = f", spectral radius {rho:.6f}" if rho is not None else ""
    # an online walk's pattern ZMP is the walker's own plan (its reference): no error to show
    track = "" if summary.get("online") else f": ZMP tracking error max {err['max'] * 1e3:.2f} mm"
    out_console.print(
        f"planned {summary['n_steps']} steps over {summary['duration']:.2f} s with the {ctrl} "
        f"controller{track}{stability}"
    )
    if summary.get("online"):
        report_online(summary["online"])


def report_online(online: dict[str, Any]) -> None:
    """The online walker's figures: command tracking, replans, solve times, ZMP margin."""
    out_console.print(
        f"  online: {online['n_landings']} footsteps placed, {online['n_replans']} replans, QP "
        f"{online['qp_solve_time_median'] * 1e6:.0f} us median ({online['qp_solve_time_max'] * 1e6:.0f} "
        f"max), smallest planned ZMP margin {online['min_zmp_margin'] * 1e3:.1f} mm"
    )
    if not online["velocity"]:
        out_console.print(
            "  command tracking: no command held for its settling steps and a whole stride "
            "after them (two steps, then two more), so none is measured"
        )
    for v in online["velocity"]:
        c, a = v["commanded"], v["achieved"]
        sim = v.get("simulated")
        in_sim = f"; simulated ({sim['vx']:.3f}, {sim['vy']:.3f}, {sim['wz']:.3f})" if sim else ""
        out_console.print(
            f"  command ({c['vx']:g}, {c['vy']:g}, {c['wz']:g}) from {v['t_start']:.1f} s: planned "
            f"({a['vx']:.3f}, {a['vy']:.3f}, {a['wz']:.3f}){in_sim} m/s, m/s, rad/s over "
            f"{v['n_steps']} steps"
        )


def _mm(x: float | None) -> str:
    return "n/a" if x is None else f"{x * 1e3:.1f} mm"


def report_simulation(summary: dict[str, Any]) -> None:
    """The run's figures: walking distance or standing excursion, ZMP, pushes."""
    s = summary["simulation"]
    from zmpwalk.results.sim_files import fall_state

    state = fall_state(s)
    z = s["zmp_error"]
    inside = 100 * (s["zmp_inside_support_share"] or 0)
    if summary["command"] == "stand":
        st = summary["standing"]
        head = (
            f"stand: {state} over {s['duration']:.2f} s; ZMP excursion max {_mm(st['zmp_excursion_max'])} "
            f"(RMS {_mm(st['zmp_excursion_rms'])}); CoM deviation max {_mm(st['com_deviation_max'])}; "
            f"max foot tilt {math.degrees(st['max_foot_tilt']):.2f} deg"
        )
    else:
        head = (
            f"walk: {state}; walked {s['distance_walked']:.3f} of {s['planned_distance']:.3f} m; "
            f"ZMP error RMS {_mm(z['rms'])} ({_mm(z['rms_below_3hz'])} below 3 Hz), max {_mm(z['max'])}"
        )
    out_console.print(
        f"{head}; ZMP inside the support polygon {inside:.1f}% of the time; "
        f"{s['real_time_factor']:.1f}x real time"
    )
    if summary.get("online"):
        report_online(summary["online"])
    steps = (summary.get("recovery") or {}).get("recovery_steps") or []
    if steps:
        landed = ", ".join(f"{r['side']} at {r['t_land']:.2f} s" for r in steps)
        out_console.print(f"  {len(steps)} recovery steps: {landed} (landings.csv)")
    for stand in (summary.get("recovery") or {}).get("recovery_stands") or []:
        end = stand["t_end"]
        until = f"to {end:.2f} s ({stand['ended']})" if end is not None else "to the end"
        out_console.print(f"  stood after the recovery from {stand['t_start']:.2f} s {until}")
    for push in s["pushes"]:
        out_console.print("  " + _push_line(push, summary["command"], s))
    if summary.get("video_note"):
        out_console.print(f"  {escape(str(summary['video_note']))}")


def _push_line(push: dict[str, Any], command: str, sim: dict[str, Any]) -> str:
    from zmpwalk.results.sim_files import PUSH_WINDOW

    end = sim["fall_time"] if sim["fell"] else sim["duration"]
    left = end - push["time"]  # [s] of the run after the push
    later = [p for p in sim["pushes"] if push["time"] < p["time"] < end]
    falling = bool(sim.get("falling_at_end"))  # fall_time is then the run's last tick
    if command == "walk":
        settle = "(settling is measured standing)"
    elif push["settle_time"] is None and sim["fell"] and not later:
        fell = "falling when the run ended" if falling else "fell"
        settle = f"{fell} {left:.2f} s after it"
    elif push["settle_time"] is None and sim["fell"]:
        fall = "falling at the run's end" if falling else "a fall"
        settle = f"did not settle before the next push ({fall} at {end:.2f} s)"
    elif push["settle_time"] is None and left < push["duration"] + PUSH_WINDOW:
        settle = f"did not settle in the {left:.2f} s the run lasted after it"
    elif push["settle_time"] is None:
        settle = f"did not settle within {PUSH_WINDOW:g} s"
    else:
        settle = f"settled in {push['settle_time']:.2f} s"
    return (
        f"push {push['impulse']:g} N s along {push['direction']} at {push['time']:g} s: peak ZMP "
        f"excursion {push['peak_zmp_excursion'] * 1e3:.0f} mm, max foot tilt "
        f"{math.degrees(push['max_foot_tilt']):.1f} deg, {settle}"
    )
