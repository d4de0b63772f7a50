"""The walking tables of docs/walking.md (and the model comparison of docs/model.md), measured on this code.

Every row is one 12 s closed-loop walk with the heading hold, position mode unless named,
its figures over t >= 2 s (``cosim.analysis.metrics.walk_summary``). The rows run on a process pool
(one per core) and print as markdown, one table per group, with the slip of the foot's
material point and, beside it, the geometric contact point's travel (the sphere's rolling
included, the figure before the slip was measured at the material point).

    .venv/bin/python studies/walk_tables.py [--out DIR] [--group NAME ...]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from cosim.analysis.metrics import expected_speed, walk_summary  # noqa: E402
from cosim.coupling.controllers import WALKING  # noqa: E402
from cosim.coupling.master import CosimConfig, HeadingHold, run_cosim, save_result  # noqa: E402
from cosim.experiments.presets import robot_with_contact  # noqa: E402
from cosim.fmi.contract import gait_frequencies  # noqa: E402
from cosim.fmi.description import DEFAULT_FMU  # noqa: E402
from cosim.fmi.fmu import GAITS  # noqa: E402
from cosim.plant.robot import RobotParams  # noqa: E402


def gait(name: str = "walk", period: float = 1.0, duty: float = 0.75) -> dict:
    """FMU inputs of a gait of period T (s) and duty factor."""
    return {"gait": GAITS[name], **gait_frequencies(period, duty)}


def hips(delta: float) -> dict:
    """Every hip's medium-value target moved by ``delta`` rad (the feet forward)."""
    return {f"{leg}.hip.target": math.pi / 6 + delta for leg in ("LF", "RF", "LH", "RH")}


HEAVY = {"trunk_mass": 1.2 * RobotParams().trunk_mass}
ENVELOPE = {  # name: (FMU parameters, RobotParams fields, mode)
    "defaults (walk, T 1 s, A 0.15 rad)": ({}, {}, "position"),
    "A 0.10 rad": ({"mu": 0.01}, {}, "position"),
    "A 0.20 rad": ({"mu": 0.04}, {}, "position"),
    "T 0.8 s": (gait(period=0.8), {}, "position"),
    "T 1.4 s": (gait(period=1.4), {}, "position"),
    "trot, T 0.8 s, duty 0.5": (gait("trot", 0.8, 0.5), {}, "position"),
    "torque mode (joint damping, compensated)": ({}, {}, "torque"),
    "trunk mass +20 %": ({}, HEAVY, "position"),
    "friction 0.5": ({}, {"friction": 0.5}, "position"),
}
OPTIONS = {
    "none (the paper's CPG, pitch filter 0.25 s)": {},
    "`contactFeedback`": {"contactFeedback": True},
    "`constantSpeedSweep`": {"constantSpeedSweep": True},
    "`stanceHeightCompensation`": {"stanceHeightCompensation": True},
    "`constantSpeedSweep` + `contactFeedback`": {"constantSpeedSweep": True, "contactFeedback": True},
    "`stanceHeightCompensation` + `constantSpeedSweep`": {"stanceHeightCompensation": True,
                                                           "constantSpeedSweep": True},
    "all three": {"contactFeedback": True, "constantSpeedSweep": True, "stanceHeightCompensation": True},
    "`pitchFilterTime` 0 (the paper's raw pitch)": {"pitchFilterTime": 0.0},
    "`pitchFilterTime` 0 + `contactFeedback`": {"pitchFilterTime": 0.0, "contactFeedback": True},
}
D08 = gait(duty=0.8)
REFLEX_OPTIONS = {  # on the Hunt-Crossley contact with the reflexes
    "nothing (the reflexes)": {},
    "`swayRoll` 0.03 rad": {"swayRoll": 0.03},
    "`swayRoll` 0.03, `swayLead` π/4": {"swayRoll": 0.03, "swayLead": math.pi / 4},
    "`swayRoll` 0.03, `swayLead` π/2": {"swayRoll": 0.03, "swayLead": math.pi / 2},
    "`levellingGain` 2": {"levellingGain": 2.0},
    "`levellingGain` 4": {"levellingGain": 4.0},
    "`levellingGain` 8": {"levellingGain": 8.0},
    "`searchWholeStance`": {"searchWholeStance": True},
    "duty 0.8 (T 1 s)": D08,
    "duty 0.8, hips +0.03 rad": {**D08, **hips(0.03)},
    "duty 0.8, hips +0.03 rad, `searchWholeStance`": {**D08, **hips(0.03), "searchWholeStance": True},
    "the same, `searchSpeed` 0.08 m/s": {**D08, **hips(0.03), "searchWholeStance": True, "searchSpeed": 0.08},
}


