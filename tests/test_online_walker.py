"""The online walker: velocity tracking, the ZMP in the support polygon at every tick,
steps inside their kinematic polygon, replanning from a measured state, stopping,
command limits and command files; every check computed here from the walker's output."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from geometry import margin_inside, sole_corners

from zmpwalk.exceptions import InvalidParameter, PlanFileError
from zmpwalk.footsteps import StepLimits, StepTiming
from zmpwalk.online import CoMState, OnlineWalker
from zmpwalk.online.commands import Command, CommandSchedule, load_commands
from zmpwalk.online.config import QpMpcConfig
from zmpwalk.online.rollout import OnlineRollout, roll_out, write_landings_csv

LIMITS = StepLimits()
SOLE_L, SOLE_W = 0.22, 0.12


def zmp_margins(r: OnlineRollout) -> np.ndarray:
    """Distance of the model ZMP c - (z_c/g) c'' inside scipy's hull of the soles in contact."""
    zmp = r.com[:, :2] - 0.8 / 9.81 * r.com_acc[:, :2]
    out = np.empty(r.t.shape[0])
    for k in range(r.t.shape[0]):
        ph = r.gait.phase[k]
        lf, rf = r.gait.left_foot[k], r.gait.right_foot[k]
        if ph == "left":
            pts = sole_corners(lf, SOLE_L, SOLE_W)
        elif ph == "right":
            pts = sole_corners(rf, SOLE_L, SOLE_W)
        else:
            assert abs(lf[2]) < 1e-12 and abs(rf[2]) < 1e-12  # both soles on the ground
            pts = np.vstack([sole_corners(lf, SOLE_L, SOLE_W), sole_corners(rf, SOLE_L, SOLE_W)])
        out[k] = margin_inside(zmp[k], pts)
    return out


def steady(r: OnlineRollout, skip: int = 3) -> tuple[int, int]:
    """Sample indices of the landings bounding whole strides after `skip` steps."""
    idx = [round(ln.t_land / 0.005) for ln in r.landings]
    a = skip
    b = len(idx) - 1
    if (b - a) % 2:
        b -= 1
    return idx[a], idx[b]


@pytest.fixture(scope="module")
def walks() -> dict[str, OnlineRollout]:
    return {
        "vx": roll_out(CommandSchedule.constant(0.3, 0.0, 0.0), 11.0),
        "vy": roll_out(CommandSchedule.constant(0.0, 0.1, 0.0), 11.0),
        # at the lateral limit (0.200 m/s): the inner step at the least width
        "vy_fast": roll_out(CommandSchedule.constant(0.0, 0.2, 0.0), 11.0),
        "wz": roll_out(CommandSchedule.constant(0.0, 0.0, 0.3), 11.0),
        "schedule": roll_out(
            CommandSchedule(
                [
                    Command(0.0, 0.3, 0.0, 0.0),
                    Command(4.0, 0.0, 0.0, 0.0),
                    Command(8.0, -0.2, 0.0, 0.0),
                    Command(13.0, 0.0, 0.0, 0.3),
                    Command(17.0, 0.0, 0.1, 0.0),
                ]
            ),
            22.0,
        ),
    }


@pytest.mark.parametrize(
    ("name", "axis", "command"), [("vx", 0, 0.3), ("vy", 1, 0.1), ("vy_fast", 1, 0.2)]
)
def test_mean_velocity_tracks_the_command(walks, name, axis, command) -> None:
    r = walks[name]
    a, b = steady(r)
    mean = (r.com[b, :2] - r.com[a, :2]) / (r.t[b] - r.t[a])  # heading stays world x here
    assert mean[axis] == pytest.approx(command, rel=0.10)
    assert abs(mean[1 - axis]) < 0.1 * command
    seg = r.stats.segments[0]
    assert seg.achieved[axis] == pytest.approx(command, rel=0.10)


@pytest.mark.parametrize("horizon", [8, 12])
def test_a_horizon_shorter_than_a_stride_still_tracks_a_sideways_command(horizon) -> None:
    """The velocity is averaged over the horizon when it is shorter than the two-step
    window (16 samples): the mean sideways velocity, from the CoM's displacement."""
    r = roll_out(CommandSchedule.constant(0.0, 0.1, 0.0), 11.0, QpMpcConfig(horizon=horizon))
    a, b = steady(r)
    mean = (r.com[b, :2] - r.com[a, :2]) / (r.t[b] - r.t[a])
    assert mean[1] == pytest.approx(0.1, rel=0.10)
    assert abs(mean[0]) < 0.01


def test_heading_rate_tracks_the_command(walks) -> None:
    r = walks["wz"]
    a, b = steady(r)
    yaw = np.unwrap(0.5 * (r.gait.left_foot[:, 3] + r.gait.right_foot[:, 3]))
    rate = (yaw[b] - yaw[a]) / (r.t[b] - r.t[a])
    assert rate == pytest.approx(0.3, rel=0.10)
    # the CoM stays about the turning spot: no net drift
    assert np.linalg.norm(r.com[b, :2] - r.com[a, :2]) < 0.05


@pytest.mark.parametrize("name", ["vx", "vy", "vy_fast", "wz", "schedule"])
def test_zmp_inside_support_polygon_every_tick(walks, name) -> None:
    m = zmp_margins(walks[name])
    print(f"{name}: least ZMP margin {m.min() * 1e3:.2f} mm")
    assert m.min() >= -1e-6


