"""One timed run for ``python -m cosim bench``, in a process of its own, against
whichever ``cosim`` package is on the path (this tree's, or a baseline commit's
checked out elsewhere): the bench runs this file as a script for both and
compares. Absolute imports only, and only what every compared version has: each
through :func:`_cosim`, which takes this tree's module path (``cosim.plant.model``)
or, in a tree whose package is flat (the baseline's), the old one (``cosim.model``).

    python cosim/bench/probe.py walk DURATION COMMANDS.npy [SOLVER]  # closed loop; saves the commands
    python cosim/bench/probe.py floor COMMANDS.npy [SOLVER]          # the model replaying them, no FMU
    python cosim/bench/probe.py traverse DURATION                    # the first DURATION s of the traversal
                                                                     # (or a few ms more: same_step_division)

SOLVER: a ``RobotParams.foot_contact_solver`` (a tree that has them; default: the tree's default), or
``earlier`` for a walk on the earlier defaults of a tree whose defaults are the walking controller on the
floor that cannot pull: the adhesive linear contact and the paper's CPG.

Prints one JSON object: wall_s and cpu_s (process time) of the run alone,
simulated_s, and what the run gives to compare (distance, FMU time, clearances).
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import sys
import tempfile
import time

import numpy as np


def _cosim(path: str):
    """The module ``cosim.<path>`` (``plant.model``), or ``cosim.<its last name>`` (``cosim.model``)
    in a tree whose package is flat."""
    name = f"cosim.{path}"
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as e:
        if e.name == "cosim" or not (name == e.name or name.startswith(f"{e.name}.")):
            raise  # not the layout: a missing dependency, or no cosim at all
        return importlib.import_module(f"cosim.{path.rsplit('.', 1)[-1]}")


def _robot(solver: str | None):
    """The tree's default robot with the foot contact solver ``solver``; Exudyn's contact object applies
    only the laws that pull, so in a tree whose default floor cannot pull it gets the adhesive one."""
    if solver is None:
        return {}
    robot = _cosim("plant.robot").RobotParams()
    if solver == "exudyn" and getattr(robot, "contact_no_tension", False):
        robot = _cosim("experiments.presets").robot_with_contact("linear")
    return {"robot": dataclasses.replace(robot, foot_contact_solver=solver)}


def walk(duration: float, commands_path: str, solver: str | None = None) -> dict:
    master = _cosim("coupling.master")
    CosimConfig, HeadingHold, run_cosim = master.CosimConfig, master.HeadingHold, master.run_cosim
    commands: list = []
    if solver == "earlier":
        settings = {"robot": _cosim("experiments.presets").robot_with_contact("linear"), "controller": "paper"}
    else:
        settings = _robot(solver)
    config = CosimConfig(duration=duration, heading=HeadingHold(), progress=False, **settings)
    c0 = time.process_time()
    result = run_cosim(config, on_step=lambda t, cmd, rate, tau: commands.append(np.concatenate([cmd, rate])))
    cpu = time.process_time() - c0
    np.save(commands_path, np.asarray(commands))
    rec = result.record
    return {
        "wall_s": result.wall_time,
        "cpu_s": cpu,
        "simulated_s": len(commands) * config.step,
        "fmu_s": result.fmu_time,
        "completed": bool(result.completed),
        "distance_m": float(rec["cog.x"][-1] - rec["cog.x"][0]),
    }


def floor(commands_path: str, solver: str | None = None) -> dict:
    QuadrupedModel = _cosim("plant.model").QuadrupedModel
    table = np.load(commands_path)
    h = 1e-3
    state = {"row": 0}

    def at_point(model, t):
        row = state["row"]
        if row >= len(table):
            return False
        model.measure()  # the master reads the state every step too
        model.set_position_targets(table[row, :8], table[row, 8:])
        state["row"] = row + 1
        return True

    model = QuadrupedModel(_robot(solver).get("robot"))
    t_end = len(table) * h + 0.5 * h
    w0, c0 = time.perf_counter(), time.process_time()
    if hasattr(model, "run"):  # the older model owned the grid loop
        model.run(t_end, at_point, h_comm=h)
    else:
        _cosim("coupling.master").CommunicationGrid(h, at_point).run(model, t_end)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    return {"wall_s": wall, "cpu_s": cpu, "simulated_s": len(table) * h, "distance_m": float(model.measure().cog[0])}


def rounds_up(duration: float, h: float) -> bool:
    """Whether the older model (``round``) divided the solve of a ``duration`` s run into
    one step more than its grid points: then every 1 ms took two solver steps."""
    n = int(round(duration / h))
    return int(round((n * h + 0.5 * h) / h)) > n


def same_step_division(full: float, wanted: float, h: float) -> float:
    """The first duration >= ``wanted`` (s, on the 1 ms grid) whose solve the older model
    divided as it did the full run's: a shortened run costs what the full run cost."""
    n = int(round(wanted / h))
    while rounds_up(n * h, h) != rounds_up(full, h):
        n += 1
    return n * h


class _Stop(Exception):
    pass


def traverse(duration: float) -> dict:
    scenarios = _cosim("experiments.scenarios")

    real_run = scenarios.run_cosim
    captured = {}

    def shortened(config, *args, **kwargs):
        short = same_step_division(config.duration, duration, config.step)
        config = dataclasses.replace(config, duration=min(config.duration, short), end_after_last_event=None)
        c0 = time.process_time()
        captured["result"] = real_run(config, *args, **kwargs)
        captured["cpu"] = time.process_time() - c0
        raise _Stop  # skip the figures and metrics after the run

    scenarios.run_cosim = shortened
    with tempfile.TemporaryDirectory() as out:
        try:
            scenarios.run_traversal(out, progress=False, animate=False)
        except _Stop:
            pass
    result = captured["result"]
    rec = result.record
    return {
        "wall_s": result.wall_time,
        "cpu_s": captured["cpu"],
        "simulated_s": float(rec.time[-1]),
        "fmu_s": result.fmu_time,
        "completed": bool(result.completed),
        "distance_m": float(rec["cog.x"][-1] - rec["cog.x"][0]),
        "min_clearance_m": result.min_clearance,
    }


if __name__ == "__main__":
    kind, args = sys.argv[1], sys.argv[2:]
    if kind == "walk":
        out = walk(float(args[0]), args[1], *args[2:3])
    elif kind == "floor":
        out = floor(args[0], *args[1:2])
    elif kind == "traverse":
        out = traverse(float(args[0]))
    else:
        raise SystemExit(f"unknown probe {kind!r}")
    print(json.dumps(out, default=float))
