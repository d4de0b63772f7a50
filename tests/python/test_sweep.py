"""``cosim sweep``: the spec's checks, the designs, the store, and studies on a LocalCluster of 2 workers
(short walks as cases): the results table, the map, a rerun that skips the finished cases, a case that
raises, one past its time limit, one whose worker dies, and one the planner refuses."""

from __future__ import annotations

import csv
import json
import logging
import os
import warnings

import dask
import pytest

from cosim.cli import main
from cosim.experiments.planner import PlannerSettings
from cosim.fmi.description import DEFAULT_FMU
from cosim.sweep.case import Case, ResultRow
from cosim.sweep.spec import SpecError, load_spec_file, merge, normalise, parse_factor_flag, parse_spec
from cosim.sweep.store import ResultStore
from cosim.sweep.study import load_summary, run_study, sweep_sections

pytestmark = pytest.mark.skipif(not DEFAULT_FMU.is_file(), reason="build the FMU first (make fmu)")

WALK = {"scenario": "walk", "duration_s": 2.0}


# --------------------------------------------------------------------------- the spec
@pytest.mark.parametrize("raw, words", [
    ({"factors": {"hole_hight_m": 0.5}}, ["unknown factor 'hole_hight_m'", "hole_height_m"]),
    ({"factors": {"hole_height_m": 7.0}}, ["hole_height_m = 7.0", "(0.0, 5.0]"]),
    ({"factors": {"hole_height_m": {"min": 0.3, "max": 0.6}}}, ["hole_height_m", "needs steps"]),
    ({"factors": {"hole_width_m": {"min": 1.0, "max": 0.8, "steps": 2}}}, ["hole_width_m", "below max"]),
    ({"factors": {"mode": ["position", "force"]}}, ["mode = 'force'", "position, torque"]),
    ({"factors": {"gait": "gallop"}}, ["gait = 'gallop'", "trot"]),
    ({"factors": {"heading_hold": "yes"}}, ["heading_hold", "true or false"]),
    ({"factors": {"controller": "reflexes"}}, ["controller", "walking, paper"]),
    ({"factors": {"param.mu": [0.01, 2.0]}}, ["param.mu", "[0.0, 1.0]"]),
    ({"factors": {"param.muu": 0.01}}, ["unknown FMU variable 'muu'"]),
    ({"factors": {"robot.kq": 1.0}}, ["RobotParams has no field 'kq'", "kp"]),
    ({"factors": {"robot.foot_contact_solver": "native"}}, ["robot.foot_contact_solver", "exudyn, linearized"]),
    ({"factors": {"planner.top_marg": 0.1}}, ["PlannerSettings has no field 'top_marg'", "top_margin"]),
    ({"factors": {"planner.level_stand_up": 1}}, ["planner.level_stand_up", "true or false"]),
    ({"factors": {"planner.extension_time": -2.0}}, ["planner.extension_time", "(0, 60]"]),
    ({"factors": {"planner.extension_time": "never"}}, ["planner.extension_time", 'a finite number or "none"']),
    ({"factors": {"planner.top_margin": "none"}}, ["planner.top_margin", "a finite number, got 'none'"]),
    ({"factors": {"scenario": "walk", "planner.top_margin": 0.1}}, ["sets the traversal's planner", "walk"]),
    ({"factors": {"amplitude_rad": 0.1, "param.mu": 0.01}}, ["amplitude_rad and param.mu"]),
    ({"factors": {"friction": [0.5, 0.5]}}, ["repeated levels"]),
    ({"factors": {"scenario": "walk", "hole_height_m": 0.5}}, ["hole_height_m applies to the traverse scenario"]),
    ({"factors": {"duration_s": 5.0}}, ["duration_s applies to the walk scenario only", "is traverse"]),
    ({"study": {"design": "random"}}, ["study.design = 'random'", "grid, lhs"]),
    ({"study": {"design": "lhs"}}, ["study.samples is required"]),
    ({"study": {"samples": 0}}, ["study.samples = 0", "[1, 100000]"]),
    ({"study": {"time_limit_s": -1}}, ["study.time_limit_s = -1"]),
    ({"study": {"map": ["friction"]}}, ["study.map"]),
    ({"study": {"map": ["friction", "moed"]}, "factors": {"friction": 0.5}}, ["study.map axis 'moed'"]),
    ({"study": {"colour": 1}}, ["unknown [study] key(s) colour"]),
    ({"factorz": {}}, ["unknown spec section(s) factorz"]),
])
def test_spec_errors_name_the_bad_key_and_its_range(raw, words):
    with pytest.raises(SpecError) as e:
        parse_spec(raw)
    for w in words:
        assert w in str(e.value)


