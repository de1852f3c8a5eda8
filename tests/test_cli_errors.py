"""Bad input and interrupted runs: one line, exit code 2, no traceback, nothing left behind."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from zmpwalk.cli import app
from zmpwalk.results.files import read_csv

BUNDLED_URDF = (
    Path(__file__).parents[1] / "src" / "zmpwalk" / "robots" / "bundled" / "humanoid.urdf"
)
EXAMPLES = Path(__file__).parents[1] / "examples"


def zmpwalk(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """Run the real command line in a subprocess."""
    return subprocess.run(
        [sys.executable, "-m", "zmpwalk", *args],
        capture_output=True,
        text=True,
        check=False,
        env={**os.environ, **(env or {})},
    )


def assert_refused(proc: subprocess.CompletedProcess[str], *words: str) -> None:
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stdout + proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == errors[0]
    for word in words:
        assert word in errors[0], errors[0]


@pytest.mark.parametrize("group", [[], ["robot"]], ids=["zmpwalk", "robot"])
def test_a_group_called_bare_prints_its_usage_not_an_error(group) -> None:
    """'zmpwalk' alone printed 'error: Usage: ...'."""
    proc = zmpwalk(*group)
    assert proc.returncode == 2 and "error:" not in proc.stderr
    assert proc.stderr.startswith(f"Usage: zmpwalk {' '.join(group)}".rstrip() + " [OPTIONS]")
    assert "Commands:" in proc.stderr


def test_out_naming_a_file_is_refused(tmp_path) -> None:
    target = tmp_path / "a_file"
    target.write_text("mine")
    assert_refused(zmpwalk("plan", "--steps", "2", "--out", str(target)), "--out", "not a folder")
    assert target.read_text() == "mine"


def test_out_unwritable_or_empty_is_refused(tmp_path) -> None:
    assert_refused(zmpwalk("plan", "--steps", "2", "--out", "/proc/x"), "--out", "cannot write")
    before = set(os.listdir(tmp_path))
    proc = subprocess.run(
        [sys.executable, "-m", "zmpwalk", "plan", "--steps", "2", "--out", ""],
        capture_output=True, text=True, check=False, cwd=tmp_path,
    )  # fmt: skip
    assert_refused(proc, "--out", "empty")
    assert set(os.listdir(tmp_path)) == before


def test_binary_footsteps_file_is_refused(tmp_path) -> None:
    bad = tmp_path / "steps.yaml"
    bad.write_bytes(bytes(range(256)) * 4)
    out = tmp_path / "o"
    assert_refused(zmpwalk("plan", "--footsteps", str(bad), "--out", str(out)), "UTF-8")
    assert not out.exists()


@pytest.mark.parametrize(
    ("value", "controller", "bound"),
    [
        ("-0.7", "preview", "must be > 0"),
        ("0.75", "qp", "must be a whole multiple of sampling_period"),
    ],
)
def test_a_footsteps_files_timing_error_names_its_field_not_a_flag(
    tmp_path, value, controller, bound
) -> None:
    """With --footsteps the timing is the file's (--single-support is refused there): an
    error names ``timing.single_support`` of that file."""
    plan = tmp_path / "steps.yaml"
    text = (EXAMPLES / "footsteps.yaml").read_text()
    assert "single_support: 0.7 " in text
    plan.write_text(text.replace("single_support: 0.7 ", f"single_support: {value} "))
    out = tmp_path / "o"
    args = ["--footsteps", str(plan), "--controller", controller, "--out", str(out)]
    proc = zmpwalk("plan", *args)
    assert_refused(proc, f"{plan}: timing.single_support: {bound}", value)
    assert "--single-support" not in proc.stderr
    assert not out.exists()


def test_a_urdf_given_as_robot_says_a_description_is_needed(tmp_path) -> None:
    proc = zmpwalk("plan", "--robot", str(BUNDLED_URDF), "--out", str(tmp_path / "o"))
    assert_refused(proc, "URDF", "description YAML")


@pytest.mark.parametrize(
    ("edit", "words"),
    [
        (("urdf: humanoid.urdf", "urdf: humanoid2.urdf"),
         ("--robot: robot.yaml: urdf:", "humanoid2.urdf does not exist")),
        (("end_frame: left_sole", "end_frame: left_hand"),
         ("--robot: robot.yaml: limbs: no limb's end_frame is the left sole 'left_sole' "
          "(soles.left.frame)",)),
    ],
    ids=["urdf", "leg-end-frame"],
)  # fmt: skip
def test_a_description_error_names_the_flag_the_file_and_its_key(tmp_path, edit, words) -> None:
    """They read 'robot.yaml.urdf: ...' (a file of that name) and 'soles.left.frame: no
    limb ends at ...' (no file, and the limbs' key at fault unnamed)."""
    desc = (BUNDLED_URDF.parent / "humanoid.yaml").read_text()
    assert edit[0] in desc
    (tmp_path / "humanoid.urdf").symlink_to(BUNDLED_URDF)  # (the copy sits elsewhere)
    bad = tmp_path / "robot.yaml"
    bad.write_text(desc.replace(*edit, 1))
    out = tmp_path / "o"
    proc = zmpwalk("plan", "--robot", str(bad), "--steps", "2", "--out", str(out))
    assert_refused(proc, *words)
    assert not out.exists()


def test_a_wrong_sole_frame_names_the_sole_field(tmp_path) -> None:
    desc = (BUNDLED_URDF.parent / "humanoid.yaml").read_text()
    bad = tmp_path / "robot.yaml"
    bad.write_text(
        desc.replace("urdf: humanoid.urdf", f"urdf: {BUNDLED_URDF}").replace(
            "{frame: left_sole,", "{frame: left_sol,"
        )
    )
    proc = zmpwalk("plan", "--robot", str(bad), "--steps", "2", "--out", str(tmp_path / "o"))
    assert_refused(proc, "soles.left.frame", "did you mean 'left_sole'")


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["plan", "--standing", "1e6"], ("error: --standing: a run of", "memory", "samples")),
        (["stand", "--duration", "1e9"], ("error: --duration: a run of 1e+09 s", "memory")),
        (["plan", "--steps", "100000"], ("error: --steps: a run of", "memory")),
    ],
)
def test_runs_that_would_not_fit_in_memory_are_refused(tmp_path, args, words) -> None:
    proc = zmpwalk(*args, "--out", str(tmp_path / "o"), env={"ZMPWALK_MEMORY_LIMIT": "1G"})
    assert_refused(proc, *words)
    assert not (tmp_path / "o").exists()


def test_one_push_is_one_push_not_one_pushes(tmp_path) -> None:
    result = CliRunner().invoke(
        app, ["stand", "--push-time", "1", "--push-time", "2", "--push-impulse", "3",
              "--out", str(tmp_path / "o")],
    )  # fmt: skip
    assert result.exit_code == 2
    assert "2 pushes, 1 given" in result.output


def test_a_full_disk_is_one_line_and_leaves_nothing(tmp_path, monkeypatch) -> None:
    """A write that fails for want of space (ENOSPC, raised here by the summary's writer)
    removes the staged files and the folder the run made, and names --out."""
    import errno

    import zmpwalk.results.files as files

    def full(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(files, "write_json", full)
    out = tmp_path / "new" / "o"
    result = CliRunner().invoke(app, ["plan", "--steps", "2", "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert "--out: cannot write the results in" in result.output
    assert "No space left on device" in result.output and "Traceback" not in result.output
    assert not (tmp_path / "new").exists()


def test_a_step_at_the_length_limit_plans(tmp_path) -> None:
    from zmpwalk.robots import load_description

    limit = load_description("bundled").max_step_length
    runner = CliRunner()
    args = ["plan", "--steps", "2", "--out", str(tmp_path)]
    assert runner.invoke(app, [*args, "--step-length", f"{limit}"]).exit_code == 0
    refused = runner.invoke(app, [*args, "--step-length", f"{limit + 0.001}"])
    assert refused.exit_code == 2
    assert "max_step_length" in refused.output


def test_plan_without_robot_equals_the_bundled_robots_pattern(tmp_path) -> None:
    runner = CliRunner()
    for name, extra in (("bare", []), ("robot", ["--robot", "bundled"])):
        result = runner.invoke(app, ["plan", "--steps", "2", *extra, "--out", str(tmp_path / name)])
        assert result.exit_code == 0, result.output
    bare_names, bare = read_csv(tmp_path / "bare" / "trajectory.csv")
    robot_names, robot = read_csv(tmp_path / "robot" / "trajectory.csv")
    assert bare_names == robot_names
    np.testing.assert_array_equal(bare, robot)


def test_reusing_an_output_folder_replaces_the_earlier_run(tmp_path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    for stale in ("sim.csv", "walk.png", "walk.gif", "summary.json"):
        (out / stale).write_text("an earlier walk")
    (out / "notes.txt").write_text("the user's own file")
    result = CliRunner().invoke(app, ["plan", "--steps", "2", "--out", str(out)])
    assert result.exit_code == 0, result.output
    names = sorted(p.name for p in out.iterdir())
    assert names == ["notes.txt", "plan.png", "summary.json", "trajectory.csv"]
    assert json.loads((out / "summary.json").read_text())["command"] == "plan"


def test_a_folder_of_no_earlier_run_keeps_the_users_files_of_result_names(tmp_path) -> None:
    """Without an earlier run's summary.json the files are the user's: only the run's own
    names are written, a report.html or walk.mp4 of theirs stays."""
    out = tmp_path / "mine"
    out.mkdir()
    for name in ("report.html", "walk.mp4"):
        (out / name).write_text("the user's own")
    result = CliRunner().invoke(app, ["plan", "--steps", "2", "--out", str(out)])
    assert result.exit_code == 0, result.output
    for name in ("report.html", "walk.mp4"):
        assert (out / name).read_text() == "the user's own"
    assert (out / "trajectory.csv").is_file()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_ctrl_c_mid_run_leaves_no_result(tmp_path, sig) -> None:
    # compile (and cache on disk) numba's kernels first, so that the signal lands in the
    # child's closed loop: on a clean clone this is the suite's first simulation, and a
    # signal during numba's compilation is not the case under test
    warm = ["walk", "--steps", "1", "--no-video", "--no-report", "--out", str(tmp_path / "w")]
    assert CliRunner().invoke(app, warm).exit_code == 0
    out = tmp_path / "walk"
    proc = subprocess.Popen(
        [sys.executable, "-m", "zmpwalk", "walk", "--steps", "100", "--no-video", "--out", str(out)],
        stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
        # a run started in the background by a shell inherits SIGINT ignored (POSIX), and
        # Python then keeps it ignored: the user's Ctrl-C reaches a foreground run
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    assert proc.stderr is not None
    deadline = time.monotonic() + 120
    for line in proc.stderr:
        if "simulation" in line or time.monotonic() > deadline:
            break
    time.sleep(1.0)  # well inside the closed loop (100 steps: ~8 s at ~10x real time)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig, err[-2000:]  # (the shell's convention: 130, 143)
    assert "Traceback" not in err
    assert not out.exists() or not list(out.iterdir())  # no staging folder left either


def test_the_robots_max_step_width_bounds_commands_and_footsteps(tmp_path) -> None:
    """A description's max_step_width (0.3 m here, the bundled robot's legs otherwise) is
    the plan's lateral limit on the command line: the online vy limit is
    (0.3 - 0.13) / (2 x 0.8 s) = 0.10625 m/s (soles side by side 0.12 m apart plus the
    walker's 0.01 m sole_margin), and a footprint 0.35 m out is refused."""
    import yaml

    from zmpwalk.robots import BUNDLED

    data = yaml.safe_load(BUNDLED.read_text())
    data["urdf"] = str(BUNDLED_URDF)
    data["max_step_width"] = 0.3
    robot = tmp_path / "narrow.yaml"
    robot.write_text(yaml.safe_dump(data))
    runner = CliRunner()
    args = ["plan", "--robot", str(robot), "--duration", "3"]
    ok = runner.invoke(app, [*args, "--velocity", "0,0.10,0", "--out", str(tmp_path / "a")])
    assert ok.exit_code == 0, ok.output
    refused = runner.invoke(app, [*args, "--velocity", "0,0.11,0", "--out", str(tmp_path / "b")])
    assert refused.exit_code == 2
    assert "vy" in refused.output and "0.1062" in refused.output.replace("\n", "")
    assert not (tmp_path / "b").exists()
    plan = tmp_path / "wide.yaml"
    plan.write_text(
        "footsteps:\n  - {side: left, x: 0, y: 0.1}\n  - {side: right, x: 0, y: -0.1}\n"
        "  - {side: left, x: 0, y: 0.25}\n  - {side: right, x: 0, y: 0.05}\n"
    )
    wide = runner.invoke(
        app, ["plan", "--robot", str(robot), "--footsteps", str(plan), "--out", str(tmp_path / "c")]
    )
    assert wide.exit_code == 2
    assert "exceeds max_step_width 0.3 m" in wide.output


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--velocity", "0.1,0,0", "--steps", "4"], ["--steps: an online walk places"]),
        (["--velocity", "0.1,0,0", "--controller", "mpc"], ["--controller: an online walk"]),
        (["--velocity", "0.1,0,0", "--np", "100"], ["--np: sets --controller mpc"]),
        (["--np", "100"], ["--np: sets --controller mpc, unused by --controller preview"]),
        (["--controller", "qp", "--preview-time", "1"], ["--preview-time: sets --controller"]),
        (["--footsteps", str(EXAMPLES / "footsteps.yaml"), "--turn", "10"], ["file gives the"]),
        (
            ["--footsteps", str(EXAMPLES / "footsteps.yaml"), "--single-support", "1"],
            ["error: --single-support: the footsteps file gives"],
        ),
        (["--footsteps", str(EXAMPLES / "footsteps.yaml"), "--standing", "3"], ["--standing:"]),
        (["--velocity", "0.1,0,0", "--standing", "3"], ["--standing: an online walk"]),
        (["--no-stop"], ["--stop: sets an online walk", "--no-stop"]),
        (["--footsteps", str(EXAMPLES / "footsteps.yaml"), "--no-stop"], ["--stop: sets an"]),
        (
            ["--robot", "bundled", "--velocity", "0.1,0,0", "--multibody-correction"],
            ["--multibody-correction: corrects the pattern of a linear tracker"],
        ),
        (
            ["--robot", "bundled", "--controller", "qp", "--multibody-correction"],
            ["--multibody-correction: corrects"],
        ),
    ],
)
def test_options_the_walk_would_not_use_are_refused(tmp_path, args, words) -> None:
    """An option with no effect on the run asked for (the tracker of another --controller,
    the step generator's with a footsteps file or an online walk) is refused, not ignored."""
    out = tmp_path / "o"
    assert_refused(zmpwalk("plan", *args, "--out", str(out)), *words)
    assert not out.exists()


