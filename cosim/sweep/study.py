"""A study from its spec to its results: the loop over the runner's rows, the
store, the progress bar, the summary and the figures.

:func:`run_study` is what ``python -m cosim sweep`` calls: it skips the cases
already in the output folder's ``results.jsonl`` (by key), runs the others on
Dask (:class:`~cosim.sweep.runner.DaskRunner`), appends each row as it
arrives, then writes ``results.csv``, ``success_map.png``,
``clearance.png`` (traversals) and ``summary.md``.
:func:`summarise` gives the figures of a finished study; :func:`sweep_sections`
their sections of ``python -m cosim report`` (which passes them to
:func:`cosim.experiments.report.write_report`: the experiments do not import the sweeps).
"""

from __future__ import annotations

import contextlib
import json
import subprocess
import time
from collections import Counter
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable, Optional

from ..coupling.failure import SOLVER_FAILED, cause_in
from .case import STATUSES, UNFINISHED_STATUSES, Case, ResultRow
from .spec import StudySpec, default_time_limit
from .store import ResultStore, write_atomic
from .task import FmuRef

#: s between two rewrites of results.csv while a study runs
CSV_EVERY_S = 30.0


@dataclass
class StudyOutcome:
    """What a run of a study did, and where it wrote."""

    out_dir: Path
    cases: list[Case]
    rows: list[ResultRow]  #: the finished rows of the spec's cases, in the spec's order
    skipped: int  #: cases already finished before this run
    ran: int  #: cases run now
    wall_s: float  #: s, this run's wall-clock time on the cluster
    workers: int  #: worker threads of the cluster
    files: dict = field(default_factory=dict)
    summary: dict = field(default_factory=dict)


def _git_commit() -> str:
    try:
        root = Path(__file__).resolve().parents[2]
        return subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10).stdout.strip()
    except Exception:
        return ""


def run_study(spec: StudySpec, out_dir: Path | str, fmu_path, *, scheduler: Optional[str] = None,
              n_workers: Optional[int] = None, ship: Optional[bool] = None, retry_failed: bool = False,
              progress: bool = True, keep_case_files: bool = False,
              echo: Callable[[str], None] = print, cases: Optional[list[Case]] = None,
              client=None) -> StudyOutcome:
    """Runs the study and writes its results. ``cases``: instead of the spec's (tests of the runner);
    ``client``: a Dask client to use instead of opening one (``scheduler``, ``n_workers`` and ``ship`` then
    unused)."""
    from .runner import DaskRunner, check_workers, open_client

    store = ResultStore(out_dir)
    cases = cases if cases is not None else spec.cases(fmu_path)
    fmu = FmuRef.of(fmu_path)
    meta = store.read_meta()
    if meta.get("fmu_sha256") and meta["fmu_sha256"] != fmu.sha256:
        echo(f"warning: {store.dir} holds results of another FMU (sha256 {meta['fmu_sha256'][:16]}, now "
             f"{fmu.sha256[:16]}); finished cases are kept, remove the folder to start afresh")
    store.write_meta({**meta, "spec": spec.to_json(), "fmu": str(fmu_path), "fmu_sha256": fmu.sha256,
                      "commit": _git_commit(), "cases": len(cases),
                      "updated_utc": datetime.now(timezone.utc).isoformat(timespec="seconds")})
    done = store.load()
    todo = [c for c in cases if c.key not in done or (retry_failed and done[c.key].status in UNFINISHED_STATUSES)]
    skipped = len(cases) - len(todo)
    echo(f"study {store.dir}: {len(cases)} cases, {skipped} already finished, {len(todo)} to run")
    time_limit = (lambda c: spec.time_limit_s) if spec.time_limit_s else default_time_limit
    t0, workers = time.perf_counter(), 0
    if todo:
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(cases), initial=skipped, unit="case", desc="study", dynamic_ncols=True)
        say = bar.write if bar is not None else echo
        keep = (store.dir / "cases") if keep_case_files else None
        counts: Counter = Counter()
        last_csv = time.perf_counter()
        opened = contextlib.nullcontext(client) if client is not None else open_client(scheduler, n_workers,
                                                                                         fmu=fmu, ship=ship)
        with opened as client:
            check_workers(client, fmu)  # a worker that cannot run a case says so once, before any runs
            workers = sum(client.nthreads().values())
            say(f"Dask: {len(client.nthreads())} workers, {workers} threads ({scheduler or 'LocalCluster'})")
            t0 = time.perf_counter()
            for ev in DaskRunner(client, fmu, time_limit, keep_dir=keep).run(todo):
                row = ev.row
                if not ev.final:
                    store.append_attempt(row)
                    say(f"case {row.key}: {row.status} ({row.reason[:160]}): retrying once")
                    continue
                store.append(row)
                done[row.key] = row
                counts[row.status] += 1
                if row.status in UNFINISHED_STATUSES:
                    say(f"case {row.key}: {row.status} after {row.attempts} attempts: {row.reason[:200]}")
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix({k: v for k, v in counts.items()}, refresh=False)
                if time.perf_counter() - last_csv > CSV_EVERY_S:
                    store.export_csv(done[c.key] for c in cases if c.key in done)
                    last_csv = time.perf_counter()
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    rows = [done[c.key] for c in cases if c.key in done]
    outcome = StudyOutcome(store.dir, cases, rows, skipped, len(todo), wall, workers)
    outcome.files = write_outputs(store, rows, spec)
    outcome.summary = summarise(rows, spec, ran=len(todo), wall_s=wall if todo else None, workers=workers,
                                ran_simulated=sum(done[c.key].status in ("success", "failure") for c in todo
                                                  if c.key in done))
    write_atomic(store.dir / "summary.json", json.dumps(outcome.summary, indent=2) + "\n")
    write_atomic(store.dir / "summary.md", "\n".join(markdown_section(store.dir, outcome.summary, level=1)) + "\n")
    outcome.files["summary"] = store.dir / "summary.md"
    return outcome


