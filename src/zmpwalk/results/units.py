"""Units and meaning of every column of the result CSVs, in one place.

``docs/results.md`` shows this table; ``summary.json`` carries it as ``units``.
Every position and velocity is in the world frame.
"""

from __future__ import annotations

from collections.abc import Iterable

_XYZ = ("x", "y", "z")

COLUMNS: dict[str, dict[str, str]] = {
    "trajectory.csv": {
        "t": "s: time",
        **{f"com_{a}": "m: CoM position (pattern)" for a in _XYZ},
        **{f"com_v{a}": "m/s: CoM velocity" for a in _XYZ},
        **{f"com_a{a}": "m/s^2: CoM acceleration" for a in _XYZ},
        "zmp_x": "m: cart-table ZMP of the pattern",
        "zmp_y": "m: cart-table ZMP of the pattern",
        "zmp_ref_x": "m: ZMP reference",
        "zmp_ref_y": "m: ZMP reference",
        **{
            f"{s}_{a}": "rad: sole heading" if a == "yaw" else "m: sole position"
            for s in ("left", "right")
            for a in (*_XYZ, "yaw")
        },
        "phase": "text: support phase, double, left or right (the support foot)",
    },
    "footsteps.csv": {
        "t_land": "s: when the foot lands",
        "side": "text: left or right",
        "x": "m: sole centre",
        "y": "m: sole centre",
        "yaw": "rad: sole heading",
    },
    "joints.csv": {
        "t": "s: time",
        **{f"base_{a}": "m: base (root link) position" for a in _XYZ},
        **{f"base_q{a}": "1: base orientation, unit quaternion" for a in (*_XYZ, "w")},
        "<joint name>": "rad: one column per URDF joint",
    },
    "sim_joints.csv": {
        "t": "s: time",
        **{f"base_{a}": "m: base (root link) position (MuJoCo)" for a in _XYZ},
        **{f"base_q{a}": "1: base orientation, unit quaternion" for a in (*_XYZ, "w")},
        "<joint name>": "rad: one column per URDF joint (MuJoCo)",
    },
    "sim.csv": {
        "t": "s: time",
        **{f"base_{a}": "m: base position (MuJoCo)" for a in _XYZ},
        **{f"base_q{a}": "1: base orientation, unit quaternion" for a in (*_XYZ, "w")},
        **{f"com_{a}": "m: CoM (MuJoCo)" for a in _XYZ},
        **{f"com_est_{a}": "m: the controller's CoM estimate" for a in _XYZ},
        "zmp_x": "m: ZMP measured by the ankle F/T sensors",
        "zmp_y": "m: ZMP measured by the ankle F/T sensors",
        "cop_contact_x": "m: centre of pressure of MuJoCo's contact forces",
        "cop_contact_y": "m: centre of pressure of MuJoCo's contact forces",
        "zmp_ref_x": "m: ZMP reference",
        "zmp_ref_y": "m: ZMP reference",
        **{f"com_ref_{a}": "m: CoM reference" for a in _XYZ},
        "fz_left": "N: ground normal force on the left foot, from its ankle F/T (quasi-static: "
        "a foot in the air reads its own inertia, some 20 N)",
        "fz_right": "N: ground normal force on the right foot, from its ankle F/T (quasi-static)",
        "tilt_left": "rad: tilt of the left sole from horizontal",
        "tilt_right": "rad: tilt of the right sole from horizontal",
        "zmp_margin": "m: signed distance of the measured ZMP inside the support polygon",
        **{
            f"sole_{s}_{a}": "rad: sole heading (MuJoCo)"
            if a == "yaw"
            else "m: sole centre (MuJoCo)"
            for s in ("left", "right")
            for a in ("x", "y", "yaw")
        },
    },
    "landings.csv": {
        "t_land": "s: when the live walker set the foot down",
        "side": "text: left or right",
        "x": "m: the walker's landing target, sole centre",
        "y": "m: the walker's landing target, sole centre",
        "yaw": "rad: the walker's landing target, sole heading",
        "recovery": "1: a recovery step (0: a step of the walk or stand)",
        "x_sim": "m: MuJoCo's sole centre at t_land",
        "y_sim": "m: MuJoCo's sole centre at t_land",
        "yaw_sim": "rad: MuJoCo's sole heading at t_land",
    },
}


RUN_SUMMARY: dict[str, str] = {
    "simulation.fall_time": "s: the tick the robot fell at, or the run's last one when it "
    "ended falling (falling_at_end) (null: it did not)",
    "simulation.final_tilt": "rad: tilt of the base from upright at the run's end",
    "simulation.duration": "s: simulated time",
    "simulation.distance_walked": "m: horizontal distance of MuJoCo's CoM, start to end",
    "simulation.planned_distance": "m: the same of the planned CoM",
    "simulation.distance_ratio": "1: distance_walked / planned_distance",
    "simulation.zmp_inside_support_share": "1: share of the ticks with the measured ZMP "
    "inside the support polygon",
    "simulation.min_zmp_margin": "m: least signed distance of the measured ZMP inside it",
    "simulation.estimator.com_error_rms": "m: the CoM estimate against MuJoCo's",
    "simulation.estimator.zmp_vs_contact_cop_rms": "m: the F/T ZMP against MuJoCo's contact CoP",
    "simulation.max_foot_tilt": "rad: largest tilt of a sole from horizontal",
    "simulation.real_time_factor": "1: simulated over wall-clock time",
    "simulation.wall_time": "s: wall-clock time of the closed loop",
    "simulation.pushes[].time": "s: start of the push",
    "simulation.pushes[].impulse": "N s",
    "simulation.pushes[].duration": "s",
    "simulation.pushes[].peak_zmp_excursion": "m: largest |measured ZMP - reference| after it",
    "simulation.pushes[].peak_com_deviation": "m: largest CoM distance from its reference",
    "simulation.pushes[].max_foot_tilt": "rad",
    "simulation.pushes[].settle_time": "s: from the push until the ZMP error stays small",
    "recovery.recovery_steps[].t_trigger": "s: when the recovery started",
    "recovery.recovery_steps[].t_land": "s: when the step landed",
    "recovery.recovery_steps[].x": "m: landing target, sole centre",
    "recovery.recovery_steps[].y": "m: landing target, sole centre",
    "recovery.recovery_steps[].yaw": "rad: landing target, sole heading",
    "recovery.triggers[].t": "s",
    "recovery.max_capture_point_excursion": "m: largest distance of the estimated capture "
    "point outside the support polygon",
    "recovery.min_capture_point_margin": "m: least signed distance of it inside",
    "recovery.recovery_stands[].t_start": "s: a walking recovery's catching step landed; "
    "the walker stands, the command on hold",
    "recovery.recovery_stands[].t_end": "s: the stand ended (null: standing at the end)",
    "estimator.kinematic_noise_applied": "m: the kinematic CoM noise the CoM filter used "
    "(kinematic_noise with the IMU noise)",
}
"""summary.json's figures of a walk or stand, by dotted path ([] : each list entry)"""


def units_block(files: Iterable[str]) -> dict[str, dict[str, str]]:
    """The column table of ``files`` (names of result CSVs, or ``summary.json`` for a
    walk's or stand's own figures), for summary.json."""
    return {name: RUN_SUMMARY if name == "summary.json" else COLUMNS[name] for name in files}
