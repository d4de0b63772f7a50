"""The paper's experiments (section IV) on the Exudyn model with the FMU.

- :func:`run_fig2`: the medium-value transition of the FMU alone (Fig. 2).
- :func:`run_gait_walk`: the default walk's gait quality (footfall diagram).
- :func:`run_cog_study`: experiment 1, the "extreme case" of Figs. 4–5 with the
  three control structures.
- :func:`run_traversal`: experiment 2, the hole in the wall (Figs. 6–9), with
  the schedule from :mod:`cosim.experiments.planner`.

Each returns a dict of measured figures and writes its CSV and PNG files.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Optional

import numpy as np

from ..analysis.gait import cog_setback, gait_metrics
from ..analysis.metrics import expected_speed, fit_speed, walk_summary
from ..coupling.controllers import DEFAULT_CONTROLLER
from ..coupling.master import CosimConfig, Event, HeadingHold, run_cosim, save_result
from ..coupling.records import Record
from ..fmi.contract import FRONT_LEGS, HIND_LEGS, LEGS, STANDING_HIP_HEIGHT, joint_var, posture_targets
from ..fmi.description import DEFAULT_FMU, read_variables, start_value
from ..fmi.fmu import ControllerFmu
from ..plant.robot import RobotParams
from .planner import ENVELOPE, Obstacle, PlannerSettings, TraversalEnvelope, eq7_share, hip_for_knee, plan_traversal

#: m, the traversal succeeds if the robot stands again within this of its initial hip height
STAND_TOLERANCE = 0.02

#: FMU settings of the traversal beside the defaults. A hip amplitude of 0.1 rad
#: (μ = 0.01): crouched, eq. (8) raises it to 0.26 rad; from the FMU's default
#: 0.15 rad it would raise it to 0.40 rad, which the planner narrows to 0.32 rad
#: (``PlannerSettings.max_stance_rise``), and the stride's yaw rocking, which
#: eats into the 4 cm side margin, grows with the sweep (the main job runs both
#: amplitudes: docs/traversal.md). (The walking controller's bias compensation
#: subtracts the pitch the medium values imply, posturePitchCompensation, instead of
#: the measured pitch: with the measured pitch, the paper's RBC, the stand-up after the
#: hole walked the robot back 0.26-0.28 m on the adhesive floor; docs/traversal.md.)
TRAVERSAL_PARAMETERS = {"mu": 0.01}
#: The traversal's heading and lateral hold: its hole's centre line held stiffer than a walk's (HeadingHold's
#: defaults, k_yaw 2, k_lateral 5, which damp the lateral line by k_yaw - d·k_lateral = 0.08 in the crouch, where a
#: steer crabs the trunk by d = 0.39 m per rad of yaw: a slow oscillation of up to 9 cm). k_yaw = k_lateral = 8 damp
#: it at about 0.5 (crouched, standing 0.5 too) with the lateral line's period 20 s; docs/traversal.md.
TRAVERSAL_HOLD = HeadingHold(k_yaw=8, k_lateral=8)  # 1/rad, 1/m
#: the holds a traversal may use (the sweep's factor ``heading_gains``, ``cosim traverse --heading-gains``)
HOLDS = {"traversal": TRAVERSAL_HOLD, "walk": HeadingHold()}

#: The three control structures of Fig. 5 (FMU switches).
PAPER_STRUCTURES = {
    "basic": {"biasCompensation": False, "amplitudeAdjustment": False},
    "basic+RBC": {"biasCompensation": True, "amplitudeAdjustment": False},
    "complete": {"biasCompensation": True, "amplitudeAdjustment": True},
}
#: Experiment 1's structures: the paper's three, and each with the contact
#: feedback into the CPG (an addition beyond the paper; the master feeds the foot forces).
STRUCTURES = {
    **PAPER_STRUCTURES,
    **{f"{name} + feedback": {**switches, "contactFeedback": True} for name, switches in PAPER_STRUCTURES.items()},
}


# --------------------------------------------------------------------------- Fig. 2
def run_fig2(out_dir: Path | str, fmu_path: Path | str = DEFAULT_FMU) -> dict:
    """Target steps of one medium value with different transition times, through
    fmpy (μ = 0: no oscillation, the command is the medium value).

    Measures y at t_change + T as a share of the step: eq. (7) says 0.99698.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    steps = [(0.5, 0.8, 1.0), (3.0, -0.6, 2.0), (7.0, 0.3, 0.5), (9.0, 1.2, 3.0)]  # (time s, target rad, T s)
    h, duration = 1e-3, 14.0
    leg, joint = LEGS[0], "knee"
    medium, target_name, time_name = (joint_var(leg, joint, f) for f in ("medium", "target", "transitionTime"))
    with ControllerFmu(fmu_path, parameters={"mu": 0.0, target_name: 0.0}) as fmu:
        t = np.arange(0, int(round(duration / h)) + 1) * h
        y = np.zeros_like(t)
        target = np.zeros_like(t)
        ttime = np.zeros_like(t)
        current_target, current_T = 0.0, fmu.get([time_name])[0]
        tc = fmu.get(["Tc"])[0]
        k_step = 0
        y[0] = fmu.get([medium])[0]
        for k in range(1, len(t)):
            if k_step < len(steps) and t[k - 1] >= steps[k_step][0] - 1e-9:
                _, current_target, current_T = steps[k_step]
                fmu.set({target_name: current_target, time_name: current_T})
                k_step += 1
            fmu.do_step(h)
            y[k] = fmu.get([medium])[0]
            target[k], ttime[k] = current_target, current_T
    target[0], ttime[0] = 0.0, ttime[1]
    shares = []
    for i, (ts, o, T) in enumerate(steps):
        k0 = int(round(ts / h))
        k1 = int(round((ts + T) / h))
        start = y[k0]
        shares.append(
            {
                "time_s": ts,
                "target_rad": o,
                "transition_time_s": T,
                "share_at_T": float((y[k1] - start) / (o - start))
                if i + 1 == len(steps) or ts + T <= steps[i + 1][0]
                else None,
            }
        )
    fig, ax = plt.subplots(2, 1, figsize=(8, 5), sharex=True, gridspec_kw={"height_ratios": [1, 2]})
    ax[0].step(t, ttime, where="post", color="tab:orange")
    ax[0].set_ylabel("transition time T (s)")
    ax[1].step(t, target, where="post", label="O (target)")
    ax[1].plot(t, y, label="y (medium value)")
    ax[1].set_ylabel("rad")
    ax[1].set_xlabel("time (s)")
    ax[1].legend()
    fig.suptitle("Fig. 2: rhythmic medium value transition (FMU alone, fmpy)")
    fig.tight_layout()
    fig.savefig(out / "fig2_transition.png", dpi=110)
    plt.close(fig)
    Record(columns=["time", "transitionTime", "target", "medium"], data=np.column_stack([t, ttime, target, y])).to_csv(
        out / "fig2_transition.csv"
    )
    return {"steps": shares, "eq7_share_at_T": eq7_share(1.0, 1.0, tc)}


