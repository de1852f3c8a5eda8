"""summary.json as typed results: each block a dataclass built from a run's named results.

The keys are those of the file (documented in docs/results.md); :func:`to_json_dict`
turns a summary into plain JSON data. The ``inputs`` block is generated from the
configuration dataclasses, so a new setting appears in it without code here.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from zmpwalk.footsteps.plan_file import plan_to_dict
from zmpwalk.pattern import PatternConfig, WalkingPattern
from zmpwalk.results.units import units_block


@dataclass(frozen=True)
class ErrorFigures:
    rms: float
    """[m]"""
    max: float
    """[m]"""


@dataclass(frozen=True)
class TrackingError:
    """Model ZMP against the reference over a pattern [m]."""

    max: float
    rms: float
    max_x: float
    max_y: float
    unit: str = "m"
    norm: str = "euclidean distance in the ground plane (max, rms); per axis (max_x, max_y)"


@dataclass(frozen=True)
class PatternSummary:
    inputs: dict[str, Any]
    n_steps: int
    n_samples: int
    duration: float
    spectral_radius: float
    zmp_tracking_error: TrackingError


@dataclass(frozen=True)
class CorrectionSummary:
    passes: int
    before: ErrorFigures
    after: ErrorFigures
    per_pass_rms: list[float]
    unit: str = "m"
    of: str = "multibody ZMP of the resolved joints against the ZMP reference"


@dataclass(frozen=True)
class RobotSummary:
    name: str
    urdf: str
    description: str | None
    mass: float
    com_height: float
    left_sole_frame: str
    right_sole_frame: str


def config_tree(config: Any) -> dict[str, Any]:
    """A configuration dataclass as nested plain data, with its class names."""
    out: dict[str, Any] = {"type": type(config).__name__}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        out[f.name] = config_tree(value) if dataclasses.is_dataclass(value) else value
    return out


def _inputs(cfg: PatternConfig, pattern: WalkingPattern) -> dict[str, Any]:
    tracker = {"name": cfg.controller, **dataclasses.asdict(cfg.tracker)}
    if "r_w" in tracker:
        tracker["rw"] = tracker["r_w"]  # the spelling of earlier summaries
    return {
        "com_height": cfg.com_height,
        "dt": cfg.dt,
        "step_height": cfg.gait.step_height,
        "zmp_offset_in_sole": list(cfg.gait.zmp_offset_in_sole),
        "sole": dataclasses.asdict(cfg.sole),
        "controller": tracker,
        "plan": plan_to_dict(pattern.plan),
        "config": config_tree(cfg),
    }


def pattern_summary(pattern: WalkingPattern) -> PatternSummary:
    """Inputs and tracking figures of a pattern."""
    err = pattern.zmp_error()
    d = np.abs(pattern.zmp - pattern.zmp_ref)
    return PatternSummary(
        inputs=_inputs(pattern.config, pattern),
        n_steps=pattern.plan.n_steps,
        n_samples=int(pattern.t.shape[0]),
        duration=float(pattern.t[-1]),
        spectral_radius=pattern.spectral_radius,
        zmp_tracking_error=TrackingError(
            max=float(err.max()),
            rms=float(np.sqrt(np.mean(err**2))),
            max_x=float(d[:, 0].max()),
            max_y=float(d[:, 1].max()),
        ),
    )


def correction_summary(correction: Any) -> CorrectionSummary:
    """The multibody ZMP correction's figures (``MultibodyCorrection``)."""
    return CorrectionSummary(
        passes=len(correction.history) - 1,
        before=ErrorFigures(correction.before.rms, correction.before.max),
        after=ErrorFigures(correction.after.rms, correction.after.max),
        per_pass_rms=[h.rms for h in correction.history],
    )


def robot_summary(robot: Any) -> RobotSummary:
    desc = robot.description
    return RobotSummary(
        name=desc.name,
        urdf=str(desc.urdf),
        description=str(desc.source) if desc.source else None,
        mass=robot.mass,
        com_height=desc.com_height,
        left_sole_frame=desc.soles["left"].frame,
        right_sole_frame=desc.soles["right"].frame,
    )


def ik_summary(joints: Any) -> dict[str, Any]:
    """Largest task errors and joint-limit violation of a joint trajectory."""
    out: dict[str, Any] = joints.errors.as_dict()
    out["units"] = "m for positions, rad for orientations and joints"
    return out


