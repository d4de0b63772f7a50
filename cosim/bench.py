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

from .description import DEFAULT_FMU
from .master import CommunicationGrid, CosimConfig, run_cosim
from .model import QuadrupedModel
from .robot import N_JOINTS, RobotParams


class CommandReplay:
    """Plays a table of recorded commands (rows: angles then rates, 8 each) into
    the model's servos, one row per communication point."""

    def __init__(self, table: np.ndarray):
        self.table = table
        self.row = 0  #: the next row to play

    def at_point(self, model: QuadrupedModel, t: float) -> bool:
        if self.row >= len(self.table):
            return False
        model.measure()  # the master reads the state every step too
        command = self.table[self.row]
        model.set_position_targets(command[:N_JOINTS], command[N_JOINTS:])
        self.row += 1
        return True


def run_bench(duration: float = 20.0, fmu_path: Path | str = DEFAULT_FMU, out: Optional[Path] = None) -> dict:
    commands: list[np.ndarray] = []

    def capture(t, cmd, rate, tau):
        commands.append(np.concatenate([cmd, rate]))

    config = CosimConfig(duration=duration, fmu_path=Path(fmu_path), progress=False)
    closed = run_cosim(config, on_step=capture)
    table = np.asarray(commands)

    model = QuadrupedModel(RobotParams())
    t0 = time.perf_counter()
    CommunicationGrid(config.step, CommandReplay(table).at_point).run(
        model, len(table) * config.step + 0.5 * config.step
    )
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
