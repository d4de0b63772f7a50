"""The random search that found the walking controller's bound set (issue 22; docs/walking.md, "The bound").

Each candidate is a draw of :mod:`bound_trials`' shapes and of FMU parameters, run as a bound at T 0.4, 0.6
and 0.8 s, duty 0.5, 6 s each (the trials' run: the walking controller without its bound set, position
mode, the default heading hold), scored by its worst period: -|speed ratio - 1| - 4 (|pitch| - 0.25) where
the pitch exceeds 0.25 rad, -3 + t/10 for a fall at t s. Three samplers, run in this order, each
narrowing on what the last one's best had in common:

* ``wide``: every shape (reach, push-off, stance pitch servo), the front and hind hips -0.3..+0.2 and
  -0.2..+0.3 rad, ``kneeSwing`` 0.2-0.8 rad, ``levellingPitchGain`` 0-1.5, three switches;
* ``low-swing``: no pitch servo, ``kneeSwing`` 0.08-0.32 rad, the hind hips +0.05..+0.4 rad, the front
  -0.35..0 rad;
* ``gathered``: the hind hips +0.2..+0.65 rad, the front -0.5..-0.05 rad, reach and push-off in half the
  draws each.

    .venv/bin/python studies/bound_search.py SAMPLER [--candidates 150] [--seed 1] [--out results/bound-search]

Appends one JSON line per run to OUT/<sampler>-<seed>.jsonl and prints the best candidates.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import bound_trials  # noqa: E402

PERIODS = (0.4, 0.6, 0.8)
DURATION_S = 6.0


def _wide(rng: random.Random) -> dict:
    t: dict = {"duty": 0.5}
    if rng.random() < 0.7:
        t["reach"] = rng.uniform(0.3, 0.9)
    if rng.random() < 0.8:
        t["push"] = rng.uniform(0.0, 0.6)
        t["push_from"] = rng.uniform(0.3, 0.8)
    t["front_hip"] = rng.uniform(-0.3, 0.2)
    t["hind_hip"] = rng.uniform(-0.2, 0.3)
    if rng.random() < 0.5:
        t["kp"] = rng.uniform(0.0, 1.0)
        t["kd"] = rng.uniform(0.0, 0.1)
    t["fmu"] = {"kneeSwing": rng.uniform(0.2, 0.8), "levellingPitchGain": rng.uniform(0.0, 1.5),
                "stanceHeightCompensation": rng.random() < 0.5, "constantSpeedSweep": rng.random() < 0.7,
                "touchdownSearch": rng.random() < 0.5}
    return t


def _narrow(rng: random.Random, reach: tuple, push: tuple, front: tuple, hind: tuple, swing: tuple,
            levelling: float) -> dict:
    """A draw without the pitch servo: reach and push-off each with probability p over (p, low, high),
    the hips over ``front``, ``hind``, ``kneeSwing`` over ``swing``, ``levellingPitchGain`` 0..levelling."""
    t: dict = {"duty": 0.5}
    if rng.random() < reach[0]:
        t["reach"] = rng.uniform(*reach[1:])
    if rng.random() < push[0]:
        t["push"] = rng.uniform(*push[1:3])
        t["push_from"] = rng.uniform(*push[3:])
    t["front_hip"] = rng.uniform(*front)
    t["hind_hip"] = rng.uniform(*hind)
    t["fmu"] = {"kneeSwing": rng.uniform(*swing), "levellingPitchGain": rng.uniform(0.0, levelling),
                "stanceHeightCompensation": False, "constantSpeedSweep": True, "touchdownSearch": rng.random() < 0.5}
    return t


def _low_swing(rng: random.Random) -> dict:
    return _narrow(rng, (0.6, 0.5, 0.95), (0.8, 0.0, 0.35, 0.3, 0.7), (-0.35, 0.0), (0.05, 0.4), (0.08, 0.32), 0.3)


def _gathered(rng: random.Random) -> dict:
    return _narrow(rng, (0.5, 0.5, 0.95), (0.5, 0.0, 0.2, 0.4, 0.8), (-0.5, -0.05), (0.2, 0.65), (0.05, 0.3), 0.4)


SAMPLERS = {"wide": _wide, "low-swing": _low_swing, "gathered": _gathered}


def score(row: dict) -> float:
    """One run's score (module docstring); a candidate's is its worst."""
    if row["fell_at_s"] is not None:
        return -3.0 + row["fell_at_s"] / 10.0
    return -abs(row["speed_ratio"] - 1.0) - 4.0 * max(0.0, row["max_abs_pitch_rad"] - 0.25)


def best(rows: list[dict], n: int = 5) -> list[tuple[float, list[dict]]]:
    """The ``n`` best candidates (those with every period run), by their worst run's score."""
    by = defaultdict(list)
    for r in rows:
        by[r["candidate"]].append(r)
    ranked = [(min(score(r) for r in rs), rs) for rs in by.values() if len(rs) == len(PERIODS)]
    return sorted(ranked, key=lambda x: -x[0])[:n]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sampler", choices=tuple(SAMPLERS))
    ap.add_argument("--candidates", type=int, default=150, help="draws (default 150)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "results" / "bound-search")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: the cores)")
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    draws = [SAMPLERS[args.sampler](rng) for _ in range(args.candidates)]
    jobs = [(i * len(PERIODS) + k, {**d, "period_s": p}, DURATION_S, "") for i, d in enumerate(draws)
            for k, p in enumerate(PERIODS)]
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    with ProcessPoolExecutor(args.workers, max_tasks_per_child=1) as pool, \
            open(args.out / f"{args.sampler}-{args.seed}.jsonl", "a") as f:
        for (index, _, _, _), row in zip(jobs, pool.map(bound_trials.run_trial, jobs)):
            row = {"candidate": index // len(PERIODS), **row}
            rows.append(row)
            f.write(json.dumps(row) + "\n")
    for s, rs in best(rows):
        runs = ", ".join(f"T {r['period_s']:g}: " + (f"{r['speed_ratio']:+.2f}" if r["fell_at_s"] is None
                                                     else f"falls at {r['fell_at_s']:.1f} s") for r in rs)
        draw = {k: v for k, v in rs[0].items() if k not in
                ("candidate", "period_s", "fell_at_s", "speed_ratio", "max_abs_pitch_rad", "swing_loaded_share")}
        print(f"{s:+.2f}  {runs}  {json.dumps(draw)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
