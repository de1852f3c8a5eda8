"""Balance under disturbances in MuJoCo on the bundled robot: the live online walker,
recovery steps against the capture point (Pratt 2006), sensor noise and latency.

Thresholds are on simulated outcomes; capture-point predictions are computed here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry import margin_inside, sole_corners

from zmpwalk.balance.controller import ControllerConfig
from zmpwalk.balance.stabilizer import StabilizerGains
from zmpwalk.footsteps import straight
from zmpwalk.online.commands import CommandSchedule
from zmpwalk.online.config import QpMpcConfig, RecoveryConfig
from zmpwalk.online.live import WalkerTargets
from zmpwalk.pattern import PatternConfig, generate_pattern
from zmpwalk.simulation.closed_loop import Push, simulate, simulate_source
from zmpwalk.simulation.mujoco_model import build_mujoco
from zmpwalk.simulation.sensors import SensorConfig

LIFT = 0.6 + 3 * 0.8
"""[s] a right single support's lift-off at 0.2 m/s (first transfer 0.6 s, steps of 0.8 s)"""
PHASES = {"early single support": LIFT + 0.1, "late single support": LIFT + 0.5,
          "double support": LIFT + 0.75}  # fmt: skip


@pytest.fixture(scope="module")
def mj(bundled):
    return build_mujoco(bundled)


@pytest.fixture(scope="module")
def standard_walk(bundled):
    d = bundled.description
    return generate_pattern(
        straight(10, 0.2, 0.2), PatternConfig(com_height=d.com_height, sole=d.soles["left"].shape)
    )


def cop_rms(log) -> float:
    """RMS distance [m] of MuJoCo's contact CoP (the physical ZMP) from the ZMP reference."""
    e = np.linalg.norm(log.cop_contact - log.zmp_ref, axis=1)
    return float(np.sqrt(np.nanmean(e**2)))


def live(
    bundled, vx: float, duration: float, stepping: bool = True, **recovery: float
) -> WalkerTargets:
    d = bundled.description
    return WalkerTargets(
        CommandSchedule.constant(vx, 0.0, 0.0),
        duration,
        QpMpcConfig(com_height=d.com_height),
        sole=d.soles["left"].shape,
        limits=d.step_limits(),
        recovery=RecoveryConfig(stepping=stepping, **recovery),
    )


def test_live_walker_walks_the_command_without_replanning_from_the_estimate(bundled, mj):
    src = live(bundled, 0.2, 6.0)
    log = simulate_source(src, bundled, ControllerConfig(), mj=mj)
    assert not log.fell
    assert src.walker.n_feedback == 0  # undisturbed, the estimate stays on the plan
    assert cop_rms(log) < 0.03
    assert log.com_true[-1, 0] > 0.8 * 0.2 * (6.0 - 0.6 - 0.8)  # after the first transfer


@pytest.mark.parametrize("direction", ["x", "-x"])
def test_standing_push_beyond_the_ankle_needs_and_takes_recovery_steps(bundled, mj, direction):
    """Capture point right after a push J at the CoM: xi = J / (m omega). At 30 N s it lies
    0.17 m out, beyond the sole's front/back edge (0.11 m): the ankle alone fails, stepping
    recovers (the swing foot landing flat on the tipped robot), and the robot comes back
    to rest."""
    J = 30.0
    omega = math.sqrt(9.81 / bundled.description.com_height)
    assert J / (bundled.mass * omega) > 0.11  # the prediction: a step is needed
    push = (Push(1.0, J, direction),)
    ankle = simulate_source(live(bundled, 0.0, 3.0, stepping=False), bundled, pushes=push, mj=mj)
    assert ankle.fell
    src = live(bundled, 0.0, 4.0)
    log = simulate_source(src, bundled, pushes=push, mj=mj)
    assert not log.fell
    steps = src.walker.recovery_steps
    assert steps and steps[0].t_trigger < 1.1  # decided during the push
    sign = 1.0 if direction == "x" else -1.0
    assert sign * steps[0].x > 0.05  # the first step goes the way of the push
    speed = np.linalg.norm(log.com_vel_true[-20:], axis=1)
    assert speed.max() < 0.1  # back at rest


def test_walking_push_in_late_single_support_recovered_by_steps(bundled, mj):
    """25 N s forward at 0.2 m/s, 0.5 s into a single support: the capture point jumps by
    J / (m omega) = 0.14 m, beyond the stance sole's front edge; recovery steps catch it."""
    J = 25.0
    omega = math.sqrt(9.81 / bundled.description.com_height)
    assert J / (bundled.mass * omega) > 0.11
    t = PHASES["late single support"]
    src = live(bundled, 0.2, 6.0)
    log = simulate_source(src, bundled, pushes=(Push(t, J, "x"),), mj=mj)
    assert not log.fell
    assert src.walker.recovery_steps