@pytest.mark.parametrize("name", ["vx", "vy", "vy_fast", "wz", "schedule"])
def test_steps_inside_kinematic_polygon(walks, name) -> None:
    r = walks[name]
    steps = r.plan.footsteps
    assert len(r.landings) >= 8
    feet = {steps[0].side: steps[0], steps[1].side: steps[1]}
    for ln in r.landings:
        stance = feet["left" if ln.side == "right" else "right"]
        c, s = math.cos(stance.yaw), math.sin(stance.yaw)
        dx, dy = ln.x - stance.x, ln.y - stance.y
        fwd, lat = c * dx + s * dy, -s * dx + c * dy
        outward = lat if ln.side == "left" else -lat
        assert abs(fwd) <= LIMITS.max_step_length + 1e-6
        assert LIMITS.min_step_width - 1e-6 <= outward <= LIMITS.max_step_width + 1e-6
        assert outward > 0.0  # legs never cross
        dyaw = (ln.yaw - stance.yaw + math.pi) % (2 * math.pi) - math.pi
        assert abs(dyaw) <= LIMITS.max_yaw_change + 1e-9
        feet[ln.side] = stance.__class__(ln.x, ln.y, ln.yaw, ln.side)  # type: ignore[arg-type]


@pytest.mark.parametrize("name", ["vx", "vy", "vy_fast", "wz", "schedule"])
def test_the_walk_as_a_footstep_plan_alternates_and_passes_its_checks(walks, name) -> None:
    r = walks[name]
    steps = r.plan.footsteps
    sides = [s.side for s in steps]
    # the two initial prints, the foot that steps first before the one that stays
    assert sides[0] == r.landings[0].side != sides[1]
    assert all(a != b for a, b in itertools.pairwise(sides[1:]))
    assert [(s.x, s.y, s.side) for s in steps[2:]] == [(ln.x, ln.y, ln.side) for ln in r.landings]
    r.plan.validate(LIMITS)


def test_schedule_stops_and_restarts(walks) -> None:
    r = walks["schedule"]
    t_land = np.array([ln.t_land for ln in r.landings])
    # standing still between the stop (t = 4 s) and the backward command (t = 8 s)
    still = (r.t > 5.5) & (r.t < 8.0)
    assert np.all(r.gait.phase[still] == "double")
    assert not np.any((t_land > 5.5) & (t_land < 8.0))
    rest = (r.t > 7.5) & (r.t < 8.0)
    assert np.max(np.abs(r.com_vel[rest, :2])) < 0.005
    lf, rf = r.gait.left_foot[rest][-1], r.gait.right_foot[rest][-1]
    c, s = math.cos(rf[3]), math.sin(rf[3])
    d = lf[:2] - rf[:2]
    assert abs(c * d[0] + s * d[1]) < 0.03  # side by side
    assert (-s * d[0] + c * d[1]) == pytest.approx(0.2, abs=0.03)
    # backward, then
    (back,) = [seg for seg in r.stats.segments if seg.commanded == (-0.2, 0.0, 0.0)]
    assert back.achieved[0] == pytest.approx(-0.2, rel=0.1)


def test_zero_command_rests_in_double_support() -> None:
    w = OnlineWalker()
    w.set_command(0.3, 0.0, 0.0)
    for _ in range(int(3.0 / 0.005)):
        w.update()
    w.set_command(0.0, 0.0, 0.0)
    for _ in range(int(4.0 / 0.005)):
        tick = w.update()
    assert w.mode == "standing" and tick.phase == "double"
    assert np.linalg.norm(tick.com_vel) < 1e-3
    mid = 0.5 * (tick.left_foot[:2] + tick.right_foot[:2])
    assert np.linalg.norm(tick.com[:2] - mid) < 5e-3
    assert abs(tick.left_foot[0] - tick.right_foot[0]) < 0.03


def test_measured_velocity_lengthens_the_next_step() -> None:
    import copy

    w = OnlineWalker()
    w.set_command(0.3, 0.0, 0.0)
    for _ in range(int(3.0 / 0.005)):
        w.update()
    while w.phase == "double" or w._pk != 2 * w._s:  # early in a single support
        w.update()
    pushed = copy.deepcopy(w)
    w.update()
    st = pushed.state
    pushed.update(measured=CoMState(st[0], st[1] + np.array([0.2, 0.0])))
    stance = w.feet()[w.phase]
    plain = w.planned_footsteps[0].x - stance.x
    longer = pushed.planned_footsteps[0].x - stance.x
    print(f"next step {plain:.3f} m planned, {longer:.3f} m after +0.2 m/s")
    assert longer > plain + 0.02


def test_swing_replanned_smoothly_when_the_landing_moves() -> None:
    w = OnlineWalker()
    w.set_command(0.3, 0.0, 0.0)
    for _ in range(int(3.0 / 0.005)):
        w.update()
    while w.phase == "double" or w._pk != 2 * w._s:
        w.update()
    swing = "left" if w.phase == "right" else "right"
    ticks = []
    st = w.state
    ticks.append(w.update(measured=CoMState(st[0], st[1] + np.array([0.15, 0.05]))))
    while ticks[-1].phase != "double":
        ticks.append(w.update())
    pose = np.array([getattr(t, f"{swing}_foot") for t in ticks])
    vel = np.array([getattr(t, f"{swing}_foot_vel") for t in ticks])
    # velocity continuous (no jump at the replans) and consistent with the positions
    assert np.max(np.abs(np.diff(vel[:, :2], axis=0))) < 0.05
    mid = 0.5 * (vel[1:, :2] + vel[:-1, :2]) * 0.005
    np.testing.assert_allclose(np.diff(pose[:, :2], axis=0), mid, atol=2e-4)
    assert np.allclose(vel[-1], 0.0, atol=1e-9) and abs(pose[-1, 2]) < 1e-12


