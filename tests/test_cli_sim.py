"""``zmpwalk walk`` / ``stand`` and ``plan --multibody-correction``: files and errors."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from zmpwalk.cli import app
from zmpwalk.results.files import read_csv


def test_walk_writes_all_results(tmp_path) -> None:
    out = tmp_path / "walk"
    result = CliRunner().invoke(app, ["walk", "--steps", "2", "--no-video", "--out", str(out)])
    assert result.exit_code == 0, result.output
    for name in ("trajectory.csv", "joints.csv", "sim.csv", "summary.json", "walk.png"):
        assert (out / name).stat().st_size > 0
    names, sim = read_csv(out / "sim.csv")
    for col in (
        "t",
        "base_x",
        "base_y",
        "base_z",
        "base_qw",
        "com_x",
        "com_est_x",
        "zmp_x",
        "zmp_ref_x",
    ):
        assert col in names
    _, traj = read_csv(out / "trajectory.csv")
    assert sim.shape[0] == traj.shape[0]
    s = json.loads((out / "summary.json").read_text())
    sim_block = s["simulation"]
    assert sim_block["fell"] is False
    assert sim_block["distance_walked"] > 0.9 * sim_block["planned_distance"]
    assert 0.0 <= sim_block["zmp_inside_support_share"] <= 1.0
    assert sim_block["real_time_factor"] > 0
    assert s["robot"]["name"] == "zmpwalk_humanoid"
    assert s["stabilizer"]["enabled"] is True
    assert s["video_note"] == "no video (--no-video)"
    err = np.hypot(sim[:, names.index("zmp_x")] - sim[:, names.index("zmp_ref_x")],
                   sim[:, names.index("zmp_y")] - sim[:, names.index("zmp_ref_y")])  # fmt: skip
    assert sim_block["zmp_error"]["rms"] == pytest.approx(np.sqrt(np.nanmean(err**2)), rel=1e-6)
    assert sim_block["falling_at_end"] is False
    assert sim_block["final_tilt"] == pytest.approx(_tilt_at_end(names, sim), abs=1e-6)
    assert sim_block["final_tilt"] < 0.1


def _tilt_at_end(names: list[str], sim: np.ndarray) -> float:
    """The base's tilt from upright at sim.csv's last row, from its quaternion's swing
    about a horizontal axis: 2 atan2(|(q_x, q_y)|, |(q_z, q_w)|)."""
    x, y, z, w = (sim[-1, names.index(f"base_q{a}")] for a in "xyzw")
    return float(2.0 * np.arctan2(np.hypot(x, y), np.hypot(z, w)))


def test_a_run_that_ends_mid_fall_is_a_fall(tmp_path) -> None:
    """40 N s forward on the ankles alone tips the standing robot over; its base passes
    0.8 rad, which stops a run, 0.56 s after the push began. A run that ends 0.5 s after
    it began finds the base past 0.5 rad: a fall under way, reported as one, not "did
    not fall"."""
    push = ["--push-time", "1", "--push-impulse", "40", "--push-direction", "x"]
    runs = {}
    for duration in ("1.4", "2.5"):
        out = tmp_path / duration
        args = ["stand", "--duration", duration, *push, "--no-stepping", "--no-video"]
        result = CliRunner().invoke(app, [*args, "--out", str(out)])
        assert result.exit_code == 0, result.output
        names, sim = read_csv(out / "sim.csv")
        s = json.loads((out / "summary.json").read_text())["simulation"]
        runs[duration] = (s, _tilt_at_end(names, sim), sim[-1, names.index("t")], result.output)
    s, tilt, t_end, output = runs["1.4"]
    assert 0.5 < tilt < 0.8  # past the end-of-run bound, short of the one that stops a run
    assert s["fell"] is True and s["falling_at_end"] is True
    assert s["final_tilt"] == pytest.approx(tilt, abs=1e-6)
    assert s["fall_time"] == pytest.approx(t_end)
    assert "FALLING at the run's end" in output and "did not fall" not in output
    assert f"falling when the run ended {t_end - 1.0:.2f} s after it" in output
    assert " fell " not in output
    s, tilt, t_end, output = runs["2.5"]  # the same fall, which stops this run
    assert s["fell"] is True and s["falling_at_end"] is False and tilt > 0.8
    assert s["fall_time"] == pytest.approx(t_end) and "FELL at" in output
    assert f"fell {t_end - 1.0:.2f} s after it" in output


