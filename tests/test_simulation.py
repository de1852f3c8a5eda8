"""MuJoCo closed loop on the bundled robot: model, estimation, walking, pushes, arms.

These are real simulations (a few seconds each on one core).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from zmpwalk.balance.controller import ArmMotion, ControllerConfig
from zmpwalk.footsteps import FootstepPlan, StepTiming, straight
from zmpwalk.pattern import PatternConfig, generate_pattern
from zmpwalk.simulation.closed_loop import Push, simulate
from zmpwalk.simulation.mujoco_model import build_mujoco


@pytest.fixture(scope="module")
def mj(bundled):
    return build_mujoco(bundled)


def standing(robot, duration):
    plan = FootstepPlan(straight(1, 0.0, 0.2).footsteps[:2], StepTiming(0.7, 0.1, duration, 0.0))
    return generate_pattern(
        plan,
        PatternConfig(
            com_height=robot.description.com_height, sole=robot.description.soles["left"].shape
        ),
    )


@pytest.fixture(scope="module")
def standard_walk(bundled):
    return generate_pattern(
        straight(10, 0.2, 0.2),
        PatternConfig(
            com_height=bundled.description.com_height, sole=bundled.description.soles["left"].shape
        ),
    )


@pytest.fixture(scope="module")
def walk_logs(bundled, mj, standard_walk):
    return {
        stab: simulate(standard_walk, bundled, ControllerConfig(stabilizer=stab), mj=mj)
        for stab in (True, False)
    }


def test_model_generated_from_urdf(bundled, mj) -> None:
    m = mj.model
    assert m.nu == len(bundled.joint_names)
    assert m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert m.opt.timestep == pytest.approx(0.001)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    total = float(np.sum(m.body_mass))
    # MuJoCo bounds each massless link (sole, sensor frames) at 0.1 g: 5 of them here
    assert total == pytest.approx(bundled.mass, abs=1e-3)
    for side in ("left", "right"):
        g = mj.sole_geom[side]
        shape = bundled.description.soles[side].shape
        np.testing.assert_allclose(m.geom_size[g][:2], [shape.length / 2, shape.width / 2])
    # torque limits from the URDF
    for name in bundled.joint_names:
        a = m.actuator(f"{name}_servo").id
        jid = bundled.model.getJointId(name)
        effort = bundled.model.effortLimit[bundled.model.joints[jid].idx_v]
        np.testing.assert_allclose(m.actuator_forcerange[a], [-effort, effort])
    for name in (
        "left_force",
        "left_torque",
        "right_force",
        "right_torque",
        "imu_quat",
        "imu_gyro",
        "imu_acc",
    ):
        assert m.sensor(name).id >= 0


def test_measured_zmp_matches_contact_cop_and_com_estimate(bundled, mj, walk_logs) -> None:
    """Ankle F/T ZMP against the CoP of MuJoCo's contact forces; estimated against true CoM."""
    log = walk_logs[True]
    both = np.isfinite(log.zmp_measured[:, 0]) & np.isfinite(log.cop_contact[:, 0])
    err = np.linalg.norm(log.zmp_measured[both] - log.cop_contact[both], axis=1)
    assert np.sqrt(np.mean(err**2)) < 0.01  # walking, impacts included
    quiet = both & (log.t < 0.9)  # standing before the first step
    assert np.abs(log.zmp_measured[quiet] - log.cop_contact[quiet]).max() < 1e-3
    com_err = np.linalg.norm(log.com_estimate - log.com_true, axis=1)
    assert np.sqrt(np.mean(com_err**2)) < 0.01


def test_walks_ten_steps_with_zmp_inside_support(standard_walk, walk_logs) -> None:
    log = walk_logs[True]
    assert not log.fell
    planned = np.linalg.norm(standard_walk.com[-1, :2] - standard_walk.com[0, :2])
    walked = np.linalg.norm(log.com_true[-1, :2] - log.com_true[0, :2])
    assert walked >= 0.9 * planned
    inside = log.inside_margin[np.isfinite(log.inside_margin)]
    assert np.mean(inside > 0) >= 0.99
    assert log.real_time_factor > 1.0  # the figure itself is a benchmark (bench/)


