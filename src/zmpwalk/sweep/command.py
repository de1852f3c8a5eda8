"""``zmpwalk sweep SPEC.yaml --out DIR [--workers N] [--address ADDR]``: the command is a thin call
of :func:`zmpwalk.sweep.run_sweep`; the command line registers :data:`sweep` with its others."""

from __future__ import annotations

from pathlib import Path

import click
from rich.markup import escape

from zmpwalk.cli.options import GroupedCommand, option


@click.command(cls=GroupedCommand)
@click.argument("spec", type=click.Path(path_type=Path))
@option(
    "--out", "out_dir", group="output", type=str, default="out/sweep", show_default=True,
    sets=("out",), help="output folder: results.csv, summary.json, figures; rerun to resume",
)  # fmt: skip
@option(
    "--workers", group="simulation", type=int, default=None, sets=("workers",),
    help="parallel runs (default: this machine's cores; 1: in this process, without Ray)",
)  # fmt: skip
@option(
    "--address", group="simulation", type=str, default=None, sets=("address",),
    help="join this Ray cluster (e.g. 10.0.0.1:6379, or 'auto') instead of starting a local Ray",
)  # fmt: skip
@option("--no-figures", group="output", is_flag=True, help="write no PNG figures")
def sweep(
    spec: Path, out_dir: str, workers: int | None, address: str | None, no_figures: bool
) -> None:
    """Run a campaign of walks or stands from SPEC (YAML): results.csv, summary.json, figures."""
    from zmpwalk.cli.console import out_console
    from zmpwalk.results.output import check_out_dir
    from zmpwalk.sweep.runner import run_sweep

    check_out_dir(out_dir)
    try:
        result = run_sweep(spec, out_dir, workers=workers, address=address, figures=not no_figures)
    except KeyboardInterrupt:
        raise SystemExit(130) from None
    s = result.summary
    rate = s["fall_rate"]
    lo, hi = s["fall_rate_ci95"]
    fell = (
        "n/a" if rate is None else f"{100 * rate:.1f} % (95 %: {100 * lo:.1f} to {100 * hi:.1f} %)"
    )
    zmp = s["of_runs_that_did_not_fall"]["zmp_rms"]["median"]
    zmp_text = "n/a" if zmp is None else f"{1e3 * zmp:.1f} mm"
    out_console.print(
        f"sweep: {len(result.rows)} of {result.total} runs ({result.ran} now, {result.engine}, "
        f"{result.workers} worker{'' if result.workers == 1 else 's'}, {result.elapsed:.1f} s); falls {s['falls']}: {fell}; "
        f"median ZMP error RMS {zmp_text}"
        + (f"; {s['errors']} runs failed (see the error column)" if s["errors"] else "")
    )
    for name in ("sweep.json", "results.csv", "summary.json", *s.get("figures", [])):
        out_console.print(f"  wrote {escape(str(Path(out_dir) / name))}")