def test_stand_with_push_and_dance(tmp_path) -> None:
    out = tmp_path / "stand"
    args = [
        "stand",
        "--duration",
        "2",
        "--push-time",
        "0.8",
        "--push-impulse",
        "5",
        "--push-direction",
        "-y",
    ]
    result = CliRunner().invoke(app, [*args, "--dance", "--no-video", "--out", str(out)])
    assert result.exit_code == 0, result.output
    s = json.loads((out / "summary.json").read_text())
    assert s["command"] == "stand"
    push = s["simulation"]["pushes"][0]
    assert push["direction"] == "-y" and push["impulse"] == 5
    assert push["peak_zmp_excursion"] > 0.005
    assert s["dance"]["frequency"] == 0.5


@pytest.mark.parametrize("stepping", ["--stepping", "--no-stepping"])
def test_a_stand_runs_as_long_as_its_plan_with_or_without_steps(tmp_path, stepping) -> None:
    """A stand of --duration D is a plan of D + one double support (0.1 s); with recovery
    steps (the live walker) and without, the simulation covers the plan's whole length,
    so a push the up-front check accepts in its last 0.1 s (0.05 s long, ending with the
    run) is applied, not refused after the run."""
    out = tmp_path / "stand"
    args = ["stand", "--duration", "0.5", "--push-time", "0.55", "--push-impulse", "2"]
    args += ["--push-duration", "0.05"]
    args += ["--push-direction", "x", stepping, "--no-video", "--no-report", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    (names, sim), (pnames, planned) = read_csv(out / "sim.csv"), read_csv(out / "trajectory.csv")
    end = sim[-1, names.index("t")]
    assert end == pytest.approx(planned[-1, pnames.index("t")]) and end == pytest.approx(0.6)
    pushed = json.loads((out / "summary.json").read_text())["pushes"][0]
    assert pushed["time"] == pytest.approx(0.55)


def test_a_stand_that_steps_writes_where_its_feet_landed(tmp_path) -> None:
    """25 N s along x at 1 s: the stand takes recovery steps. landings.csv lists them as
    summary.json's recovery does (time, side, target) and where MuJoCo's sole stood,
    within 2 cm of the target; sim.csv's MuJoCo soles start on the stand's footprints
    (the plan's, 0.2 m apart about the origin) and end on the last landings."""
    out = tmp_path / "stand"
    args = ["stand", "--duration", "2.5", "--push-time", "1", "--push-impulse", "25"]
    args += ["--push-direction", "x", "--no-video", "--no-report", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    steps = summary["recovery"]["recovery_steps"]
    assert len(steps) >= 2 and "landings.csv" in summary["units"]
    for path in summary["units"]["summary.json"]:  # each figure with a unit is in the summary
        nodes, lists = [summary], []
        for key in path.split("."):
            nodes = [n[key.removesuffix("[]")] for n in nodes]  # (KeyError: not there)
            if key.endswith("[]"):
                lists.append(key)
                nodes = [e for n in nodes for e in n]
        # (a stand takes no recovery stand: only that list may be empty)
        assert nodes or lists == ["recovery_stands[]"], path
    import csv

    with open(out / "landings.csv", newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r["recovery"] == "1"]
    assert [(r["side"], float(r["t_land"])) for r in rows] == [
        (s["side"], pytest.approx(s["t_land"], abs=1e-4)) for s in steps
    ]
    for r, s in zip(rows, steps, strict=True):
        assert float(r["x"]) == pytest.approx(s["x"], abs=1e-6)
        landed = np.array([float(r["x_sim"]), float(r["y_sim"])])
        assert np.linalg.norm(landed - [s["x"], s["y"]]) < 0.02
    names, sim = read_csv(out / "sim.csv")
    col = {n: sim[:, names.index(n)] for n in names}
    np.testing.assert_allclose([col["sole_left_y"][0], col["sole_right_y"][0]], [0.1, -0.1],
                               atol=2e-3)  # fmt: skip
    for r in rows:  # MuJoCo's sole at the tick of the landing, as sim.csv has it
        k = int(np.argmin(np.abs(col["t"] - float(r["t_land"]))))
        assert col["t"][k] == pytest.approx(float(r["t_land"]), abs=1e-6)
        for a in ("x", "y", "yaw"):
            assert float(r[f"{a}_sim"]) == pytest.approx(col[f"sole_{r['side']}_{a}"][k], abs=2e-6)


def test_an_online_walk_pushed_marks_its_recovery_steps_among_its_landings(tmp_path) -> None:
    """25 N s along x early in a single support of a 0.2 m/s walk: landings.csv holds the
    walk's steps (recovery 0) and the recovery steps (1), these as summary.json lists them;
    the walker stands from a recovery step's landing, and the console says so."""
    out = tmp_path / "walk"
    args = ["walk", "--velocity", "0.2,0,0", "--duration", "5", "--push-time", "3.1"]
    args += ["--push-impulse", "25", "--push-direction", "x", "--no-video", "--no-report"]
    result = CliRunner().invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    import csv

    with open(out / "landings.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    recovery = json.loads((out / "summary.json").read_text())["recovery"]
    steps = recovery["recovery_steps"]
    assert steps and {r["recovery"] for r in rows} == {"0", "1"}
    stand = recovery["recovery_stands"][0]
    landed = [float(r["t_land"]) for r in rows if r["recovery"] == "1"]
    assert min(abs(stand["t_start"] - t) for t in landed) < 1e-4
    assert f"stood after the recovery from {stand['t_start']:.2f} s" in result.output
    marked = [(r["side"], round(float(r["t_land"]), 4)) for r in rows if r["recovery"] == "1"]
    assert marked == [(s["side"], round(s["t_land"], 4)) for s in steps]
    times = [float(r["t_land"]) for r in rows]
    assert times == sorted(times)


def test_video_when_rendering_is_available(tmp_path) -> None:
    mujoco = pytest.importorskip("mujoco")
    try:
        mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 32, 32).close()
    except Exception as err:  # no offscreen OpenGL here
        pytest.skip(f"offscreen rendering unavailable: {err}")
    out = tmp_path / "video"
    runner = CliRunner()
    result = runner.invoke(app, ["stand", "--duration", "0.4", "--out", str(out)])
    assert result.exit_code == 0, result.output
    video = Path(json.loads((out / "summary.json").read_text())["video"])
    assert video.parent == out and video.suffix in (".mp4", ".gif")
    assert video.stat().st_size > 5_000
    gif_out = tmp_path / "gif"
    args = ["stand", "--duration", "0.4", "--video-format", "gif", "--no-report"]
    result = runner.invoke(app, [*args, "--out", str(gif_out)])
    assert result.exit_code == 0, result.output
    from PIL import Image

    assert Image.open(gif_out / "walk.gif").n_frames >= 8


def test_an_unknown_opengl_backend_gives_a_note_and_no_video(tmp_path) -> None:
    import os
    import subprocess
    import sys

    out = tmp_path / "gl"
    proc = subprocess.run(
        [sys.executable, "-m", "zmpwalk", "stand", "--duration", "0.3", "--no-report",
         "--out", str(out)],
        capture_output=True, text=True, check=False, env={**os.environ, "MUJOCO_GL": "foo"},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    notes = [line for line in proc.stdout.splitlines() if "no video" in line]
    assert len(notes) == 1 and "MUJOCO_GL" in notes[0], proc.stdout
    assert (out / "sim.csv").exists() and not list(out.glob("walk.*[fg4]"))


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["walk", "--k-c", "2"], "--k-c: must be > omega_n"),
        (["walk", "--k-p", "5"], "--k-p: must be in (0, omega_n)"),
        (["walk", "--foot-damping", "-1"], "--foot-damping: must be >= 0"),
        (["stand", "--push-impulse", "5"], "--push-time"),
        (["stand", "--push-impulse", "5", "--push-time", "1"], "--push-direction"),
        (
            [
                "stand",
                "--push-impulse",
                "5",
                "--push-time",
                "9",
                "--push-direction",
                "x",
                "--duration",
                "3",
            ],
            "past the end of the run",
        ),
        (
            [
                "stand",
                "--duration",
                "1",
                "--push-time",
                "0.5",
                "--push-impulse",
                "5",
                "--push-direction",
                "x",
                "--push-duration",
                "10",
            ],
            "--push-duration: a push from 0.5 s over 10 s ends past the end of the run",
        ),
        (["stand", "--push-impulse", "5", "--push-direction", "up"], "push-direction"),
        (["stand", "--duration", "-1"], "duration"),
        (
            ["stand", "--push-impulse", "-5", "--push-time", "1", "--push-direction", "x"],
            "--push-impulse: must be >= 0",
        ),
        (["plan", "--multibody-correction"], "needs a robot"),
    ],
)
def test_bad_simulation_input(tmp_path, args, match) -> None:
    out = tmp_path / "bad"
    result = CliRunner().invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert match in result.output
    assert "Traceback" not in result.output
    assert not out.exists() or not any(out.iterdir())