def test_walking_push_early_in_single_support_needs_a_swing_the_foot_can_make(bundled, mj):
    """25 N s forward 0.1 s after lift-off at 0.2 m/s. Cutting the swing to 0.2 s from
    lift-off lands it one MPC sample after the trigger: a quintic over 0.27 m in 0.1 s
    peaks at 10/sqrt(3) * 0.27 / 0.1^2 = 156 m/s^2, the foot lands hard
    and the robot falls. The walking recovery timing (0.3 s from lift-off, at least
    0.2 s after the trigger) survives."""
    J, t = 25.0, PHASES["early single support"]
    quick = live(bundled, 0.2, 5.5, walking_single_support=0.2, min_landing_time=0.1)
    assert simulate_source(quick, bundled, pushes=(Push(t, J, "x"),), mj=mj).fell
    src = live(bundled, 0.2, 5.5)
    log = simulate_source(src, bundled, pushes=(Push(t, J, "x"),), mj=mj)
    assert not log.fell
    first = src.walker.recovery_steps[0]
    assert first.t_land - first.t_trigger == pytest.approx(0.2, abs=1e-6)  # not sooner
    assert first.t_land - (t - 0.1) <= 0.4 + 1e-9  # from lift-off: cut from 0.7 s
    assert first.x > log.com_true[round(t / 0.005), 0] + 0.2  # a long step ahead of the CoM


def test_walking_push_out_past_the_stance_foot_lands_the_swing_then_steps_out(bundled, mj):
    """15 N s towards -y 0.1 s after lift-off at 0.2 m/s, the right foot in stance: the
    capture point runs out past the right sole, where the left foot cannot go (legs
    never cross). The swing foot lands at once, short and beside the stance foot, and
    the right foot steps out in a quick step: the robot survives (the walking recovery
    timing, quick_outward off, falls from about 14 N s here, docs/simulation.md)."""
    t, lift = PHASES["early single support"], LIFT
    src = live(bundled, 0.2, 6.0)
    log = simulate_source(src, bundled, pushes=(Push(t, 15.0, "-y"),), mj=mj)
    assert not log.fell
    w = src.walker
    stance = next(f for f in w.landings if f.side == "right" and f.t_land < lift)
    first, second = w.recovery_steps[:2]
    assert first.side == "left" and first.t_land - lift <= 0.3 + 1e-9
    assert first.y - stance.y < 0.15  # beside the stance foot
    assert second.side == "right" and second.t_land - first.t_land <= 0.3 + 1e-9
    assert second.y < stance.y - 0.15  # stepped out, the way of the push


@pytest.mark.parametrize(
    ("phase", "direction"),
    [(p, d) for p in PHASES for d in ("x", "-x", "y", "-y")
     if (p, d) not in {("early single support", "-y"), ("double support", "y")}],
)  # fmt: skip
def test_walking_survives_25_n_s_at_three_phases_of_the_gait(bundled, mj, phase, direction):
    """25 N s at 0.2 m/s, early and late in a (right) single support and in the double
    support before the next one, in the four directions. Left out: towards the stance
    foot early in a single support and in double support, where the two-stage capture
    bound of non-crossing steps at the step width limit is below 25 N s (19.5 and
    18.9 N s, docs/simulation.md)."""
    src = live(bundled, 0.2, 8.0)
    log = simulate_source(src, bundled, pushes=(Push(PHASES[phase], 25.0, direction),), mj=mj)
    assert not log.fell


@pytest.mark.parametrize("offset", [-0.05, -0.02, 0.0])
def test_walking_push_out_past_the_stance_foot_late_in_a_swing_steps_out_paced(bundled, mj, offset):
    """25 N s towards -y late in a right single support: the left swing lands beside
    the right foot, and the capture point predicted at that landing still lies within
    the step width limit after a 0.3 s step out, so the right foot takes 0.3 s (not the
    quick 0.2 s, which lands harder): it lands out the way of the push, and the robot
    survives at each push time."""
    src = live(bundled, 0.2, 8.0)
    t = PHASES["late single support"] + offset
    log = simulate_source(src, bundled, pushes=(Push(t, 25.0, "-y"),), mj=mj)
    assert not log.fell
    first, second = src.walker.recovery_steps[:2]
    assert first.side == "left" and second.side == "right"
    assert second.t_land - first.t_land == pytest.approx(0.305, abs=1e-6)  # a tick + 0.3 s
    assert second.y < first.y - 0.3