def test_a_robot_description_that_is_not_yaml_is_one_line(tmp_path) -> None:
    robot = tmp_path / "robot.yaml"
    robot.write_text("name: x\nurdf: [1\n")
    proc = zmpwalk("walk", "--robot", str(robot), "--out", str(tmp_path / "o"))
    assert_refused(proc, "is not valid YAML (line 3, column 1: expected ',' or ']'")


def test_a_video_format_without_a_video_is_refused(tmp_path) -> None:
    out = tmp_path / "o"
    args = ["stand", "--duration", "0.3", "--no-video", "--video-format", "gif", "--out"]
    assert_refused(zmpwalk(*args, str(out)), "--video-format: sets the video's format")
    assert not out.exists()


def test_recovery_steps_asked_of_a_footstep_walk_are_refused(tmp_path) -> None:
    """A walk of footsteps follows its plan (preview control): --stepping there is refused;
    --no-stepping holds (the ankle alone) and runs, as on a stand or an online walk."""
    out = tmp_path / "o"
    words = ["--stepping: recovery steps are the live walker's", "drop --stepping"]
    assert_refused(zmpwalk("walk", "--steps", "1", "--stepping", "--out", str(out)), *words)
    assert not out.exists()
    args = ["walk", "--steps", "1", "--no-stepping", "--no-video", "--no-report", "--out"]
    result = CliRunner().invoke(app, [*args, str(out)])
    assert result.exit_code == 0, result.output
    two = tmp_path / "two.yaml"  # two footprints: a stand, which the live walker runs
    two.write_text("footsteps:\n  - {side: left, x: 0, y: 0.1}\n  - {side: right, x: 0, y: -0.1}\n")
    args = ["walk", "--footsteps", str(two), "--stepping", "--no-video", "--no-report", "--out"]
    result = CliRunner().invoke(app, [*args, str(tmp_path / "two")])
    assert result.exit_code == 0, result.output


