"""One case on a worker: the co-simulation task that Dask runs.

:func:`run_case` builds the robot, the FMU parameters and the obstacle of a
:class:`~cosim.sweep.case.Case`, runs :func:`cosim.experiments.scenarios.run_gait_walk` or
:func:`cosim.experiments.scenarios.run_traversal` in a scratch folder and returns the
case's :class:`~cosim.sweep.case.ResultRow` as a JSON object. It never raises
for a case's own failure: a geometry the planner refuses, or any exception,
becomes a row with its reason. Only a hang (past the time limit) or a dead
worker process is left to the runner (:mod:`cosim.sweep.runner`).
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
import time
import traceback
from dataclasses import dataclass, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Optional

import numpy as np

from .case import Case, ResultRow

#: Dask event topic on which a task announces its start: {"key": dask key, "worker": address, "time": epoch s}
START_TOPIC = "cosim-sweep-start"


@dataclass(frozen=True)
class FmuRef:
    """The controller FMU of a study: its file on the client and its SHA-256. A worker uses ``path`` when the file
    there has this hash (same machine or a shared file system), else the copy shipped with the package
    (:func:`cosim.sweep.runner.ship_package`)."""

    path: str
    sha256: str

    @classmethod
    def of(cls, path) -> "FmuRef":
        return cls(str(Path(path).resolve()), file_sha256(path))

    def shipped_name(self) -> str:
        return f"{self.sha256[:16]}.fmu"


_SHA_CACHE: dict[tuple[str, float], str] = {}


def file_sha256(path) -> str:
    p = Path(path)
    stamp = (str(p), p.stat().st_mtime)
    if stamp not in _SHA_CACHE:
        _SHA_CACHE[stamp] = hashlib.sha256(p.read_bytes()).hexdigest()
    return _SHA_CACHE[stamp]


def resolve_fmu(ref: FmuRef) -> Path:
    """The FMU file on this machine (FileNotFoundError naming both places looked at)."""
    local = Path(ref.path)
    if local.is_file() and file_sha256(local) == ref.sha256:
        return local
    from .. import __file__ as package_init

    shipped = Path(package_init).resolve().parents[1] / "fmu" / ref.shipped_name()
    if shipped.is_file():
        return shipped
    raise FileNotFoundError(f"the study's FMU (sha256 {ref.sha256[:16]}) is neither at {local} nor shipped at "
                            f"{shipped}")


def check_worker(fmu: FmuRef) -> str:
    """Raises, with the reason, when this worker lacks what a case needs (the study's FMU, the native foot
    contact of the default solver, Exudyn, fmpy); else the FMU's path here. The runner asks every worker once
    before the study (:func:`cosim.sweep.runner.check_workers`)."""
    import exudyn  # noqa: F401
    import fmpy  # noqa: F401

    from ..plant.foot_contact import native_library

    native_library()
    return str(resolve_fmu(fmu))


def announce_start(dask_key: str) -> None:
    """Tell the client this task started (for its time limit); nothing outside a Dask worker."""
    try:
        from distributed import get_worker

        w = get_worker()
    except (ImportError, ValueError):
        return
    w.log_event(START_TOPIC, {"key": dask_key, "worker": w.address, "time": time.time()})


def run_case(case: Case, fmu: FmuRef, dask_key: str = "", keep_dir: Optional[str] = None) -> dict:
    """The case's ResultRow (as JSON). ``keep_dir``: write the case's files there, else in a scratch folder."""
    announce_start(dask_key)
    t0 = time.perf_counter()
    worker = _worker_address()
    try:
        _fault(case.fault)
        fmu_path = resolve_fmu(fmu)
        if keep_dir:
            out = Path(keep_dir)
            out.mkdir(parents=True, exist_ok=True)
            row = _simulate(case, fmu_path, out)
        else:
            with tempfile.TemporaryDirectory(prefix="cosim-case-") as d:
                row = _simulate(case, fmu_path, Path(d))
    except Exception as e:  # any failure of the case is its result, not the study's
        from ..experiments.planner import PlanError
        from ..fmi.description import FmuConfigurationError

        if isinstance(e, (PlanError, FmuConfigurationError)):  # refused before it runs: the reason is final
            row = ResultRow(case.key, case.as_dict(), "refused", reason=str(e))
        else:
            row = ResultRow(case.key, case.as_dict(), "error", reason=f"{type(e).__name__}: {e}",
                            extra={"traceback": traceback.format_exc()[-4000:]})
    row.computing_s = time.perf_counter() - t0
    row.worker = worker
    row.finished_utc = datetime.now(timezone.utc).isoformat(timespec="seconds")
    return row.to_json()


def _worker_address() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"pid {os.getpid()}"


def _fault(fault: Optional[str]) -> None:
    if fault is None:
        return
    if fault == "raise":
        raise RuntimeError("fault injected by the test hook")
    if fault == "hang":
        while True:
            time.sleep(1.0)
    if fault == "exit":
        time.sleep(0.5)  # the start event on its way first
        os._exit(3)
    raise ValueError(f"unknown fault {fault!r}")


# --------------------------------------------------------------------------- building a case
def robot_of(case: Case):
    """The RobotParams of a case: the model's defaults, the trunk mass and friction, the contact preset, then
    any ``robot.<field>``."""
    from ..experiments.presets import robot_with_contact
    from ..plant.robot import RobotParams

    c = case.as_dict()
    robot = RobotParams(trunk_mass=float(c["trunk_mass_kg"]), friction=float(c["friction"]))
    robot = robot_with_contact(c["contact"], robot)
    extra = {k[len("robot."):]: v for k, v in c.items() if k.startswith("robot.")}
    return replace(robot, **extra) if extra else robot


def parameters_of(case: Case, fmu_path) -> dict:
    """The FMU parameters of a case on top of its controller's: the gait, mu from ``amplitude_rad``, the
    frequencies from ``period_s`` at the FMU's duty factor, then any ``param.<name>``."""
    from ..fmi.contract import GAITS, gait_frequencies
    from ..fmi.description import read_variables, start_value

    c = case.as_dict()
    params: dict = {}
    params["gait"] = GAITS[c["gait"]]
    if c.get("amplitude_rad") is not None:
        params["mu"] = float(c["amplitude_rad"]) ** 2
    if c.get("period_s") is not None or c.get("duty_factor") is not None:
        v = read_variables(fmu_path)
        t_stance, t_swing = math.pi / start_value(v, "omegaStance"), math.pi / start_value(v, "omegaSwing")
        duty = float(c["duty_factor"]) if c.get("duty_factor") is not None else t_stance / (t_stance + t_swing)
        period = float(c["period_s"]) if c.get("period_s") is not None else t_stance + t_swing
        params.update(gait_frequencies(period, duty))
    params.update({k[len("param."):]: v for k, v in c.items() if k.startswith("param.")})
    return params