def test_flags_and_designs():
    assert parse_factor_flag("mode=position,torque") == ("mode", ["position", "torque"])
    assert parse_factor_flag("friction=0.5:1.0:3") == ("friction", {"min": 0.5, "max": 1.0, "steps": 3})
    assert parse_factor_flag("heading_hold=true") == ("heading_hold", True)
    with pytest.raises(SpecError, match="NAME=VALUES"):
        parse_factor_flag("friction")
    grid = parse_spec(merge({"factors": {"scenario": "traverse"}},
                            [("hole_height_m", {"min": 0.4, "max": 0.6, "steps": 3}), ("mode", ["position", "torque"])],
                            {}))
    cases = grid.cases()
    assert len(cases) == 6 and len({c.key for c in cases}) == 6
    assert sorted({c["hole_height_m"] for c in cases}) == [0.4, 0.5, 0.6]
    assert grid.axes() == ("hole_height_m", "mode")
    # in a study of both scenarios a walk ignores the obstacle: two hole heights give one walk case
    both = parse_spec({"factors": {"scenario": ["walk", "traverse"], "duration_s": 2.0, "hole_height_m": [0.4, 0.5]}})
    assert sorted(c.scenario for c in both.cases()) == ["traverse", "traverse", "walk"]
    lhs = {"study": {"design": "lhs", "samples": 10, "seed": 3},
           "factors": {"scenario": "traverse", "hole_width_m": {"min": 0.8, "max": 1.2},
                       "mode": ["position", "torque"]}}
    a, b = parse_spec(lhs).cases(), parse_spec(lhs).cases()
    assert [c.key for c in a] == [c.key for c in b]  # seeded
    widths = sorted(c["hole_width_m"] for c in a)
    assert [int((w - 0.8) / 0.4 * 10) for w in widths] == list(range(10))  # one draw in each stratum
    assert sum(c["mode"] == "torque" for c in a) == 5
    other = parse_spec({**lhs, "study": {**lhs["study"], "seed": 4}}).cases()
    assert [c.key for c in other] != [c.key for c in a]


def test_the_example_studies_parse():
    root = DEFAULT_FMU.parents[2]
    envelope = parse_spec(load_spec_file(root / "studies" / "envelope.toml"))
    cases = envelope.cases()
    assert len(cases) == 100 and {c.scenario for c in cases} == {"traverse"}
    assert min(c["hole_height_m"] for c in cases) >= 0.342 and max(c["trunk_mass_kg"] for c in cases) <= 43.2
    assert len(parse_spec(load_spec_file(root / "studies" / "walks.toml")).cases()) == 12
    walking = parse_spec(load_spec_file(root / "studies" / "walking-envelope.toml")).cases()
    assert len(walking) == 32 and {c["gait"] for c in walking} == {"walk", "trot"}
    assert min(c["period_s"] for c in walking) >= 0.6 and max(c["amplitude_rad"] for c in walking) <= 0.2
    papers_wall = parse_spec(load_spec_file(root / "studies" / "papers-wall-amplitude.toml")).cases()
    assert len(papers_wall) == 24 and {c.get("planner.max_stance_rise") for c in papers_wall} == {0.0126, "none"}
    loaded, baseline = (parse_spec(load_spec_file(root / "studies" / f"{name}.toml")).cases()
                        for name in ("loaded-walk", "loaded-walk-baseline"))
    # the same 32 walks, with and without the three options
    same = ("amplitude_rad", "period_s", "mode", "trunk_mass_kg", "friction")
    assert [[c[k] for k in same] for c in loaded] == [[c[k] for k in same] for c in baseline]
    assert {c["param.searchWholeStance"] for c in loaded} == {True} and {c["duty_factor"] for c in baseline} == {0.75}


