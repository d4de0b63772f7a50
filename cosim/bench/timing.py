"""Timing of the co-simulation against a baseline commit (``python -m cosim bench``).

Three figures, each as computing time per simulated second (s/s):

1. **walk**: the closed loop with the FMU (fmpy) and the heading hold, as
   ``cosim walk`` runs it; with the share of it spent in the FMU and fmpy calls.
2. **floor**: the same model replaying the walk's recorded joint commands with
   no FMU: what the Exudyn model costs by itself (with a measurement per step).
3. **traversal**: the first :data:`TRAVERSAL_SECONDS` s of the traversal
   scenario (approach, crouch and the trunk into the hole, with the wall contact).
4. **walk_<solver>**, **floor_<solver>**: the walk and the floor with the other
   foot contact solver (``RobotParams.foot_contact_solver``; this tree only,
   against the baseline's walk and floor; Exudyn's contact objects apply only the
   laws that pull, so on the adhesive linear contact).
5. **walk_earlier_defaults**: the walk on the earlier defaults, the adhesive linear
   contact and the paper's CPG, in this tree, against its default walk (the walking
   controller on the floor that cannot pull) in the same pairs.

Every figure is measured for this tree and for the baseline, a checkout of
commit :data:`BASELINE_COMMIT` (issue 11's reference; ``make bench`` checks it
out under ``target/`` and builds its own FMU there), in separate processes
(:mod:`cosim.bench.probe`), alternately old, new, old, new, ... for
:data:`PAIRS` pairs: the machines are shared and noisy, and alternating runs
see the same load. Reported: the medians of the wall-clock figures, the
medians of the process-time (CPU) figures (less sensitive to the other
processes), their ratios old/new and the goals of issue 11. Without a
baseline checkout only this tree is timed.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Optional

from ..fmi.description import DEFAULT_FMU, REPO_ROOT
from ..plant.foot_contact import FOOT_CONTACT_SOLVERS
from ..plant.robot import RobotParams

BASELINE_COMMIT = "c9ab64f"
BASELINE_DIR = REPO_ROOT / "target" / f"base-{BASELINE_COMMIT}"
PAIRS = 3  #: old/new pairs per figure
TRAVERSAL_SECONDS = 16.0  #: s of the traversal scenario timed: approach, crouch, the trunk into the hole
#: issue 11: (ratio old/new, s/s on the machine that measured the baseline at 0.48 and 2.4 s/s)
GOALS = {"walk": (3.0, 0.15), "traversal": (6.0, 0.4)}
PROBE = Path(__file__).resolve().parent / "probe.py"
#: the foot contact solver that is not the default, timed beside it (this tree only)
OTHER_SOLVER = next(s for s in FOOT_CONTACT_SOLVERS if s != RobotParams().foot_contact_solver)


class Tree:
    """A source tree whose ``cosim`` package a probe runs against."""

    def __init__(self, name: str, root: Path):
        self.name = name
        self.root = Path(root)

    def probe(self, *args: str) -> dict:
        env = {**os.environ, "PYTHONPATH": str(self.root)}
        out = subprocess.run(
            [sys.executable, str(PROBE), *args], cwd=self.root, env=env, capture_output=True, text=True
        )
        if out.returncode != 0:
            raise RuntimeError(f"bench probe {args[0]} in {self.root} failed:\n{out.stderr[-3000:]}")
        return json.loads(out.stdout.strip().splitlines()[-1])


def _per_second(runs: list[dict], key: str) -> float:
    return statistics.median(r[key] / r["simulated_s"] for r in runs)


def _figure(runs: dict[str, list[dict]]) -> dict:
    """Medians (s/s) per tree and the ratios baseline/new."""
    fig: dict = {}
    for tree, rs in runs.items():
        fig[f"{tree}_wall_s_per_s"] = _per_second(rs, "wall_s")
        fig[f"{tree}_cpu_s_per_s"] = _per_second(rs, "cpu_s")
    if "baseline" in runs:
        fig["ratio_wall"] = fig["baseline_wall_s_per_s"] / fig["new_wall_s_per_s"]
        fig["ratio_cpu"] = fig["baseline_cpu_s_per_s"] / fig["new_cpu_s_per_s"]
    fig["runs"] = runs
    return fig


def run_bench(
    duration: float = 20.0,
    fmu_path: Path | str = DEFAULT_FMU,
    out: Optional[Path] = None,
    baseline: Optional[Path] = None,
    pairs: int = PAIRS,
    traversal_seconds: float = TRAVERSAL_SECONDS,
) -> dict:
    """Times walk, floor and traversal for this tree and the baseline (module docstring);
    writes the full figures (every run) to ``out`` and returns a flat summary.

    ``fmu_path`` must be this tree's default FMU (each tree's probes use their own).
    """
    if Path(fmu_path).resolve() != Path(DEFAULT_FMU).resolve():
        raise ValueError("the bench times each tree with its own default FMU (make fmu)")
    base_root = Path(baseline) if baseline is not None else BASELINE_DIR
    trees = [Tree("new", REPO_ROOT)]
    if (base_root / "cosim").is_dir() and (base_root / "target" / "fmu" / "QuadrupedCpg.fmu").is_file():
        trees = [Tree("baseline", base_root), Tree("new", REPO_ROOT)]  # old first in every pair
    runs: dict[str, dict[str, list[dict]]] = {k: {t.name: [] for t in trees} for k in ("walk", "floor", "traversal")}
    other_walk, other_floor = f"walk_{OTHER_SOLVER}", f"floor_{OTHER_SOLVER}"
    runs[other_walk], runs[other_floor] = {"new": []}, {"new": []}
    runs["walk_earlier_defaults"] = {"new": []}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(pairs):
            for tree in trees:
                commands = str(Path(tmp) / f"{tree.name}-{i}.npy")
                runs["walk"][tree.name].append(tree.probe("walk", str(duration), commands))
                runs["floor"][tree.name].append(tree.probe("floor", commands))
            commands = str(Path(tmp) / f"{OTHER_SOLVER}-{i}.npy")
            runs[other_walk]["new"].append(trees[-1].probe("walk", str(duration), commands, OTHER_SOLVER))
            runs[other_floor]["new"].append(trees[-1].probe("floor", commands, OTHER_SOLVER))
            commands = str(Path(tmp) / f"earlier-{i}.npy")
            runs["walk_earlier_defaults"]["new"].append(trees[-1].probe("walk", str(duration), commands, "earlier"))
            for tree in trees:
                runs["traversal"][tree.name].append(tree.probe("traverse", str(traversal_seconds)))
    if len(trees) == 2:  # the other solver's figures against the baseline's walk and floor
        runs[other_walk]["baseline"] = runs["walk"]["baseline"]
        runs[other_floor]["baseline"] = runs["floor"]["baseline"]
        runs["walk_earlier_defaults"]["baseline"] = runs["walk"]["baseline"]
    figures = {kind: _figure(r) for kind, r in runs.items()}
    walk_new = runs["walk"]["new"]
    fmu_share = statistics.median(r["fmu_s"] / r["wall_s"] for r in walk_new)
    fmu_us = statistics.median(1e6 * r["fmu_s"] / (r["simulated_s"] / 1e-3) for r in walk_new)
    summary: dict = {
        "baseline": f"{BASELINE_COMMIT} ({base_root})" if len(trees) == 2 else "none (no baseline checkout)",
        "pairs": pairs,
        "walk_duration_s": duration,
        "traversal_first_s": traversal_seconds,
        "foot_contact_solver": RobotParams().foot_contact_solver,
        "other_foot_contact_solver": OTHER_SOLVER,
    }
    for kind in ("walk", "floor", "traversal", other_walk, other_floor, "walk_earlier_defaults"):
        f = figures[kind]
        summary[f"{kind}_s_per_s"] = f["new_wall_s_per_s"]
        summary[f"{kind}_cpu_s_per_s"] = f["new_cpu_s_per_s"]
        if len(trees) == 2:
            summary[f"{kind}_baseline_s_per_s"] = f["baseline_wall_s_per_s"]
            summary[f"{kind}_baseline_cpu_s_per_s"] = f["baseline_cpu_s_per_s"]
            summary[f"{kind}_ratio"] = f["ratio_wall"]
            summary[f"{kind}_ratio_cpu"] = f["ratio_cpu"]
        if kind in GOALS:
            ratio, absolute = GOALS[kind]
            summary[f"{kind}_goal"] = f">= {ratio:g}x, <= {absolute:g} s/s"
    summary["walk_earlier_defaults_over_walk"] = (figures["walk_earlier_defaults"]["new_wall_s_per_s"]
                                                  / figures["walk"]["new_wall_s_per_s"])
    summary["fmu_and_fmpy_share"] = fmu_share
    summary["fmu_and_fmpy_us_per_step"] = fmu_us
    summary["walk_distance_m"] = statistics.median(r["distance_m"] for r in walk_new)
    summary[f"{other_walk}_distance_m"] = statistics.median(r["distance_m"] for r in runs[other_walk]["new"])
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(json.dumps({"summary": summary, "figures": figures}, indent=2, default=float))
    return summary