def test_plan_with_multibody_correction(tmp_path) -> None:
    out = tmp_path / "mb"
    result = CliRunner().invoke(
        app,
        ["plan", "--robot", "bundled", "--steps", "3", "--multibody-correction", "--out", str(out)],
    )
    assert result.exit_code == 0, result.output
    block = json.loads((out / "summary.json").read_text())["multibody_zmp"]
    assert block["passes"] == 2
    assert block["after"]["rms"] < 0.5 * block["before"]["rms"]
    assert os.path.getsize(out / "plan.png") > 10_000


def test_latency_lowers_the_applied_zmp_gain_and_says_so(tmp_path) -> None:
    """--latency: summary.json keeps the configured k_p and reports the one applied, which
    is the delay-scaled gain of the run's settings (its math: tests/test_stabilizer.py)."""
    import math

    from zmpwalk.balance.controller import ControllerConfig
    from zmpwalk.balance.stabilizer import StabilizerGains, delay_scaled_gains
    from zmpwalk.robots import load_robot

    out = tmp_path / "stand"
    args = ["stand", "--duration", "1", "--latency", "0.02", "--no-video", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    s = json.loads((out / "summary.json").read_text())
    assert s["sensors"]["latency"] == 0.02
    st, cfg = s["stabilizer"], ControllerConfig()
    omega = math.sqrt(9.81 / load_robot("bundled").description.com_height)
    want = delay_scaled_gains(StabilizerGains(), omega, 0.02, 0.005, cfg.servo_lag, cfg.zmp_filter)
    assert st["k_p"] == 1.0 and st["k_p_applied"] == pytest.approx(want.k_p, rel=1e-9)
    assert st["k_p_applied"] < 0.5
    soles = s["sole_targets"]  # the settings that map the sole targets are recorded
    assert soles["land_flat"] is cfg.land_flat and soles["reach_knee"] == cfg.reach_knee


def test_the_summary_records_the_kinematic_noise_the_imu_noise_asked_for(tmp_path) -> None:
    """docs/simulation.md: sqrt(3 mm^2 + (2 z_c s)^2) for an IMU noise s."""
    import math

    from zmpwalk.robots import load_robot

    out = tmp_path / "stand"
    args = ["stand", "--duration", "0.5", "--imu-noise", "1", "--no-video", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    est = json.loads((out / "summary.json").read_text())["estimator"]
    z_c = load_robot("bundled").description.com_height
    assert est["kinematic_noise"] == 0.003
    assert est["kinematic_noise_applied"] == pytest.approx(
        math.sqrt(0.003**2 + (2 * z_c * math.pi / 180) ** 2), rel=1e-12
    )


def test_each_push_is_judged_up_to_the_next_and_a_fall_named_after_the_last(tmp_path) -> None:
    """5 N s at 1 s, then 60 N s at 2.5 s that throws the robot: the first push's figures
    stop at the second (its peak ZMP excursion is sim.csv's largest |ZMP - reference|
    between the two, and it settled), the fall is the second's ('fell X s after it');
    both had read the fall ('did not settle within 2 s', a 2.3 m excursion for 5 N s)."""
    out = tmp_path / "two"
    result = CliRunner().invoke(
        app, ["stand", "--duration", "4", "--push-time", "1", "--push-time", "2.5",
              "--push-impulse", "5", "--push-impulse", "60", "--push-direction", "x",
              "--push-direction", "x", "--no-video", "--no-report", "--out", str(out)],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    sim = json.loads((out / "summary.json").read_text())["simulation"]
    first, second = sim["pushes"]
    names, data = read_csv(out / "sim.csv")
    col = {n: data[:, i] for i, n in enumerate(names)}
    between = (col["t"] >= 1.0) & (col["t"] < 2.5)
    err = np.hypot(col["zmp_x"] - col["zmp_ref_x"], col["zmp_y"] - col["zmp_ref_y"])[between]
    assert first["peak_zmp_excursion"] == pytest.approx(np.nanmax(err), rel=1e-6)
    assert first["settle_time"] is not None and first["settle_time"] < 1.5
    assert sim["fell"] and second["settle_time"] is None
    lines = [x.strip() for x in result.output.splitlines() if x.strip().startswith("push ")]
    assert lines[0].endswith(f"settled in {first['settle_time']:.2f} s")
    assert lines[1].endswith(f"fell {sim['fall_time'] - 2.5:.2f} s after it")


def _documented_columns(name: str) -> list[str]:
    """The column names of docs/results.md's table under the heading of ``name``."""
    text = (Path(__file__).resolve().parents[1] / "docs" / "results.md").read_text()
    section = text.split(f"### `{name}`", 1)[1].split("\n#", 1)[0]
    return [line.split("`")[1] for line in section.splitlines() if line.startswith("| `")]


def test_every_csv_has_the_columns_its_units_and_docs_list_in_order(tmp_path) -> None:
    """A pushed online walk writes all six CSVs; summary.json's units and
    docs/results.md list each one's columns in the file's order (columns are read by
    position too)."""
    out = tmp_path / "walk"
    args = ["walk", "--velocity", "0.2,0,0", "--duration", "2", "--no-video", "--push-time",
            "1.5", "--push-impulse", "15", "--push-direction", "y", "--out", str(out)]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    units = json.loads((out / "summary.json").read_text())["units"]
    files = ("trajectory.csv", "joints.csv", "sim.csv", "sim_joints.csv", "footsteps.csv",
             "landings.csv")  # fmt: skip
    for name in files:
        header = (out / name).read_text().splitlines()[0].split(",")
        listed, documented = list(units[name]), _documented_columns(name)
        if name in ("joints.csv", "sim_joints.csv"):  # base pose, then one column per joint
            assert documented[-1] == "<joint name>" and len(header) > len(documented)
            documented = documented[:-1]
            header = header[: len(documented)]
            listed = listed[: len(documented)]
        assert listed == header, name
        assert documented == header, name