def write_outputs(store: ResultStore, rows: list[ResultRow], spec: StudySpec) -> dict:
    from .figures import clearance_margins, predicted_clearance, success_map

    x, y = spec.axes()
    ok = sum(r.success for r in rows)
    files = {"jsonl": store.jsonl, "csv": store.export_csv(rows)}
    files["map"] = success_map(rows, x, y, store.dir / "success_map.png",
                               title=f"{store.dir.name}: {ok}/{len(rows)} cases succeeded")
    c = clearance_margins(rows, x, store.dir / "clearance.png")
    if c is not None:
        files["clearance"] = c
    p = predicted_clearance(rows, store.dir / "predicted_clearance.png")
    if p is not None:
        files["predicted_clearance"] = p
    return files


def summarise(rows: list[ResultRow], spec: Optional[StudySpec] = None, ran: Optional[int] = None,
              wall_s: Optional[float] = None, workers: int = 0, ran_simulated: int = 0) -> dict:
    """Counts, success rates, failures' causes, success by factor level, computing cost (per simulated case;
    ``ran``, ``ran_simulated``, ``wall_s``, ``workers``: this run's cases, its simulated ones, wall clock, threads)."""
    counts = {s: sum(r.status == s for r in rows) for s in STATUSES}
    simulated = [r for r in rows if r.status in ("success", "failure")]
    computing = sum(r.computing_s or 0.0 for r in simulated)
    causes = Counter()
    for r in rows:
        if r.status != "success":  # a failure's causes are joined by "; " (cosim.sweep.task)
            text = r.reason or r.status
            for cause in (text.split("; ") if r.status == "failure" else [text]):
                causes[_cause_class(r.status, cause)] += 1
    by_level: dict = {}
    varied = spec.varied() if spec else []
    for name in varied:
        if not isinstance(spec.factors[name], list):
            continue  # a continuous range: see the map
        levels: dict = {}
        for r in simulated:
            v = r.inputs.get(name)
            levels.setdefault(str(v), [0, 0])
            levels[str(v)][0] += int(r.success)
            levels[str(v)][1] += 1
        if levels:
            by_level[name] = levels
    per_case = computing / len(simulated) if simulated else None
    out = {
        "cases": len(rows),
        "counts": counts,
        "success_rate_of_simulated": (counts["success"] / len(simulated)) if simulated else None,
        "success_rate_of_all": (counts["success"] / len(rows)) if rows else None,
        "causes": dict(causes.most_common(12)),
        "success_by_level": by_level,
        "computing_s_total": computing,
        "computing_s_per_case": per_case,
        "cases_per_hour_per_core": 3600.0 / per_case if per_case else None,
        "axes": list(spec.axes()) if spec else None,
    }
    if wall_s is not None and ran:
        out.update(ran=ran, ran_simulated=ran_simulated, wall_s=wall_s, workers=workers,
                   wall_cases_per_hour_per_core=(ran_simulated / wall_s * 3600.0 / max(workers, 1)
                                                 if ran_simulated else None))
    return out


