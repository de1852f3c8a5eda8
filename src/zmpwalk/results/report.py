"""report.html: one self-contained page of a run (no network needed to open it).

The page holds the summary table, interactive time plots (zoom, pan, hover,
click to seek) of the ZMP and the CoM per axis, the signed ZMP margin to the
support polygon and the feet's normal forces, a 3D replay of the robot with a
timeline, the run's video when there is one, and the matplotlib figures as a
static fallback. Its scripts are written for this page (``assets/report.js``, a
canvas plotter and a canvas 3D renderer, about 30 kB) and inlined with the data,
so the file opens from disk in any browser.

Data travel as base64 float32 arrays. The 3D replay shows the robot's link
shapes (:mod:`zmpwalk.viewer.geometry`) at poses computed here by pinocchio's
forward kinematics from sim_joints.csv (the simulated robot; joints.csv, the plan's,
without a simulation), subsampled to ``fps`` frames per second.
"""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from zmpwalk.constants import GRAVITY, SIDES
from zmpwalk.reference.support_polygon import signed_distance_inside

ASSETS = Path(__file__).parent / "assets"


def _b64(values: Any) -> str:
    return base64.b64encode(np.asarray(values, dtype="<f4").tobytes()).decode("ascii")


def _data_uri(path: Path, mime: str) -> str:
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _fmt(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}" if math.isfinite(value) else "-"
    if value is None:
        return "-"
    return str(value)


def _summary_rows(summary: dict[str, Any]) -> list[tuple[str, str]]:
    rows: list[tuple[str, str]] = [("command", _fmt(summary.get("command", "plan")))]
    robot = summary.get("robot") or {}
    if robot:
        rows.append(("robot", f"{robot.get('name', '-')} ({_fmt(robot.get('mass'))} kg)"))
    sim = summary.get("simulation")
    pattern = summary.get("pattern") or summary
    if "n_steps" in pattern:
        rows.append(("steps", _fmt(pattern.get("n_steps"))))
    if "duration" in pattern:
        rows.append(("planned duration [s]", _fmt(pattern.get("duration"))))
    track = pattern.get("zmp_tracking_error") or {}
    if track and not summary.get("online"):  # (an online walk's pattern is its own reference)
        rows.append(
            (
                "planned ZMP tracking error max / rms [mm]",
                f"{track['max'] * 1e3:.2f} / {track['rms'] * 1e3:.2f}",
            )
        )
    if sim:
        rows.append(("fell", _fmt(sim.get("fell"))))
        if sim.get("fell"):
            rows.append(("fall time [s]", _fmt(sim.get("fall_time"))))
        if sim.get("falling_at_end"):
            rows.append(
                ("falling at the run's end, base tilt [deg]", _fmt(math.degrees(sim["final_tilt"])))
            )
        if sim.get("distance_walked") is not None:
            rows.append(
                (
                    "distance walked / planned [m]",
                    f"{sim['distance_walked']:.3f} / {sim['planned_distance']:.3f}",
                )
            )
        z = sim.get("zmp_error") or {}
        if z:
            rows.append(
                (
                    "ZMP error rms / below 3 Hz / max [mm]",
                    f"{z['rms'] * 1e3:.1f} / {z['rms_below_3hz'] * 1e3:.1f} / {z['max'] * 1e3:.1f}",
                )
            )
        share = sim.get("zmp_inside_support_share")
        if share is not None:
            rows.append(("ZMP inside the support polygon", f"{share * 100:.1f} %"))
        if sim.get("max_foot_tilt") is not None:
            rows.append(("max foot tilt [deg]", f"{math.degrees(sim['max_foot_tilt']):.2f}"))
        if sim.get("real_time_factor") is not None:
            rows.append(("real-time factor", f"{sim['real_time_factor']:.2f}"))
        for p in sim.get("pushes") or []:
            settle = p.get("settle_time")
            rows.append(
                (
                    f"push at {p['time']:g} s",
                    f"{p['impulse']:g} N s along {p['direction']}: peak ZMP excursion "
                    f"{p['peak_zmp_excursion'] * 1e3:.0f} mm, "
                    + (f"settled in {settle:.2f} s" if settle is not None else "did not settle"),
                )
            )
    ik = summary.get("ik") or {}
    if ik:
        rows.append(
            (
                "IK max CoM / sole error [mm]",
                f"{ik.get('max_com_error', 0) * 1e3:.3g} / {ik.get('max_sole_position_error', 0) * 1e3:.3g}",
            )
        )
    return rows