def test_the_options_an_online_walk_uses_are_accepted(tmp_path) -> None:
    """The walking QP's --qp-* settings, --controller qp (the same QP), the step timing and
    width, --no-stop: an online walk uses them all."""
    args = ["plan", "--velocity", "0.1,0,0", "--duration", "1", "--controller", "qp",
            "--qp-horizon", "20", "--single-support", "0.6", "--step-width", "0.22",
            "--no-stop", "--out", str(tmp_path / "o")]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output


def test_robot_init_never_writes_over_its_urdf_or_into_a_folder(tmp_path) -> None:
    urdf = tmp_path / "robot.urdf"
    urdf.write_bytes(BUNDLED_URDF.read_bytes())
    assert_refused(zmpwalk("robot", "init", str(urdf), "--out", str(urdf)), "URDF itself")
    assert urdf.read_bytes() == BUNDLED_URDF.read_bytes()
    assert_refused(zmpwalk("robot", "init", str(urdf), "--out", str(tmp_path)), "is a folder")
    (tmp_path / "file").write_text("")
    bad = tmp_path / "file" / "x.yaml"
    assert_refused(zmpwalk("robot", "init", str(urdf), "--out", str(bad)), "is not a folder")
    missing = tmp_path / "nowhere" / "x.yaml"
    assert_refused(
        zmpwalk("robot", "init", str(urdf), "--out", str(missing)), "--out: ", "does not exist"
    )
    assert_refused(
        zmpwalk("robot", "init", str(urdf), "--package-dir", str(tmp_path / "nowhere")),
        "--package-dir",
        "does not exist",
    )
    assert not (tmp_path / "nowhere").exists()
    legless = tmp_path / "one.urdf"
    legless.write_text('<robot name="one"><link name="a"/></robot>')
    assert_refused(
        zmpwalk("robot", "init", str(legless), "--out", str(tmp_path / "o.yaml")), "no legs"
    )