def test_stabilizer_tracks_zmp_better_than_playback(walk_logs) -> None:
    def rms(log):
        e = np.linalg.norm(log.zmp_measured - log.zmp_ref, axis=1)
        return float(np.sqrt(np.nanmean(e**2)))

    assert rms(walk_logs[True]) < 0.8 * rms(walk_logs[False])
    assert rms(walk_logs[True]) < 0.045


def test_foot_damping_lowers_zmp_error_and_its_ringing(
    bundled, mj, standard_walk, walk_logs
) -> None:
    """The stance ankle's CoP loop against the stabilizer alone, same walk: lower RMS and
    less of the error's power above 30 Hz (the ringing of the ZMP feedback loop)."""
    from scipy.signal import welch

    from zmpwalk.balance.foot_damping import FootDampingGains

    without = simulate(
        standard_walk, bundled, ControllerConfig(foot_damping=FootDampingGains(0.0)), mj=mj
    )
    assert not without.fell

    def rms_and_ringing(log):
        e = log.zmp_measured - log.zmp_ref
        f, p = welch(np.nan_to_num(e), fs=1.0 / standard_walk.dt, nperseg=256, axis=0)
        power = p.sum(axis=1)
        rms = float(np.sqrt(np.nanmean(np.sum(e**2, axis=1))))
        return rms, float(power[f >= 30.0].sum() / power.sum())

    rms_on, ring_on = rms_and_ringing(walk_logs[True])
    rms_off, ring_off = rms_and_ringing(without)
    assert rms_on < 0.9 * rms_off
    assert ring_on < 0.6 * ring_off


@pytest.mark.parametrize("direction", ["x", "-x", "y", "-y"])
def test_standing_survives_push_of_015_m_per_s(bundled, mj, direction) -> None:
    impulse = 0.15 * bundled.mass  # N s for a 0.15 m/s change of the CoM velocity
    log = simulate(
        standing(bundled, 3.0),
        bundled,
        ControllerConfig(),
        pushes=(Push(1.0, impulse, direction),),
        mj=mj,
    )
    assert not log.fell
    # the push moved the robot: the CoM left its reference measurably, then came back
    dev = np.linalg.norm(log.com_true[:, :2] - log.com_ref[:, :2], axis=1)
    assert dev.max() > 0.003
    assert dev[-1] < 0.01
    assert np.nanmax(log.foot_tilt) < math.radians(2.0)  # feet stay flat


def test_keeps_walking_after_a_push_mid_walk(bundled, mj, standard_walk) -> None:
    log = simulate(
        standard_walk,
        bundled,
        ControllerConfig(),
        pushes=(Push(4.0, 0.1 * bundled.mass, "y"),),
        mj=mj,
    )
    assert not log.fell
    walked = np.linalg.norm(log.com_true[-1, :2] - log.com_true[0, :2])
    assert walked >= 0.9 * 2.0


def test_arm_rhythm_while_balancing(bundled, mj) -> None:
    """Hands swing forward and up together; their motion is embedded in the CoM Jacobian,
    so the body moves back against them and the CoM stays over the feet."""
    motion = ArmMotion(amplitude=0.1, frequency=0.8)
    log = simulate(standing(bundled, 4.0), bundled, ControllerConfig(arm_motion=motion), mj=mj)
    assert not log.fell
    inside = log.inside_margin[np.isfinite(log.inside_margin)]
    assert np.mean(inside > 0) == 1.0
    w = 2 * math.pi * motion.frequency
    hand_x = np.array(
        [0.5 * motion.amplitude * min(1.0, t * motion.frequency) * math.sin(w * t) for t in log.t]
    )
    base_x = log.base_position[:, 0] - log.base_position[:, 0].mean()
    assert np.ptp(base_x) > 0.005  # the body compensates ...
    assert np.corrcoef(base_x, hand_x)[0, 1] < -0.5  # ... against the hands
    assert np.ptp(log.com_true[:, 0]) < 0.3 * np.ptp(base_x)  # and the CoM barely moves