def _planned_margin(run: Any) -> np.ndarray:
    """Signed distance of the planned ZMP inside the planned support polygon [m] per sample."""
    tr = run.traj
    out = np.full(tr["t"].size, np.nan)
    from zmpwalk.reference.support_polygon import support_polygon

    for k in range(tr["t"].size):
        phase = run.phase[k] if run.phase else "double"
        feet = {s: np.array([tr[f"{s}_x"][k], tr[f"{s}_y"][k], tr[f"{s}_yaw"][k]]) for s in SIDES}
        poly = support_polygon(feet["left"], feet["right"], phase, run.sole)
        out[k] = signed_distance_inside(np.array([tr["zmp_x"][k], tr["zmp_y"][k]]), poly)
    return out


def _plots(run: Any) -> tuple[dict[str, str], list[dict[str, Any]]]:
    """Series (base64 float32) and figure specs of the time plots."""
    series: dict[str, str] = {}
    figs: list[dict[str, Any]] = []
    tr = run.traj
    series["t_plan"] = _b64(tr["t"])
    pushes = [[p.time, p.time + p.duration] for p in run.pushes]
    if run.sim is not None:
        sm = run.sim
        series["t_sim"] = _b64(sm["t"])
        for axis in ("x", "y"):
            for key in (f"zmp_ref_{axis}", f"zmp_{axis}", f"com_{axis}", f"com_ref_{axis}"):
                series[key] = _b64(sm[key])
            figs.append(
                {
                    "id": f"fig_{axis}",
                    "title": f"ZMP and CoM along {axis}",
                    "unit": "m",
                    "lines": [
                        {
                            "t": "t_sim",
                            "y": f"zmp_ref_{axis}",
                            "label": "ZMP reference",
                            "color": "#2ca02c",
                        },
                        {
                            "t": "t_sim",
                            "y": f"zmp_{axis}",
                            "label": "ZMP measured",
                            "color": "#d62728",
                            "width": 1,
                        },
                        {
                            "t": "t_sim",
                            "y": f"com_ref_{axis}",
                            "label": "CoM planned",
                            "color": "#7f7f7f",
                            "dash": True,
                        },
                        {
                            "t": "t_sim",
                            "y": f"com_{axis}",
                            "label": "CoM measured",
                            "color": "#1f77b4",
                        },
                    ],
                }
            )
        series["margin"] = _b64(sm["zmp_margin"] * 1e3)
        figs.append(
            {
                "id": "fig_margin",
                "title": "Signed ZMP margin to the support polygon (> 0 inside)",
                "unit": "mm",
                "zero": True,
                "lines": [{"t": "t_sim", "y": "margin", "label": "margin", "color": "#9467bd"}],
            }
        )
        series["fz_left"], series["fz_right"] = _b64(sm["fz_left"]), _b64(sm["fz_right"])
        figs.append(
            {
                "id": "fig_forces",
                "title": "Normal force on each foot",
                "unit": "N",
                "lines": [
                    {"t": "t_sim", "y": "fz_left", "label": "left", "color": "#1f77b4"},
                    {"t": "t_sim", "y": "fz_right", "label": "right", "color": "#d62728"},
                ],
            }
        )
    else:
        for axis in ("x", "y"):
            for key in (f"zmp_ref_{axis}", f"zmp_{axis}", f"com_{axis}"):
                series[key] = _b64(tr[key])
            figs.append(
                {
                    "id": f"fig_{axis}",
                    "title": f"ZMP and CoM along {axis} (plan)",
                    "unit": "m",
                    "lines": [
                        {
                            "t": "t_plan",
                            "y": f"zmp_ref_{axis}",
                            "label": "ZMP reference",
                            "color": "#2ca02c",
                        },
                        {
                            "t": "t_plan",
                            "y": f"zmp_{axis}",
                            "label": "ZMP of the pattern",
                            "color": "#d62728",
                        },
                        {"t": "t_plan", "y": f"com_{axis}", "label": "CoM", "color": "#1f77b4"},
                    ],
                }
            )
        series["margin"] = _b64(_planned_margin(run) * 1e3)
        figs.append(
            {
                "id": "fig_margin",
                "title": "Signed margin of the pattern's ZMP to the support polygon",
                "unit": "mm",
                "zero": True,
                "lines": [{"t": "t_plan", "y": "margin", "label": "margin", "color": "#9467bd"}],
            }
        )
    for f in figs:
        f["bands"] = pushes
    return series, figs