def test_files_that_are_not_text_are_refused_naming_them(tmp_path) -> None:
    junk = tmp_path / "junk.csv"
    junk.write_bytes(bytes(range(128, 256)) * 3)
    out = str(tmp_path / "o")
    assert_refused(zmpwalk("plan", "--commands", str(junk), "--out", out), "not a UTF-8")
    assert_refused(zmpwalk("robot", "check", str(junk)), "not a UTF-8")
    assert_refused(zmpwalk("sweep", str(junk), "--out", out), "not a UTF-8")
    assert not (tmp_path / "o").exists()


def test_a_walking_qp_period_of_one_tick_plans(tmp_path) -> None:
    """T = dt: no tick lies inside the first period, its sample constraint is the bound
    (dt 0.01 s: a horizon of one 0.8 s step is then 80 samples, inside N's bound of 100)."""
    result = CliRunner().invoke(
        app,
        ["plan", "--velocity", "0.1,0,0", "--duration", "2", "--dt", "0.01",
         "--qp-sampling-period", "0.01", "--qp-horizon", "80", "--out", str(tmp_path / "o")],
    )  # fmt: skip
    assert result.exit_code == 0, result.output


def test_a_servo_stiffness_past_the_physics_steps_stability_is_refused(tmp_path) -> None:
    """kp = 1e12 N m/rad made MuJoCo diverge (NaN in sim.csv, a fall, exit 0): refused
    before the simulation with the bound of the lightest joint and nothing written."""
    out = tmp_path / "o"
    proc = zmpwalk("walk", "--steps", "2", "--no-video", "--servo-kp", "1e12", "--out", str(out))
    assert_refused(proc, "--servo-kp", "must be <=", "physics step")
    assert not out.exists()


def test_a_description_key_with_a_typo_is_refused_with_the_nearest_key(tmp_path) -> None:
    """A misspelt setting would fall back to the derived one without a word."""
    from zmpwalk.robots import BUNDLED

    text = BUNDLED.read_text().replace("max_step_length:", "max_step_lenght:")
    text = text.replace("urdf: humanoid.urdf", f"urdf: {BUNDLED_URDF}")
    (tmp_path / "typo.yaml").write_text(text)
    proc = zmpwalk("robot", "check", str(tmp_path / "typo.yaml"))
    assert_refused(proc, "unknown key 'max_step_lenght'", "did you mean 'max_step_length'")


def test_yaml_exponents_are_numbers_in_footstep_files(tmp_path) -> None:
    """PyYAML reads 1e0 (no dot) as a string: a footsteps file may still write it."""
    plan = tmp_path / "plan.yaml"
    plan.write_text(
        "timing: {initial_standing: 1e0}\nfootsteps:\n  - {side: left, x: 0, y: 1e-1}\n"
        "  - {side: right, x: 0, y: -1e-1}\n  - {side: left, x: 1e-1, y: 1e-1}\n"
    )
    result = CliRunner().invoke(
        app, ["plan", "--footsteps", str(plan), "--out", str(tmp_path / "o")]
    )
    assert result.exit_code == 0, result.output