def test_commands_beyond_the_limits_are_refused() -> None:
    w = OnlineWalker()
    vx_max, _, wz_max = w.command_limits()
    assert vx_max == pytest.approx(LIMITS.max_step_length / 0.8)
    assert wz_max == pytest.approx(LIMITS.max_yaw_change / 0.8)
    for kw, name in (((0.6, 0, 0), "vx"), ((0, 0.5, 0), "vy"), ((0, 0, 1.0), "wz")):
        with pytest.raises(InvalidParameter) as info:
            w.set_command(*kw)
        assert info.value.field == name and f"{name}_max" in str(info.value)
    w.set_command(vx_max, 0.0, 0.0)


@pytest.mark.parametrize("duration", [0.002, 0.0, -1.0, math.nan])
def test_a_walk_shorter_than_one_tick_is_refused(duration) -> None:
    from zmpwalk.online.live import WalkerTargets

    still = CommandSchedule.constant(0.0, 0.0, 0.0)
    for start in (
        lambda: roll_out(still, duration),
        lambda: WalkerTargets(still, duration, QpMpcConfig()),
    ):
        with pytest.raises(InvalidParameter, match=r"dt = 0\.005 s") as info:
            start()
        assert info.value.field == "duration"
    assert roll_out(still, 0.005).t.shape == (2,)


def test_recovery_times_off_the_mpc_samples_are_refused() -> None:
    from zmpwalk.online.config import RecoveryConfig

    for name in (
        "single_support",
        "walking_single_support",
        "min_landing_time",
        "inner_single_support",
        "inner_double_support",
    ):
        with pytest.raises(InvalidParameter) as info:
            OnlineWalker(recovery=RecoveryConfig(**{name: 0.15}))
        assert info.value.field == f"recovery.{name}" and "whole multiple" in str(info.value)


def test_recovery_thresholds_that_could_not_act_are_refused() -> None:
    """A step starts only at a replan from the estimate, so a step threshold below the
    feedback threshold would act as that one; a trigger margin must lie inside."""
    from zmpwalk.online.config import RecoveryConfig

    with pytest.raises(InvalidParameter, match=r"feedback_threshold = 0\.02 m") as info:
        RecoveryConfig(step_threshold=0.01)
    assert info.value.field == "step_threshold"
    for margin in (0.0, -0.5):
        with pytest.raises(InvalidParameter) as info:
            RecoveryConfig(capture_margin=margin)
        assert info.value.field == "capture_margin"
    RecoveryConfig(step_threshold=0.02, capture_margin=0.01)


@pytest.mark.parametrize("field", ["position", "velocity"])
def test_a_state_that_is_not_finite_is_refused_before_it_reaches_the_qp(field) -> None:
    from zmpwalk.online.config import RecoveryConfig

    w = OnlineWalker(recovery=RecoveryConfig())
    good = {"position": np.array([0.0, 0.0, 0.8]), "velocity": np.zeros(3)}
    bad = CoMState(**{**good, field: np.array([np.nan, 0.0, 0.0])})
    for feed in (w.observe, w.set_state):
        with pytest.raises(InvalidParameter) as info:
            feed(bad)
        assert info.value.field == f"state.{field}" and "finite" in str(info.value)
    w.observe(CoMState(**good))
    w.update()


def test_a_stand_margin_not_beyond_the_standing_trigger_is_refused() -> None:
    """Standing after a recovery with the capture point no deeper than capture_margin
    would start a standing recovery at once."""
    from zmpwalk.online.config import RecoveryConfig

    with pytest.raises(InvalidParameter) as info:
        OnlineWalker(recovery=RecoveryConfig(stand_margin=0.05, capture_margin=0.05))
    assert info.value.field == "recovery.stand_margin"
    assert "capture_margin = 0.05 m" in str(info.value)
    fine = RecoveryConfig(stand_margin=0.05, capture_margin=0.04)
    assert OnlineWalker(recovery=fine).stand_margin == 0.05
    off = RecoveryConfig(stand_after_capture=False, stand_margin=0.05)
    assert OnlineWalker(recovery=off).stand_margin == math.inf


@pytest.mark.parametrize("length", [0.22, 0.20])  # the bundled robot's soles, Talos's
def test_the_stand_margin_follows_the_sole_and_stays_reachable(length) -> None:
    """By default the stand's margin is stand_depth of half the sole length, which keeps
    it inside the deepest point of two soles side by side (their midpoint's distance to
    the edges of a scipy hull of the two rectangles): a fixed 0.1 m is that deep for
    0.20 m soles, where the walker would never stand."""
    from zmpwalk.footsteps.footstep import SoleShape
    from zmpwalk.online.config import RecoveryConfig

    sole = SoleShape(length, 0.12)
    walker = OnlineWalker(sole=sole, recovery=RecoveryConfig())
    w = 0.5 * QpMpcConfig().step_width
    corners = np.vstack([sole_corners(np.array([0.0, y, 0.0]), length, 0.12) for y in (w, -w)])
    deepest = margin_inside(np.zeros(2), corners)
    assert walker.stand_margin == pytest.approx(0.9 * deepest)
    # a margin the soles cannot hold is refused up front
    with pytest.raises(InvalidParameter) as info:
        OnlineWalker(sole=sole, recovery=RecoveryConfig(stand_margin=deepest))
    assert info.value.field == "recovery.stand_margin" and "never stand" in str(info.value)
    # derived no deeper than a capture_margin of 0.05 m (soles shorter than 2 * 0.05 /
    # stand_depth = 0.111 m), it would start a standing recovery at once: no stand
    for short, stands in ((0.110, False), (0.112, True)):
        fixed = RecoveryConfig(capture_margin=0.05)
        w_short = OnlineWalker(sole=SoleShape(short, 0.12), recovery=fixed)
        assert math.isfinite(w_short.stand_margin) is stands, short
    with pytest.raises(InvalidParameter) as info:  # explicit: refused
        OnlineWalker(sole=SoleShape(0.08, 0.05), recovery=RecoveryConfig(stand_margin=0.02))
    assert info.value.field == "recovery.stand_margin" and "capture_margin = 0.02" in str(
        info.value
    )
    off = RecoveryConfig(stand_after_capture=False, stand_margin=deepest)
    assert OnlineWalker(sole=sole, recovery=off).stand_margin == math.inf