def test_planner_factors_reach_the_plan():
    from cosim.sweep.task import planner_of

    spec = parse_spec({"factors": {"scenario": "traverse", "planner": {"level_stand_up": [True, False]},
                                   "planner.extension_time": 4}})
    cases = spec.cases()
    assert sorted(planner_of(c).level_stand_up for c in cases) == [False, True]
    assert {planner_of(c).extension_time for c in cases} == {4.0}
    assert len({c.key for c in cases}) == 2 and planner_of(normalise({"scenario": "traverse"})) == PlannerSettings()
    # an Optional field's "none" (any case) is None in the plan, and a level of its own
    spec = parse_spec({"factors": {"scenario": "traverse", "planner.max_stance_rise": [0.0126, "None"]}})
    rises = sorted((planner_of(c).max_stance_rise for c in spec.cases()), key=str)
    assert rises == [0.0126, None] and len({c.key for c in spec.cases()}) == 2


def test_case_key_is_of_the_normalised_inputs():
    implicit = normalise({"scenario": "walk", "duration_s": 2.0})
    explicit = normalise({"scenario": "walk", "duration_s": 2.0, "friction": 0.8, "mode": "position",
                          "amplitude_rad": 0.15, "period_s": 1.0})
    assert implicit.key == explicit.key
    assert normalise({"scenario": "walk", "duration_s": 2.0, "friction": 0.7}).key != implicit.key
    assert normalise({"scenario": "traverse"})["amplitude_rad"] == pytest.approx(0.1)  # the traversal's mu


def test_store_skips_a_torn_line_and_keeps_the_last_row_of_a_key(tmp_path):
    store = ResultStore(tmp_path)
    store.append(ResultRow("a", {"x": 1}, "error", reason="first"))
    store.append(ResultRow("b", {"x": 2}, "success", success=True))
    store.append(ResultRow("a", {"x": 1}, "success", success=True))
    with open(store.jsonl, "a") as f:
        f.write('{"key": "c", "inputs": {"x"')  # a crash in mid-write
    rows = store.load()
    assert set(rows) == {"a", "b"} and rows["a"].status == "success"
    store.export_csv(rows.values())
    table = list(csv.DictReader(open(store.csv)))
    assert [r["key"] for r in table] == ["a", "b"] and table[0]["x"] == "1"


def test_cli_sweep_refuses_a_bad_spec_and_lists_a_dry_run(capsys, tmp_path):
    with pytest.raises(SystemExit) as e:
        main(["sweep", "--help"])
    assert e.value.code == 0 and "spec file (TOML" in capsys.readouterr().out
    assert main(["sweep", "--factor", "hole_hight_m=0.5", "--dry-run", "--out", str(tmp_path)]) == 2
    assert "unknown factor 'hole_hight_m'" in capsys.readouterr().err
    spec = tmp_path / "s.toml"
    spec.write_text('[study]\ndesign = "grid"\n[factors]\nscenario = "walk"\nduration_s = 2.0\n'
                    'mode = ["position", "torque"]\n')
    assert main(["sweep", str(spec), "--factor", "friction=0.6,0.8", "--dry-run", "--out", str(tmp_path)]) == 0
    assert "4 cases (grid)" in capsys.readouterr().out
    bad = tmp_path / "bad.toml"
    bad.write_text("[factors\n")
    assert main(["sweep", str(bad), "--dry-run"]) == 2
    assert "bad.toml" in capsys.readouterr().err


