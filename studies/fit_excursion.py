"""Fits the planner's excursion model (cosim.experiments.excursion_model) to a traversal study's measured
excursions: each case that entered the wall gives its crouch (depth below the initial posture's hip height, the
crouched hip amplitude) and the trunk's largest heave, pitch, roll, sway and yaw there.

    .venv/bin/python studies/fit_excursion.py results/sweep-envelope [--out cosim/experiments/crouched_excursion.json]

Without --out it prints the fit and writes nothing.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from dataclasses import fields
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from cosim.analysis.excursion import Excursion  # noqa: E402
from cosim.experiments.excursion_model import FEATURES, QUANTILES, ExcursionModel  # noqa: E402
from cosim.experiments.planner import overall_width, trunk_top_above_hips  # noqa: E402
from cosim.fmi.contract import leg_length  # noqa: E402
from cosim.plant.robot import RobotParams  # noqa: E402
from cosim.sweep.store import ResultStore  # noqa: E402


def study_cases(study: Path) -> tuple[list[list[float]], list[Excursion], list[list[float]]]:
    """The features, measured excursions and clearance losses of the study's traversals that entered the wall,
    with the default robot's trunk (the study's robots differ in mass and friction only)."""
    robot = RobotParams()
    width, top_above_hips = overall_width(robot), trunk_top_above_hips(robot)
    stand = leg_length(robot.thigh_length, robot.shank_length, robot.knee0)  # the planner's initial hip height
    features, excursions, losses = [], [], []
    names = [f.name for f in fields(Excursion)]
    for row in ResultStore(study).load().values():
        values = [getattr(row, f"excursion_{n}", None) for n in names]
        clearances = (row.min_top_clearance_m, row.min_left_clearance_m, row.min_right_clearance_m)
        if row.crouch_hip_height_m is None or row.crouch_amplitude_rad is None or None in values + list(clearances):
            continue
        step = row.crouch_hip_height_m * math.sin(row.crouch_amplitude_rad)
        features.append([stand - row.crouch_hip_height_m, step])
        excursions.append(Excursion(*values))
        planned_top = row.inputs["hole_height_m"] - row.crouch_hip_height_m - top_above_hips
        side_margin = (row.inputs["hole_width_m"] - width) / 2
        losses.append([planned_top - clearances[0], side_margin - min(clearances[1:])])
    return features, excursions, losses


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study", type=Path, help="a `cosim sweep` study folder of traversals")
    ap.add_argument("--out", type=Path,
                    help="the table to write (the planner's: cosim/experiments/crouched_excursion.json)")
    args = ap.parse_args(argv)
    spec = json.loads((args.study / "study.json").read_text()) if (args.study / "study.json").is_file() else {}
    features, excursions, losses = study_cases(args.study)
    if not excursions:
        print(f"error: {args.study} has no traversal that entered the wall with its excursion", file=sys.stderr)
        return 2
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    source = {"study": args.study.name, "seed": spec.get("spec", {}).get("study", {}).get("seed"), "commit": commit}
    model = ExcursionModel.fit(features, excursions, losses, source)
    print(f"{len(excursions)} cases; features {', '.join(FEATURES)}; ranges {model.ranges}")
    for name, c in model.components.items():
        coefficients = ", ".join(f"{v:+.4f}" for v in c.coefficients)
        bounds = ", ".join(f"{q}: {v:+.4f}" for q, v in zip(QUANTILES, c.residual_quantiles))
        print(f"  {name:10s} [{coefficients}], residual quantiles {bounds}")
    if args.out:
        args.out.write_text(json.dumps(model.to_json(), indent=2) + "\n")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