def test_command_file(tmp_path) -> None:
    good = tmp_path / "cmd.csv"
    good.write_text("t,vx,vy,wz\n0,0.2,0,0\n2.5,0,0.1,0\n")
    sched = load_commands(good)
    assert sched.at(0.0) == (0.2, 0.0, 0.0) and sched.at(3.0) == (0.0, 0.1, 0.0)
    assert sched.at(2.4999) == (0.2, 0.0, 0.0)
    # a spreadsheet's byte-order mark before the header reads as the same file
    marked = tmp_path / "bom.csv"
    marked.write_bytes(b"\xef\xbb\xbf" + good.read_bytes())
    assert load_commands(marked).rows == sched.rows
    # before its first row's t the schedule commands nothing (the walker stands)
    late = tmp_path / "late.csv"
    late.write_text("t,vx,vy,wz\n2,0.2,0,0\n")
    assert load_commands(late).at(1.99) == (0.0, 0.0, 0.0)
    assert load_commands(late).at(2.0) == (0.2, 0.0, 0.0)
    for text, row, col in (
        ("t,vx,vy,wz\n0,0.2,0,0\n1,abc,0,0\n", 3, "vx"),
        ("t,vx,vy,wz\n0,0.2,0,0\n0,0,0,0\n", 3, "t"),
        ("t,vx,vy,wz\n0,0.2,0,nan\n", 2, "wz"),
        ("t,vx,vy,wz\n0,0.2,0\n", 2, "wz"),
        ("time,vx,vy,wz\n0,0,0,0\n", 1, None),
        ("t,vx,vy,wz\n0,__import__('os'),0,0\n", 2, "vx"),
    ):
        bad = tmp_path / "bad.csv"
        bad.write_text(text)
        with pytest.raises(PlanFileError) as info:
            load_commands(bad)
        msg = str(info.value)
        assert "\n" not in msg and f"row {row}" in msg
        if col:
            assert f"column '{col}'" in msg


def test_landings_table(walks, tmp_path) -> None:
    r = walks["vx"]
    out = tmp_path / "landings.csv"
    write_landings_csv(out, r.landings)
    lines = out.read_text().splitlines()
    assert lines[0] == "t_land,side,x,y,yaw" and len(lines) == len(r.landings) + 1
    t_land = np.array([ln.t_land for ln in r.landings])
    np.testing.assert_allclose(np.diff(t_land), 0.8, atol=1e-9)  # one step period apart
    sides = [ln.side for ln in r.landings]
    assert all(a != b for a, b in itertools.pairwise(sides))


@pytest.mark.parametrize(("length", "width"), [(0.22, 0.12), (0.20, 0.12), (0.08, 0.05)])
def test_the_standing_trigger_keeps_a_robot_at_rest_still(length, width) -> None:
    """The standing trigger's margin is 0.05 m, at most half the depth of two soles side
    by side (a scipy hull's, at their midpoint): a robot with 8 cm soles, 4 cm deep
    there, stood inside a fixed 0.05 m and stepped at rest. At rest it takes no step;
    0.06 m/s of CoM velocity more than the margin allows makes it step; a margin as
    deep as the soles is refused."""
    from zmpwalk.footsteps.footstep import SoleShape
    from zmpwalk.online.config import RecoveryConfig

    sole = SoleShape(length, width)
    w = 0.5 * QpMpcConfig().step_width
    corners = np.vstack([sole_corners(np.array([0.0, y, 0.0]), length, width) for y in (w, -w)])
    depth = margin_inside(np.zeros(2), corners)
    walker = OnlineWalker(sole=sole, recovery=RecoveryConfig())
    assert walker.capture_margin == pytest.approx(min(0.05, 0.5 * depth))
    for push in (0.0, walker.omega * (depth - walker.capture_margin) + 0.06):
        walker = OnlineWalker(sole=sole, recovery=RecoveryConfig())
        for k in range(int(2.0 / 0.005)):
            st = walker.state
            kick = np.array([push, 0.0]) if k == 20 else np.zeros(2)
            walker.update()
            walker.observe(CoMState(st[0], st[1] + kick))
        assert bool(walker.triggers) is (push > 0.0), push
    with pytest.raises(InvalidParameter) as info:
        OnlineWalker(sole=sole, recovery=RecoveryConfig(capture_margin=depth))
    assert info.value.field == "recovery.capture_margin" and "at rest" in str(info.value)


@pytest.mark.parametrize("single_support", [0.1, 0.2])
def test_standing_recovery_step_of_one_sample(single_support) -> None:
    """A standing walker told of a forward push (CoM velocity 0.6 m/s: capture point
    0.6 / omega = 0.17 m ahead, beyond the 0.11 m front edge) steps, even with a recovery
    single support of one MPC sample; the first step lands a double plus a single
    support after the trigger, ahead of the feet."""
    from zmpwalk.online.config import RecoveryConfig

    w = OnlineWalker(recovery=RecoveryConfig(single_support=single_support))
    for _ in range(20):
        w.update()
    st = w.state
    w.observe(CoMState(st[0], st[1] + np.array([0.6, 0.0])))
    t0 = w.t
    for _ in range(int(1.0 / 0.005)):
        st = w.state
        w.update()
        w.observe(CoMState(st[0], st[1]))  # from here the plan is what happens
    assert w.triggers and w.triggers[0][1] == "standing"
    first = w.recovery_steps[0]
    assert first.t_land - t0 == pytest.approx(0.1 + single_support, abs=0.006)
    assert first.x > 0.05


