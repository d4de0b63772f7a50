"""The bound at the short periods (issue 22; docs/walking.md, "The bound at T 0.4 s"): where the walking
controller's bound set (:data:`cosim.coupling.controllers.BOUND`) falls, at T 0.4 s below duty 0.6, and the
search that found the crouch the walking controller takes there instead (``BOUND_CROUCH``, below T 0.5 s).

``search``: a random search (each draw sets every value of the crouch, so the runs are the same whichever
of the two the walking controller would take), each candidate a bound at T 0.4 s, duty 0.5 and 0.4, 20 s each
(``python -m cosim walk --gait bound``'s run: the master, the FMU, the default floor, A 0.15 rad, position
mode), scored by the sum over the two of the time to the fall, or 20 + 10 min(1, speed ratio) for a run
that stands. A draw: the front and hind hips' medium values -0.25..+0.1 and +0.2..+0.6 rad from the
standing posture, the front and hind knees' -0.15..+0.3 rad (positive flexes them: a crouch), ``kneeSwing``
0.05-0.3 rad, ``kneeSwingExponent`` 1-4, ``levellingPitchGain`` 0 or 0-0.6, the touch-down search on in
7 of 10 draws, the heading hold's k_yaw and k_lateral 0.3-2.

``search-long``: the same near the set, for the cells it misses from T 0.5 s (duty 0.4 from T 0.6 s) and
those a change of it lost before (T 0.5 s at duty 0.4, duty 0.6 from T 0.7 s), 20 s each, position mode,
scored by the runs that meet the goal less each other run's shortfall; a draw: the hips -0.2..+0.1 (front)
and +0.25..+0.55 rad (hind), the knees -0.1..+0.1 rad, ``kneeSwing`` 0.08-0.25 rad, ``kneeSwingExponent``
1-4, ``levellingPitchGain`` 0-0.3, the bound's hold.

``threshold``: the walking controller's crouch (``BOUND_CROUCH``) and its set, each at T 0.4, 0.45, 0.475
and 0.5 s, duty 0.4-0.6, both modes: where the one takes over from the other.

``envelope``: the search's best candidate, and the set with that candidate's front hips and swing, over the
issue's envelope (T 0.4-0.8 s, duty 0.4-0.6, 20 s) in both modes, and each of its parts on top of the set
(four cells).

    .venv/bin/python studies/bound_short_periods.py search [--candidates 200] [--seed 11] [--only INDEX]
    .venv/bin/python studies/bound_short_periods.py search-long --seed 12 [--candidates 200]
    .venv/bin/python studies/bound_short_periods.py envelope [--seed 11 --candidate 123]
    .venv/bin/python studies/bound_short_periods.py threshold

Writes OUT/search-<seed>.jsonl or OUT/search-long-<seed>.jsonl (one line per candidate), OUT/envelope.json
or OUT/threshold.json, and prints the results.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from cosim.analysis.metrics import expected_speed, walk_summary  # noqa: E402
from cosim.coupling.controllers import BOUND, BOUND_CROUCH, BOUND_HIP_SHIFT  # noqa: E402
from cosim.coupling.master import CosimConfig, HeadingHold, run_cosim  # noqa: E402
from cosim.experiments.presets import DEFAULT_CONTACT, robot_with_contact  # noqa: E402
from cosim.fmi.contract import FRONT_LEGS, GAITS, HIND_LEGS, STANDING_HIP, STANDING_KNEE, gait_frequencies, joint_var  # noqa: E402
from cosim.fmi.description import DEFAULT_FMU, read_variables, start_value  # noqa: E402

MU = 0.0225  #: rad², A 0.15 rad
DURATION_S = 20.0
SEARCH_CELLS = ((0.4, 0.5), (0.4, 0.4))
ENVELOPE = tuple((period, duty) for period in (0.4, 0.5, 0.6, 0.7, 0.8) for duty in (0.4, 0.5, 0.6))
PART_CELLS = ((0.4, 0.4), (0.4, 0.5), (0.6, 0.4), (0.8, 0.5))


def posture(joint: str, front: float, hind: float, standing: float) -> dict:
    """The ``joint``'s medium values (inputs) at ``standing`` + ``front`` / + ``hind`` rad."""
    return {**{joint_var(leg, joint, "target"): standing + front for leg in FRONT_LEGS},
            **{joint_var(leg, joint, "target"): standing + hind for leg in HIND_LEGS}}


def draw(rng: random.Random) -> dict:
    """One candidate (module docstring): FMU values over the set, the hold's gains, and the posture's shifts."""
    front, hind = rng.uniform(-0.25, 0.1), rng.uniform(0.2, 0.6)
    knee_front, knee_hind = rng.uniform(-0.15, 0.3), rng.uniform(-0.15, 0.3)
    fmu = {"kneeSwing": rng.uniform(0.05, 0.3), "kneeSwingExponent": rng.uniform(1, 4),
           "levellingPitchGain": rng.choice([0, rng.uniform(0, 0.6)]), "touchdownSearch": float(rng.random() < 0.7),
           **posture("hip", front, hind, STANDING_HIP), **posture("knee", knee_front, knee_hind, STANDING_KNEE)}
    hold = {"k_yaw": rng.uniform(0.3, 2), "k_lateral": rng.uniform(0.3, 2)}
    return {"fmu": fmu, "hold": hold,
            "shifts_rad": {"hip front": front, "hip hind": hind, "knee front": knee_front, "knee hind": knee_hind}}