def test_walking_push_to_the_swing_side_late_in_single_support_lengthens_the_swing(bundled, mj):
    """22 N s towards +y 0.5 s into a left swing at 0.2 m/s: at the trigger, one MPC
    sample later, the swing has one sample left and its landing is fixed; landing there,
    the robot falls. Put off by a sample (min_landing_time 0.2 s), the landing moves
    out: the left foot lands wide, its outer edge beyond the capture point
    xi = c + c'/omega (computed here from MuJoCo's CoM) at touch-down, and it survives."""
    J, lift = 22.0, LIFT
    omega = math.sqrt(9.81 / bundled.description.com_height)
    half_sole = 0.5 * bundled.description.soles["left"].shape.width
    push = (Push(lift + 0.5, J, "y"),)
    fixed = live(bundled, 0.2, 6.0, min_landing_time=0.1)
    assert simulate_source(fixed, bundled, pushes=push, mj=mj).fell
    src = live(bundled, 0.2, 6.0)
    log = simulate_source(src, bundled, pushes=push, mj=mj)
    assert not log.fell
    first = src.walker.recovery_steps[0]
    stance = next(f for f in src.walker.landings if f.side == "right" and f.t_land < lift)
    assert first.side == "left" and first.t_land - first.t_trigger >= 0.2 - 1e-9
    print(f"landed {first.y - stance.y:.3f} m out")
    assert first.y - stance.y > QpMpcConfig().step_width + 0.1  # wide
    k = round(first.t_land / 0.005)
    xi = log.com_true[k, 1] + log.com_vel_true[k, 1] / omega
    assert first.y + half_sole > xi  # the capture point inside the landed sole


def test_walking_push_caught_then_the_walker_stands_and_resumes_the_command(bundled, mj):
    """22 N s towards +y in the double support before a right swing at 0.2 m/s (the
    left foot about to carry the robot). The right foot swings in beside the left one
    and the left foot steps out, which catches the capture point: the walker stands on
    its feet as they landed once the capture point lies inside their hull by
    stand_margin (the true capture point, computed here from MuJoCo's CoM and scipy's
    hull of the two soles), and resumes the command when settled."""
    t = PHASES["double support"]
    push = (Push(t, 22.0, "y"),)
    src = live(bundled, 0.2, 8.0)
    log = simulate_source(src, bundled, pushes=push, mj=mj)
    assert not log.fell
    w, rc = src.walker, RecoveryConfig()
    stands = w.recovery_stands
    for s in stands:
        assert s.ended == "settled" and s.t_end - s.t_start >= rc.stand_time - 1e-9
        assert not any(s.t_start < f.t_land < s.t_end for f in w.landings)  # stood
    stand = stands[0]
    caught = [f for f in w.landings if f.t_land <= stand.t_start][-2:]
    assert caught[-1].t_land == pytest.approx(stand.t_start)
    omega = math.sqrt(9.81 / bundled.description.com_height)
    k = round(stand.t_start / 0.005)
    xi = log.com_true[k, :2] + log.com_vel_true[k] / omega
    sole = bundled.description.soles["left"].shape
    soles = [sole_corners(np.array([f.x, f.y, f.yaw]), sole.length, sole.width) for f in caught]
    hull = margin_inside(xi, np.vstack(soles))
    print(f"capture point {hull:.3f} m inside the hull; stood {stand.t_end - stand.t_start:.2f} s")
    assert hull > 0.5 * w.stand_margin  # the true capture point, well inside
    assert w.mode == "walking" and not w.command_on_hold
    k1 = round(stands[-1].t_end / 0.005)
    ahead = log.com_true[-1, 0] - log.com_true[k1, 0]
    print(f"{len(stands)} stands; {ahead:.2f} m walked on in {log.t[-1] - log.t[k1]:.2f} s")
    assert ahead > 0.1  # walking on along the command