def test_plot_report_and_view_refuse_a_folder_that_is_not_one_run(tmp_path) -> None:
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    for name in ("sweep.json", "summary.json", "results.csv"):
        (sweep / name).write_text("{}")
    damaged = tmp_path / "damaged"
    damaged.mkdir()
    (damaged / "trajectory.csv").write_text("t\n0\n")
    (damaged / "summary.json").write_text("{bad")
    for command in ("plot", "report", "view"):
        assert_refused(zmpwalk(command, str(sweep)), "a sweep's folder")
        assert_refused(zmpwalk(command, str(damaged)), "not readable JSON")
    assert_refused(zmpwalk("plot", str(tmp_path / "nowhere")), "nowhere is not a folder")


def test_plot_and_report_refuse_a_damaged_run_folder_in_one_line(tmp_path) -> None:
    """A walk's folder without its sim.csv, with a text cell in it or a row longer than
    its header (a cell inserted, the columns after it shifted), or whose summary.json
    lacks the entries every run's summary holds: one line naming the file, exit 2, as
    for a folder without summary.json."""
    import shutil

    run = tmp_path / "run"
    proc = zmpwalk("walk", "--steps", "1", "--no-video", "--no-report", "--out", str(run))
    assert proc.returncode == 0, proc.stderr
    width = len((run / "sim.csv").read_text().splitlines()[0].split(","))
    cases = {
        "no sim": "holds no sim.csv",
        "text cell": "sim.csv: line 4, column t: 'abc' is not",
        "long row": f"sim.csv: line 5 has {width + 1} cells, its header {width}",
    }
    for name in cases:
        shutil.copytree(run, tmp_path / name)
    (tmp_path / "no sim" / "sim.csv").unlink()
    sim = tmp_path / "text cell" / "sim.csv"
    lines = sim.read_text().splitlines()
    lines[3] = ",".join(["abc", *lines[3].split(",")[1:]])
    sim.write_text("\n".join(lines) + "\n")
    sim = tmp_path / "long row" / "sim.csv"
    lines = sim.read_text().splitlines()
    cells = lines[4].split(",")
    lines[4] = ",".join([cells[0], "0.5", *cells[1:]])  # a cell inserted: the rest shift
    sim.write_text("\n".join(lines) + "\n")
    for command in ("plot", "report"):
        for name, words in cases.items():
            assert_refused(zmpwalk(command, str(tmp_path / name)), words)
    (run / "summary.json").write_text('{"command": "walk"}')
    for command in ("plot", "report"):  # (report wrote a page of it)
        assert_refused(zmpwalk(command, str(run)), "summary.json: no 'pattern' entry")


def test_an_errors_unit_in_brackets_reaches_the_terminal(tmp_path) -> None:
    """rich read '[s]' as a style tag and dropped it ('must be > 0 , got 0')."""
    proc = zmpwalk("plan", "--single-support", "0", "--out", str(tmp_path / "o"))
    assert_refused(proc, "must be > 0 [s], got 0")


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--single-support", "0.001"], ("--single-support", ">= dt = 0.005 s", "0.001")),
        (["--dt", "0.01", "--double-support", "0.006"], ("--double-support", ">= dt = 0.01 s")),
    ],
    ids=["single-support", "double-support"],
)  # fmt: skip
def test_a_phase_shorter_than_a_sample_is_refused(tmp_path, args, words) -> None:
    """A 1 ms single support at 5 ms samples planned a swing no sample saw."""
    out = tmp_path / "o"
    assert_refused(zmpwalk("plan", "--steps", "2", *args, "--out", str(out)), *words)
    assert not out.exists()


def test_a_qp_backend_that_is_not_installed_is_one_line(tmp_path) -> None:
    """osqp is offered by --qp-backend but not installed by zmpwalk[test]: qpsolvers'
    SolverNotFound traceback, exit 1."""
    import importlib.util

    if importlib.util.find_spec("osqp") is not None:
        pytest.skip("osqp is installed here")
    for args in (["plan", "--controller", "qp"], ["walk", "--velocity", "0.2,0,0"]):
        out = tmp_path / args[0]
        proc = zmpwalk(*args, "--qp-backend", "osqp", "--out", str(out))
        assert_refused(proc, "--qp-backend", "'osqp' is not installed", "pip install osqp")
        assert not out.exists()


def test_a_command_file_row_past_the_limits_names_the_file(tmp_path) -> None:
    commands = tmp_path / "cmd.csv"
    commands.write_text("t,vx,vy,wz\n0,0.1,0,0\n2,0,0.9,0\n")
    proc = zmpwalk("plan", "--commands", str(commands), "--out", str(tmp_path / "o"))
    assert_refused(proc, str(commands), "t = 2 s", "vy_max")


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--controller", "mpc", "--np", "60000", "--nc", "60000", "--nl", "60000"],
         ("--np", "[1, 4000]")),
        (["--preview-time", "1e9"], ("--preview-time", "(0, 20]")),
    ],
    ids=["mpc-horizon", "preview-time"],
)  # fmt: skip
def test_a_controller_horizon_too_long_for_memory_is_refused(tmp_path, args, words) -> None:
    """Np = 60000 allocated 27 GiB and a 1e9 s preview 1.5 TiB (tracebacks)."""
    proc = zmpwalk("plan", "--steps", "2", *args, "--out", str(tmp_path / "o"))
    assert_refused(proc, *words)