# --------------------------------------------------------------------------- the walk's gait
def run_gait_walk(
    out_dir: Path | str,
    fmu_path: Path | str = DEFAULT_FMU,
    duration: float = 12.0,
    mode: str = "position",
    parameters: Optional[dict] = None,
    robot: Optional[RobotParams] = None,
    progress: bool = True,
    heading_hold: bool = True,
    controller: str = DEFAULT_CONTROLLER,
) -> dict:
    """A walk with ``controller`` (and ``parameters``) and the heading hold
    (unless ``heading_hold`` is false): its summary with the gait figures
    (:func:`walk_summary`), the per-leg figures, the
    footfall diagram and the walk plot."""
    from ..analysis.plots import plot_footfall, plot_walk

    params = dict(parameters or {})
    variables = read_variables(fmu_path)
    v_expected = expected_speed(start_value(variables, "mu", params), start_value(variables, "omegaStance", params))
    config = CosimConfig(
        duration=duration,
        mode=mode,
        fmu_path=Path(fmu_path),
        controller=controller,
        parameters=params,
        robot=robot or RobotParams(),
        heading=HeadingHold.for_gait(params.get("gait", 1)) if heading_hold else None,
        progress=progress,
    )
    result = run_cosim(config)
    out = Path(out_dir)
    save_result(result, out)
    gait = gait_metrics(result.record)
    summary = walk_summary(result.record, expected=v_expected, gait=gait)
    summary.update(completed=result.completed, fell_at_s=result.fell_at, solver_failure=result.solver_failure_message,
                   computing_s_per_simulated_s=result.seconds_per_simulated_second)
    legs = gait["legs"]
    for g in legs.values():
        g.pop("slips", None)
    with open(out / "gait.json", "w") as f:
        json.dump({"summary": summary, "legs": legs}, f, indent=2)
    plot_footfall(result.record, out / "footfall.png", t_range=(max(0.0, duration - 6.0), duration),
                  title=f"footfall diagram, last 6 s of a {duration:g} s walk ({mode} mode)")
    plot_walk(result.record, out / "walk.png", expected_speed=v_expected, title=f"walk, {mode} mode")
    return {"summary": summary, "legs": legs}