@pytest.mark.parametrize("direction", ["y", "-y"])
def test_standing_sideways_push_against_the_two_step_capture_bound(bundled, mj, direction):
    """Pushed sideways, the unloaded foot lifts at once and steps in beside the loaded
    one in a short single support, then the loaded one steps out: the capture point
    xi(T) = p + (xi_0 - p) exp(omega T) (Koolen 2012), the ankle holding it at the loaded
    sole's outer edge p, must lie inside the outward sole when it lands after
    T = inner single + inner double (at least a control tick) + single support. That
    bounds the impulse (computed here, about 45 N s); at four push times 0.15 s apart the
    robot survives 0.85 of it and falls at 1.1, at three of the four at least (survival
    near the bound depends on the push's timing against the sway)."""
    d, rc = bundled.description, RecoveryConfig()
    lim = d.step_limits()
    omega = math.sqrt(9.81 / d.com_height)
    w, half = d.soles["left"].shape.width, 0.5 * QpMpcConfig().step_width
    p = half + 0.5 * w
    inward = max(lim.min_step_width, w + lim.sole_clearance + QpMpcConfig().sole_margin)
    reach = half - inward + lim.max_step_width + 0.5 * w
    T = rc.inner_single_support + max(rc.inner_double_support, 0.005) + rc.single_support
    bound = bundled.mass * omega * (p + (reach - p) * math.exp(-omega * T))
    print(f"two-step capture bound {bound:.1f} N s")
    sign = 1.0 if direction == "y" else -1.0
    as_bound = {0.85: 0, 1.1: 0}  # runs that survive below the bound, fall above it
    for t in (0.8, 0.95, 1.1, 1.25):
        for scale in as_bound:
            src = live(bundled, 0.0, 4.0)
            log = simulate_source(src, bundled, pushes=(Push(t, scale * bound, direction),), mj=mj)
            as_bound[scale] += log.fell is (scale > 1.0)
            if log.fell:
                continue
            first, second = src.walker.recovery_steps[:2]
            assert (first.side, second.side) == (
                ("right", "left") if sign > 0 else ("left", "right")
            )
            # the first step lifts at the trigger, lands one inner single support later
            assert first.t_land - first.t_trigger == pytest.approx(rc.inner_single_support)
            assert second.t_land - first.t_land == pytest.approx(
                max(rc.inner_double_support, 0.005) + rc.single_support
            )
            assert sign * second.y > half + 0.2  # stepped out
    print(f"as the bound predicts, of 4: {as_bound}")
    assert min(as_bound.values()) >= 3


def test_standing_sideways_40_n_s_survives_some_push_times(bundled, mj):
    """40 N s along y and -y, 0.88 of the two-step capture bound (previous test): the
    steps catch the capture point near the outward sole's edge, and whether the robot
    survives depends on the push's timing against the sway (landing impacts, the sole
    rocking on its edge). At eight push times 0.8 to 1.22 s it survives most of them
    (11 of 16 measured); half is the bar here."""
    survived = 0
    for direction in ("y", "-y"):
        for i in range(8):
            src = live(bundled, 0.0, 7.0)
            push = (Push(0.8 + 0.45 * i / 8, 40.0, direction),)
            survived += not simulate_source(src, bundled, pushes=push, mj=mj).fell
    print(f"survived {survived} of 16")
    assert survived >= 8


@pytest.mark.parametrize(("direction", "J"), [("x", 32.0), ("-x", 32.0), ("y", 34.0), ("-y", 34.0)])
def test_standing_survives_32_n_s_along_x_and_34_along_y(bundled, mj, direction, J):
    """Standing, 32 N s along x and -x and 34 N s along y and -y (1.4x the 23 N s the
    ankle alone survives along x; along y 0.75 of the two-step capture bound, about the
    33 N s of the ankle alone, which the steps keep at every push time tried): recovery
    steps catch them and the robot comes back to rest (at 32 N s along -x after about
    15 steps). The stretched leg's sole lifting in double support
    (ControllerConfig.reach_knee) keeps the landing from throwing the robot off the
    ground."""
    src = live(bundled, 0.0, 7.0)
    log = simulate_source(src, bundled, pushes=(Push(1.0, J, direction),), mj=mj)
    assert not log.fell
    assert len(src.walker.recovery_steps) >= 2
    assert src.walker.mode == "standing"  # the steps ended beside each other
    speed = np.linalg.norm(log.com_vel_true[-20:], axis=1)
    assert speed.max() < 0.1  # back at rest


def test_standing_sideways_41_n_s_needs_the_estimate_in_the_plans_heading(bundled, mj):
    """41 N s along y and -y at six push times: the pushed robot turns on its soles
    (0.1-0.4 rad), and with the IMU's heading the estimated CoM turns with it against the
    plan whose steps the joints place relative to the stance foot; anchored at the
    stance sole's planned yaw (the default) the estimate stays in the plan's frame. The
    default survives most of the twelve pushes, the IMU heading few (11 and 1 measured)."""
    from zmpwalk.balance.state_estimation import EstimatorConfig

    survived = {True: 0, False: 0}
    for direction in ("y", "-y"):
        for t in (0.80, 0.86, 0.92, 0.98, 1.04, 1.10):
            for heading in survived:
                cfg = ControllerConfig(estimator=EstimatorConfig(stance_heading=heading))
                src = live(bundled, 0.0, 7.0)
                log = simulate_source(src, bundled, cfg, pushes=(Push(t, 41.0, direction),), mj=mj)
                survived[heading] += not log.fell and src.walker.mode == "standing"
    print(f"survived with the planned heading {survived[True]}, the IMU's {survived[False]}")
    assert survived[True] >= 8
    assert survived[False] <= 4


