"""Sweeps: real MuJoCo runs, a real local Ray, real files and a real interrupted process."""

from __future__ import annotations

import copy
import csv
import dataclasses
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from zmpwalk.footsteps import SoleShape, standing
from zmpwalk.pattern import PatternConfig, generate_pattern
from zmpwalk.robots import RobotModel
from zmpwalk.simulation.closed_loop import simulate
from zmpwalk.simulation.mujoco_model import SimulationConfig, build_mujoco
from zmpwalk.sweep import SpecError, check_runs, parse_spec, run_sweep
from zmpwalk.sweep.model import vary_model, worker_models
from zmpwalk.sweep.parameters import ModelVariation
from zmpwalk.sweep.spec import run_seed

SPEC = {
    "run": "stand",
    "options": {"duration": 1.0, "mass_noise": 0.05},
    "runs": 3,
    "seed": 11,
    "vary": {"mass_scale": {"values": [0.95, 1.05]}, "friction": {"uniform": [0.6, 1.0]}},
}
"""6 runs: a grid of 2 masses, 3 sampled frictions each, per-body mass noise"""


def _write(tmp: Path, data: dict, name: str = "spec.yaml") -> Path:
    path = tmp / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return sorted(rows, key=lambda r: int(r["run"]))


def _without_wall_time(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]


@pytest.fixture(scope="module")
def serial_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("serial")
    run_sweep(_write(out.parent, SPEC, "serial.yaml"), out, workers=1, progress=False)
    return out


def test_six_runs_six_rows_with_their_seeds_and_values(serial_sweep: Path) -> None:
    rows = _rows(serial_sweep / "results.csv")
    assert [int(r["run"]) for r in rows] == list(range(6))
    # each run's seed is the spec seed's SeedSequence child of the run's index
    for r in rows:
        child = np.random.SeedSequence(11, spawn_key=(int(r["run"]),))
        assert int(r["seed"]) == int(child.generate_state(1, np.uint64)[0])
    assert [float(r["mass_scale"]) for r in rows] == [0.95] * 3 + [1.05] * 3
    frictions = [float(r["friction"]) for r in rows]
    assert all(0.6 <= f <= 1.0 for f in frictions) and len(set(frictions)) == 6
    for r in rows:
        assert r["fell"] == "False" and r["error"] == "" and r["recovery_steps"] == "0"
        assert r["falling_at_end"] == "False" and 0.0 <= float(r["final_tilt"]) < 0.1
        assert 0.0 < float(r["zmp_rms"]) <= float(r["zmp_max"])
        assert float(r["wall_time"]) > 0.0
    summary = yaml.safe_load((serial_sweep / "summary.json").read_text())
    assert summary["finished"] == 6 and summary["falls"] == summary["falling_at_end"] == 0
    assert {b["value"] for b in summary["parameters"]["mass_scale"]["bins"]} == {0.95, 1.05}
    assert (serial_sweep / "sweep_friction.png").stat().st_size > 10_000
    assert (serial_sweep / "sweep_mass_scale.png").stat().st_size > 10_000


def test_two_ray_workers_give_the_same_rows_bit_for_bit(serial_sweep: Path, tmp_path: Path) -> None:
    result = run_sweep(_write(tmp_path, SPEC), tmp_path / "ray", workers=2, progress=False)
    assert result.engine == "ray" and result.ran == 6
    assert _without_wall_time(_rows(tmp_path / "ray" / "results.csv")) == _without_wall_time(
        _rows(serial_sweep / "results.csv")
    )


