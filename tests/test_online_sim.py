"""Online walking in MuJoCo and on the command line: velocity commands the walking QP steps to."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from zmpwalk.cli import app
from zmpwalk.online.commands import Command, CommandSchedule
from zmpwalk.online.source import OnlineWalk
from zmpwalk.pattern import PatternConfig
from zmpwalk.pipeline import RunSettings, simulate_run
from zmpwalk.results.files import read_csv

SCHEDULE = CommandSchedule(
    [
        Command(0.0, 0.3, 0.0, 0.0),
        Command(3.0, 0.0, 0.0, 0.0),
        Command(4.5, -0.2, 0.0, 0.0),
        Command(7.0, 0.0, 0.0, 0.3),
        Command(9.5, 0.0, 0.1, 0.0),
    ]
)


@pytest.mark.parametrize(
    ("commands", "duration"),
    [
        (CommandSchedule.constant(0.3, 0.0, 0.0), 10.0),
        (CommandSchedule.constant(0.0, 0.1, 0.0), 10.0),
        (CommandSchedule.constant(0.0, 0.0, 0.3), 10.0),
        (SCHEDULE, 12.0),
    ],
    ids=["vx", "vy", "wz", "schedule"],
)
def test_the_robot_walks_the_command_and_ends_where_planned(bundled, commands, duration) -> None:
    desc = bundled.description
    cfg = PatternConfig(com_height=desc.com_height, sole=desc.soles["left"].shape)
    run = simulate_run(
        OnlineWalk(commands, duration), RunSettings(pattern=cfg, video=False), bundled
    )
    assert not run.log.fell
    planned = run.pattern.com[-1, :2]
    travelled = np.sum(np.linalg.norm(np.diff(run.pattern.com[:, :2], axis=0), axis=1))
    miss = np.linalg.norm(run.log.com_true[-1, :2] - planned)
    # where it ends, against the planned path's length (a turn in place has a short one)
    assert miss <= 0.15 * max(travelled, 0.1), (miss, travelled)
    inside = run.log.inside_margin[np.isfinite(run.log.inside_margin)]
    assert np.mean(inside > 0) > 0.95


def test_cli_walks_online_and_reports_the_online_block(tmp_path) -> None:
    out = tmp_path / "plan"
    result = CliRunner().invoke(
        app, ["plan", "--velocity", "0.3,0,0", "--duration", "6", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    online = summary["online"]
    assert online["n_replans"] >= 55  # every 0.1 s over 6 s
    assert online["min_zmp_margin"] > 0
    # the pattern's ZMP is the walker's plan itself: no tracking error is printed (it
    # read 0.00 mm); the margin of that plan is
    assert "tracking error" not in result.output
    assert "smallest planned ZMP margin" in result.output
    rows = (out / "footsteps.csv").read_text().splitlines()
    assert rows[0] == "t_land,side,x,y,yaw"
    assert len(rows) - 1 == online["n_landings"] == len(summary["inputs"]["plan"]["footsteps"]) - 2


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("t,vx,vy,wz\n0,0.3,0,0\n1,abc,0,0\n", ("row 3", "vx")),
        ("t,vx,vy\n0,0.3,0\n", ("wz",)),
    ],
)
def test_malformed_commands_file_names_row_and_column(tmp_path, text, words) -> None:
    path = tmp_path / "cmd.csv"
    path.write_text(text)
    result = CliRunner().invoke(
        app, ["plan", "--commands", str(path), "--out", str(tmp_path / "o")]
    )
    assert result.exit_code == 2, result.output
    for word in words:
        assert word in result.output
    assert not (tmp_path / "o").exists()


def test_a_schedule_starting_later_stands_until_its_first_row(tmp_path) -> None:
    """Rows at t = 2 s and later: the feet stay where they stand for 2 s, then walk;
    the walk is the one of a schedule that says zero from t = 0 (trajectory.csv)."""
    late, explicit = tmp_path / "late.csv", tmp_path / "explicit.csv"
    late.write_text("t,vx,vy,wz\n2,0.2,0,0\n")
    explicit.write_text("t,vx,vy,wz\n0,0,0,0\n2,0.2,0,0\n")
    tables = {}
    for path in (late, explicit):
        out = tmp_path / path.stem
        args = ["plan", "--commands", str(path), "--duration", "4", "--out", str(out)]
        result = CliRunner().invoke(app, args)
        assert result.exit_code == 0, result.output
        tables[path.stem] = read_csv(out / "trajectory.csv")
    names, late_rows = tables["late"]
    assert tables["explicit"][0] == names
    np.testing.assert_array_equal(late_rows, tables["explicit"][1])
    t = late_rows[:, names.index("t")]
    feet = late_rows[:, [names.index(c) for c in ("left_x", "left_y", "right_x", "right_y")]]
    assert np.ptp(feet[t <= 2.0], axis=0).max() == 0.0  # standing until the first row
    assert np.ptp(feet[:, [0, 2]], axis=0).min() > 0.1  # then both feet walk forward


def test_a_command_beyond_the_step_limits_is_refused_with_the_maximum(tmp_path) -> None:
    result = CliRunner().invoke(app, ["plan", "--velocity", "2,0,0", "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert "--velocity" in result.output
    from zmpwalk.robots import load_description

    vx_max = load_description("bundled").max_step_length / (0.7 + 0.1)  # per step period
    assert f"{vx_max:.3g}" in result.output.replace("\n", "")


def test_qp_controller_on_a_fixed_plan(tmp_path) -> None:
    out = tmp_path / "qp"
    result = CliRunner().invoke(
        app, ["plan", "--steps", "3", "--controller", "qp", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["inputs"]["controller"]["name"] == "qp"


@pytest.mark.parametrize(("vx", "wz"), [(0.3, 0.0), (0.0, 0.6)])
def test_the_summary_reports_the_simulated_velocity(bundled, vx, wz) -> None:
    """Forward, and turning past pi within the measured strides."""
    from zmpwalk.results.summary import run_summary

    desc = bundled.description
    cfg = PatternConfig(com_height=desc.com_height, sole=desc.soles["left"].shape)
    walk = OnlineWalk(CommandSchedule.constant(vx, 0.0, wz), 10.0 if wz else 8.0)
    run = simulate_run(walk, RunSettings(pattern=cfg, video=False), bundled)
    segment = run_summary(run, bundled, "walk").online.velocity[0]
    log = run.log
    a, b = np.searchsorted(log.t, [segment.t_start, segment.t_end])
    span = log.t[b] - log.t[a]
    # the same means from the positions and MuJoCo's sole sites, not the recorded
    # velocities or the base: x travelled, and the soles' yaw summed tick to tick
    dx = (log.com_true[b, 0] - log.com_true[a, 0]) / span
    turn = np.diff(log.soles[a : b + 1, :, 2], axis=0)
    turned = float(np.mean(np.sum((turn + np.pi) % (2 * np.pi) - np.pi, axis=0)))
    if vx:
        assert segment.simulated["vx"] == pytest.approx(dx, rel=0.02)
        assert segment.simulated["vx"] == pytest.approx(vx, rel=0.1)
    else:
        assert turned > 1.2 * np.pi
        assert segment.simulated["wz"] == pytest.approx(turned / span, rel=0.03)
        assert segment.simulated["wz"] == pytest.approx(wz, rel=0.1)


def test_an_online_walk_stops_and_rests_after_its_command(bundled) -> None:
    """After ``duration`` under 0.3 m/s the walk stops: the last footprints side by side,
    step_width apart, the CoM of MuJoCo at rest above their midpoint; without ``stop``
    it ends mid-stride at ``duration``, the CoM still at speed."""
    desc = bundled.description
    cfg = PatternConfig(com_height=desc.com_height, sole=desc.soles["left"].shape)
    walk = OnlineWalk(CommandSchedule.constant(0.3, 0.0, 0.0), 5.0)
    assert walk.total_duration == pytest.approx(5.0 + 3 * 0.8 + 1.0)
    run = simulate_run(walk, RunSettings(pattern=cfg, video=False), bundled)
    assert not run.log.fell
    assert run.log.t[-1] == pytest.approx(walk.total_duration)
    g = run.pattern.gait
    left, right = g.left_foot[-1], g.right_foot[-1]
    assert left[0] == pytest.approx(right[0], abs=0.02)
    assert left[1] - right[1] == pytest.approx(walk.qp.step_width, abs=0.02)
    assert str(g.phase[-1]) == "double"
    # at rest for the last second: MuJoCo's CoM moves less than 1 cm over the feet midpoint
    last = run.log.t >= run.log.t[-1] - 1.0
    com = run.log.com_true[last, :2]
    assert np.ptp(com, axis=0).max() < 0.01
    np.testing.assert_allclose(com[-1], 0.5 * (left[:2] + right[:2]), atol=0.03)
    plain = simulate_run(walk.replace(stop=False), RunSettings(pattern=cfg, video=False), bundled)
    assert plain.log.t[-1] == pytest.approx(5.0)
    assert np.linalg.norm(plain.pattern.com_vel[-1, :2]) > 0.1


def test_a_command_schedule_that_ends_at_rest_adds_no_stop() -> None:
    walk = OnlineWalk(CommandSchedule([Command(0.0, 0.3, 0.0, 0.0), Command(4.0, 0, 0, 0)]), 6.0)
    assert walk.stopping == 0.0 and walk.total_duration == 6.0
    moving = OnlineWalk(SCHEDULE, 11.0)
    rows = moving.schedule().rows
    assert rows[-1] == Command(11.0, 0.0, 0.0, 0.0)
    assert [r.t for r in rows[:-1]] == [r.t for r in SCHEDULE.rows if r.t < 11.0]


def test_commands_too_short_to_measure_say_so(tmp_path) -> None:
    """Commands held 1.5-3 s: none lasts its two settling steps and a stride (3.2 s at
    the default timing), so no tracking figure is measured, and the console says why
    instead of printing nothing."""
    commands = tmp_path / "short.csv"
    commands.write_text("t,vx,vy,wz\n0,0.3,0,0\n3,0,0,0\n4.5,-0.2,0,0\n7,0,0,0.3\n9.5,0,0.1,0\n")
    out = tmp_path / "plan"
    result = CliRunner().invoke(
        app, ["plan", "--commands", str(commands), "--duration", "12", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert json.loads((out / "summary.json").read_text())["online"]["velocity"] == []
    assert "no command held for its settling steps and a whole stride" in result.output


def test_the_example_schedule_is_tracked(tmp_path) -> None:
    """examples/commands.csv (the README's) holds each command 4 s: the three after the
    start are measured (from their own t on), each within 5 % of its command in the plan."""
    import csv

    commands = Path(__file__).resolve().parents[1] / "examples" / "commands.csv"
    with open(commands, newline="") as fh:
        rows = [[float(v) for v in r] for r in list(csv.reader(fh))[1:]]
    out = tmp_path / "plan"
    args = ["plan", "--commands", str(commands), "--duration", "16", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    measured = json.loads((out / "summary.json").read_text())["online"]["velocity"]
    assert len(measured) == 3
    for m, row in zip(measured, rows[1:], strict=True):
        commanded = [m["commanded"][k] for k in ("vx", "vy", "wz")]
        achieved = np.array([m["achieved"][k] for k in ("vx", "vy", "wz")])
        np.testing.assert_allclose(commanded, row[1:], atol=1e-12)
        assert m["t_start"] >= row[0]
        assert np.abs(achieved - row[1:]).max() <= 0.05 * max(abs(v) for v in row[1:]), m
