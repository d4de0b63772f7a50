"""Shared helpers of the gait study (issue 9): run one walk case, save its record, measure it.

Run from the repository root: ``.venv/bin/python -m study.<script>``.
"""
from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Callable, Optional

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import cosim.master as master  # noqa: E402
from cosim.fmu import GAITS  # noqa: E402
from cosim.master import CosimConfig, HeadingHold, run_cosim  # noqa: E402
from cosim.model import RobotParams  # noqa: E402
from cosim import gait  # noqa: E402

RUNS = ROOT / "study" / "runs"  # records (not committed: large)
RESULTS = ROOT / "study" / "results"  # metrics JSON (committed)


def gait_params(gait_name: str = "walk", period: float = 1.0, duty: float = 0.75, amplitude: float = 0.15) -> dict:
    """FMU parameters of a gait: period T (s), duty factor, hip amplitude A (rad, mu = A^2)."""
    return {"gait": GAITS[gait_name], "mu": amplitude ** 2,
            "omegaStance": math.pi / (duty * period), "omegaSwing": math.pi / ((1.0 - duty) * period)}


class _Capture:
    """Monkeypatch helper: remembers the FMU instance run_cosim creates, so that an
    ``on_step`` hook can read FMU outputs (stance, medium values) and adjust the
    commands in place before they reach the servos (prototyping only). ``model`` is the
    QuadrupedModel (for emulated sensors: foot normal forces, trunk roll)."""

    fmu = None
    model = None


def _patched_model_class():
    base = master.QuadrupedModel

    class CapturingModel(base):  # type: ignore[misc, valid-type]
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            _Capture.model = self

    return base, CapturingModel


def _patched_fmu_class():
    base = master.ControllerFmu

    class CapturingFmu(base):  # type: ignore[misc, valid-type]
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            _Capture.fmu = self

    return base, CapturingFmu


def run_case(name: str, fmu_params: dict, robot: Optional[RobotParams] = None, duration: float = 12.0,
             events=(), hook_factory: Optional[Callable] = None, heading: bool = True, mode: str = "position",
             save: bool = True, settle: float = 3.0) -> dict:
    """One closed-loop run; returns the gait metrics (and saves record + metrics).

    ``hook_factory(get_fmu, robot)`` returns ``on_step(t, cmd, rate, tau)``; the hook may
    change ``cmd``/``rate`` in place (they are what the servos then receive).
    """
    robot = robot or RobotParams()
    cfg = CosimConfig(duration=duration, mode=mode, parameters=dict(fmu_params), robot=robot,
                      events=list(events), heading=HeadingHold() if heading else None, progress=False)
    on_step = None
    base = None
    mbase = None
    if hook_factory is not None:
        base, patched = _patched_fmu_class()
        master.ControllerFmu = patched
        mbase, mpatched = _patched_model_class()
        master.QuadrupedModel = mpatched
        on_step = hook_factory(lambda: _Capture.fmu, robot)
        if mode == "torque":
            on_step = _torque_adapter(on_step, fmu_params)
    t0 = time.perf_counter()
    try:
        res = run_cosim(cfg, on_step=on_step)
    finally:
        if base is not None:
            master.ControllerFmu = base
        if mbase is not None:
            master.QuadrupedModel = mbase
    wall = time.perf_counter() - t0
    rec = res.record
    v_kin = gait.kinematic_speed(fmu_params.get("mu", 0.0225), fmu_params.get("omegaStance", 4 * math.pi / 3))
    m = gait.gait_metrics(rec, foot_radius=robot.foot_radius, settle=settle)
    s = gait.walk_quality(rec, v_kin, settle=settle, foot_radius=robot.foot_radius)
    out = {"name": name, "completed": res.completed, "fell_at_s": res.fell_at, "wall_s": wall, **s,
           "legs": m["legs"]}
    if save:
        d = RUNS / name
        d.mkdir(parents=True, exist_ok=True)
        rec.to_csv(d / "record.csv")
        RESULTS.mkdir(parents=True, exist_ok=True)
        with open(RESULTS / f"{name}.json", "w") as f:
            json.dump(out, f, indent=1, default=float)
    return out


def _torque_adapter(on_step, fmu_params):
    """Torque mode: a hook changes the angle commands; the joints then get the FMU's PD torque
    tau = clip(kp (cmd - q) + kd (rate - qd), +-limit) recomputed with the changed commands and the
    measured joint state (what the FMU would put out had the change been made inside it). Adding
    kp dcmd + kd drate to the FMU's torque instead is wrong once the FMU's torque saturates."""
    from cosim.model import JOINT_SIGN, N_BASE

    kp = float(fmu_params.get("kp", 5000.0))
    kd = float(fmu_params.get("kd", 40.0))
    lim = float(fmu_params.get("torqueLimit", 300.0))

    def wrapped(t, cmd, rate, tau):
        on_step(t, cmd, rate, tau)
        q, qd = _Capture.model.coordinates()
        tau[:] = np.clip(kp * (cmd - JOINT_SIGN * q[N_BASE:]) + kd * (rate - JOINT_SIGN * qd[N_BASE:]), -lim, lim)

    return wrapped


def row(o: dict) -> str:
    """One markdown table row of the headline figures."""
    return (f"| {o['name']} | {o['speed_ratio']:.2f} | {100 * o['loaded_share']:.0f} % | {o['slip_mm_mean']:.1f} mm "
            f"| {o['lateral_drift_m']:+.2f} m | {o['max_abs_pitch_rad']:.2f} | {o['max_abs_roll_rad']:.2f} "
            f"| {1e3 * o['clearance_m_min']:.0f} mm | {1e3 * o['touchdown_delay_s']:+.0f}/{1e3 * o['liftoff_delay_s']:+.0f} ms "
            f"| {o['duty_measured']:.2f} | {'' if o['completed'] else 'FELL ' + str(o['fell_at_s'])} |")


HEADER = ("| case | speed/kin | loaded stance | slip/stance | lateral drift | max abs pitch | max abs roll | swing clearance (min) "
          "| TD/LO delay | duty (contact) | |\n|---|---|---|---|---|---|---|---|---|---|---|")