def test_rerun_after_a_partial_results_file_runs_only_the_missing(
    serial_sweep: Path, tmp_path: Path
) -> None:
    out = tmp_path / "partial"
    out.mkdir()
    (out / "sweep.json").write_bytes((serial_sweep / "sweep.json").read_bytes())
    lines = (serial_sweep / "results.csv").read_text().splitlines(keepends=True)
    # header, runs in the file's order 0..1, then half a line (killed mid-write)
    (out / "results.csv").write_text("".join(lines[:3]) + lines[3][:17])
    result = run_sweep(_write(tmp_path, SPEC), out, workers=1, progress=False)
    assert result.ran == 4 and result.total == 6
    assert _without_wall_time(_rows(out / "results.csv")) == _without_wall_time(
        _rows(serial_sweep / "results.csv")
    )
    again = run_sweep(_write(tmp_path, SPEC), out, workers=1, progress=False, figures=False)
    assert again.ran == 0 and len(_rows(out / "results.csv")) == 6


def test_rerun_after_a_killed_process_completes_the_sweep(tmp_path: Path) -> None:
    spec = {
        **SPEC,
        "options": {"duration": 2.0},
        "runs": 4,
        "vary": {"k_c": {"values": [4.0, 6.0]}},
    }
    path = _write(tmp_path, spec)
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [sys.executable, "-m", "zmpwalk.sweep", str(path), "--out", str(out), "--workers", "1"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            results = out / "results.csv"
            if results.exists() and results.read_text().count("\n") >= 3:  # header + 2 runs
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    before = len(_rows(out / "results.csv"))
    assert 2 <= before < 8
    result = run_sweep(path, out, workers=1, progress=False, figures=False)
    assert result.ran == 8 - before
    rows = _rows(out / "results.csv")
    assert [int(r["run"]) for r in rows] == list(range(8))
    assert [float(r["k_c"]) for r in rows] == [4.0] * 4 + [6.0] * 4


def test_a_changed_spec_in_the_same_folder_is_refused(serial_sweep: Path, tmp_path: Path) -> None:
    before = (serial_sweep / "results.csv").read_bytes()
    with pytest.raises(SpecError) as err:
        run_sweep(_write(tmp_path, {**SPEC, "seed": 12}), serial_sweep, workers=1, progress=False)
    assert err.value.field == "out" and "another spec" in err.value.message
    assert (serial_sweep / "results.csv").read_bytes() == before


def test_a_results_file_without_todays_columns_is_refused_naming_them(
    serial_sweep: Path, tmp_path: Path
) -> None:
    # a results.csv written before falling_at_end / final_tilt were columns: resuming it
    # would mix two fall rules in one file
    out = tmp_path / "old"
    out.mkdir()
    (out / "sweep.json").write_bytes((serial_sweep / "sweep.json").read_bytes())
    lines = (serial_sweep / "results.csv").read_text().splitlines()
    header = lines[0].split(",")
    cut = [header.index("falling_at_end"), header.index("final_tilt")]
    old = [",".join(c for i, c in enumerate(line.split(",")) if i not in cut) for line in lines[:3]]
    (out / "results.csv").write_text("\n".join(old) + "\n")
    before = (out / "results.csv").read_bytes()
    with pytest.raises(SpecError) as err:
        run_sweep(_write(tmp_path, SPEC), out, workers=1, progress=False)
    assert err.value.field == "out"
    assert "lacks falling_at_end, final_tilt" in err.value.message
    assert (out / "results.csv").read_bytes() == before


def test_a_run_ending_mid_fall_is_a_fall_in_its_row_and_the_summary(tmp_path: Path) -> None:
    # the stand of test_cli_sim's mid-fall test: 40 N s forward on the ankles alone, ended
    # while it tips (1.4 s) and carried to its fall (2.5 s)
    spec = {
        "run": "stand",
        "options": {"push_time": 1.0, "push_impulse": 40.0, "push_direction": "x",
                    "stepping": False},
        "vary": {"duration": {"values": [1.4, 2.5]}},
    }  # fmt: skip
    result = run_sweep(_write(tmp_path, spec), tmp_path / "o", workers=1, progress=False)
    rows = {r["duration"]: r for r in result.rows}
    tipping, fallen = rows[1.4], rows[2.5]
    assert tipping["fell"] and tipping["falling_at_end"] and 0.5 < tipping["final_tilt"] < 0.8
    assert fallen["fell"] and not fallen["falling_at_end"] and fallen["fall_time"] < 2.5
    summary = yaml.safe_load((tmp_path / "o" / "summary.json").read_text())
    assert summary["falls"] == 2 and summary["falling_at_end"] == 1


def test_the_digest_ignores_layout_but_not_the_order_of_vary() -> None:
    a = parse_spec(SPEC)
    text = """# the same spec, laid out otherwise
seed: 11
vary:
  mass_scale:
    values: [0.95, 1.05]
  friction: {uniform: [0.6, 1]}   # 1, not 1.0
runs: 3
options: {mass_noise: 0.05, duration: 1}
run: stand
"""
    b = parse_spec(yaml.safe_load(text))
    reordered = {**SPEC, "vary": dict(reversed(list(SPEC["vary"].items())))}
    assert a.digest == b.digest
    assert parse_spec(reordered).digest != a.digest


BAD = [
    (
        {"vary": {"frction": {"uniform": [0.5, 1]}}},
        "vary.frction",
        "unknown parameter of stand; known: step_width",
    ),
    ({"vary": {"friction": {"gauss": [1, 0.1]}}}, "vary.friction", "unknown distribution 'gauss'"),
    ({"vary": {"k_c": {"values": []}}}, "vary.k_c.values", "an empty list"),
    (
        {"vary": {"friction": {"uniform": [1.0, 0.5]}}},
        "vary.friction.uniform",
        "lo must be < hi, got lo 1, hi 0.5",
    ),
    (
        {"vary": {"friction": {"uniform": [0.0, 0.5]}}},
        "vary.friction",
        "uniform lo 0: must be in (0, 5], got 0",
    ),
    (
        {"vary": {"friction": {"normal": [0.5, 0.2]}}},
        "vary.friction",
        "normal mean - 3 sd -0.1: must be in (0, 5]",
    ),
    ({"vary": {"friction": {"normal": [0.5, 0]}}}, "vary.friction.normal", "sd must be > 0"),
    (
        {"vary": {"push_direction": {"uniform": [0, 1]}}},
        "vary.push_direction.uniform",
        "vary it with values or choice",
    ),
    (
        {"vary": {"mass_scale": {"values": [1.0, 3.0]}}},
        "vary.mass_scale",
        "values value 3: must be in [0.5, 2], got 3",
    ),
    (
        {"vary": {"push_impulse": {"uniform": [0, 30]}}},
        "options.push_time",
        "give one per push: 1 push, 0 given (the spec gives none: add it)",
    ),
    (
        {
            "options": {
                "duration": 1.0,
                "push_time": 2.0,
                "push_impulse": 5.0,
                "push_direction": "y",
            }
        },
        "options.push_time",
        "past the end of the run",
    ),
    (
        {"options": {"k_c": -1}},
        "options.k_c",
        "for input-to-state stability (z_c = 0.68 m), got -1",
    ),
    ({"runs": 0}, "runs", "must be in [1,"),
    ({"repeat": 2}, "repeat", "unknown key"),
    ({"vary": {"robot": {"values": ["bundled"]}}}, "vary.robot", "one per sweep"),
    (
        {"run": "walk", "options": {"steps": 2, "controller": "qp", "multibody_correction": True}},
        "options.multibody_correction",
        "linear tracker",
    ),
    # what the command line refuses as unused, a spec refuses too
    (
        {"run": "walk", "options": {"steps": 2, "np": 300}},
        "options.np",
        "sets controller: mpc, unused by controller: preview",
    ),
    (
        {"run": "walk", "options": {"steps": 2}, "vary": {"nc": {"values": [10, 20]}}},
        "vary.nc",
        "unused by",
    ),
    (
        {"options": {"duration": 1.0, "stabilizer": False, "k_c": 6.0}},
        "options.k_c",
        "sets the stabilizer, off with stabilizer: false",
    ),
    (
        {"options": {"duration": 1.0, "dance_amplitude": 0.1}},
        "options.dance_amplitude",
        "sets the arm motion: add dance: true",
    ),
    (
        {"vary": {"imu_noise": {"uniform": [0.0, 50.0]}}},
        "vary.imu_noise",
        "uniform middle 25: must be in [0, 20]",  # (the value tried, named as such)
    ),
    (
        {"run": "walk", "options": {"steps": 2}, "vary": {"stepping": {"values": [True, False]}}},
        "vary.stepping",
        "a walk of footsteps follows its plan: drop stepping: true",
    ),
    (
        {"run": "walk", "options": {"steps": 2}, "vary": {"stepping": {"choice": [False, True]}}},
        "vary.stepping",
        "a walk of footsteps follows its plan",  # (whatever the order of the values)
    ),
    (
        {
            "run": "walk",
            "options": {"steps": 2, "stepping": True},
            "vary": {"stabilizer": {"values": [True, False]}},
        },
        "options.stepping",
        "a walk of footsteps follows its plan",  # (a varied switch does not use it)
    ),
]


@pytest.mark.parametrize(
    "spec",
    [
        {"run": "walk", "options": {"steps": 2, "np": 400},
         "vary": {"controller": {"values": ["preview", "mpc"]}}},
        {"run": "walk", "options": {"steps": 2, "k_c": 6.0},
         "vary": {"stabilizer": {"values": [True, False]}}},
        {"run": "stand", "options": {"duration": 1.0, "dance_amplitude": 0.1},
         "vary": {"dance": {"values": [True, False]}}},
    ],
)  # fmt: skip
def test_a_key_some_runs_use_is_not_refused(spec: dict) -> None:
    """Under a varied switch (controller, stabilizer, dance) a key is used by the runs
    where the switch turns it on: the spec passes the checks, every run built."""
    runs = check_runs(parse_spec({"runs": 1, "seed": 3, **spec}))
    switch = next(iter(spec["vary"]))
    assert {r.params[switch] for r in runs} == set(spec["vary"][switch]["values"])


@pytest.mark.parametrize(("change", "key", "words"), BAD)
def test_a_bad_spec_is_one_error_naming_its_key_and_nothing_runs(
    tmp_path: Path, change: dict, key: str, words: str
) -> None:
    spec = {"run": "stand", "options": {"duration": 1.0}, "runs": 2, **change}
    out = tmp_path / "out"
    with pytest.raises(SpecError) as err:
        run_sweep(_write(tmp_path, spec), out, workers=1, progress=False)
    assert err.value.field == key
    assert words in err.value.message
    assert not out.exists()


@pytest.mark.parametrize(
    ("spec", "line"),
    [
        ({"run": "stand", "vary": {"friction": {"uniform": [1.0, 0.5]}}},
         "error: vary.friction.uniform: empty range: lo must be < hi, got lo 1, hi 0.5"),
        # the spec's seed, not the command line's --seed (the sensor-noise seed)
        ({"run": "stand", "seed": -1}, "error: seed: must be in [0, 9223372036854775807], got -1"),
    ],
)  # fmt: skip
def test_the_command_prints_one_line_and_exits_2(tmp_path: Path, spec: dict, line: str) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "zmpwalk.sweep", str(_write(tmp_path, spec)), "--out",
         str(tmp_path / "o")],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [line]
    assert not (tmp_path / "o").exists()