def planner_of(case: Case):
    """The PlannerSettings of a case: the defaults, then any ``planner.<field>`` (``"none"``: None)."""
    from ..experiments.planner import PlannerSettings
    from .spec import NONE

    return PlannerSettings(**{k[len("planner."):]: None if v == NONE else v
                              for k, v in case.as_dict().items() if k.startswith("planner.")})


def obstacle_of(case: Case):
    from ..experiments.planner import Obstacle

    c = case.as_dict()
    return Obstacle(wall_distance=float(c["wall_distance_m"]), wall_thickness=float(c["wall_thickness_m"]),
                    hole_width=float(c["hole_width_m"]), hole_height=float(c["hole_height_m"]))


def _simulate(case: Case, fmu_path: Path, out: Path) -> ResultRow:
    robot = robot_of(case)
    params = parameters_of(case, fmu_path)
    if case.scenario == "walk":
        return _walk(case, fmu_path, out, robot, params)
    return _traverse(case, fmu_path, out, robot, params)


def _walk(case: Case, fmu_path: Path, out: Path, robot, params: dict) -> ResultRow:
    from ..analysis.metrics import walk_envelope_failures
    from ..coupling.records import Record
    from ..experiments.scenarios import run_gait_walk

    r = run_gait_walk(out, fmu_path, duration=float(case["duration_s"]), mode=case["mode"], parameters=params,
                      robot=robot, progress=False, heading_hold=bool(case["heading_hold"]),
                      controller=case["controller"])
    s = r["summary"]
    rec = Record.from_csv(out / "record.csv")
    tail = rec.time >= rec.time[-1] - 1.0
    fell = s["fell_at_s"] is not None
    causes = [f"fell at {s['fell_at_s']:.2f} s"] if fell else [] if s["completed"] else [
        s.get("solver_failure") or "stopped before its end time"]
    if not fell:
        causes += walk_envelope_failures(s)  # issue 9's walking envelope: speed, never backwards, tilt
    success = not causes
    reason = "; ".join(causes)
    return ResultRow(
        case.key, case.as_dict(), "success" if success else "failure", success=success, reason=reason,
        completed=bool(s["completed"]), fell=fell, fell_at_s=s["fell_at_s"],
        final_hip_height_m=float(np.mean(rec["trunk.z"][tail]) - robot.hip_z),
        steady_speed_m_s=s["steady_speed_m_s"], expected_speed_m_s=s.get("expected_speed_m_s"),
        lateral_drift_m=s["lateral_drift_m"], max_abs_pitch_rad=s["max_abs_pitch_rad"],
        max_abs_roll_rad=s["max_abs_roll_rad"], stance_loaded_share=s["stance_loaded_share"],
        slip_per_stance_mean_m=s["slip_per_stance_mean_m"], duty_measured=s["duty_measured"],
        dragged_swings=s["dragged_swings"], simulated_s=s["duration_s"],
        extra={"speed_ratio": s.get("speed_ratio"),
               "computing_s_per_simulated_s": s.get("computing_s_per_simulated_s")},
    )