def test_small_push_no_step_as_the_capture_point_predicts(bundled, mj):
    J = 0.15 * bundled.mass
    omega = math.sqrt(9.81 / bundled.description.com_height)
    assert J / (bundled.mass * omega) < 0.11 - live(bundled, 0.0, 3.0).walker.capture_margin
    src = live(bundled, 0.0, 3.0)
    log = simulate_source(src, bundled, pushes=(Push(1.0, J, "x"),), mj=mj)
    assert not log.fell
    assert src.walker.recovery_steps == [] and src.walker.triggers == []


def test_imu_and_ft_noise_filtered(bundled, mj, standard_walk):
    noisy = SensorConfig(imu_noise=0.5, ft_force_noise=2.0, ft_torque_noise=0.2, seed=1)
    log = simulate(standard_walk, bundled, ControllerConfig(), mj=mj, sensors=noisy)
    assert not log.fell
    assert cop_rms(log) <= 0.030
    worse = SensorConfig(imu_noise=2.0, ft_force_noise=2.0, ft_torque_noise=0.2, seed=1)
    assert not simulate(standard_walk, bundled, ControllerConfig(), mj=mj, sensors=worse).fell


@pytest.mark.parametrize("seed", [0, 3])
def test_imu_noise_alone_sets_off_no_recovery_step_standing(bundled, mj, seed) -> None:
    """Standing 3 s, unpushed, IMU 2 deg and F/T noise: no trigger and no step (seed 3's
    first reading put the kinematic CoM 58 mm off). MuJoCo's capture point stays deeper
    inside scipy's hull of the soles than the trigger's margin, so a trigger would be
    the estimate's alone."""
    sensors = SensorConfig(imu_noise=2.0, ft_force_noise=2.0, ft_torque_noise=0.2, seed=seed)
    src = live(bundled, 0.0, 3.0)
    log = simulate_source(src, bundled, mj=mj, sensors=sensors)
    assert not log.fell
    feet = src.walker.feet()
    d = bundled.description.soles["left"].shape
    corners = np.vstack(
        [sole_corners(np.array([f.x, f.y, f.yaw]), d.length, d.width) for f in feet.values()]
    )
    omega = math.sqrt(9.81 / bundled.description.com_height)
    xi = log.com_true[:, :2] + log.com_vel_true / omega
    shallowest = min(margin_inside(p, corners) for p in xi)
    assert shallowest > src.walker.capture_margin
    assert src.walker.triggers == [] and src.walker.recovery_steps == []


def test_latency_of_20_ms_with_the_default_gains_scaled_for_the_delay(bundled, mj, standard_walk):
    """The default gains, k_p lowered from the known delay (delay_gain_scaling), the CoM
    predicted across it: no fall, the physical ZMP within 40 mm RMS of its reference."""
    cfg = ControllerConfig()
    assert cfg.gains == StabilizerGains() and cfg.delay_gain_scaling
    log = simulate(standard_walk, bundled, cfg, mj=mj, sensors=SensorConfig(latency=0.02))
    assert not log.fell
    assert cop_rms(log) <= 0.040


def test_latency_of_20_ms_with_gains_set_by_hand_and_no_scaling(bundled, mj, standard_walk):
    """delay_gain_scaling off applies the gains as given: k_c 4.5, k_p 0.25 by hand also
    keep the ZMP within 40 mm RMS at 20 ms; k_p 1 as given does not (about 90 mm)."""
    sensors = SensorConfig(latency=0.02)
    hand = ControllerConfig(gains=StabilizerGains(k_c=4.5, k_p=0.25), delay_gain_scaling=False)
    log = simulate(standard_walk, bundled, hand, mj=mj, sensors=sensors)
    assert not log.fell and cop_rms(log) <= 0.040
    assert log.gains == hand.gains
    raw = simulate(
        standard_walk, bundled, ControllerConfig(delay_gain_scaling=False), mj=mj, sensors=sensors
    )
    assert raw.fell or cop_rms(raw) > 0.060
