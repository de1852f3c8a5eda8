"""Figures drawn from a run's files (matplotlib, Agg): plan.png, walk.png, stand.png.

Every figure is drawn from the CSVs and summary.json of a run folder, so
``zmpwalk plot DIR`` redraws exactly what the run drew. One layout: a top view
with the footprints, x and y against time, and the signed ZMP margin to the
support polygon against time (> 0 inside).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon

from zmpwalk.footsteps.footstep import SoleShape
from zmpwalk.reference.support_polygon import (
    signed_distance_inside,
    sole_corners_in_world,
    support_polygon,
)
from zmpwalk.results.files import read_columns
from zmpwalk.results.sim_files import fall_state
from zmpwalk.simulation.log import DIRECTIONS

Table = dict[str, np.ndarray]


def read_table(path: Path) -> Table:
    """A result CSV as columns by name (numbers as float arrays, text as str arrays)."""
    table: Table = read_columns(path)
    with open(path, encoding="utf-8", newline="") as fh:
        rows = list(csv.reader(fh))
    for j, name in enumerate(rows[0]):
        if name not in table:
            table[name] = np.array([r[j] for r in rows[1:]])
    return table


class _Figure:
    """Top view (world x-y) over x(t), y(t) and the ZMP margin m(t)."""

    def __init__(self, footsteps: list[dict[str, Any]], sole: SoleShape, title: str) -> None:
        self.fig = plt.figure(figsize=(12, 10), constrained_layout=True)
        grid = self.fig.add_gridspec(3, 2, height_ratios=[1.2, 1, 0.7])
        self.top = self.fig.add_subplot(grid[0, :])
        self.panels = [self.fig.add_subplot(grid[1, j]) for j in range(2)]
        self.margin = self.fig.add_subplot(grid[2, :], sharex=self.panels[0])
        for step in footsteps:
            corners = sole_corners_in_world(np.array([step["x"], step["y"], step["yaw"]]), sole)
            colour = "tab:blue" if step["side"] == "left" else "tab:red"
            self.top.add_patch(Polygon(corners, closed=True, alpha=0.12, color=colour))
            self.top.add_patch(Polygon(corners, closed=True, fill=False, lw=0.8, color=colour))
        self.top.set_aspect("equal", adjustable="datalim")
        self.top.set_xlabel("x [m] (world)")
        self.top.set_ylabel("y [m] (world)")
        self.top.set_title(f"{title} (footprints: blue left, red right)")
        for j, axis in enumerate("xy"):
            self.panels[j].set_xlabel("t [s]")
            self.panels[j].set_ylabel(f"{axis} [m] (world)")
        self.margin.set_xlabel("t [s]")
        self.margin.set_ylabel("ZMP margin [mm]\n(> 0 inside the support polygon)")
        self.margin.axhline(0.0, color="red", lw=0.8)

    def landed(self, landings: Table, sole: SoleShape) -> None:
        """Footprints as MuJoCo's soles stood where the live walker set them down
        (landings.csv's columns): dashed, recovery steps in purple."""
        poses = np.column_stack([landings[a] for a in ("x_sim", "y_sim", "yaw_sim")])
        for pose, recovery in zip(poses, landings["recovery"], strict=True):
            if not np.all(np.isfinite(pose)):
                continue
            self.top.add_patch(
                Polygon(sole_corners_in_world(pose, sole), closed=True, fill=False, lw=1.0,
                        ls="--", color="purple" if recovery == 1 else "0.4")
            )  # fmt: skip

    def curve(self, t: np.ndarray, x: np.ndarray, y: np.ndarray, label: str, **style: Any) -> None:
        """A planar trajectory in the top view and against time."""
        self.top.plot(x, y, label=label, **style)
        for panel, values in zip(self.panels, (x, y), strict=True):
            panel.plot(t, values, label=label, **style)

    def save(self, path: Path) -> None:
        self.top.legend(loc="upper left", fontsize=8)
        self.panels[0].legend(fontsize=8)
        self.margin.legend(fontsize=8)
        for ax in (self.top, *self.panels, self.margin):
            ax.grid(alpha=0.3)
        tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
        self.fig.savefig(tmp, dpi=100)
        plt.close(self.fig)
        tmp.replace(path)


def model_zmp_margin(traj: Table, sole: SoleShape) -> np.ndarray:
    """Signed distance [m] of the pattern's ZMP inside its planned support polygon, per sample."""
    left = np.column_stack([traj["left_x"], traj["left_y"], traj["left_yaw"]])
    right = np.column_stack([traj["right_x"], traj["right_y"], traj["right_yaw"]])
    zmp = np.column_stack([traj["zmp_x"], traj["zmp_y"]])
    return np.array(
        [
            signed_distance_inside(zmp[k], support_polygon(left[k], right[k], str(ph), sole))
            for k, ph in enumerate(traj["phase"])
        ]
    )


def _inputs(summary: dict[str, Any]) -> tuple[list[dict[str, Any]], SoleShape]:
    inputs = summary["inputs"] if "inputs" in summary else summary["pattern"]["inputs"]
    return inputs["plan"]["footsteps"], SoleShape(**inputs["sole"])


def plot_plan(run_dir: Path, path: Path) -> Path:
    """plan.png: footprints, ZMP reference and planned ZMP, CoM, ZMP margin."""
    summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    traj = read_table(run_dir / "trajectory.csv")
    footsteps, sole = _inputs(summary)
    ctrl = summary["inputs"]["controller"]["name"]
    f = _Figure(footsteps, sole, f"{summary['n_steps']} steps, {ctrl} controller")
    t = traj["t"]
    f.curve(t, traj["zmp_ref_x"], traj["zmp_ref_y"], "ZMP reference", color="k", ls="--", lw=1.2)
    f.curve(t, traj["zmp_x"], traj["zmp_y"], "ZMP (planned)", color="tab:green", lw=1.2)
    f.curve(t, traj["com_x"], traj["com_y"], "CoM", color="tab:orange", lw=2)
    if "multibody_zmp_uncorrected_x" in traj:
        x, y = traj["multibody_zmp_uncorrected_x"], traj["multibody_zmp_uncorrected_y"]
        f.curve(t, x, y, "multibody ZMP, uncorrected", lw=1, alpha=0.8)
    f.margin.plot(t, 1e3 * model_zmp_margin(traj, sole), color="tab:green", label="planned ZMP")
    f.save(path)
    return path


def _landings(path: Path) -> Table | None:
    """landings.csv as columns (:func:`read_table`; None when the file is missing or
    holds only its header)."""
    if not path.is_file():
        return None
    with open(path, encoding="utf-8") as fh:
        if len(fh.readlines()) < 2:
            return None
    return read_table(path)


def plot_simulation(run_dir: Path, path: Path) -> Path:
    """walk.png / stand.png: reference vs measured ZMP, CoM, pushes, fall, ZMP margin."""
    summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    sim = read_table(run_dir / "sim.csv")
    footsteps, sole = _inputs(summary)
    s = summary["simulation"]
    state = fall_state(s)
    stab = "stabilizer on" if summary["stabilizer"]["enabled"] else "no stabilizer"
    f = _Figure(footsteps, sole, f"{summary['command']}: {stab}, {state}")
    t = sim["t"]
    f.curve(t, sim["zmp_ref_x"], sim["zmp_ref_y"], "ZMP reference", color="k", ls="--", lw=1.2)
    f.curve(t, sim["zmp_x"], sim["zmp_y"], "ZMP measured (ankle F/T)", color="tab:green", lw=0.8)
    f.curve(
        t, sim["com_ref_x"], sim["com_ref_y"], "CoM reference", color="tab:orange", lw=1, ls=":"
    )
    f.curve(t, sim["com_x"], sim["com_y"], "CoM (MuJoCo)", color="tab:orange", lw=2)
    f.margin.plot(t, 1e3 * sim["zmp_margin"], color="tab:green", lw=0.8, label="measured ZMP")
    landings = _landings(run_dir / "landings.csv")
    if landings is not None:
        f.landed(landings, sole)
        kinds = set(landings["recovery"].tolist())
        drawn = [t for k, t in ((0, "grey steps"), (1, "purple recovery steps")) if k in kinds]
        f.top.set_title(f.top.get_title() + f"\nlanded (MuJoCo, dashed): {', '.join(drawn)}")
    for p in summary.get("pushes") or []:
        k = int(np.searchsorted(t, p["time"]))
        if k < len(t):
            d = DIRECTIONS[p["direction"]]
            c = (sim["com_x"][k], sim["com_y"][k])
            f.top.annotate("", xy=c, xytext=(c[0] - 0.15 * d[0], c[1] - 0.15 * d[1]),
                           arrowprops={"arrowstyle": "->", "color": "purple", "lw": 2})  # fmt: skip
        for ax in (*f.panels, f.margin):
            ax.axvspan(p["time"], p["time"] + p["duration"], color="purple", alpha=0.2)
    if s["fell"] and s["fall_time"] is not None:
        for ax in (*f.panels, f.margin):
            ax.axvline(s["fall_time"], color="red", lw=1.5, label="fall")
    f.save(path)
    return path


def figure_name(summary: dict[str, Any]) -> str:
    """plan.png, walk.png or stand.png, after the command that made the run."""
    command = summary.get("command") or ("walk" if "simulation" in summary else "plan")
    return {"plan": "plan.png", "stand": "stand.png"}.get(command, "walk.png")


def plot_run(run_dir: Path, out_dir: Path | None = None) -> Path:
    """Draw the figure of the run in ``run_dir`` into ``out_dir`` (default: the same folder)."""
    summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    path = (out_dir or run_dir) / figure_name(summary)
    if "simulation" in summary:
        return plot_simulation(run_dir, path)
    return plot_plan(run_dir, path)