def _scene(run: Any, fps: float) -> dict[str, Any]:
    """Per-frame data of the 3D replay, subsampled to about ``fps`` frames per second."""
    from zmpwalk.viewer.geometry import ShapePoser, robot_shapes

    step = max(1, round(1.0 / (fps * run.dt))) if run.dt > 0 else 1
    times = run.traj["t"][::step]
    times = times[times <= run.duration + 1e-9]
    frames = [run.frame_at(float(t)) for t in times]
    scene: dict[str, Any] = {
        "times": _b64(times),
        "footsteps": [
            {
                "side": s.side,
                "corners": np.round(run.sole_corners(np.array([s.x, s.y, s.yaw])), 4).tolist(),
            }
            for s in run.footsteps
        ],
        "sole": [run.sole.length, run.sole.width],
        "com": _b64([f.com for f in frames]),
        "zmp_ref": _b64([f.zmp_ref for f in frames]),
        "zmp": _b64([f.zmp if f.zmp is not None else (np.nan, np.nan) for f in frames]),
        "feet": _b64([[f.feet[s] for s in SIDES] for f in frames]),
        "forces": _b64([[f.forces.get(s, np.nan) for s in SIDES] for f in frames]),
        "support": [
            np.round(f.support, 4).tolist() if f.support is not None else [] for f in frames
        ],
        "pushes": [
            {"t0": p.time, "t1": p.time + p.duration, "dir": p.unit.tolist(), "impulse": p.impulse}
            for p in run.pushes
        ],
        "weight": GRAVITY * float(run.robot.mass) if run.robot is not None else 450.0,
        "shapes": [],
    }
    if run.robot is not None and run.q is not None:
        shapes = robot_shapes(run.robot.model, str(run.robot.description.urdf))
        poser = ShapePoser(run.robot.model, shapes)
        poses = np.empty((len(frames), len(shapes), 12))
        for i, f in enumerate(frames):
            T = poser.poses(f.q)
            poses[i, :, :9] = T[:, :3, :3].reshape(len(shapes), 9)
            poses[i, :, 9:] = T[:, :3, 3]
        scene["shapes"] = [
            {
                "kind": s.kind,
                "size": [round(float(v), 5) for v in s.size],
                "rgba": [round(float(c), 3) for c in s.rgba],
            }
            for s in shapes
        ]
        scene["poses"] = _b64(poses)
    return scene


def _media(run_dir: Path) -> dict[str, str]:
    media = {}
    if (run_dir / "walk.mp4").is_file():
        media["mp4"] = _data_uri(run_dir / "walk.mp4", "video/mp4")
    if (run_dir / "walk.gif").is_file():
        media["gif"] = _data_uri(run_dir / "walk.gif", "image/gif")
    for name in ("walk.png", "stand.png", "plan.png"):
        if (run_dir / name).is_file():
            media[name] = _data_uri(run_dir / name, "image/png")
    return media