def _cause_class(status: str, cause: str) -> str:
    """A cause without its numbers, so that alike failures count together."""
    if status in ("error", "worker-died"):
        return f"{status}: {cause.split(':')[0]}"
    if status == "timeout":
        return "timeout"
    if status == "refused":
        text = cause.split(":")[0]
        if "envelope" in cause:
            return f"refused (outside the envelope: {cause.split(' =')[0]})"
        for key in ("predicts no clearance", "wide", "high", "too close", "amplitude", "schedule", "range"):
            if key in cause:
                return f"refused ({key})"
        return f"refused: {text[:60]}"
    solver_cause = cause_in(cause)
    if solver_cause is not None:
        return f"{SOLVER_FAILED}: {solver_cause}"
    for prefix in ("fell", "trunk touched the wall", "touched the wall", "did not come out", "final hip height",
                   "stopped"):
        if cause.startswith(prefix):
            return prefix
    return cause[:60]


def format_summary(s: dict) -> str:
    c = s["counts"]
    lines = [f"  {s['cases']} cases: " + ", ".join(f"{k} {v}" for k, v in c.items() if v or k == "success")]
    if s["success_rate_of_simulated"] is not None:
        lines.append(f"  success rate: {s['success_rate_of_simulated'] * 100:.0f} % of the simulated cases "
                     f"({c['success']}/{c['success'] + c['failure']}), {s['success_rate_of_all'] * 100:.0f} % of all")
    for name, levels in s["success_by_level"].items():
        lines.append(f"  by {name}: " + ", ".join(f"{lv} {k}/{n}" for lv, (k, n) in levels.items()))
    if s["causes"]:
        lines.append("  causes: " + "; ".join(f"{k} ×{v}" for k, v in s["causes"].items()))
    if s["computing_s_per_case"]:
        lines.append(f"  computing: {s['computing_s_per_case']:.1f} s per simulated case on its worker → "
                     f"{s['cases_per_hour_per_core']:.0f} cases per hour per core")
    if s.get("wall_s"):
        rate = s.get("wall_cases_per_hour_per_core")
        lines.append(f"  this run: {s['ran']} cases ({s.get('ran_simulated', 0)} simulated) in {s['wall_s']:.1f} s "
                     f"on {s['workers']} worker threads" + (f" → {rate:.0f} simulated cases per hour per core "
                                                            "(wall clock)" if rate else ""))
    return "\n".join(lines)


def markdown_section(study_dir: Path, s: dict, level: int = 2, rel: str = "") -> list[str]:
    """The study's section of a Markdown report; image paths relative to ``rel`` (a prefix)."""
    h = "#" * level
    c = s["counts"]
    parts = [f"{h} Study `{Path(study_dir).name}` (`cosim sweep`)", "",
             "| status | cases |", "|---|---|"] + [f"| {k} | {v} |" for k, v in c.items()] + [""]
    if s["success_rate_of_simulated"] is not None:
        parts += [f"Success rate: **{s['success_rate_of_simulated'] * 100:.0f} %** of the {c['success'] + c['failure']}"
                  f" simulated cases ({s['success_rate_of_all'] * 100:.0f} % of all {s['cases']}).", ""]
    if s["causes"]:
        parts += ["| cause (not a success) | cases |", "|---|---|"]
        parts += [f"| {k} | {v} |" for k, v in s["causes"].items()] + [""]
    for name, levels in s["success_by_level"].items():
        parts += [f"- by `{name}`: " + ", ".join(f"{lv}: {k}/{n}" for lv, (k, n) in levels.items())]
    if s["success_by_level"]:
        parts.append("")
    if s["computing_s_per_case"]:
        parts += [f"Computing: {s['computing_s_per_case']:.1f} s per simulated case, "
                  f"{s['cases_per_hour_per_core']:.0f} cases per hour per core.", ""]
    parts += [f"![success map]({rel}success_map.png)", ""]
    if (Path(study_dir) / "clearance.png").is_file():
        parts += [f"![clearance margins]({rel}clearance.png)", ""]
    if (Path(study_dir) / "predicted_clearance.png").is_file():
        parts += [f"![predicted against measured clearance]({rel}predicted_clearance.png)", ""]
    parts += [f"Rows: `{rel}results.csv` (one per case).", ""]
    return parts


def load_summary(study_dir: Path | str) -> Optional[dict]:
    """The summary of a study folder (``summary.json``, written at the end of every run), or None."""
    path = Path(study_dir) / "summary.json"
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError:
        return None


def sweep_sections(out_dir: Path | str) -> list[str]:
    """A section of the report (``sweeps`` of :func:`cosim.experiments.report.write_report`) per study
    (``cosim sweep``) whose results are in a ``sweep*`` folder of ``out_dir`` (``results/sweep`` by default):
    counts, success rate, causes, the success map and the clearances."""
    parts: list[str] = []
    for study in sorted(Path(out_dir).glob("sweep*")):
        summary = load_summary(study)
        if summary is not None:
            parts += markdown_section(study, summary, level=2, rel=f"{study.name}/")
    return parts
