"""summary.json and the figures of a sweep: fall rate and ZMP error against each varied parameter."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from zmpwalk.sweep.parameters import parameters
from zmpwalk.sweep.spec import SweepSpec

Z95 = 1.959963984540054
"""the standard normal's 97.5 % quantile"""


def wilson(falls: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a proportion ``falls / n`` (95 % by default)."""
    if n == 0:
        return (0.0, 1.0)
    p = falls / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if falls == 0 else max(0.0, centre - half)
    hi = 1.0 if falls == n else min(1.0, centre + half)
    return (lo, hi)


def _stats(values: list[float]) -> dict[str, float | None]:
    x = np.array([v for v in values if v is not None], dtype=float)
    if x.size == 0:
        return {"median": None, "p90": None, "max": None}
    return {
        "median": float(np.median(x)),
        "p90": float(np.quantile(x, 0.9)),
        "max": float(x.max()),
    }


def _group(rows: list[dict[str, Any]]) -> dict[str, Any]:
    n = len(rows)
    falls = sum(bool(r["fell"]) for r in rows)
    lo, hi = wilson(falls, n)
    standing = [r["zmp_rms"] for r in rows if not r["fell"]]
    return {
        "runs": n,
        "falls": falls,
        "fall_rate": falls / n if n else None,
        "fall_rate_ci95": [lo, hi],
        "zmp_rms_median": _stats(standing)["median"],
    }


def bins(spec: SweepSpec, name: str, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Runs grouped by the value of ``name``: each value of a grid or a choice; else intervals."""
    dist = spec.vary[name]
    if dist.kind in ("values", "choice"):
        return [
            {"value": v, **_group([r for r in rows if r[name] == v])}
            for v in dict.fromkeys(dist.args)
        ]
    x = np.array([r[name] for r in rows], dtype=float)
    n_bins = int(min(10, max(3, round(math.sqrt(max(len(rows), 1)) / 2))))
    if dist.kind == "uniform":
        edges = np.linspace(dist.args[0], dist.args[1], n_bins + 1)
    else:  # normal: bins of equal counts
        edges = np.quantile(x, np.linspace(0, 1, n_bins + 1)) if x.size else np.zeros(n_bins + 1)
    out = []
    for i in range(n_bins):
        lo, hi = float(edges[i]), float(edges[i + 1])
        inside = (x >= lo) & ((x < hi) if i < n_bins - 1 else (x <= hi))
        out.append(
            {"lo": lo, "hi": hi, **_group([r for r, k in zip(rows, inside, strict=True) if k])}
        )
    return out


def sweep_summary(spec: SweepSpec, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The figures of a sweep's rows (runs with an error are counted apart)."""
    ok = [r for r in rows if r["error"] is None]
    table = parameters(spec.run)
    overall = _group(ok)
    standing = [r for r in ok if not r["fell"]]
    return {
        "run": spec.run,
        "digest": spec.digest,
        "runs": spec.size,
        "finished": len(rows),
        "errors": len(rows) - len(ok),
        "falls": overall["falls"],
        "fall_rate": overall["fall_rate"],
        "fall_rate_ci95": overall["fall_rate_ci95"],
        "of_runs_that_did_not_fall": {
            "zmp_rms": _stats([r["zmp_rms"] for r in standing]),
            "zmp_max": _stats([r["zmp_max"] for r in standing]),
            "inside_share": _stats([r["inside_share"] for r in standing]),
            "distance_ratio": _stats([r["distance_ratio"] for r in standing]),
            "units": {"zmp_rms": "m", "zmp_max": "m", "inside_share": "1", "distance_ratio": "1"},
        },
        "fall_time": _stats([r["fall_time"] for r in ok if r["fell"]]),
        "wall_time": {
            "total": float(sum(r["wall_time"] for r in rows)),
            "mean": float(np.mean([r["wall_time"] for r in rows])) if rows else None,
            "unit": "s",
            "of": "each run's own time in its worker (plan, simulation, summary)",
        },
        "parameters": {
            name: {
                "distribution": dist.to_data(),
                "unit": table[name].meta.unit,
                "bins": bins(spec, name, ok),
            }
            for name, dist in spec.vary.items()
        },
        "falling_at_end": sum(bool(r.get("falling_at_end")) for r in ok),
    }


def plot_sweep(spec: SweepSpec, rows: list[dict[str, Any]], out_dir: Path) -> list[Path]:
    """One PNG per varied parameter: fall rate (95 % interval), and the ZMP RMS error of
    each run that did not fall with the median per group."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r["error"] is None]
    table = parameters(spec.run)
    written = []
    for name, dist in spec.vary.items():
        unit = table[name].meta.unit
        label = f"{name} [{unit}]" if unit else name
        groups = bins(spec, name, ok)
        fig, (ax_fall, ax_zmp) = plt.subplots(2, 1, figsize=(6.4, 6.0), sharex=True)
        pos: dict[Any, int] = {}
        categorical = dist.kind in ("values", "choice") and table[name].kind in (str, bool)
        if categorical:
            pos = {g["value"]: i for i, g in enumerate(groups)}
            xs = np.arange(len(groups), dtype=float)
            ax_zmp.set_xticks(xs, [str(g["value"]) for g in groups])
        elif "value" in groups[0]:
            xs = np.array([float(g["value"]) for g in groups])
        else:
            xs = np.array([0.5 * (g["lo"] + g["hi"]) for g in groups])
        rate = np.array(
            [np.nan if g["fall_rate"] is None else 100 * g["fall_rate"] for g in groups]
        )
        ci = np.array(
            [[100 * g["fall_rate_ci95"][0], 100 * g["fall_rate_ci95"][1]] for g in groups]
        )
        err = np.clip(np.nan_to_num(np.vstack([rate - ci[:, 0], ci[:, 1] - rate])), 0.0, None)
        ax_fall.errorbar(xs, rate, yerr=err, fmt="o-", color="tab:red", capsize=3)
        ax_fall.set_ylabel("fall rate [%] (95 % interval)")
        ax_fall.set_ylim(-3, 103)
        ax_fall.grid(alpha=0.3)

        xof = {id(r): pos[r[name]] if categorical else float(r[name]) for r in ok}

        # a falling robot's ZMP "error" says nothing of tracking: runs that did not fall only
        pts = [
            (xof[id(r)], 1e3 * r["zmp_rms"])
            for r in ok
            if not r["fell"] and r["zmp_rms"] is not None
        ]
        if pts:
            px, py = zip(*pts, strict=True)
            ax_zmp.scatter(px, py, s=14, alpha=0.6, color="tab:blue", label="a run (did not fall)")
        med = np.array(
            [np.nan if g["zmp_rms_median"] is None else 1e3 * g["zmp_rms_median"] for g in groups]
        )
        ax_zmp.plot(xs, med, "-", color="black", lw=1.5, label="median")
        ax_zmp.set_ylabel("ZMP error RMS [mm]\n(runs that did not fall)")
        ax_zmp.set_xlabel(label)
        ax_zmp.grid(alpha=0.3)
        ax_zmp.legend(fontsize=8)
        fig.suptitle(f"{spec.run}: {len(ok)} runs against {name}")
        fig.tight_layout()
        path = out_dir / f"sweep_{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