# --------------------------------------------------------------------------- studies on a LocalCluster
@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Port .* is already in use")  # another cluster's routes
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_study_of_four_cases_table_map_rerun_and_a_case_that_raises(client, tmp_path):
    spec = parse_spec({"study": {"time_limit_s": 120, "map": ["mode", "friction"]},
                       "factors": {**WALK, "mode": ["position", "torque"]}})
    cases = spec.cases()
    refused = normalise({"scenario": "traverse", "hole_height_m": 0.3})  # below the lowest crouch
    raises = Case.of({**cases[0].as_dict(), "param.mu": 5.0})  # out of the FMU's range: the worker raises
    cases += [refused, raises]
    out = tmp_path / "sweep"
    o = run_study(spec, out, DEFAULT_FMU, cases=cases, client=client, progress=False)
    rows = {r.key: r for r in o.rows}
    assert o.ran == 4 and len(rows) == 4
    for c in cases[:2]:
        r = rows[c.key]
        assert r.status == "success" and r.success and r.completed and not r.fell, r.reason
        assert r.simulated_s == pytest.approx(2.0, abs=0.01) and r.computing_s > 0
        assert 0.5 < r.final_hip_height_m < 0.7 and r.steady_speed_m_s is not None
        assert r.stance_loaded_share is not None and r.attempts == 1
    assert rows[refused.key].status == "refused" and "cannot pass" in rows[refused.key].reason
    assert rows[refused.key].computing_s < 30
    r = rows[raises.key]
    assert r.status == "error" and "mu = 5.0 is out of its valid range" in r.reason and r.attempts == 2
    assert "mu = 5.0" in r.first_error
    # the table: one row per case, inputs and outcome
    table = list(csv.DictReader(open(out / "results.csv")))
    assert len(table) == 4
    assert {"key", "mode", "friction", "status", "final_hip_height_m", "computing_s"} <= set(table[0])
    assert sorted(t["status"] for t in table) == ["error", "refused", "success", "success"]
    assert len((out / "results.jsonl").read_text().splitlines()) == 4
    assert len((out / "attempts.jsonl").read_text().splitlines()) == 1  # the raising case's first attempt
    png = (out / "success_map.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    assert not (out / "clearance.png").exists()  # no simulated traversal
    s = load_summary(out)
    assert s["counts"]["success"] == 2 and s["counts"]["error"] == 1 and s["counts"]["refused"] == 1
    assert s["cases_per_hour_per_core"] > 0
    assert json.loads((out / "study.json").read_text())["fmu_sha256"]
    section = "\n".join(sweep_sections(tmp_path))  # the report's section
    assert "Study `sweep`" in section and "](sweep/success_map.png)" in section and "| error | 1 |" in section
    # a rerun skips every finished case (no cluster needed); --retry-failed reruns the error only
    again = run_study(spec, out, DEFAULT_FMU, cases=cases, progress=False)
    assert again.ran == 0 and again.skipped == 4
    assert len((out / "results.jsonl").read_text().splitlines()) == 4
    retried = run_study(spec, out, DEFAULT_FMU, cases=cases, client=client, progress=False, retry_failed=True)
    assert retried.ran == 1 and retried.skipped == 3


def test_a_case_past_its_time_limit_and_a_dead_worker_are_recorded_and_retried_once(client, tmp_path):
    spec = parse_spec({"study": {"time_limit_s": 1.0}, "factors": {"scenario": "walk", "duration_s": 20.0}})
    slow = spec.cases()[0]  # 20 s of walking take 6 s of computing or more (0.32 s/s at best here), not 1 s
    dies = Case.of(slow.as_dict(), fault="exit")
    o = run_study(spec, tmp_path, DEFAULT_FMU, cases=[slow, dies], client=client, progress=False)
    rows = {r.key: r for r in o.rows}
    t = rows[slow.key]
    assert t.status == "timeout" and "time limit of 1 s" in t.reason and t.attempts == 2
    d = rows[dies.key]
    assert d.status == "worker-died" and "died" in d.reason and d.attempts == 2
    # the cluster goes on: both workers are back
    client.wait_for_workers(2, timeout=60)


# --------------------------------------------------------------------------- a cluster started by hand
def test_the_readmes_cluster_recipe_runs_from_another_folder(tmp_path):
    """As the README shows it: a scheduler and two workers started by hand in a folder where ``import cosim``
    fails, the package shipped by the client. Every case needs what the shipped package carries (the
    native foot contact of the default solver among it). Not shipped, the workers cannot run a case, and the
    study says so once before any runs. One worker process is killed in the middle of the shipped study: every
    case still ends with exactly one row, and the study ends."""
    import signal
    import socket
    import subprocess
    import sys
    import time
    from pathlib import Path

    import psutil
    from distributed import Client

    from cosim.fmi.description import REPO_ROOT

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    bin_dir = Path(sys.executable).parent
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    probe = subprocess.run([sys.executable, "-c", "import cosim"], cwd=elsewhere, env=env, capture_output=True)
    assert probe.returncode != 0, "the workers' folder must not see the repository's package"
    quiet = {"cwd": elsewhere, "env": env, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [subprocess.Popen([str(bin_dir / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], **quiet)]
    try:
        time.sleep(2.0)
        # as the README starts them: a nanny (which unpacks the shipped package) with two worker processes
        nanny = subprocess.Popen([str(bin_dir / "dask"), "worker", address, "--nworkers", "2", "--nthreads", "1",
                                  "--no-dashboard"], **quiet)
        procs.append(nanny)
        with Client(address, timeout=60) as c:
            c.wait_for_workers(2, timeout=120)
        # not shipped, the workers cannot import cosim: the study says so once, before any case, and records none
        unshipped = tmp_path / "unshipped"
        refused = subprocess.run([sys.executable, "-m", "cosim", "sweep", "--scheduler", address, "--no-ship",
                                  "--factor", "scenario=walk", "--factor", "duration_s=2", "--factor",
                                  "friction=0.5:1.0:6", "--out", str(unshipped), "--no-progress"], cwd=REPO_ROOT,
                                 capture_output=True, text=True, timeout=300)
        assert refused.returncode == 2, refused.stdout + refused.stderr
        assert refused.stderr.count("cannot run a case") == 1, refused.stderr
        assert "2 of 2 workers" in refused.stderr and "cosim" in refused.stderr, refused.stderr
        assert not (unshipped / "results.jsonl").is_file() or not (unshipped / "results.jsonl").read_text().strip()
        out = tmp_path / "sweep"
        study = subprocess.Popen([sys.executable, "-m", "cosim", "sweep", "--scheduler", address, "--factor",
                                  "scenario=walk", "--factor", "duration_s=2", "--factor", "friction=0.5:1.0:6",
                                  "--out", str(out), "--no-progress"], cwd=REPO_ROOT, stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, text=True)
        results = out / "results.jsonl"
        deadline = time.monotonic() + 300
        while not (results.is_file() and results.read_text().strip()) and time.monotonic() < deadline:
            assert study.poll() is None, study.communicate()[0]
            time.sleep(0.2)
        assert results.is_file(), "no case finished"
        # mid-study (the first row is in, five are not): one worker process killed, which its nanny restarts
        worker_processes = [p for p in psutil.Process(nanny.pid).children(recursive=True)
                            if "spawn_main" in " ".join(p.cmdline())]
        assert len(worker_processes) >= 2, [p.cmdline() for p in worker_processes]
        worker_processes[0].send_signal(signal.SIGKILL)
        finished_before = len(results.read_text().splitlines())
        assert finished_before < 6, "the study ended before the kill"
        output, _ = study.communicate(timeout=600)
        assert study.returncode == 0, output
        rows = [json.loads(line) for line in results.read_text().splitlines()]
        keys = [r["key"] for r in rows]
        assert len(rows) == 6 and len(set(keys)) == 6, keys  # none lost, none duplicated
        assert all(r["status"] == "success" for r in rows), [(r["status"], r.get("first_error")) for r in rows]
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.terminate()
        for p in procs:
            p.wait(timeout=30)