# --------------------------------------------------------------------------- experiment 1
def cog_study_events(
    robot: RobotParams, crouch_knee: float = 1.9, transition_time: float = 2.0, times=(4.0, 7.0, 10.0, 13.0)
) -> list[Event]:
    """Bend the front legs, then the hind legs, then extend the front, then the hind legs."""
    crouch_hip = hip_for_knee(robot, crouch_knee)
    T = transition_time
    return [
        Event(times[0], posture_targets(FRONT_LEGS, crouch_hip, crouch_knee, T), label="bend front legs"),
        Event(times[1], posture_targets(HIND_LEGS, crouch_hip, crouch_knee, T), label="bend hind legs"),
        Event(times[2], posture_targets(FRONT_LEGS, robot.hip0, robot.knee0, T), label="extend front legs"),
        Event(times[3], posture_targets(HIND_LEGS, robot.hip0, robot.knee0, T), label="extend hind legs"),
    ]


def posture_cog_height(robot: RobotParams, hip: np.ndarray, knee: np.ndarray) -> np.ndarray:
    """m, the robot's COG height in the posture of the medium values: each leg's
    hip and knee medium angles (rows: samples; columns: LF, RF, LH, RH) taken as
    the leg's angles to the vertical, the feet on the ground, the trunk's centre
    at the mean hip height (its pitch neglected). The "preset" height of Fig. 5."""
    l1, l2 = robot.thigh_length, robot.shank_length
    hip_height = l1 * np.cos(hip) + l2 * np.cos(hip - knee)  # per leg, above its foot
    thigh = hip_height - 0.5 * l1 * np.cos(hip)
    shank = hip_height - l1 * np.cos(hip) - 0.5 * l2 * np.cos(hip - knee)
    trunk = hip_height.mean(axis=1) - robot.hip_z
    total = robot.trunk_mass * trunk + robot.thigh_mass * thigh.sum(axis=1) + robot.shank_mass * shank.sum(axis=1)
    return total / robot.total_mass


def cog_errors(
    record: Record, modulation_start: float, reference_window: tuple[float, float], robot: RobotParams
) -> dict:
    """COG errors against the preset reference of Fig. 5.

    Height reference: the COG height of the posture the medium values ask for
    (:func:`posture_cog_height`), offset to the measured COG height over
    ``reference_window``. Forward reference: the constant-speed line fitted to
    the COG over ``reference_window`` (walking, before the modulation). Errors
    over t ≥ ``modulation_start``; ``cog_rms_m`` combines both directions.
    """
    t = record.time
    z, x = record["cog.z"], record["cog.x"]
    hip = record.stack([joint_var(leg, "hip", "medium") for leg in LEGS])
    knee = record.stack([joint_var(leg, "knee", "medium") for leg in LEGS])
    preset = posture_cog_height(robot, hip, knee)
    win = (t >= reference_window[0]) & (t <= reference_window[1])
    z_ref = preset + float(np.mean(z[win] - preset[win]))
    v, c = np.polyfit(t[win], x[win], 1)
    x_ref = c + v * t
    sel = t >= modulation_start
    ez, ex = (z - z_ref)[sel], (x - x_ref)[sel]
    return {
        "reference_speed_m_s": float(v),
        "height_rms_m": float(np.sqrt(np.mean(ez**2))),
        "height_max_m": float(np.max(np.abs(ez))),
        "forward_rms_m": float(np.sqrt(np.mean(ex**2))),
        "forward_max_m": float(np.max(np.abs(ex))),
        "cog_rms_m": float(np.sqrt(np.mean(ex**2 + ez**2))),
        "setback_max_m": cog_setback(t, x, t0=modulation_start),
        "pitch_min_rad": float(np.min(record["pitch"][sel])),
        "pitch_max_rad": float(np.max(record["pitch"][sel])),
        "_z_ref": z_ref,
        "_x_ref": x_ref,
    }