#: ``search-long``: the set's cells where it misses the goal (duty 0.4 from T 0.6 s) and those a change of it
#: lost before (T 0.5 s at duty 0.4, duty 0.6 from T 0.7 s)
LONG_CELLS = ((0.6, 0.4), (0.7, 0.4), (0.8, 0.4), (0.5, 0.4), (0.7, 0.6), (0.8, 0.6))


def draw_long(rng: random.Random) -> dict:
    """A candidate near the set (``search-long``): the hips about its shifts, the knees within 0.1 rad of the
    standing posture's, the swing, its exponent and the levelling on the pitch."""
    front, hind = rng.uniform(-0.2, 0.1), rng.uniform(0.25, 0.55)
    knee_front, knee_hind = rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)
    fmu = {"kneeSwing": rng.uniform(0.08, 0.25), "kneeSwingExponent": rng.uniform(1, 4),
           "levellingPitchGain": rng.uniform(0, 0.3),
           **posture("hip", front, hind, STANDING_HIP), **posture("knee", knee_front, knee_hind, STANDING_KNEE)}
    return {"fmu": fmu, "hold": None,
            "shifts_rad": {"hip front": front, "hip hind": hind, "knee front": knee_front, "knee hind": knee_hind}}


def run_case(job: tuple) -> dict:
    """A bound of the walking controller with its set, ``fmu`` over it and the hold's gains ``hold``
    (None: the bound's, :meth:`HeadingHold.for_gait`)."""
    label, fmu, hold, period, duty, mode = job
    freqs = gait_frequencies(period, duty)
    config = CosimConfig(duration=DURATION_S, mode=mode, fmu_path=DEFAULT_FMU, controller="walking",
                         parameters={"gait": GAITS["bound"], "mu": MU, **freqs, **fmu},
                         robot=robot_with_contact(DEFAULT_CONTACT),
                         heading=HeadingHold(**hold) if hold else HeadingHold.for_gait(GAITS["bound"]), progress=False)
    result = run_cosim(config)
    s = walk_summary(result.record, expected=expected_speed(MU, freqs["omegaStance"]))
    return {"label": label, "period_s": period, "duty": duty, "mode": mode, "fell_at_s": result.fell_at,
            "speed_ratio": s["speed_ratio"], "max_abs_pitch_rad": s["max_abs_pitch_rad"]}


def meets(row: dict) -> bool:
    """The issue's goal: 0.8-1.2 of the speed, |pitch| < 0.25 rad, no fall."""
    return row["fell_at_s"] is None and 0.8 <= row["speed_ratio"] <= 1.2 and row["max_abs_pitch_rad"] < 0.25


def cell(row: dict) -> str:
    if row["fell_at_s"] is not None:
        return f"falls at {row['fell_at_s']:.1f} s"
    text = f"{row['speed_ratio']:+.2f}; {row['max_abs_pitch_rad']:.2f}"
    return f"**{text}**" if meets(row) else text


def long_score(rows: list[dict]) -> float:
    """``search-long``: the runs that meet the goal, less each run's shortfall (speed, pitch, a fall)."""
    return sum(1.0 if meets(r) else -(1.0 if r["fell_at_s"] is not None else
                                      max(0.0, 0.8 - r["speed_ratio"]) + max(0.0, r["max_abs_pitch_rad"] - 0.25))
               for r in rows)


def by_case(rows: list[dict]) -> dict:
    """The rows by (label, mode, period, duty)."""
    return {(r["label"], r["mode"], r["period_s"], r["duty"]): r for r in rows}


def search_score(rows: list[dict]) -> float:
    return sum(r["fell_at_s"] if r["fell_at_s"] is not None else DURATION_S + 10 * min(1.0, r["speed_ratio"])
               for r in rows)


def candidates(seed: int, n: int, sampler=draw) -> list[dict]:
    rng = random.Random(seed)
    return [sampler(rng) for _ in range(n)]


def the_set() -> dict:
    """The set's FMU values whatever the period (below T 0.5 s the walking controller now crouches instead):
    :data:`BOUND`, the crouch's other values at the FMU's defaults."""
    variables = read_variables(DEFAULT_FMU)
    return {**{name: float(start_value(variables, name)) for name in BOUND_CROUCH if name not in BOUND}, **BOUND}