def test_a_ray_address_nothing_answers_at_is_refused_before_anything_is_written(
    tmp_path: Path,
) -> None:
    """ray.init waits minutes on an address no server answers at, then raises; the sweep
    refuses it up front (a TCP connection within 5 s), naming --address, exit 2."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]  # free, and closed once the probe is
    spec = _write(tmp_path, {"run": "stand", "options": {"duration": 1.0}, "runs": 2})
    out = tmp_path / "out"
    for address, words in (
        (f"127.0.0.1:{port}", f"no Ray cluster answers at 127.0.0.1:{port}"),
        ("notahost.invalid:6379", "no Ray cluster answers"),
        ("10.0.0.1", "must be HOST:PORT"),
        ("10.0.0.1:99999", "must be HOST:PORT"),
    ):
        with pytest.raises(SpecError) as err:
            run_sweep(spec, out, address=address, progress=False)
        assert err.value.field == "address" and words in err.value.message, address
    assert not out.exists()
    done = subprocess.run(
        [sys.executable, "-m", "zmpwalk", "sweep", str(spec), "--out", str(out),
         "--address", f"127.0.0.1:{port}"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"error: --address: no Ray cluster answers at 127.0.0.1:{port} (Connection refused)"
    ]
    assert not out.exists()


def _server(reply: bytes | None) -> tuple[socket.socket, threading.Thread]:
    """A TCP server on 127.0.0.1 that answers each connection with ``reply`` (None: says
    nothing and holds it open until closed)."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()

    def serve() -> None:
        held = []
        while True:
            try:
                conn, _ = server.accept()
            except OSError:  # closed
                break
            if reply is not None:
                conn.recv(64)
                conn.sendall(reply)
            held.append(conn)
        for conn in held:
            conn.close()

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    return server, thread