def _sole_contains(foot: np.ndarray, sole, point: np.ndarray, tol: float = 1e-9) -> bool:
    """Whether ``point`` (x, y) lies in the sole rectangle of a foot pose (x, y, z, yaw)."""
    c, s = math.cos(foot[3]), math.sin(foot[3])
    d = point - foot[:2]
    local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
    return bool(np.all(np.abs(local) <= 0.5 * np.array([sole.length, sole.width]) + tol))


@pytest.mark.parametrize(("vy", "inner_ds"), [(0.45, 0.0), (-0.45, 0.0), (0.45, 0.1)])
def test_standing_sideways_push_lifts_the_unloaded_foot_at_once(vy, inner_ds) -> None:
    """A sideways push (capture point vy / omega = 0.13 m out, past the loaded sole's
    centre): the other foot lifts at the trigger, 3 cm high at most, and lands one
    inner single support later; the plan's ZMP c - c''/omega^2 lies on the stance sole
    (a rectangle computed here) at every tick of that swing. Then the loaded foot steps
    out: it lifts the inner double support after that landing (0: one control tick
    after it) and lands one single support later."""
    from zmpwalk.online.config import RecoveryConfig

    rc = RecoveryConfig(inner_double_support=inner_ds)
    w = OnlineWalker(recovery=rc)
    for _ in range(20):
        w.update()
    st = w.state
    w.observe(CoMState(st[0], st[1] + np.array([0.0, vy])))
    ticks = []
    for _ in range(int(1.0 / 0.005)):
        st = w.state
        ticks.append(w.update())
        w.observe(CoMState(st[0], st[1]))
    t0 = w.triggers[0][0]
    first, second = w.recovery_steps[:2]
    inner, outer = ("right", "left") if vy > 0 else ("left", "right")
    assert (first.side, second.side) == (inner, outer)
    assert first.t_land - t0 == pytest.approx(rc.inner_single_support, abs=1e-9)
    assert second.t_land - first.t_land == pytest.approx(
        max(inner_ds, 0.005) + rc.single_support, abs=1e-9
    )
    both = [t for t in ticks if first.t_land - 1e-9 < t.t < second.t_land - 1e-9]
    assert sum(t.phase == "double" for t in both) == max(1, round(inner_ds / 0.005))
    swing = [t for t in ticks if t0 < t.t < first.t_land - 1e-9]
    assert swing and all(t.phase == outer for t in swing)  # single support from the start
    for t in swing:
        stance = t.left_foot if outer == "left" else t.right_foot
        lifted = t.right_foot if outer == "left" else t.left_foot
        assert _sole_contains(stance, w.sole, t.zmp), (t.t, t.zmp)
        assert lifted[2] <= rc.inner_step_height + 1e-9
    assert max((t.right_foot if outer == "left" else t.left_foot)[2] for t in swing) > 0.015


def test_a_sideways_push_while_the_walk_stops_keeps_the_double_support_first() -> None:
    """Pushed sideways again while a recovery's closing transfer runs (mode 'stopping',
    the ZMP on its way to the feet midpoint, both feet loaded): no foot lifts at the
    trigger; the first step lands a double plus a single support after it."""
    from zmpwalk.online.config import RecoveryConfig

    rc = RecoveryConfig()
    w = OnlineWalker(recovery=rc)
    for _ in range(20):
        w.update()

    def tick() -> None:
        st = w.state
        w.update()
        w.observe(CoMState(st[0], st[1]))

    st = w.state
    w.observe(CoMState(st[0], st[1] + np.array([0.0, 0.4])))
    while w.mode != "stopping":
        tick()
    st = w.state
    w.observe(CoMState(st[0], st[1] + np.array([0.0, -0.4])))
    t1 = w.t
    for _ in range(int(1.0 / 0.005)):
        tick()
    assert next(why for t, why in w.triggers if t >= t1 - 1e-9) == "standing"
    first = next(s for s in w.recovery_steps if s.t_land > t1)
    assert first.t_land - t1 == pytest.approx(rc.double_support + rc.single_support, abs=0.006)


