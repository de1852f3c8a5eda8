"""``zmpwalk plan``: files written, and bad input refused cleanly."""

import json
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from zmpwalk.cli import app
from zmpwalk.results.files import read_csv

REQUIRED = [
    "t",
    "com_x",
    "com_y",
    "com_z",
    "com_vx",
    "com_vy",
    "com_ax",
    "com_ay",
    "zmp_x",
    "zmp_y",
    "zmp_ref_x",
    "zmp_ref_y",
    "left_x",
    "left_y",
    "left_z",
    "left_yaw",
    "right_x",
    "right_y",
    "right_z",
    "right_yaw",
    "phase",
]


def test_plan_writes_trajectory_summary_and_figure(tmp_path) -> None:
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["plan", "--steps", "4", "--out", str(out)])
    assert result.exit_code == 0, result.output
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    for col in REQUIRED:
        assert col in header
    names, data = read_csv(out / "trajectory.csv")
    t = data[:, names.index("t")]
    np.testing.assert_allclose(np.diff(t), 0.005, atol=1e-9)
    assert t[0] == 0.0
    # starts at rest at the first ZMP reference point
    assert data[0, names.index("com_x")] == data[0, names.index("zmp_ref_x")]
    assert data[0, names.index("com_vx")] == 0.0
    summary = json.loads((out / "summary.json").read_text())
    err = np.hypot(
        data[:, names.index("zmp_x")] - data[:, names.index("zmp_ref_x")],
        data[:, names.index("zmp_y")] - data[:, names.index("zmp_ref_y")],
    )
    assert summary["zmp_tracking_error"]["max"] == pytest.approx(err.max(), abs=1e-8)
    assert summary["spectral_radius"] < 1
    assert summary["duration"] == pytest.approx(t[-1])
    assert summary["inputs"]["controller"]["name"] == "preview"
    assert (out / "plan.png").stat().st_size > 10_000


def test_plan_from_file_and_mpc(tmp_path) -> None:
    from pathlib import Path

    plan_file = Path(__file__).parents[1] / "examples" / "footsteps.yaml"
    out = tmp_path / "mpc"
    result = CliRunner().invoke(
        app,
        [
            "plan",
            "--footsteps",
            str(plan_file),
            "--controller",
            "mpc",
            "--np",
            "320",
            "--nc",
            "80",
            "--rw",
            "1e-4",
            "--out",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["inputs"]["controller"]["Nc"] == 80
    assert summary["n_steps"] == 5


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["--steps", "-1"], "steps"),
        (["--step-width", "0"], "step-width"),
        (["--dt", "0"], "dt"),
        (["--dt", "nan"], "dt"),
        (["--com-height", "inf"], "com-height"),
        (
            ["--step-length", "0.9"],
            "--step-length: footsteps[2] of the generated walk: step length",
        ),
        (["--turn", "80"], "--turn: footsteps[2] of the generated walk: step width 0.092 m"),
        (["--turn", "1"], "--turn: footsteps[2] of the generated walk: yaw change 57.3 deg"),
        (["--robot", "nosuch"], "--robot: nosuch is not a file"),
        (["--footsteps", "/no/such/file.yaml"], "--footsteps: /no/such/file.yaml does not exist"),
        (["--commands", "/no/such/file.csv"], "--commands: /no/such/file.csv: cannot read"),
        (["--controller", "mpc", "--nc", "400"], "--nc: must be <= Np"),
        (["--controller", "mpc", "--np", "300"], "--nc: must be <= Np = 300, got 320 (its default"),
        (["--controller", "mpc", "--np", "300", "--nc", "300"], "--nl: must be <= Np = 300"),
        (["--controller", "mpc", "--rw", "0"], "rw"),
        (["--controller", "mpc", "--rw", "1e-6"], "spectral radius"),
        (["--controller", "lqr"], "controller"),
        (["--single-support", "0"], "single-support"),
    ],
)
def test_bad_input_exit_2_and_nothing_written(tmp_path, args, field) -> None:
    out = tmp_path / "bad"
    result = CliRunner().invoke(app, ["plan", *args, "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert field in result.output
    assert "Traceback" not in result.output
    assert not (out / "trajectory.csv").exists()


def test_malformed_plan_file_via_subprocess_has_no_traceback(tmp_path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("footsteps:\n  - {side: left, x: 0}\n")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "zmpwalk",
            "plan",
            "--footsteps",
            str(bad),
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr + proc.stdout
    assert "missing 'y'" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o" / "trajectory.csv").exists()


def test_plot_redraws_a_runs_figure_from_its_files(tmp_path) -> None:
    out = tmp_path / "run"
    runner = CliRunner()
    assert runner.invoke(app, ["plan", "--steps", "2", "--out", str(out)]).exit_code == 0
    (out / "plan.png").unlink()
    result = runner.invoke(app, ["plot", str(out)])
    assert result.exit_code == 0, result.output
    assert (out / "plan.png").stat().st_size > 10_000
    assert sorted(p.name for p in out.iterdir()) == ["plan.png", "summary.json", "trajectory.csv"]
    assert runner.invoke(app, ["plot", str(tmp_path / "none")]).exit_code == 2