def run_cog_study(
    out_dir: Path | str,
    fmu_path: Path | str = DEFAULT_FMU,
    duration: float = 18.0,
    mode: str = "position",
    progress: bool = True,
    structures=tuple(STRUCTURES),
    times=(4.0, 7.0, 10.0, 13.0),
    robot: RobotParams | None = None,
    parameters: dict | None = None,
    controller: str = DEFAULT_CONTROLLER,
) -> dict:
    """Experiment 1 with each control structure: COG errors, Figs. 4 and 5.

    ``robot`` (default: the model's defaults), ``controller`` and ``parameters``
    (FMU parameters for every structure on top of the controller's; the
    structure's own switches win) select the plant and the walking options."""
    from ..analysis.plots import plot_cog_study

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    robot = robot or RobotParams()
    results, records = {}, {}
    for name in structures:
        config = CosimConfig(
            duration=duration,
            mode=mode,
            fmu_path=Path(fmu_path),
            controller=controller,
            parameters={**(parameters or {}), **STRUCTURES[name]},
            events=cog_study_events(robot, times=times),
            robot=robot,
            heading=HeadingHold(),
            progress=progress,
        )
        result = run_cosim(config)
        save_result(result, out / name)
        # The speed before the modulation: from when the gait has grown to its amplitude.
        metrics = cog_errors(result.record, times[0], (times[0] - 1.5, times[0]), robot)
        records[name] = (result.record, metrics)
        results[name] = {k: v for k, v in metrics.items() if not k.startswith("_")}
        results[name].update(
            completed=result.completed,
            fell_at_s=result.fell_at,
            solver_failure=result.solver_failure_message,
            computing_s_per_simulated_s=result.seconds_per_simulated_second,
        )
    plot_cog_study(records, out)
    with open(out / "cog_study.json", "w") as f:
        json.dump(results, f, indent=2)
    return results


# --------------------------------------------------------------------------- experiment 2
#: how the traversal's posture changes are timed: ``clock`` (the default), over the plan's transition
#: time; ``progress``, each over the distance the plan gives it at the robot's measured speed
#: (Event.distance). Measured on the 100-case envelope study: 91 (clock) against 88 (progress) of 100,
#: 4 cases passing only with the clock and 1 only with the progress (docs/traversal.md)
TRANSITION_TIMINGS = ("clock", "progress")
#: the longest a progress-timed transition may take, as a multiple of the plan's time
PROGRESS_TIME_LIMIT = 2.0


def traversal_events(
    plan, timing: str = "clock", min_time: float = PlannerSettings().min_crouch_time
) -> list[Event]:
    """The plan's phases as events on the measured trunk position; with ``timing`` "progress" each
    transition covers the plan's distance (speed × transition time) at the measured speed, within
    [``min_time``, PROGRESS_TIME_LIMIT × the plan's time]."""
    if timing not in TRANSITION_TIMINGS:
        raise ValueError(f"unknown transition timing {timing!r}: one of {', '.join(TRANSITION_TIMINGS)}")

    def by_progress(p) -> dict:
        if timing == "clock":
            return {}
        return {"distance": plan.speed * p.transition_time,
                "time_range": (min(min_time, p.transition_time), PROGRESS_TIME_LIMIT * p.transition_time)}

    return [Event(0.0, p.values(), at_x=p.trigger_x, label=f"phase {p.number}: {p.name}", **by_progress(p))
            for p in plan.phases if p.targets]