@pytest.mark.parametrize("rise", [1.0, 0.5])
def test_push_to_the_swing_side_one_sample_before_touch_down_lengthens_the_swing(rise) -> None:
    """A measured +0.4 m/s towards the swing side when the swing has one MPC sample left:
    the landing is put off to min_landing_time (0.2 s) after the trigger, so that the QP
    can still move it out; the swing height rises again by ``lengthened_rise`` x the step
    height (the lift profile's peak, at mid-time, over a quintic to the ground) and
    touches down at rest (its velocity the finite difference of its height throughout)."""
    from zmpwalk.online.config import RecoveryConfig

    w = OnlineWalker(recovery=RecoveryConfig(lengthened_rise=rise))
    w.set_command(0.2, 0.0, 0.0)
    for _ in range(int(3.0 / 0.005)):
        w.update()
    while w.phase == "double" or w._pl is None or w._pk != w._pl - w._s:
        st = w.state
        w.update()
        w.observe(CoMState(st[0], st[1]))
    swing = "left" if w.phase == "right" else "right"
    out = 1.0 if swing == "left" else -1.0
    planned = w.planned_footsteps[0]
    st, t0 = w.state, w.t
    w.observe(CoMState(st[0], st[1] + np.array([0.0, 0.4 * out])))
    ticks = [w.update()]
    while ticks[-1].phase != "double":
        st = w.state
        w.observe(CoMState(st[0], st[1]))
        ticks.append(w.update())
    landed = w.landings[-1]
    assert landed.side == swing and landed.t_land - t0 >= 0.2 - 1e-9
    assert out * (landed.y - planned.y) > 0.05  # moved out
    z = np.array([getattr(t, f"{swing}_foot")[2] for t in ticks])
    vz = np.array([getattr(t, f"{swing}_foot_vel")[2] for t in ticks])
    assert z[:-1].min() > 0.0  # clear of the ground until touch-down
    assert z.max() > 0.9 * rise * w.config.step_height  # lifted again to move out
    assert z.max() < (rise + 0.5) * w.config.step_height
    assert z[-2] < 1e-3 and abs(vz[-2]) < 0.05  # the tick before touch-down: nearly at rest
    # trapezoidal rule: its error dt^3 z''' / 12 grows with the rise's amplitude
    np.testing.assert_allclose(
        np.diff(z), 0.5 * (vz[1:] + vz[:-1]) * 0.005, atol=1e-5 + 4e-5 * rise
    )


def test_a_horizon_shorter_than_one_step_is_refused() -> None:
    """A horizon N T under one step period (single + double support) has replans that see
    no landing ahead: refused with the least N. One step of horizon walks the fastest
    mixed command of the step limits' range (the QP feasible at every replan, the CoM
    at its commanded speed)."""
    with pytest.raises(InvalidParameter, match=r"at least 8 samples of 0\.1 s, got 7"):
        OnlineWalker(QpMpcConfig(horizon=7))
    with pytest.raises(InvalidParameter, match=r"= 0\.5 s\): at least 5 samples"):
        OnlineWalker(QpMpcConfig(horizon=4), timing=StepTiming(single_support=0.4))
    with pytest.raises(InvalidParameter, match=r"at least 160 samples of 0\.005 s \(at most 100"):
        OnlineWalker(QpMpcConfig(sampling_period=0.005, horizon=100))
    r = roll_out(CommandSchedule.constant(0.3, 0.1, 0.2), 6.0, QpMpcConfig(horizon=8))
    k = (r.t > 3.0) & (r.t < 5.4)  # three strides under the command, well after the start
    speed = np.linalg.norm(np.diff(r.com[k], axis=0), axis=1).sum() / (r.t[k][-1] - r.t[k][0])
    assert speed == pytest.approx(math.hypot(0.3, 0.1), rel=0.15)


def _in_single_support(rc, ticks: int = 0, wz: float = 0.0) -> OnlineWalker:
    """A walker with recovery ``rc`` at 0.2 m/s (turning at ``wz`` [rad/s]), ``ticks``
    control ticks into the single support that follows t = 3 s."""
    w = OnlineWalker(recovery=rc)
    w.set_command(0.2, 0.0, wz)
    for _ in range(int(3.0 / 0.005)):
        w.update()
    while w.phase == "double":
        w.update()
    for _ in range(ticks):
        w.update()
    return w


def _landing_tick(w: OnlineWalker) -> bool:
    """Whether the walker's next tick ends its current phase (a swing's: the landing)."""
    return w._pl is not None and w._pl - w._pk == 1


def _held_after_a_recovery(rc) -> OnlineWalker:
    """A walker at 0.2 m/s pushed sideways (a measured +0.4 m/s) in a single support,
    whose estimate at the recovery's first landing puts the capture point on the
    midpoint of the feet it lands on: it stands there, the command on hold."""
    w = _in_single_support(rc)
    st = w.state
    w.observe(CoMState(st[0], st[1] + np.array([0.0, 0.4])))
    w.update()
    assert w.recovering
    n = len(w.landings)
    for _ in range(200):
        if len(w.landings) > n:
            break
        if _landing_tick(w):
            stance, target = w.feet()[w.phase], w.planned_footsteps[0]
            mid = 0.5 * (stance.position_in_world + target.position_in_world)
            w.observe(CoMState(mid, np.zeros(2)))
        else:
            st = w.state
            w.observe(CoMState(st[0], st[1]))
        w.update()
    assert w.command_on_hold and w.active_command == (0.0, 0.0, 0.0)
    assert w.command == (0.2, 0.0, 0.0)  # held, not dropped
    assert w.recovery_stands[-1].t_start == pytest.approx(w.landings[-1].t_land)
    return w


def _midpoint(w: OnlineWalker) -> np.ndarray:
    f = w.feet()
    return 0.5 * (f["left"].position_in_world + f["right"].position_in_world)