def parts(best: dict) -> dict:
    """Each of the candidate's parts on top of the set (label: FMU values, hold)."""
    fmu, shifts, base = best["fmu"], best["shifts_rad"], the_set()
    swing = {k: fmu[k] for k in ("kneeSwing", "kneeSwingExponent")}
    front_hips = posture("hip", shifts["hip front"], BOUND_HIP_SHIFT["hind"], STANDING_HIP)
    return {
        "the set": (base, None),
        "its front hips": ({**base, **front_hips}, None),
        "its knees": ({**base, **posture("knee", shifts["knee front"], shifts["knee hind"], STANDING_KNEE)}, None),
        "its swing": ({**base, **swing}, None),
        "its levellingPitchGain": ({**base, "levellingPitchGain": fmu["levellingPitchGain"]}, None),
        "its hold": (base, best["hold"]),
        "its front hips and swing": ({**base, **front_hips, **swing}, None),
    }


#: the periods about BOUND_CROUCH_BELOW_S where the walking controller's two bound additions were compared
THRESHOLD_PERIODS = (0.4, 0.45, 0.475, 0.5)


def threshold_jobs() -> list[tuple]:
    """The crouch and the set, each over THRESHOLD_PERIODS x duty 0.4-0.6 in both modes."""
    return [(name, fmu, None, p, d, mode) for name, fmu in (("the crouch", dict(BOUND_CROUCH)), ("the set", the_set()))
            for mode in ("position", "torque") for p in THRESHOLD_PERIODS for d in (0.4, 0.5, 0.6)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("what", choices=("search", "search-long", "envelope", "threshold"))
    ap.add_argument("--candidates", type=int, default=200, help="search: draws (default 200)")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--only", type=int, action="append", help="search: only the draw of this index (repeatable)")
    ap.add_argument("--candidate", type=int, default=123, help="envelope: the draw to run (default 123)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "bound-short-periods")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: the cores)")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(args.workers) as pool:
        if args.what in ("search", "search-long"):
            short = args.what == "search"
            draws = candidates(args.seed, args.candidates, draw if short else draw_long)
            with open(args.out / f"{args.what}-{args.seed}.jsonl", "a") as f:
                for i, d in enumerate(draws):
                    if args.only and i not in args.only:
                        continue
                    rows = list(pool.map(run_case, [(str(i), d["fmu"], d["hold"], p, duty, "position")
                                                    for p, duty in (SEARCH_CELLS if short else LONG_CELLS)]))
                    line = {"candidate": i, "score": (search_score if short else long_score)(rows), **d, "runs": rows}
                    f.write(json.dumps(line) + "\n")
                    f.flush()
                    print(i, f"{line['score']:.1f}", ", ".join(cell(r) for r in rows), flush=True)
            return 0
        if args.what == "threshold":
            rows = list(pool.map(run_case, threshold_jobs()))
            (args.out / "threshold.json").write_text(json.dumps(rows, indent=2))
            print("| T, duty | the crouch | the crouch, torque | the set | the set, torque |\n|---|---|---|---|---|")
            by = by_case(rows)
            for p in THRESHOLD_PERIODS:
                for d in (0.4, 0.5, 0.6):
                    cells = (cell(by[(n, m, p, d)]) for n in ("the crouch", "the set") for m in ("position", "torque"))
                    print(f"| {p:g} s, {d:g} | " + " | ".join(cells) + " |")
            return 0
        best = candidates(args.seed, args.candidate + 1)[args.candidate]
        label, mixed = f"candidate {args.candidate}", "its front hips and swing"
        part_sets = parts(best)
        whole = {label: (best["fmu"], best["hold"]), mixed: part_sets[mixed]}
        jobs = [(name, fmu, hold, p, d, mode) for name, (fmu, hold) in whole.items()
                for mode in ("position", "torque") for p, d in ENVELOPE]
        jobs += [(name, fmu, hold, p, d, "position") for name, (fmu, hold) in part_sets.items()
                 for p, d in PART_CELLS]
        rows = list(pool.map(run_case, jobs))
    (args.out / "envelope.json").write_text(json.dumps({"candidate": best, "rows": rows}, indent=2))
    print(json.dumps(best))
    by = by_case(rows)
    print(f"| T, duty | {label} | {label}, torque | the set with {mixed} | the same, torque |\n|---|---|---|---|---|")
    for p, d in ENVELOPE:
        cells = (cell(by[(name, mode, p, d)]) for name in whole for mode in ("position", "torque"))
        print(f"| {p:g} s, {d:g} | " + " | ".join(cells) + " |")
    for name in whole:
        for mode in ("position", "torque"):
            met = sum(meets(by[(name, mode, p, d)]) for p, d in ENVELOPE)
            print(f"{name}, {mode}: {met} of {len(ENVELOPE)} meet the goal")
    names = list(part_sets)
    print("\n| T, duty | " + " | ".join(names) + " |\n|---" * 1 + "|---" * len(names) + "|")
    for p, d in PART_CELLS:
        print(f"| {p:g} s, {d:g} | " + " | ".join(cell(by[(n, 'position', p, d)]) for n in names) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