def test_a_server_that_is_not_rays_is_refused_and_a_ray_cluster_is_not(tmp_path: Path) -> None:
    """A TCP server that is not a Ray cluster (an HTTP one, a silent one) made ray.init wait
    minutes: it is refused within the timeout, naming --address; a real Ray GCS (gRPC)
    passes the same check."""
    import ray

    from zmpwalk.sweep.runner import check_address

    spec = _write(tmp_path, {"run": "stand", "options": {"duration": 1.0}, "runs": 2})
    out = tmp_path / "out"
    for reply in (b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n", None):
        server, thread = _server(reply)
        address = f"127.0.0.1:{server.getsockname()[1]}"
        start = time.monotonic()
        with pytest.raises(SpecError) as err:
            if reply is None:
                check_address(address, timeout=0.5)
            else:
                run_sweep(spec, out, address=address, progress=False)
        assert time.monotonic() - start < 5.0
        assert err.value.field == "address"
        assert f"the server at {address} is not a Ray cluster's (" in err.value.message
        server.close()
        thread.join(timeout=5)
    assert not out.exists()
    ray.init(num_cpus=1, include_dashboard=False, logging_level="ERROR", log_to_driver=False)
    try:
        check_address(ray.get_runtime_context().gcs_address)
    finally:
        ray.shutdown()


def test_physics_set_on_a_copy_equal_the_builders_model(bundled: RobotModel) -> None:
    cfg = SimulationConfig(friction=0.7, contact_timeconst=0.01, kp=2.0e4, kd=300.0)
    nominal = build_mujoco(bundled)
    before = copy.copy(nominal.model)
    got = vary_model(nominal, cfg, ModelVariation(), np.random.default_rng(0)).model
    ref = build_mujoco(bundled, cfg).model
    arrays = [a for a in dir(ref) if isinstance(getattr(ref, a, None), np.ndarray)]
    assert len(arrays) > 100
    for name in arrays:
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name), err_msg=name)
        np.testing.assert_array_equal(
            getattr(nominal.model, name), getattr(before, name), err_msg=name
        )


