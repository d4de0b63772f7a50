"""The bound over the issue's envelope (issue 22), as a user gets it: ``python -m cosim walk --gait bound``'s
run (the master, the FMU, the heading hold of :meth:`HeadingHold.for_gait`), 20 s per run on the default
floor, A 0.15 rad, T 0.4-0.8 s, duty 0.4-0.6; the walking controller's bound additions (the set,
:data:`cosim.coupling.controllers.BOUND`, and below T 0.5 s the crouch, ``BOUND_CROUCH``) in position and
torque mode, beside the paper's CPG and the walking controller without them (their parameters at the FMU's
defaults, the default hold), each of the set's parts taken out in turn, and from T 0.5 s the set with the
front feet under the hips (their shift 0). Speed
as a share of the kinematic speed, figures over t >= 2 s.

    .venv/bin/python studies/bound_envelope.py [--duration 20] [--out results/bound-envelope] [--workers N]

Writes OUT/rows.json and prints the tables of docs/walking.md ("The bound").
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from cosim.analysis.metrics import expected_speed, walk_summary  # noqa: E402
from cosim.coupling.controllers import BOUND, BOUND_CROUCH_BELOW_S, gait_additions  # noqa: E402
from cosim.coupling.master import CosimConfig, HeadingHold, run_cosim  # noqa: E402
from cosim.experiments.presets import DEFAULT_CONTACT, robot_with_contact  # noqa: E402
from cosim.fmi.contract import FRONT_LEGS, GAITS, gait_frequencies  # noqa: E402
from cosim.fmi.description import DEFAULT_FMU, read_variables, start_value  # noqa: E402

MU = 0.0225  #: rad², A 0.15 rad
PERIODS = (0.4, 0.5, 0.6, 0.7, 0.8)
DUTIES = (0.4, 0.5, 0.6)
BOUND_GAIT = GAITS["bound"]


def _defaults(names) -> dict:
    """The FMU's start values of ``names``: the walking controller without (part of) its bound set."""
    variables = read_variables(DEFAULT_FMU)
    return {name: float(start_value(variables, name)) for name in names}


#: the set's parts, each taken out in turn (its FMU values back at the FMU's defaults, or the default hold)
PARTS = {
    "hips": [name for name in BOUND if name.endswith(".hip.target")],
    "kneeSwing": ["kneeSwing"],
    "levellingPitchGain": ["levellingPitchGain"],
}

#: the front hips' medium values: the set with the front feet under the hips when taken back
FRONT_HIPS = tuple(n for n in PARTS["hips"] if n.split(".", 1)[0] in FRONT_LEGS)

#: label: (controller, the set's values taken back to the FMU's defaults (None: all the run's bound additions),
#: default hold instead of the bound's, mode)
VARIANTS = {
    "paper": ("paper", (), True, "position"),
    "walking without the set": ("walking", None, True, "position"),
    "walking": ("walking", (), False, "position"),
    "walking, torque": ("walking", (), False, "torque"),
    **{f"without {part}": ("walking", tuple(names), False, "position") for part, names in PARTS.items()},
    "with the default hold": ("walking", (), True, "position"),
    "front feet under the hips": ("walking", FRONT_HIPS, False, "position"),
    "front feet under the hips, torque": ("walking", FRONT_HIPS, False, "torque"),
}
#: the variants run over fewer cases (:data:`PART_CASES`): each part taken out
PART_VARIANTS = frozenset({*(f"without {part}" for part in PARTS), "with the default hold"})
PART_CASES = tuple((period, duty) for period in (0.5, 0.6, 0.8) for duty in (0.5, 0.6))


#: the variants of the set's own values, run where the set applies (from T BOUND_CROUCH_BELOW_S on)
SET_VARIANTS = frozenset({"front feet under the hips", "front feet under the hips, torque"})


def run_case(job: tuple) -> dict:
    label, period, duty, duration = job
    controller, taken_back, default_hold, mode = VARIANTS[label]
    if taken_back is None:  # all of the run's bound additions: the set, or below T 0.5 s the crouch
        taken_back = tuple(gait_additions("walking", BOUND_GAIT, period))
    freqs = gait_frequencies(period, duty)
    params = {"gait": BOUND_GAIT, "mu": MU, **freqs, **_defaults(taken_back)}
    config = CosimConfig(duration=duration, mode=mode, fmu_path=DEFAULT_FMU, controller=controller,
                         parameters=params, robot=robot_with_contact(DEFAULT_CONTACT),
                         heading=HeadingHold() if default_hold else HeadingHold.for_gait(BOUND_GAIT), progress=False)
    result = run_cosim(config)
    s = walk_summary(result.record, expected=expected_speed(MU, freqs["omegaStance"]))
    return {"variant": label, "period_s": period, "duty": duty, "fell_at_s": result.fell_at,
            "speed_ratio": s["speed_ratio"], "max_abs_pitch_rad": s["max_abs_pitch_rad"],
            "max_abs_roll_rad": s["max_abs_roll_rad"], "swing_loaded_share": s["swing_loaded_share"]}


def jobs(duration: float) -> list[tuple]:
    out = []
    for label in VARIANTS:
        cases = PART_CASES if label in PART_VARIANTS else [(p, d) for p in PERIODS for d in DUTIES
                                                           if label not in SET_VARIANTS or p >= BOUND_CROUCH_BELOW_S]
        out += [(label, p, d, duration) for p, d in cases]
    return out


def cell(row: dict) -> str:
    if row["fell_at_s"] is not None:
        return f"falls at {row['fell_at_s']:.1f} s"
    return f"{row['speed_ratio']:+.2f}; {row['max_abs_pitch_rad']:.2f}"


def markdown(rows: list[dict]) -> str:
    by = {(r["variant"], r["period_s"], r["duty"]): r for r in rows}
    out = []
    for labels in (["paper", "walking without the set", "walking", "walking, torque"],
                   ["walking"] + [v for v in VARIANTS if v in PART_VARIANTS],
                   ["walking", "front feet under the hips", "walking, torque", "front feet under the hips, torque"]):
        out.append("| T, duty | " + " | ".join(labels) + " |")
        out.append("|---" * (len(labels) + 1) + "|")
        keys = sorted({(p, d) for (v, p, d) in by if v == labels[-1]})
        for p, d in keys:
            cells = (cell(by[(v, p, d)]) if (v, p, d) in by else "" for v in labels)
            out.append(f"| {p:g} s, {d:g} | " + " | ".join(cells) + " |")
        out.append("")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=20.0, help="s per run (default 20)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "bound-envelope", help="rows.json goes here")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: the cores)")
    args = ap.parse_args(argv)
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run_case, jobs(args.duration)))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "rows.json").write_text(json.dumps(rows, indent=2))
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