def run_traversal(
    out_dir: Path | str,
    obstacle: Obstacle = Obstacle(),
    fmu_path: Path | str = DEFAULT_FMU,
    mode: str = "position",
    progress: bool = True,
    settings: PlannerSettings = PlannerSettings(),
    settle_time: float = 3.0,
    animate: bool = True,
    parameters: Optional[dict] = None,
    robot: Optional[RobotParams] = None,
    envelope: Optional[TraversalEnvelope] = ENVELOPE,
    heading: Optional[HeadingHold] = None,
    transition_timing: str = "clock",
    controller: str = DEFAULT_CONTROLLER,
) -> dict:
    """Experiment 2: plan, then traverse the hole in closed loop; figures and metrics.

    Raises PlanError before any simulation when the geometry cannot be passed or is
    outside ``envelope`` (None: no envelope). ``heading``: the heading and lateral
    hold (default :data:`TRAVERSAL_HOLD`; its y_ref is set to the hole's centre).
    ``transition_timing``: see :data:`TRANSITION_TIMINGS`.
    """
    from ..analysis.drawing import animation_gif, snapshot_strip
    from ..analysis.excursion import measured_excursion
    from ..analysis.plots import plot_traversal

    robot = robot or RobotParams()
    params = {**TRAVERSAL_PARAMETERS, **(parameters or {})}
    variables = read_variables(fmu_path)
    plan = plan_traversal(
        obstacle,
        robot,
        mu=start_value(variables, "mu", params),
        omega_stance=start_value(variables, "omegaStance", params),
        settings=settings,
        tc=start_value(variables, "Tc", params),
        envelope=envelope,
    )
    if plan.amplitude_limit is not None:  # the crouched sweep narrowed for the knees (the plan's reason)
        params["amplitudeLimit"] = min(plan.amplitude_limit, start_value(variables, "amplitudeLimit", params))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "plan.json", "w") as f:
        json.dump(plan.to_json(), f, indent=2)
    wall = obstacle.wall(robot, plan.x_front0)
    # The phases fire on the measured position: run until the last one is
    # ``settle_time`` beyond its transition, within twice the predicted time.
    events = traversal_events(plan, transition_timing, settings.min_crouch_time)
    last = events[-1]
    last_T = plan.phases[-1].transition_time if last.distance is None else last.time_range[1]
    config = CosimConfig(
        duration=2.0 * plan.duration,
        mode=mode,
        fmu_path=Path(fmu_path),
        controller=controller,
        scenario="traverse",
        parameters={**STRUCTURES["complete"], **params},
        events=events,
        robot=robot,
        wall=wall,
        heading=replace(heading or TRAVERSAL_HOLD, y_ref=wall.hole_center_y),
        progress=progress,
        end_after_last_event=last_T + settle_time,
    )
    result = run_cosim(config)
    save_result(result, out)
    rec = result.record
    summary = walk_summary(rec)
    t = rec.time
    tail = t >= t[-1] - 1.0
    hip_height_end = float(np.mean(rec["trunk.z"][tail]) - robot.hip_z)
    rear_x_end = float(rec["trunk.x"][-1] - robot.trunk_length / 2)
    c = result.min_clearance or {}
    excursion = measured_excursion(rec, wall, plan.crouch_hip_height, robot)
    predicted = plan.predicted_excursion
    metrics = {
        "completed": result.completed,
        "fell_at_s": result.fell_at,
        "solver_failure": result.solver_failure_message,
        "came_out": rear_x_end > wall.x_back,
        "min_top_clearance_m": c.get("top"),
        "min_left_clearance_m": c.get("left"),
        "min_right_clearance_m": c.get("right"),
        # the plan's prediction beside the measurement (issue 20): the clearances and the excursion in the hole
        "predicted_top_clearance_m": plan.predicted_top_clearance,
        "predicted_side_clearance_m": plan.predicted_side_clearance,
        "predicted_excursion": predicted.to_json() if predicted is not None else None,
        "measured_excursion": excursion.to_json() if excursion is not None else None,
        "crouch_hip_height_m": plan.crouch_hip_height,
        "crouch_amplitude_rad": plan.crouch_amplitude,
        "margins": plan.margins,
        "trunk_touched_wall": bool(min(c.get("top", np.inf), c.get("left", np.inf), c.get("right", np.inf)) <= 0.0),
        "wall_contact": result.wall_contact,
        "touched_wall": bool(result.wall_contact and result.wall_contact["steps"]),
        "final_hip_height_m": hip_height_end,
        "max_abs_pitch_rad": summary["max_abs_pitch_rad"],
        "max_abs_roll_rad": summary["max_abs_roll_rad"],
        "lateral_drift_m": summary["lateral_drift_m"],
        "cog_setback_m": cog_setback(t, rec["cog.x"], t0=result.fired[0][0] if result.fired else 0.0),
        "max_abs_lateral_m": float(np.max(np.abs(rec["cog.y"]))),
        "predicted_speed_m_s": plan.speed,
        "measured_speed_m_s": fit_speed(t[t >= 1.0], rec["cog.x"][t >= 1.0]),
        "computing_s_per_simulated_s": result.seconds_per_simulated_second,
        "events_fired": [{"time_s": tt, "label": label} for tt, label in result.fired],
    }
    metrics["success"] = bool(
        result.completed
        and metrics["came_out"]
        and not metrics["trunk_touched_wall"]
        and not metrics["touched_wall"]
        and abs(hip_height_end - STANDING_HIP_HEIGHT) <= STAND_TOLERANCE
    )
    with open(out / "traversal.json", "w") as f:
        json.dump(metrics, f, indent=2)
    plot_traversal(rec, out, plan, wall, robot)
    snapshot_strip(rec, out / "fig7_snapshots.png", robot, wall, times=np.linspace(t[0], t[-1], 8))
    if animate:
        animation_gif(rec, out / "traversal.gif", robot, wall)
    return {"plan": plan, "metrics": metrics, "result": result}
