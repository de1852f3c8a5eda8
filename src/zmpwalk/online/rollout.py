"""Run the online walker under a command schedule and collect a walking pattern's arrays."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from zmpwalk.exceptions import InvalidParameter
from zmpwalk.footsteps.footstep import Footstep, FootstepPlan, SoleShape, StepLimits, StepTiming
from zmpwalk.online.commands import CommandSchedule
from zmpwalk.online.config import QpMpcConfig, check_duration
from zmpwalk.online.errors import CommandFileError
from zmpwalk.online.walker import Landing, OnlineWalker
from zmpwalk.reference.gait import GaitSamples
from zmpwalk.reference.support_polygon import signed_distance_inside, support_polygon


class VelocitySegment(NamedTuple):
    """Commanded vs achieved mean velocity over the steady steps of one command.

    Velocities are in the heading frame of the feet (mean yaw of both soles):
    (vx, vy) [m/s]; wz [rad/s] is the heading rate of the feet.
    """

    t_start: float
    t_end: float
    commanded: tuple[float, float, float]
    achieved: tuple[float, float, float]
    n_steps: int


class OnlineStats(NamedTuple):
    """Statistics of an online walk."""

    segments: tuple[VelocitySegment, ...]
    """steady-state velocity per command that was held long enough"""
    n_replans: int
    solve_time_median: float
    """median build + solve time of one replan [s]"""
    solve_time_max: float
    """longest build + solve time [s]"""
    min_zmp_margin: float
    """least distance of the model ZMP inside the support polygon over every tick [m]"""


@dataclass(frozen=True)
class OnlineRollout:
    """An online walk sampled at ``t[k] = k dt`` (world frame) and its statistics.

    ``zmp_ref`` is the walker's ZMP-centring target (the gait convention: support
    sole centre, linear transfers, feet midpoint standing), not the ZMP itself.
    """

    t: np.ndarray
    com: np.ndarray
    """(N, 3) [m]"""
    com_vel: np.ndarray
    """(N, 3) [m/s]"""
    com_acc: np.ndarray
    """(N, 3) [m/s^2]"""
    zmp: np.ndarray
    """cart-table ZMP (N, 2) [m]"""
    zmp_ref: np.ndarray
    """ZMP-centring target (N, 2) [m]"""
    gait: GaitSamples
    plan: FootstepPlan
    """initial stance then every landed footstep (the timing holds the walker's phases)"""
    landings: tuple[Landing, ...]
    stats: OnlineStats
    commands: np.ndarray
    """command (vx, vy, wz) of the tick ending at each sample (set at its start), (N, 3)"""


def roll_out(
    commands: CommandSchedule,
    duration: float,
    config: QpMpcConfig | None = None,
    timing: StepTiming | None = None,
    sole: SoleShape | None = None,
    limits: StepLimits | None = None,
    start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    settle_steps: int = 2,
) -> OnlineRollout:
    """Walk for ``duration`` [s] from standing, from the planned state at every replan."""
    walker = OnlineWalker(config, timing, sole, limits, start)
    duration = check_duration(duration, walker.config.dt)
    for row in commands.rows:
        try:
            walker.set_command(row.vx, row.vy, row.wz)
        except InvalidParameter as exc:
            if commands.source is not None:
                raise CommandFileError(
                    f"{commands.source}: the row of t = {row.t:g} s: {exc}"
                ) from None
            raise InvalidParameter(exc.field, f"command at t = {row.t:g} s: {exc}") from None
    walker.set_command(0.0, 0.0, 0.0)
    dt = walker.config.dt
    n = round(duration / dt) + 1
    t = np.arange(n) * dt
    com = np.empty((n, 3))
    com_vel = np.empty((n, 3))
    com_acc = np.empty((n, 3))
    zmp = np.empty((n, 2))
    zmp_ref = np.empty((n, 2))
    lf = np.empty((n, 4))
    rf = np.empty((n, 4))
    lv = np.empty((n, 4))
    rv = np.empty((n, 4))
    phase = np.empty(n, dtype="<U6")
    cmd = np.empty((n, 3))
    x = walker.state
    com[0] = (x[0, 0], x[0, 1], walker.config.com_height)
    com_vel[0] = (x[1, 0], x[1, 1], 0.0)
    com_acc[0] = (x[2, 0], x[2, 1], 0.0)
    zmp[0] = x[0] - walker.config.com_height / walker.config.gravity * x[2]
    zmp_ref[0] = walker.zmp_target()
    feet = walker.feet()
    lf[0] = (feet["left"].x, feet["left"].y, 0.0, feet["left"].yaw)
    rf[0] = (feet["right"].x, feet["right"].y, 0.0, feet["right"].yaw)
    lv[0] = rv[0] = 0.0
    phase[0] = "double"
    cmd[0] = commands.at(0.0)
    for k in range(1, n):
        walker.set_command(*commands.at(walker.t))
        tick = walker.update()
        com[k], com_vel[k], com_acc[k], zmp[k] = tick.com, tick.com_vel, tick.com_acc, tick.zmp
        lf[k], rf[k], lv[k], rv[k] = (
            tick.left_foot, tick.right_foot, tick.left_foot_vel, tick.right_foot_vel,
        )  # fmt: skip
        phase[k] = tick.phase
        zmp_ref[k] = walker.zmp_target()
        cmd[k] = walker.command
    gait = GaitSamples(t, zmp_ref, lf, rf, lv, rv, phase)
    margins = np.array(
        [
            signed_distance_inside(
                zmp[k], support_polygon(lf[k], rf[k], str(phase[k]), walker.sole)
            )
            for k in range(n)
        ]
    )
    landings = tuple(walker.landings)
    # the plan's first print is the foot that steps first (sides alternate from it)
    first_two = sorted(
        (
            Footstep(lf[0, 0], lf[0, 1], lf[0, 3], "left"),
            Footstep(rf[0, 0], rf[0, 1], rf[0, 3], "right"),
        ),
        key=lambda f: f.side != (landings[0].side if landings else "left"),
    )
    plan = FootstepPlan(
        tuple(first_two) + tuple(Footstep(ln.x, ln.y, ln.yaw, ln.side) for ln in landings),  # type: ignore[arg-type]
        walker.timing,
    )
    st = np.array(walker.solve_times)
    stats = OnlineStats(
        segments=velocity_segments(t, com_vel, lf, rf, cmd, landings, settle_steps),
        n_replans=walker.n_replans,
        solve_time_median=float(np.median(st)) if st.size else 0.0,
        solve_time_max=float(st.max()) if st.size else 0.0,
        min_zmp_margin=float(margins.min()),
    )
    return OnlineRollout(t, com, com_vel, com_acc, zmp, zmp_ref, gait, plan, landings, stats, cmd)


def velocity_segments(
    t: np.ndarray,
    com_vel: np.ndarray,
    left_foot: np.ndarray,
    right_foot: np.ndarray,
    cmd: np.ndarray,
    landings: tuple[Landing, ...],
    settle_steps: int = 2,
) -> tuple[VelocitySegment, ...]:
    """Mean velocity over whole strides (pairs of steps between landings) of each command,
    skipping ``settle_steps`` steps after the command changes.

    The heading is the mean yaw of both soles; the velocity is rotated into it per sample.
    """
    dt = float(t[1] - t[0])
    idx = [round(ln.t_land / dt) for ln in landings]
    out: list[VelocitySegment] = []
    # group landing intervals by the command held over them
    groups: list[tuple[tuple[float, float, float], list[int]]] = []
    for i in range(len(idx) - 1):
        a, b = idx[i], idx[i + 1]
        c0 = (float(cmd[a, 0]), float(cmd[a, 1]), float(cmd[a, 2]))
        if not np.all(cmd[a : b + 1] == cmd[a]):
            groups.append(((np.nan, np.nan, np.nan), []))
            continue
        if groups and groups[-1][0] == c0:
            groups[-1][1].append(i)
        else:
            groups.append((c0, [i]))
    for c, steps in groups:
        steps = steps[settle_steps:]
        if len(steps) % 2:
            steps = steps[:-1]
        if len(steps) < 2:
            continue
        a, b = idx[steps[0]], idx[steps[-1] + 1]
        yaw = 0.5 * (left_foot[a:b, 3] + right_foot[a:b, 3])
        cy, sy = np.cos(yaw), np.sin(yaw)
        v = com_vel[a:b, :2]
        vx = float(np.mean(cy * v[:, 0] + sy * v[:, 1]))
        vy = float(np.mean(-sy * v[:, 0] + cy * v[:, 1]))
        y0 = 0.5 * (left_foot[a, 3] + right_foot[a, 3])
        y1 = 0.5 * (left_foot[b, 3] + right_foot[b, 3])
        wz = float((y1 - y0) / (t[b] - t[a]))
        out.append(
            VelocitySegment(
                float(t[a]),
                float(t[b]),
                (float(c[0]), float(c[1]), float(c[2])),
                (vx, vy, wz),
                len(steps),
            )
        )
    return tuple(out)


def write_landings_csv(path: str | Path, landings: tuple[Landing, ...] | list[Landing]) -> None:
    """Write the footsteps as they landed: ``t_land,side,x,y,yaw`` [s, -, m, m, rad], world."""
    with Path(path).open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(Landing._fields)
        for ln in landings:
            w.writerow((f"{ln.t_land:.4f}", ln.side, f"{ln.x:.6f}", f"{ln.y:.6f}", f"{ln.yaw:.6f}"))
