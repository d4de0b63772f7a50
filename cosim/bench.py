"""Timing of the closed loop against its physical floor (``python -m cosim bench``).

1. The walk in closed loop with the FMU (fmpy), timed as a whole and in the
   FMU and fmpy calls alone.
2. The same model replaying the recorded joint commands with no FMU: what the
   Exudyn dynamics cost by themselves.

The coupling overhead is (closed loop − replay) / replay.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Optional

import numpy as np

from .fmu import DEFAULT_FMU
from .master import CosimConfig, run_cosim
from .model import QuadrupedModel, RobotParams


def run_bench(duration: float = 20.0, fmu_path: Path | str = DEFAULT_FMU, out: Optional[Path] = None) -> dict:
    commands: list[np.ndarray] = []

    def capture(t, cmd, rate, tau):
        commands.append(np.concatenate([cmd, rate]))

    config = CosimConfig(duration=duration, fmu_path=Path(fmu_path), progress=False)
    closed = run_cosim(config, on_step=capture)
    table = np.asarray(commands)

    model = QuadrupedModel(RobotParams())
    k = {"i": 0}

    def replay(model, t):
        i = k["i"]
        if i >= len(table):
            return False
        model.measure()  # the master reads the state every step too
        model.set_position_targets(table[i, :8], table[i, 8:])
        k["i"] = i + 1
        return True

    t0 = time.perf_counter()
    model.run(len(table) * config.step + 0.5 * config.step, replay, h_comm=config.step)
    floor = time.perf_counter() - t0
    simulated = len(table) * config.step
    result = {
        "simulated_s": simulated,
        "closed_loop_s_per_s": closed.wall_time / simulated,
        "fmu_and_fmpy_share": closed.fmu_time / closed.wall_time,
        "fmu_and_fmpy_us_per_step": 1e6 * closed.fmu_time / len(table),
        "replay_floor_s_per_s": floor / simulated,
        "coupling_overhead": (closed.wall_time - floor) / floor,
        "replay_distance_m": float(model.measure().cog[0]),
        "closed_loop_distance_m": float(closed.record["cog.x"][-1]),
    }
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(json.dumps(result, indent=2))
    return result