def test_a_failed_run_into_new_nested_folders_leaves_none(tmp_path) -> None:
    """Refused at the joint resolution (after the output folder was made): the folders
    the run created, parents included, are removed again."""
    out = tmp_path / "nest" / "a" / "b"
    proc = zmpwalk(
        "walk", "--steps", "2", "--no-video", "--single-support", "0.05", "--double-support",
        "0.01", "--out", str(out),
    )  # fmt: skip
    assert_refused(proc, "joint velocity limits")
    assert not (tmp_path / "nest").exists()


def test_sweep_out_naming_a_file_is_refused(tmp_path) -> None:
    target = tmp_path / "a_file"
    target.write_text("mine")
    spec = Path(__file__).parents[1] / "examples" / "sweep.yaml"
    assert_refused(zmpwalk("sweep", str(spec), "--out", str(target)), "--out", "not a folder")
    assert target.read_text() == "mine"


def test_a_server_host_that_is_not_this_machines_is_refused(tmp_path) -> None:
    """--host must resolve to an address of this machine a server answers at (another
    machine's address made the viewer hang); multicast and broadcast addresses bind but
    take no connection."""
    for host, words in (
        ("203.0.113.7", "is not an address of this machine"),  # TEST-NET-3, never local
        ("nothost.invalid", "does not resolve"),
        ("224.0.0.1", "is not an address of this machine (a multicast address)"),
        ("255.255.255.255", "is not an address of this machine"),
        ("127.255.255.255", "is not an address of this machine"),  # loopback broadcast
    ):
        for command in ("view", "drive"):
            args = [command, str(tmp_path), "--host", host] if command == "view" else [
                command, "--host", host, "--no-browser"
            ]  # fmt: skip
            assert_refused(zmpwalk(*args), "'--host'", words)


def test_a_server_port_already_taken_is_refused(tmp_path) -> None:
    """A --port another socket listens on: viser served on the next port instead, away
    from the address a user forwards with ssh -L."""
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = str(taken.getsockname()[1])
        for args in (["view", str(tmp_path)], ["drive"]):
            proc = zmpwalk(*args, "--port", port, "--no-browser")
            assert_refused(proc, "'--port'", f"{port} is taken on 127.0.0.1")


def test_drive_help_does_not_list_the_arm_motion_it_refuses() -> None:
    """drive moves no arms: its --dance-* are refused (below), so its help leaves them out;
    stand, which has --dance, lists them."""
    runner = CliRunner()
    drive, stand = (runner.invoke(app, [c, "--help"]) for c in ("drive", "stand"))
    assert drive.exit_code == stand.exit_code == 0
    assert "--dance" not in drive.output and "--k-c" in drive.output
    assert "--dance-amplitude" in stand.output


def test_view_help_says_what_run_dir_is_and_lists_options_only() -> None:
    """An argument is no option: view's help names RUN_DIR in its usage line and text,
    and no option group lists it without a description."""
    result = CliRunner().invoke(app, ["view", "--help"])
    assert result.exit_code == 0
    usage, text = result.output.split("\n\n")[:2]
    assert usage.endswith("RUN_DIR") and "RUN_DIR (a folder walk, stand or plan wrote)" in (
        " ".join(text.split())
    )
    assert not any(line.strip() == "RUN_DIR" for line in result.output.splitlines())


def test_gains_the_run_would_not_use_are_refused(tmp_path) -> None:
    """The arm motion's settings without --dance (drive has none), the stabilizer's with
    --no-stabilizer."""
    out = str(tmp_path / "o")
    for args, words in (
        (["stand", "--dance-amplitude", "0.1", "--out", out], ("add --dance",)),
        (["drive", "--dance-frequency", "1", "--no-browser"], ("moves no arms",)),
        (["walk", "--no-stabilizer", "--k-c", "6", "--out", out], ("--k-c", "--no-stabilizer")),
        (["stand", "--no-stabilizer", "--delay-gain-scaling", "--out", out], ("--delay-gain",)),
    ):
        assert_refused(zmpwalk(*args), *words)
    assert not (tmp_path / "o").exists()