def report_html(run_dir: str | Path, fps: float = 25.0, name: str | None = None) -> str:
    """The text of report.html for the run in ``run_dir`` (``name``: its title, the folder's)."""
    from zmpwalk.viewer.recording import RecordedRun

    run_dir = Path(run_dir)
    run = RecordedRun(run_dir)
    series, figs = _plots(run)
    media = _media(run_dir)
    title_text = f"zmpwalk {run.summary.get('command', 'plan')}: {name or run_dir.name}"
    data = {
        "title": title_text,
        "series": series,
        "figures": figs,
        "scene": _scene(run, fps),
        "duration": run.duration,
        "t0": run.t0,
    }
    rows = "\n".join(
        f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>"
        for k, v in _summary_rows(run.summary)
    )
    video = ""
    if "mp4" in media:
        video += f'<video controls muted loop src="{media["mp4"]}"></video>'
    elif "gif" in media:
        video += f'<img alt="walk.gif: MuJoCo rendering of the run" src="{media["gif"]}">'
    statics = "".join(
        f'<figure><img alt="{name}" src="{media[name]}"><figcaption>{name}</figcaption></figure>'
        for name in ("walk.png", "stand.png", "plan.png")
        if name in media
    )
    plots = "".join(f'<div class="plot" id="{f["id"]}"></div>' for f in figs)
    payload = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    title = html.escape(title_text)
    css = (ASSETS / "report.css").read_text(encoding="utf-8")
    js = (ASSETS / "report.js").read_text(encoding="utf-8")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>{css}</style></head>
<body>
<h1>{title}</h1>
<section id="summary"><h2>Summary</h2><table>{rows}</table></section>
<section id="replay"><h2>3D replay</h2>
<div class="replay"><canvas id="scene" width="960" height="540"></canvas>
<div class="legend">
<span class="key" style="background:#1f77b4"></span>left foot
<span class="key" style="background:#d62728"></span>right foot
<span class="key" style="background:rgba(44,160,44,.45)"></span>support polygon
<span class="dot" style="background:#2ca02c"></span>ZMP reference
<span class="dot" style="background:#d62728"></span>ZMP measured
<span class="dot" style="background:#ff7f0e"></span>CoM (and its ground projection)
<span class="key" style="background:#555"></span>normal force (arrow, 0.5 m = body weight)
<span class="key" style="background:#e377c2"></span>push
</div>
<div class="timeline"><button id="play">Play</button>
<input id="time" type="range" min="0" max="1000" step="1" value="0">
<span id="tlabel">0.000 s</span>
<label>speed <select id="speed"><option>0.1</option><option>0.25</option><option>0.5</option>
<option selected>1</option><option>2</option></select></label>
<label><input id="follow" type="checkbox" checked> follow</label></div>
<p class="hint">Drag to orbit, wheel to zoom. Plots: drag to zoom in time, wheel to zoom,
double-click to reset, click to seek.</p></div></section>
<section id="plots"><h2>Time plots</h2>{plots}</section>
{f'<section id="video"><h2>Video</h2>{video}</section>' if video else ""}
{f'<section id="static"><h2>Static figures</h2>{statics}</section>' if statics else ""}
<script id="data" type="application/json">{payload}</script>
<script>{js}</script>
</body></html>
"""


def write_report(run_dir: str | Path, fps: float = 25.0, name: str | None = None) -> Path:
    """Write ``run_dir/report.html`` (see the module's docstring) and return its path."""
    from zmpwalk.results.files import atomic_write

    out = Path(run_dir) / "report.html"
    text = report_html(run_dir, fps=fps, name=name)
    atomic_write(out, lambda fh: fh.write(text))
    return out