def test_other_soles_use_a_model_compiled_with_them(bundled: RobotModel) -> None:
    sole = SoleShape(length=0.25, width=0.14)
    desc = bundled.description
    other = dataclasses.replace(
        desc, soles={s: dataclasses.replace(v, shape=sole) for s, v in desc.soles.items()}
    )
    ref = build_mujoco(RobotModel(other)).model
    got = worker_models("bundled").nominal(SimulationConfig(friction=0.5), sole).model
    for name in ("geom_size", "geom_rbound", "geom_aabb", "bvh_aabb", "geom_friction"):
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name), err_msg=name)


def test_the_simulated_robot_weighs_what_its_mass_scale_says(bundled: RobotModel) -> None:
    plan = standing(0.2, 1.0)
    desc = bundled.description
    pattern = generate_pattern(
        plan, PatternConfig(com_height=desc.com_height, sole=desc.soles["left"].shape)
    )
    nominal = build_mujoco(bundled)
    weights = {}
    for scale in (1.0, 1.2):
        mj = vary_model(
            nominal, SimulationConfig(), ModelVariation(mass_scale=scale), np.random.default_rng(0)
        )
        assert mj.model.body_subtreemass[0] == pytest.approx(scale * nominal.model.body_mass.sum())
        log = simulate(pattern, bundled, mj=mj)
        assert not log.fell
        weights[scale] = float(np.mean(log.normal_force[-60:].sum(axis=1)))
    g = 9.81
    # the F/T sensors see the ground force less the feet below them (nominal feet: 2 %)
    assert weights[1.0] == pytest.approx(nominal.model.body_mass.sum() * g, rel=0.03)
    assert weights[1.2] / weights[1.0] == pytest.approx(1.2, rel=0.01)