@dataclass(frozen=True)
class PlanSummary:
    """summary.json of ``zmpwalk plan``: the pattern's block at the top level."""

    pattern: PatternSummary
    robot: RobotSummary | None = None
    ik: dict[str, Any] | None = None
    multibody_zmp: CorrectionSummary | None = None
    online: OnlineSummary | None = None

    def to_dict(self) -> dict[str, Any]:
        out = to_json_dict(self.pattern)
        out["command"] = "plan"
        for name in ("robot", "ik", "multibody_zmp", "online"):
            value = getattr(self, name)
            if value is not None:
                out[name] = to_json_dict(value)
        files = ("trajectory.csv",) + (("joints.csv",) if self.robot is not None else ())
        out["units"] = units_block(files + (("footsteps.csv",) if self.online else ()))
        return out


def to_json_dict(value: Any) -> Any:
    """Dataclasses, numpy values and non-finite floats as JSON data (NaN and inf -> None)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_json_dict(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): to_json_dict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json_dict(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_json_dict(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


@dataclass(frozen=True)
class StabilizerSummary:
    enabled: bool
    k_c: float
    k_p: float
    omega_n: float
    zmp_filter_time_constant: float
    foot_damping: dict[str, Any]
    k_p_applied: float | None = None
    """the k_p the run used: k_p, lowered for a measurement delay (delay_gain_scaling);
    None with the stabilizer off"""


@dataclass(frozen=True)
class RunSummary:
    """summary.json of ``zmpwalk walk`` and ``zmpwalk stand``."""

    command: str
    simulation: Any
    """:class:`~zmpwalk.results.sim_files.SimulationSummary`"""
    robot: RobotSummary
    ik: dict[str, Any]
    stabilizer: StabilizerSummary
    physics: dict[str, Any]
    dance: dict[str, float] | None
    pattern: PatternSummary
    multibody_zmp: CorrectionSummary | None
    standing: Any = None
    """:class:`~zmpwalk.results.sim_files.StandingSummary` of a stand, else None"""
    video: str | None = None
    video_note: str | None = None
    pushes: list[dict[str, Any]] | None = None
    """the pushes applied (time, impulse, direction, duration)"""
    online: OnlineSummary | None = None
    """the online walker's figures, for a walk under a velocity command"""
    sensors: dict[str, Any] | None = None
    """the simulated sensors' noise, latency and seed"""
    recovery: dict[str, Any] | None = None
    """recovery steps taken (time, side, landing pose), capture-point excursion"""
    sole_targets: dict[str, Any] | None = None
    """the controller's mappings of the sole targets besides the foot damping: land flat
    and the reach lift (their settings)"""
    estimator: dict[str, Any] | None = None
    """the orientation and CoM filters' settings, and the kinematic CoM noise applied
    with the IMU noise known (``kinematic_noise_applied``)"""

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_json_dict(self)
        files = ("trajectory.csv", "joints.csv", "sim.csv", "summary.json", "sim_joints.csv")
        live = ("landings.csv",) if self.recovery is not None else ()
        out["units"] = units_block(files + (("footsteps.csv",) if self.online else ()) + live)
        return out


def run_summary(run: Any, robot: Any, command: str) -> RunSummary:
    """The summary of a :class:`~zmpwalk.pipeline.SimulatedRun` (``command``: walk or stand)."""
    from zmpwalk.results.sim_files import simulation_summary, standing_summary

    s = run.settings
    c, cfg, sim = s.controller, s.pattern, s.simulation
    simulation = simulation_summary(run.log, run.pattern)
    fd = c.foot_damping
    return RunSummary(
        command=command,
        simulation=simulation,
        robot=robot_summary(robot),
        ik=ik_summary(run.planned.joints),
        stabilizer=StabilizerSummary(
            enabled=c.stabilizer,
            k_c=c.gains.k_c,
            k_p=c.gains.k_p,
            omega_n=math.sqrt(cfg.gravity / cfg.com_height),
            zmp_filter_time_constant=c.zmp_filter,
            foot_damping={
                "enabled": c.stabilizer and fd.enabled,
                "damping": fd.damping,
                "leak_time": fd.leak_time,
                "unit": "N m s/rad, s",
            },
            k_p_applied=(run.log.gains or c.gains).k_p if c.stabilizer else None,
        ),
        physics={
            **dataclasses.asdict(sim),
            "controller_period": cfg.dt,
            "servo_kp": sim.kp,
            "servo_kd": sim.kd,
            "integrator": "implicitfast",
        },
        dance=dataclasses.asdict(c.arm_motion) if c.arm_motion is not None else None,
        pattern=pattern_summary(run.pattern),
        multibody_zmp=correction_summary(run.planned.correction)
        if run.planned.correction
        else None,
        standing=standing_summary(run.log, simulation.pushes) if command == "stand" else None,
        pushes=[dataclasses.asdict(p) for p in s.pushes],
        online=(
            online_summary(run.planned.online, run.log, run.pattern) if run.planned.online else None
        ),
        sensors=dataclasses.asdict(s.sensors),
        recovery=run.recovery.as_dict() if getattr(run, "recovery", None) else None,
        sole_targets={
            "land_flat": c.land_flat,
            "land_flat_deadband": c.land_flat_deadband,
            "land_flat_time": c.land_flat_time,
            "reach_knee": c.reach_knee,
            "unit": "rad, s, share of the start knee bend (0: off)",
        },
        estimator={
            **dataclasses.asdict(c.estimator),
            "kinematic_noise_applied": run.log.kinematic_noise,
            "unit": "Hz, m, m/s^2",
        },
    )