def test_a_tick_the_physics_or_the_latency_cannot_divide_is_refused_before_any_stage(
    tmp_path,
) -> None:
    """--dt must be a whole multiple of the 1 ms physics step and --latency of --dt: both
    refused before the pattern (they were found when the simulation stage built the loop)."""
    cases = [
        (["--dt", "0.0033"], "--dt: must be a multiple of the physics step 0.001 s, got 0.0033"),
        (["--latency", "0.0033"], "--latency: must be a whole multiple of the controller period 0.005 s"),
        (["--dt", "0.004", "--latency", "0.006"], "controller period 0.004 s, got 0.006"),
    ]  # fmt: skip
    for (args, words), command in zip(cases, ("walk", "stand", "walk"), strict=True):
        result = CliRunner().invoke(
            app, [command, *args, "--no-video", "--out", str(tmp_path / "o")]
        )
        assert result.exit_code == 2, result.output
        assert words in result.output
        assert "zmpwalk: pattern" not in result.output
        assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["plan", "--velocity", "0.1,0,0", "--qp-sampling-period", "0.5"],
         "--qp-sampling-period: must divide the step timing into whole samples (--double-support: "
         "must be a whole multiple of sampling_period = 0.5 s, got 0.1 s)"),
        (["plan", "--velocity", "0.1,0,0", "--double-support", "0.15"],
         "--double-support: must be a whole multiple of --qp-sampling-period = 0.1 s, got 0.15 s"),
        (["plan", "--controller", "mpc", "--rw", "1e-6"],
         "increase --rw (1e-3 is stable at --np = --nc = --nl = 320) and/or add the DARE "
         "terminal cost (--terminal-cost)"),
        (["plan", "--controller", "mpc", "--rw", "1e-6", "--terminal-cost"],
         "with the terminal cost a slow pole stays unstable at small --rw under the log "
         "weights: increase --rw (3e-5 is stable"),
        (["stand", "--step-width", "0.05"],
         "--step-width: must lie in [0.13, 0.45] m (step limits, sole, sole_margin), got 0.05"),
        (["walk", "--robot", "nosuch"], "--robot: nosuch is not a file"),
        (["walk", "--robot", ""], "--robot: empty; give a description YAML or one of"),
        (["stand", "--push-duration", "0.2"],
         "--push-duration: sets each push's duration: add a push (--push-time"),
        (["stand", "--duration", "inf"], "--duration: must be finite and > 0 [s], got inf"),
        (["stand", "--duration", "1", "--dt", "0.003"],
         "--dt: must divide the recovery steps' MPC sampling_period into whole ticks"),
        (["plan", "--steps", "2", "--sideways", "--step-length", "0.5"],
         "--step-length: footsteps[2] of the generated walk: step width 0.700 m exceeds"),
        (["plan", "--sideways", "--turn", "0.2", "--steps", "4", "--step-length", "0.1"],
         "--turn: a sideways walk keeps its heading: must be 0 with sideways, got 0.2"),
        (["walk", "--velocity", "0.4,0.2,0.6", "--duration", "6"],
         "lower --com-height or command a slower --velocity (shorter steps)"),
    ],
)  # fmt: skip
def test_an_error_names_the_option_the_user_set(tmp_path, args, words) -> None:
    """The QP period that breaks the step timing names --qp-sampling-period (it named the
    --double-support the user left alone), a stand's step width names its bounds, a
    --robot that is no file names --robot; a stand's errors name a stand's options
    (--duration, not the walk's --standing; --dt, not the --qp-sampling-period it lacks),
    a sideways walk's width its --step-length, and a sideways walk refuses a turn it
    would drop, each before any stage; an online walk the legs cannot follow is advised
    a slower --velocity (it has no steps to shorten)."""
    result = zmpwalk(*args, "--out", str(tmp_path / "o"))
    assert_refused(result, words)
    assert "zmpwalk: simulation" not in result.stdout + result.stderr
    assert not (tmp_path / "o").exists()


def test_drive_in_mujoco_without_a_desktop_is_refused_in_one_line() -> None:
    """MuJoCo's passive viewer opens a GLFW window: without a display GLFW printed its
    warning and 'ERROR: could not initialize GLFW', exit 1; now one line, exit 2."""
    proc = zmpwalk("drive", "--viewer", "mujoco", env={"DISPLAY": "", "WAYLAND_DISPLAY": ""})
    assert_refused(proc, "--viewer: mujoco needs a desktop", "--viewer browser")
    assert "GLFW" not in proc.stderr.replace("GLFW cannot open a window", "")