def test_mass_noise_changes_each_body_within_3_sd(bundled: RobotModel) -> None:
    nominal = build_mujoco(bundled)
    mj = vary_model(
        nominal, SimulationConfig(), ModelVariation(mass_noise=0.1, inertia_noise=0.1),
        np.random.default_rng(run_seed(1, 0)),
    )  # fmt: skip
    m = mj.model
    moving = nominal.model.body_mass > 0
    ratio = m.body_mass[moving] / nominal.model.body_mass[moving]
    assert np.all(np.abs(ratio - 1) <= 0.3 + 1e-12) and np.std(ratio) > 0.02
    assert m.body_subtreemass[0] == pytest.approx(m.body_mass.sum())
    inertia = m.body_inertia[moving] / nominal.model.body_inertia[moving]
    assert np.allclose(inertia, inertia[:, :1])  # one factor per body keeps the inertia valid
    assert not np.allclose(inertia[:, 0], ratio)
    data = mujoco.MjData(m)
    mujoco.mj_forward(m, data)
    assert np.all(np.isfinite(data.qacc))


def test_a_row_is_what_simulate_run_gives_for_the_same_settings(
    bundled: RobotModel, tmp_path: Path
) -> None:
    from zmpwalk.pipeline import RunSettings, simulate_run
    from zmpwalk.results.sim_files import simulation_summary
    from zmpwalk.simulation.log import Push
    from zmpwalk.simulation.sensors import SensorConfig
    from zmpwalk.sweep.spec import sensor_seed

    spec = {
        "run": "stand",
        "options": {"duration": 2.0, "push_time": 0.5, "push_direction": "x", "imu_noise": 0.5},
        "vary": {"push_impulse": {"values": [22.0]}},
    }
    result = run_sweep(_write(tmp_path, spec), tmp_path / "o", workers=1, progress=False)
    (row,) = result.rows
    desc = bundled.description
    settings = RunSettings(
        pattern=PatternConfig(com_height=desc.com_height, sole=desc.soles["left"].shape),
        pushes=(Push(time=0.5, impulse=22.0, direction="x"),),
        sensors=SensorConfig(imu_noise=0.5, seed=sensor_seed(row["seed"])),
        video=False,
    )
    run = simulate_run(standing(0.2, 2.0), settings, bundled)
    s = simulation_summary(run.log, run.pattern)
    assert run.recovery is not None and len(run.recovery.steps) >= 1  # the push calls for steps
    assert row["recovery_steps"] == len(run.recovery.steps)
    assert (row["fell"], row["fall_time"]) == (s.fell, s.fall_time)
    assert (row["falling_at_end"], row["final_tilt"]) == (s.falling_at_end, s.final_tilt)
    assert (row["zmp_rms"], row["zmp_max"]) == (s.zmp_error.rms, s.zmp_error.max)
    assert row["inside_share"] == s.zmp_inside_support_share