def _traverse(case: Case, fmu_path: Path, out: Path, robot, params: dict) -> ResultRow:
    from ..analysis.gait import gait_metrics
    from ..experiments.scenarios import HOLDS, STAND_TOLERANCE, run_traversal
    from ..fmi.contract import STANDING_HIP_HEIGHT

    r = run_traversal(out, obstacle_of(case), fmu_path, mode=case["mode"], progress=False, animate=False,
                      settings=planner_of(case), parameters=params, robot=robot,
                      transition_timing=case["transition_timing"], controller=case["controller"],
                      heading=HOLDS[case["heading_gains"]])
    m, result = r["metrics"], r["result"]
    g = gait_metrics(result.record)
    fell = m["fell_at_s"] is not None
    causes = []
    if fell:
        causes.append(f"fell at {m['fell_at_s']:.2f} s")
    elif not m["completed"]:
        causes.append(m.get("solver_failure") or "stopped before its end time")
    if m["trunk_touched_wall"]:
        c = {k: m[f"min_{k}_clearance_m"] for k in ("top", "left", "right")}
        touched = ", ".join(f"{k} {v * 1e3:.0f} mm" for k, v in c.items() if v is not None and v <= 0)
        causes.append(f"trunk touched the wall ({touched})")
    contact = m.get("wall_contact")  # the legs' and trunk's wall contacts, where the model reports them
    if m.get("touched_wall") and not m["trunk_touched_wall"]:
        bodies = ", ".join(sorted((contact or {}).get("bodies", {}))) or "the robot"
        causes.append(f"touched the wall ({bodies})")
    if not m["came_out"]:
        causes.append("did not come out")
    dh = m["final_hip_height_m"] - STANDING_HIP_HEIGHT
    if not fell and abs(dh) > STAND_TOLERANCE:
        causes.append(f"final hip height {dh * 1e3:+.0f} mm off the standing {STANDING_HIP_HEIGHT:.3f} m")
    success = bool(m["success"])
    return ResultRow(
        case.key, case.as_dict(), "success" if success else "failure", success=success,
        reason="" if success else "; ".join(causes) or "not a success",
        completed=bool(m["completed"]), fell=fell, fell_at_s=m["fell_at_s"], came_out=bool(m["came_out"]),
        min_top_clearance_m=_finite(m["min_top_clearance_m"]), min_left_clearance_m=_finite(m["min_left_clearance_m"]),
        min_right_clearance_m=_finite(m["min_right_clearance_m"]),
        predicted_top_clearance_m=_finite(m["predicted_top_clearance_m"]),
        predicted_side_clearance_m=_finite(m["predicted_side_clearance_m"]),
        crouch_hip_height_m=m["crouch_hip_height_m"], crouch_amplitude_rad=_finite(m["crouch_amplitude_rad"]),
        **{f"excursion_{k}": v for k, v in (m["measured_excursion"] or {}).items()},
        final_hip_height_m=m["final_hip_height_m"],
        steady_speed_m_s=m["measured_speed_m_s"], expected_speed_m_s=m["predicted_speed_m_s"],
        lateral_drift_m=m["lateral_drift_m"], max_abs_pitch_rad=m["max_abs_pitch_rad"],
        max_abs_roll_rad=m["max_abs_roll_rad"], stance_loaded_share=g["loaded_stance_share"],
        slip_per_stance_mean_m=g["slip_mean_m"], duty_measured=g["duty_measured"],
        dragged_swings=g["dragged_swings"], simulated_s=result.simulated_time,
        extra={"cog_setback_m": m["cog_setback_m"], "max_abs_lateral_m": m["max_abs_lateral_m"],
               "wall_contact": contact,
               "computing_s_per_simulated_s": m["computing_s_per_simulated_s"],
               "events_fired": m["events_fired"]},
    )


def _finite(v):
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None
