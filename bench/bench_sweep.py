"""Sweep throughput: 2 Ray workers against 1 (serial, in-process), and Ray's overhead per run.

    .venv/bin/python bench/bench_sweep.py [--runs 24] [--steps 2] [--workers 2]

One invocation measures, on the same machine one after the other:

1. serial: ``workers=1`` (no Ray), after one warm-up run in this process;
2. Ray: a local Ray with ``--workers`` CPUs, started here first (its start-up is
   reported apart), with one warm-up run per worker (each worker process imports
   zmpwalk and builds the robot's models once, on its first task).

3. control: two plain serial processes at once (no Ray), half the runs each: how
   much a run slows down when both cores are busy, Ray or not.

Throughput is runs per second over the measured runs. Ray's overhead per run is
what each run costs a worker beyond its own time (``wall_time`` in results.csv):
``elapsed * workers / runs - mean(wall_time)``, so it includes the scheduling, the
transport of the spec and the row, the CSV write and the idle tail; it is also
given for an empty Ray task (the scheduling alone).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")


def spec(runs: int, steps: int, seed: int) -> dict:
    return {
        "run": "walk",
        "options": {"steps": steps},
        "runs": runs,
        "seed": seed,
        "vary": {"friction": {"uniform": [0.6, 1.0]}, "mass_scale": {"uniform": [0.95, 1.05]}},
    }


def two_processes(tmp: Path, runs: int, steps: int) -> dict:
    """Two serial sweeps in two processes at once (no Ray): elapsed and a run's own time."""
    import subprocess
    import sys

    code = (
        "import json, sys; from zmpwalk.sweep import parse_spec, run_sweep; "
        "spec = parse_spec(json.loads(sys.argv[1])); "
        "run_sweep(parse_spec({**json.loads(sys.argv[1]), 'runs': 1, 'seed': 97}), "
        "sys.argv[2] + '_warm', workers=1, progress=False, figures=False); "
        "r = run_sweep(spec, sys.argv[2], workers=1, progress=False, figures=False); "
        "print(json.dumps([r.elapsed, sum(x['wall_time'] for x in r.rows) / len(r.rows)]))"
    )
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-c",
                code,
                json.dumps(spec(runs // 2, steps, 50 + i)),
                str(tmp / f"control{i}"),
            ],
            stdout=subprocess.PIPE,
            text=True,
        )
        for i in range(2)
    ]
    out = [json.loads(p.communicate()[0].strip().splitlines()[-1]) for p in procs]
    return {
        "elapsed_s": max(o[0] for o in out),
        "runs_per_s": runs / max(o[0] for o in out),
        "run_wall_s": statistics.mean(o[1] for o in out),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=24)
    ap.add_argument("--steps", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()

    import ray

    from zmpwalk.sweep import parse_spec, run_sweep

    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    measured = parse_spec(spec(args.runs, args.steps, 1))
    kw = {"progress": False, "figures": False}

    run_sweep(parse_spec(spec(1, args.steps, 99)), tmp / "warm_serial", workers=1, **kw)
    serial = run_sweep(measured, tmp / "serial", workers=1, **kw)

    t0 = time.perf_counter()
    ray.init(
        num_cpus=args.workers, include_dashboard=False, logging_level="ERROR", log_to_driver=False
    )
    ray_start = time.perf_counter() - t0
    warm = parse_spec(spec(args.workers, args.steps, 98))
    t0 = time.perf_counter()
    run_sweep(warm, tmp / "warm_ray", workers=args.workers, **kw)
    first_tasks = time.perf_counter() - t0
    parallel = run_sweep(measured, tmp / "ray", workers=args.workers, **kw)

    @ray.remote(num_cpus=1)
    def empty(x: int) -> int:
        return x

    ray.get([empty.remote(i) for i in range(20)])
    t0 = time.perf_counter()
    n_empty = 200
    ray.get([empty.remote(i) for i in range(n_empty)])
    empty_task = (time.perf_counter() - t0) * args.workers / n_empty
    ray.shutdown()

    control = two_processes(tmp, args.runs, args.steps)

    def wall(rows: list[dict]) -> float:
        return statistics.mean(r["wall_time"] for r in rows)

    same = [{k: v for k, v in r.items() if k != "wall_time"} for r in serial.rows] == [
        {k: v for k, v in r.items() if k != "wall_time"} for r in parallel.rows
    ]
    t1 = args.runs / serial.elapsed
    t2 = args.runs / parallel.elapsed
    run_serial = wall(serial.rows)
    run_ray = wall(parallel.rows)
    overhead = parallel.elapsed * args.workers / args.runs - run_ray
    serial_overhead = serial.elapsed / args.runs - run_serial
    result = {
        "machine": f"{os.cpu_count()} cores",
        "runs": args.runs,
        "run": f"walk --steps {args.steps} (bundled robot), friction and mass sampled",
        "serial": {"elapsed_s": serial.elapsed, "runs_per_s": t1, "run_wall_s": run_serial},
        "ray": {
            "workers": args.workers,
            "start_s": ray_start,
            "first_task_per_worker_s": first_tasks,
            "elapsed_s": parallel.elapsed,
            "runs_per_s": t2,
            "run_wall_s": run_ray,
        },
        "speedup": t2 / t1,
        "ray_overhead_per_run_s": overhead,
        "ray_overhead_share": overhead / run_ray,
        "serial_overhead_per_run_s": serial_overhead,
        "empty_task_s": empty_task,
        "control_two_serial_processes": control,
        "rows_identical": same,
    }
    print(json.dumps(result, indent=2))
    print(
        f"speedup {t2 / t1:.2f}x with {args.workers} workers (target >= 1.7x); Ray overhead "
        f"{1e3 * overhead:.1f} ms per run = {100 * overhead / run_ray:.1f} % of a run's "
        f"{run_ray:.2f} s (target <= 5 %); empty task {1e3 * empty_task:.2f} ms; rows identical: {same}"
    )
    print(
        f"control, 2 plain processes at once: {control['runs_per_s'] / t1:.2f}x; a run takes "
        f"{control['run_wall_s']:.2f} s there, {run_ray:.2f} s in Ray, {run_serial:.2f} s alone"
    )


if __name__ == "__main__":
    main()
