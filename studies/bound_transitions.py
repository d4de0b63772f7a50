"""Gait transitions into the bound and out of it (issue 22): ``python -m cosim transitions``' run
(:func:`cosim.experiments.transitions.run_gait_transitions`) through walk -> trot -> bound -> trot -> walk
(5 s each, the walk T 1 s duty 0.75, the trot T 0.6 s duty 0.6, the bound T 0.6 s) or straight back to the
walk, over the FMU's blend time ``gaitTransitionTime``, the hips' medium-value ``transitionTime``, the
bound's duty factor and the servo mode. Docs: docs/walking.md, "Gait transitions".

    .venv/bin/python studies/bound_transitions.py [--out results/bound-transitions] [--workers N] [--phases]

Each run's files go to OUT/<name>/; prints a markdown table.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from cosim.experiments.gait_stages import parse_stages  # noqa: E402
from cosim.experiments.transitions import run_gait_transitions  # noqa: E402
from cosim.fmi.contract import LEGS, joint_var  # noqa: E402

THROUGH_TROT = "walk:1:0.75:5,trot:0.6:0.6:5,bound:0.6:{duty}:5,trot:0.6:0.6:5,walk:1:0.75:5"
STRAIGHT_TO_WALK = "walk:1:0.75:5,trot:0.6:0.6:5,bound:0.6:0.5:5,walk:1:0.75:5"

#: (name, gaitTransitionTime s, the hips' transitionTime s, mode, stages)
RUNS = (
    ("default", 1.0, 1.0, "position", THROUGH_TROT.format(duty=0.5)),
    ("default, torque", 1.0, 1.0, "torque", THROUGH_TROT.format(duty=0.5)),
    *((f"blend {blend:g} s, hips {hips:g} s", blend, hips, "position", THROUGH_TROT.format(duty=0.5))
      for blend in (0.5, 2.0) for hips in (1.0, 3.0)),
    ("hips 3 s", 1.0, 3.0, "position", THROUGH_TROT.format(duty=0.5)),
    *((f"straight to the walk, hips {hips:g} s", 1.0, hips, "position", STRAIGHT_TO_WALK)
      for hips in (1.0, 3.0)),
    *((f"bound duty 0.6, hips {hips:g} s", 1.0, hips, "position", THROUGH_TROT.format(duty=0.6))
      for hips in (1.0, 3.0)),
    ("hips 3 s, torque", 1.0, 3.0, "torque", THROUGH_TROT.format(duty=0.5)),
    ("straight to the walk, torque", 1.0, 1.0, "torque", STRAIGHT_TO_WALK),
    ("bound duty 0.6, torque", 1.0, 1.0, "torque", THROUGH_TROT.format(duty=0.6)),
)


#: the change into the bound or out of it delayed by 0-0.5 s (0 to 5/6 of the bound's period): the runs of
#: ``--phases``, the default run's stages otherwise
PHASE_DELAYS_S = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)
PHASE_RUNS = tuple(
    (f"{mode}, {change} {delay:g} s later", 1.0, 1.0, mode,
     f"walk:1:0.75:5,trot:0.6:0.6:{5 + (delay if change == 'into the bound' else 0):g},"
     f"bound:0.6:0.5:{5 + (delay if change == 'out of the bound' else 0):g},trot:0.6:0.6:5,walk:1:0.75:5")
    for mode in ("position", "torque") for delay in PHASE_DELAYS_S for change in ("out of the bound", "into the bound"))


def run(job: tuple) -> dict:
    (name, blend, hips, mode, stages), out = job
    params = {"gaitTransitionTime": blend, **{joint_var(leg, "hip", "transitionTime"): hips for leg in LEGS}}
    s = run_gait_transitions(Path(out) / name.replace(" ", "-").replace(",", ""), parse_stages(stages), mode=mode,
                             parameters=params, progress=False)
    return {"name": name, "completed": s["completed"], "largest_step_back_m": s["largest_step_back_m"],
            "stages": [(st["gait"], st["speed_ratio"], st["max_abs_pitch_rad"]) for st in s["stages"]]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "bound-transitions")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: the cores)")
    ap.add_argument("--phases", action="store_true",
                    help="instead: the default run with its change into or out of the bound 0-0.5 s later")
    args = ap.parse_args(argv)
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run, [(r, args.out) for r in (PHASE_RUNS if args.phases else RUNS)]))
    print("| run | completed | largest step back | each stage's speed; largest \\|pitch\\| |\n|---|---|---|---|")
    for r in rows:
        stages = ", ".join(f"{g} {v:+.2f}; {p:.2f}" for g, v, p in r["stages"])
        done = "yes" if r["completed"] else "falls"
        print(f"| {r['name']} | {done} | {r['largest_step_back_m'] * 100:.1f} cm | {stages} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