def rows(group: str) -> dict:
    """name -> (FMU parameters, RobotParams fields, mode, contact, controller) of a group's rows. The groups
    of the earlier results name their switches in the parameters, on the paper's CPG (``paper``); the
    co-simulation's defaults are ``defaults``: the walking controller (with the trot's parts in a trot)."""
    if group == "defaults":
        return {k: (p, r, m, "rubber", "walking") for k, (p, r, m) in ENVELOPE.items()}
    if group == "envelope":
        return {k: (p, r, m, "linear", "paper") for k, (p, r, m) in ENVELOPE.items()}
    if group == "reflexes-envelope":
        return {k: ({**WALKING, **p}, r, m, "hunt-crossley", "paper") for k, (p, r, m) in ENVELOPE.items()}
    if group == "paper-on-hunt-crossley":
        return {k: (p, r, m, "hunt-crossley", "paper") for k, (p, r, m) in list(ENVELOPE.items())[:2]}
    if group == "options":
        return {k: (p, {}, "position", "linear", "paper") for k, p in OPTIONS.items()}
    if group == "reflex-options":
        return {k: ({**WALKING, **p}, {}, "position", "hunt-crossley", "paper") for k, p in REFLEX_OPTIONS.items()}
    raise SystemExit(f"unknown group {group!r}: one of {', '.join(GROUPS)}")


GROUPS = ("defaults", "envelope", "options", "reflexes-envelope", "paper-on-hunt-crossley", "reflex-options")


def run_row(args: tuple) -> dict:
    group, name, (params, robot_fields, mode, contact, controller), out = args
    robot = robot_with_contact(contact, replace(RobotParams(), **robot_fields))
    config = CosimConfig(duration=12.0, mode=mode, fmu_path=DEFAULT_FMU, parameters=params, robot=robot,
                         heading=HeadingHold(), progress=False, controller=controller)
    result = run_cosim(config)
    v = expected_speed(params.get("mu", 0.0225), params.get("omegaStance", 4 * math.pi / 3))
    s = walk_summary(result.record, expected=v)
    folder = Path(out) / group / "".join(c if c.isalnum() else "_" for c in name).strip("_")
    save_result(result, folder)
    (folder / "summary.json").write_text(json.dumps(s, indent=2))
    return {"group": group, "name": name, "completed": bool(result.completed), **s}


def markdown(results: list[dict]) -> str:
    head = ("| walk | speed | stance loaded | slip / stance | contact point's travel | swing clearance | "
            "lateral drift | max \\|pitch\\|, \\|roll\\| | setback |")
    lines = [head, "|" + "---|" * 9]
    for r in results:
        speed = f"{r['speed_ratio']:.2f}" if r["completed"] else f"fell ({r['speed_ratio']:.2f})"
        lines.append(
            f"| {r['name']} | {speed} | {r['stance_loaded_share'] * 100:.0f} % | "
            f"{r['slip_per_stance_mean_m'] * 1e3:.1f} mm | {r['contact_travel_per_stance_mean_m'] * 1e3:.1f} mm | "
            f"{r['swing_clearance_min_m'] * 1e3:.0f} mm | {r['lateral_drift_m']:+.2f} m | "
            f"{r['max_abs_pitch_rad']:.2f}, {r['max_abs_roll_rad']:.2f} | {r['cog_setback_m'] * 100:.1f} cm |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "walk-tables", help="records and summaries")
    ap.add_argument("--group", action="append", choices=GROUPS, help="only these groups (repeatable)")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: the cores)")
    args = ap.parse_args(argv)
    jobs = [(g, name, spec, args.out) for g in (args.group or GROUPS) for name, spec in rows(g).items()]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(run_row, jobs))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "rows.json").write_text(json.dumps(results, indent=2))
    for g in args.group or GROUPS:
        print(f"\n### {g}\n")
        print(markdown([r for r in results if r["group"] == g]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