@pytest.mark.parametrize("offset", [0.0, 0.05])
def test_a_walking_recovery_that_catches_the_capture_point_stands_then_resumes(offset) -> None:
    """Standing after the catching landing: with the capture point kept on the feet's
    midpoint the walk resumes at the first replan after stand_time; kept ``offset`` =
    0.05 m from it (beyond resume_radius), 4 stand_time after the landing. It stands
    still meanwhile (no step, the CoM at rest)."""
    from zmpwalk.online.config import RecoveryConfig

    rc = RecoveryConfig()
    w = _held_after_a_recovery(rc)
    n, t0 = len(w.landings), w.recovery_stands[-1].t_start
    old = w.landings[-2]  # the stance the recovery step landed beside
    zmp = [w.zmp_target()]
    for _ in range(int(5.0 * rc.stand_time / 0.005)):
        if not w.command_on_hold:
            break
        w.observe(CoMState(_midpoint(w) + np.array([0.0, offset]), np.zeros(2)))
        tick = w.update()
        zmp.append(w.zmp_target())
        if w.command_on_hold:
            assert tick.phase == "double" and w.mode in ("stopping", "standing")
            assert np.linalg.norm(tick.com_vel[:2]) < 0.1  # (walking: 0.2 m/s)
    assert len(w.landings) == n  # stood: no step
    # the ZMP target moves from the old stance to the feet's midpoint over the transfer
    zmp = np.array(zmp)
    np.testing.assert_allclose(zmp[0], (old.x, old.y), atol=1e-9)
    np.testing.assert_allclose(zmp[-2], _midpoint(w), atol=1e-9)
    step = np.linalg.norm(_midpoint(w) - zmp[0]) * 0.005 / w.timing.double_support
    assert np.linalg.norm(np.diff(zmp[:-1], axis=0), axis=1).max() < 1.01 * step
    stand = w.recovery_stands[-1]
    settled = offset < rc.resume_radius
    assert stand.ended == ("settled" if settled else "timed out")
    least = rc.stand_time if settled else 4.0 * rc.stand_time
    assert least - 1e-9 <= stand.t_end - t0 <= least + w.config.sampling_period + 1e-9
    assert w.mode == "walking" and w.active_command == (0.2, 0.0, 0.0)


@pytest.mark.parametrize("after_steps", [True, False])
def test_a_walking_recovery_whose_steps_run_out_uncaught_stands(after_steps) -> None:
    """Pushed sideways (a measured +0.4 m/s) in a single support, then fed its own plan:
    no new trigger, and with stand_margin just short of the depth of two soles side by
    side no landing catches the capture point. The recovery ends after ``steps``
    landings; with stand_after_steps the walker stands at the last of them, the command
    on hold; without it, it walks on."""
    from zmpwalk.online.config import RecoveryConfig

    rc = RecoveryConfig(stand_margin=0.1095, stand_after_steps=after_steps)
    w = _in_single_support(rc)
    st = w.state
    w.observe(CoMState(st[0], st[1] + np.array([0.0, 0.4])))
    for _ in range(int(3.0 / 0.005)):
        st = w.state
        w.update()
        w.observe(CoMState(st[0], st[1]))
        if not w.recovering:
            break
    assert len(w.triggers) == 1 and len(w.recovery_steps) == rc.steps
    if after_steps:
        assert len(w.recovery_stands) == 1 and w.command_on_hold
        assert w.recovery_stands[0].t_start == pytest.approx(w.recovery_steps[-1].t_land)
    else:
        assert not w.recovery_stands and not w.command_on_hold and w.mode == "walking"


def test_commands_set_while_standing_after_a_recovery() -> None:
    """The last command set while on hold is the one taken up; a zero command steps the
    feet (where the recovery left them) side by side and the walker stands."""
    from zmpwalk.online.config import RecoveryConfig

    w = _held_after_a_recovery(RecoveryConfig())
    w.set_command(0.1, 0.0, 0.0)
    w.set_command(0.0, 0.0, 0.0)  # the last one counts
    f = w.feet()
    wide = abs(f["left"].y - f["right"].y)
    for _ in range(int(6.0 / 0.005)):
        w.observe(CoMState(*w.state[:2]))
        w.update()
    assert not w.command_on_hold and w.recovery_stands[-1].ended == "settled"
    assert w.mode == "standing"
    f = w.feet()
    assert abs(abs(f["left"].y - f["right"].y) - w.config.step_width) < 0.05 < abs(wide - 0.2)
    assert abs(f["left"].x - f["right"].x) < 0.05


def test_a_push_while_standing_after_a_recovery_ends_the_hold_with_a_step() -> None:
    """A capture point past the support polygon's edge while on hold starts a standing
    recovery and takes the command up again."""
    from zmpwalk.online.config import RecoveryConfig

    w = _held_after_a_recovery(RecoveryConfig())
    for _ in range(40):  # through the transfer, standing
        w.observe(CoMState(_midpoint(w), np.zeros(2)))
        w.update()
    assert w.command_on_hold and w.mode == "standing"
    poly = w.support_polygon()
    xi = np.array([poly[:, 0].max() + 0.05, _midpoint(w)[1]])  # past the front edge
    w.observe(CoMState(xi, np.zeros(2)))
    w.update()
    stand = w.recovery_stands[-1]
    assert stand.ended == "pushed" and stand.t_end == pytest.approx(w.t - 0.005)
    assert w.triggers[-1][1] == "standing" and w.recovering
    assert w.active_command == (0.2, 0.0, 0.0)


def _outward_step_after_an_inward_landing(
    rc, xi_out: float, v_out: float, strides: int, wz: float = 0.0
):
    """A walker at 0.2 m/s pushed towards its stance foot 0.1 s into a single support
    (``strides`` = 0: the right foot's after t = 3 s; 1: the left foot's after it), a
    measured 0.4 m/s outward: the swing lands beside the stance foot. At that landing
    the estimate puts the CoM moving ``v_out`` [m/s] outward with its capture point
    ``xi_out`` [m] outward of the loaded sole's centre; then it is fed its own plan.
    Turning at ``wz`` [rad/s], outward is along the loaded sole's lateral axis. Returns
    (loaded print, inward landing, the loaded foot's landing after it)."""
    w = _in_single_support(rc, wz=wz)
    for _ in range(strides):
        while w.phase != "double":
            w.update()
        while w.phase == "double":
            w.update()
    for _ in range(20):
        w.update()
    loaded = w.feet()[w.phase]
    out = (1.0 if loaded.side == "left" else -1.0) * np.array(
        [-math.sin(loaded.yaw), math.cos(loaded.yaw)]
    )  # the loaded sole's outward lateral axis in world
    st = w.state
    w.observe(CoMState(st[0], st[1] + 0.4 * out))
    w.update()
    n = len(w.landings)
    c = loaded.position_in_world + (xi_out - v_out / w.omega) * out
    for _ in range(int(2.0 / 0.005)):
        if len(w.landings) == n and _landing_tick(w):
            w.observe(CoMState(c, v_out * out))
        else:
            st = w.state
            w.observe(CoMState(st[0], st[1]))
        w.update()
        if len(w.landings) == n + 2:
            break
    assert [why for _, why in w.triggers] == ["walking"]  # one trigger: the push
    inward, step_out = w.landings[n], w.landings[n + 1]
    assert inward.side != loaded.side and step_out.side == loaded.side
    return loaded, inward, step_out