def test_multibody_correction_lowers_the_simulated_zmp_error(
    bundled, mj, standard_walk, walk_logs
) -> None:
    """Below 3 Hz (the gait itself, without impacts and servo ringing), playing back the
    corrected pattern tracks the ZMP reference better than the uncorrected one."""
    from zmpwalk.dynamics.correction import correct_multibody_zmp
    from zmpwalk.results.sim_files import low_frequency_zmp_error

    corrected = correct_multibody_zmp(standard_walk, bundled).pattern
    log = simulate(corrected, bundled, ControllerConfig(stabilizer=False), mj=mj)
    assert not log.fell

    def rms(x):
        return float(np.sqrt(np.mean(x**2)))

    before = rms(low_frequency_zmp_error(walk_logs[False]))
    after = rms(low_frequency_zmp_error(log))
    assert after < 0.75 * before
    # and the stabilizer beats playback on the same measure
    assert rms(low_frequency_zmp_error(walk_logs[True])) < before


def test_talos_walks_in_mujoco(talos) -> None:
    """The same pipeline on a robot not designed here (meshes resolved from package://)."""
    pattern = generate_pattern(
        straight(4, 0.2, 0.2),
        PatternConfig(
            com_height=talos.description.com_height, sole=talos.description.soles["left"].shape
        ),
    )
    log = simulate(pattern, talos, ControllerConfig())
    assert not log.fell
    walked = np.linalg.norm(log.com_true[-1, :2] - log.com_true[0, :2])
    assert walked >= 0.9 * 0.8
    inside = log.inside_margin[np.isfinite(log.inside_margin)]
    assert np.mean(inside > 0) >= 0.99


def test_stabilizer_keeps_feet_flatter_and_settles_sooner(bundled, mj) -> None:
    """Same 11 N s forward push: without the stabilizer the robot rocks onto its toes
    and takes longer to bring the ZMP back to its reference."""
    from zmpwalk.results.sim_files import push_response

    pattern = standing(bundled, 3.0)
    push = (Push(1.0, 11.0, "x"),)
    on = push_response(simulate(pattern, bundled, ControllerConfig(), pushes=push, mj=mj))[0]
    off = push_response(
        simulate(pattern, bundled, ControllerConfig(stabilizer=False), pushes=push, mj=mj)
    )[0]
    assert on.max_foot_tilt < 0.5 * off.max_foot_tilt
    assert on.settle_time is not None
    assert off.settle_time is None or on.settle_time < 0.5 * off.settle_time
    assert on.peak_zmp_excursion <= off.peak_zmp_excursion + 0.002


@pytest.mark.parametrize(
    ("time", "duration"),
    [(0.1, 0.05), (0.1012, 0.002), (0.1031, 0.0001), (0.0999, 0.0003)],
    ids=["ticks", "between-ticks", "inside-one-physics-step", "across-a-tick"],
)
def test_a_push_delivers_its_impulse_however_short(bundled, time: float, duration: float) -> None:
    """With contacts off only the push moves the robot's horizontal momentum: m dv_CoM
    (MuJoCo's subtree velocity, 0.1 s after the push, against the same run unpushed)
    equals the impulse, for pushes on controller ticks, between them (5 ms), inside one
    1 ms physics step and across a tick."""
    pattern = standing(bundled, 0.3)

    def run(pushes: tuple[Push, ...]):
        mj = build_mujoco(bundled)
        mj.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        return simulate(pattern, bundled, ControllerConfig(), pushes=pushes, mj=mj)

    free, pushed = run(()), run((Push(time, 3.0, "y", duration),))
    k = int(np.searchsorted(free.t, 0.2))
    dp = bundled.mass * (pushed.com_vel_true[k] - free.com_vel_true[k])
    np.testing.assert_allclose(dp, [0.0, 3.0], atol=1e-3)