@dataclass(frozen=True)
class VelocityFigures:
    """Commanded against achieved mean velocity over the steady steps of one command.

    (vx, vy) [m/s] in the feet's heading frame, wz [rad/s].
    """

    t_start: float
    t_end: float
    commanded: dict[str, float]
    achieved: dict[str, float]
    """by the plan (the walker's roll-out)"""
    n_steps: int
    simulated: dict[str, float] | None = None
    """by the simulated robot over the same steps (None: a plan, or it fell before)"""


@dataclass(frozen=True)
class OnlineSummary:
    """The online walker's figures: tracking of the command, replans, solve times, margin."""

    velocity: list[VelocityFigures]
    n_replans: int
    n_landings: int
    qp_solve_time_median: float
    """build + solve of one replan [s]"""
    qp_solve_time_max: float
    """[s]"""
    min_zmp_margin: float
    """least distance of the planned ZMP inside the support polygon [m]"""


def _axes(v: Any) -> dict[str, float]:
    return dict(zip(("vx", "vy", "wz"), map(float, v), strict=True))


def simulated_velocity(
    t_start: float, t_end: float, log: Any, pattern: WalkingPattern
) -> dict[str, float] | None:
    """Mean CoM velocity of the simulated robot over [t_start, t_end] [s]: (vx, vy) [m/s] in
    the planned feet's heading frame, wz [rad/s] from its base's yaw; None past a fall."""
    a, b = np.searchsorted(log.t, [t_start, t_end])
    if b >= log.t.shape[0] or b <= a:
        return None
    yaw = 0.5 * (pattern.left_foot[a:b, 3] + pattern.right_foot[a:b, 3])
    v = log.com_vel_true[a:b]
    c, s = np.cos(yaw), np.sin(yaw)
    qx, qy, qz, qw = log.base_quaternion[a : b + 1].T  # every tick: a turn may pass pi
    base_yaw = np.unwrap(np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy**2 + qz**2)))
    wz = (base_yaw[-1] - base_yaw[0]) / (log.t[b] - log.t[a])
    return _axes((np.mean(c * v[:, 0] + s * v[:, 1]), np.mean(-s * v[:, 0] + c * v[:, 1]), wz))


def online_summary(
    rollout: Any, log: Any = None, pattern: WalkingPattern | None = None
) -> OnlineSummary:
    """The summary block of an :class:`~zmpwalk.online.rollout.OnlineRollout` (with a
    simulation ``log`` and its ``pattern``, the simulated robot's velocities too)."""
    st = rollout.stats

    def simulated(seg: Any) -> dict[str, float] | None:
        if log is None or pattern is None:
            return None
        return simulated_velocity(seg.t_start, seg.t_end, log, pattern)

    return OnlineSummary(
        velocity=[
            VelocityFigures(
                s.t_start, s.t_end, _axes(s.commanded), _axes(s.achieved), s.n_steps, simulated(s)
            )
            for s in st.segments
        ],
        n_replans=st.n_replans,
        n_landings=len(rollout.landings),
        qp_solve_time_median=st.solve_time_median,
        qp_solve_time_max=st.solve_time_max,
        min_zmp_margin=st.min_zmp_margin,
    )