def _lip_end(y: float, v: float, p: float, t: float, omega: float) -> tuple[float, float]:
    """scipy's integration of the lateral LIP y'' = omega^2 (y - p) over ``t`` [s]."""
    from scipy.integrate import solve_ivp

    sol = solve_ivp(lambda _, s: [s[1], omega**2 * (s[0] - p)], (0.0, t), [y, v],
                    rtol=1e-11, atol=1e-13)  # fmt: skip
    return float(sol.y[0, -1]), float(sol.y[1, -1])


PACING = [  # (xi_out [m], v_out [m/s], inner_double_support [s], strides, wz [rad/s])
    (0.0, 0.0, 0.0, 0, 0.0), (0.05, 0.0, 0.0, 0, 0.0), (0.065, 0.0, 0.0, 0, 0.0),
    (0.068, 0.0, 0.0, 0, 0.0), (0.08, 0.0, 0.0, 0, 0.0), (0.11, 0.0, 0.0, 0, 0.0),
    (0.05, 0.2, 0.0, 1, 0.0), (0.08, -0.1, 0.0, 1, 0.0), (0.02, 0.0, 0.1, 0, 0.0),
    (0.09, 0.0, 0.1, 0, 0.0), (0.05, 0.0, 0.0, 0, 0.3), (0.08, 0.0, 0.0, 0, 0.3),
]  # fmt: skip


@pytest.mark.parametrize(("xi_out", "v_out", "inner_ds", "strides", "wz"), PACING)
def test_a_step_out_past_the_stance_foot_is_as_slow_as_the_capture_point_allows(
    xi_out, v_out, inner_ds, strides, wz
) -> None:
    """The loaded foot's step out after the inward landing takes the most whole samples,
    from single_support up to walking_single_support, after which the step width limit
    still catches the capture point. Here: the lateral LIP y'' = omega^2 (y - p)
    integrated by scipy from the estimate at the inward landing, p at the loaded sole's
    outer edge until lift-off (the landing tick and the double support, one tick at
    inner_double_support 0), then at the inward sole's edge; caught when y + y'/omega
    ends within max_step_width of the inward print, along the loaded sole's lateral
    axis. Right and left stance feet, straight and turning."""
    from zmpwalk.online.config import RecoveryConfig

    rc = RecoveryConfig(inner_double_support=inner_ds)
    case = (xi_out, v_out, strides, wz)
    loaded, inward, step_out = _outward_step_after_an_inward_landing(rc, *case)
    cfg, omega = QpMpcConfig(), math.sqrt(9.81 / 0.8)
    sign = 1.0 if loaded.side == "left" else -1.0
    lateral = sign * np.array([-math.sin(loaded.yaw), math.cos(loaded.yaw)])
    d = np.array([inward.x - loaded.x, inward.y - loaded.y])
    y_in = float(lateral @ d)  # outward of the loaded sole's centre [m]
    edge = 0.5 * SOLE_W - cfg.zmp_margin
    hold = cfg.dt + max(inner_ds, cfg.dt)
    y1, v1 = _lip_end(xi_out - v_out / omega, v_out, edge, hold, omega)

    def caught(t_swing: float) -> bool:
        y, v = _lip_end(y1, v1, y_in + edge, t_swing, omega)
        return y + v / omega <= y_in + LIMITS.max_step_width

    T = cfg.sampling_period
    n_short, n_long = round(rc.single_support / T), round(rc.walking_single_support / T)
    n = next((n for n in range(n_long, n_short, -1) if caught(n * T)), n_short)
    assert step_out.t_land - inward.t_land == pytest.approx(hold - cfg.dt + n * T, abs=1e-9)
    fast = RecoveryConfig(inner_double_support=inner_ds, paced_outward=False)
    _, inward, step_out = _outward_step_after_an_inward_landing(fast, *case)
    assert step_out.t_land - inward.t_land == pytest.approx(
        hold - cfg.dt + rc.single_support, abs=1e-9
    )


def test_the_step_out_pacing_chooses_both_timings_over_its_test_range() -> None:
    """The cases above span both outcomes on each stance foot, double support and turn
    (else their comparison could not fail)."""
    from zmpwalk.online.config import RecoveryConfig

    for cases in ([c for c in PACING if c[3] == 0 and c[2] == 0.0 and c[4] == 0.0],
                  [c for c in PACING if c[3] == 1], [c for c in PACING if c[2] > 0.0],
                  [c for c in PACING if c[4] != 0.0]):  # fmt: skip
        times = set()
        for xi_out, v_out, inner_ds, strides, wz in cases:
            rc = RecoveryConfig(inner_double_support=inner_ds)
            _, inward, step_out = _outward_step_after_an_inward_landing(
                rc, xi_out, v_out, strides, wz
            )
            times.add(round(step_out.t_land - inward.t_land - max(inner_ds, 0.005), 3))
        assert times == {0.2, 0.3}