def test_a_fixed_plan_takes_a_horizon_shorter_than_a_step(tmp_path) -> None:
    """The one-step horizon bound is the online walker's (it places its own steps); a
    fixed plan's known steps only track worse with a short horizon: N 6 (0.6 s against
    a 0.8 s step) plans, its ZMP inside the plan's polygons."""
    out = tmp_path / "o"
    result = CliRunner().invoke(
        app, ["plan", "--steps", "4", "--controller", "qp", "--qp-horizon", "6", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert json.loads((out / "summary.json").read_text())["zmp_tracking_error"]["max"] < 0.15


def test_a_plan_summary_without_its_command_is_still_a_plan(tmp_path) -> None:
    """A plan's summary.json that lacks 'command' (older plans) plots as a plan."""
    out = tmp_path / "o"
    assert CliRunner().invoke(app, ["plan", "--steps", "2", "--out", str(out)]).exit_code == 0
    path = out / "summary.json"
    summary = json.loads(path.read_text())
    del summary["command"]
    path.write_text(json.dumps(summary))
    result = CliRunner().invoke(app, ["plot", str(out)])
    assert result.exit_code == 0, result.output
    assert (out / "plan.png").is_file()


def test_a_fixed_plan_horizon_that_lets_the_com_run_away_says_so(tmp_path) -> None:
    """N T = 0.3 s against 0.7 s single supports: the QP loses the CoM; the error names
    the horizon against the single support, not only the constraint set."""
    result = zmpwalk(
        "plan", "--steps", "4", "--controller", "qp", "--qp-horizon", "3",
        "--out", str(tmp_path / "o"),
    )  # fmt: skip
    assert_refused(result, "N T = 0.3 s, is shorter than the 0.7 s single support", "--qp-horizon")
    assert not (tmp_path / "o").exists()


def test_a_com_height_the_straight_legs_do_not_reach_is_refused_up_front(tmp_path) -> None:
    """The bound is the CoM height with the legs straight, here from MuJoCo (the
    nominal posture, leg joints at zero: the CoM's height over the higher sole site);
    above it walks and stands are refused before the pattern, and robot check warns."""
    import mujoco
    import yaml

    from zmpwalk.robots import load_robot
    from zmpwalk.simulation.mujoco_model import build_mujoco

    robot = load_robot("bundled")
    mj = build_mujoco(robot)
    data = mujoco.MjData(mj.model)
    legs = {j for s in ("left", "right") for j in robot.description.leg(s).joints}
    for i, name in enumerate(robot.joint_names):
        data.qpos[mj.qpos_of_joint[i]] = 0.0 if name in legs else robot.q_nominal[7 + i]
    mujoco.mj_forward(mj.model, data)
    soles = max(data.site_xpos[mj.sole_site[s]][2] for s in ("left", "right"))
    top = float(data.subtree_com[0][2] - soles)
    for command in ("walk", "stand"):
        proc = zmpwalk(command, "--com-height", f"{top + 0.002:.4f}", "--out", str(tmp_path / "o"))
        assert_refused(proc, f"--com-height: must be below {top:.3f} m")
        assert "zmpwalk: pattern" not in proc.stderr + proc.stdout
    assert not (tmp_path / "o").exists()
    high = yaml.safe_load(Path(robot.description.source).read_text())
    high["urdf"] = str(robot.description.urdf)
    high["com_height"] = round(top + 0.01, 3)
    spec = tmp_path / "high.yaml"
    spec.write_text(yaml.safe_dump(high))
    proc = zmpwalk("robot", "check", str(spec))
    assert f"com_height: {high['com_height']:g} m is not below {top:.3f} m" in proc.stdout


def test_robot_init_refuses_a_file_that_is_no_urdf_in_one_line(tmp_path) -> None:
    """urdfdom printed its own two lines before the error on a file that is not XML."""
    broken = tmp_path / "broken.urdf"
    broken.write_text('<robot name="x">\n<link name="a">\n</robot>\n')
    sdf = tmp_path / "model.urdf"
    sdf.write_text('<?xml version="1.0"?>\n<sdf version="1.6"></sdf>\n')
    yaml_file = tmp_path / "robot.yaml"
    yaml_file.write_text("urdf: robot.urdf\n")
    for path, words in (
        (broken, "is not valid XML (line 3, column 3)"),
        (sdf, "its root element is <sdf>, not <robot>"),
        (yaml_file, "is a YAML file; robot init reads a URDF"),
    ):
        proc = zmpwalk("robot", "init", str(path), "--out", str(tmp_path / "out.yaml"))
        assert_refused(proc, words)
        assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert not (tmp_path / "out.yaml").exists()


def test_a_command_file_that_starts_after_the_walk_is_refused(tmp_path) -> None:
    """Every row at or after --duration: the walk stood in silence, exit 0."""
    late = tmp_path / "late.csv"
    late.write_text("t,vx,vy,wz\n20,0.2,0,0\n")
    proc = zmpwalk(
        "walk", "--commands", str(late), "--duration", "10", "--out", str(tmp_path / "o")
    )
    assert_refused(proc, "--commands: the first command starts at t = 20 s", "duration = 10 s")
    assert not (tmp_path / "o").exists()


def test_a_key_given_twice_in_a_users_yaml_is_refused(tmp_path) -> None:
    """PyYAML keeps the last of two equal keys; a sweep spec's second options: block,
    a footstep file's second timing: or a description's second com_height: was taken
    in silence."""
    spec = tmp_path / "spec.yaml"
    spec.write_text("run: stand\noptions: {duration: 1}\nruns: 2\noptions: {duration: 2}\n")
    plan = tmp_path / "plan.yaml"
    plan.write_text(
        "footsteps:\n  - {x: 0, y: 0.1, side: left}\n  - {x: 0, y: -0.1, side: right}\n"
        "timing: {single_support: 0.7}\ntiming: {single_support: 0.9}\n"
    )
    robot = tmp_path / "robot.yaml"
    from zmpwalk.robots import BUNDLED

    text = BUNDLED.read_text().replace(
        "urdf: humanoid.urdf", f"urdf: {BUNDLED.parent}/humanoid.urdf"
    )
    robot.write_text(text + "\ncom_height: 0.6\n")
    flow = tmp_path / "flow.yaml"  # two equal keys on one line
    flow.write_text("run: stand\noptions: {duration: 1, duration: 2}\nruns: 2\n")
    plan_json = tmp_path / "plan.json"
    plan_json.write_text(
        '{"footsteps": [{"x": 0, "y": 0.1, "side": "left"}, {"x": 0, "y": -0.1, '
        '"side": "right"}], "timing": {"single_support": 0.7, "single_support": 0.9}}'
    )
    for args, words in (
        (["sweep", str(flow), "--out", str(tmp_path / "s")], "key 'duration' given twice"),
        (
            ["plan", "--footsteps", str(plan_json), "--out", str(tmp_path / "p")],
            "key 'single_support' given twice in one object",
        ),
        (
            ["sweep", str(spec), "--out", str(tmp_path / "s")],
            "line 4, column 1: key 'options' given twice",
        ),
        (
            ["plan", "--footsteps", str(plan), "--out", str(tmp_path / "p")],
            "key 'timing' given twice",
        ),
        (["robot", "check", str(robot)], "key 'com_height' given twice in one mapping"),
    ):
        assert_refused(zmpwalk(*args), words)


def test_stand_help_calls_its_own_options_the_stands() -> None:
    """--duration and --step-width of a stand were listed under "Walk options"."""
    proc = zmpwalk("stand", "--help")
    assert proc.returncode == 0
    lines = proc.stdout.splitlines()
    assert "Stand options:" in lines and "Walk options:" not in lines
    section = lines[lines.index("Stand options:") + 1 :]
    assert any(line.strip().startswith("--duration") for line in section[:6])
