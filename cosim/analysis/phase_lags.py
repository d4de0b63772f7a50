"""The legs' phase lags in a run, measured from the CPG's commanded stance, and how long a gait
change takes to reach its new lags (issue 22's gait transitions).

A leg's commanded touch-down is the rise of ``<leg>.stance`` (the FMU's z turning positive). At each
touch-down of a leg, its lag is the time since the last touch-down of ``LEGS[0]`` (LF) over the period of
the LF cycle it falls in (from that touch-down to LF's next): the gait's lags
(``cosim.fmi.contract.GAIT_LAGS``: leg i reaches a phase lag_i·T after LF) once the cycle is steady,
and while the period changes too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from ..coupling.records import Record
from ..fmi.contract import LEGS

#: a touch-down counts as in a gait within this share of the period of its lag
LAG_TOLERANCE = 0.05


@dataclass(frozen=True)
class Touchdown:
    time_s: float  #: the commanded touch-down
    leg: int  #: index in LEGS
    lag: float  #: share of the LF cycle's period since its start (LF's touch-down), in [0, 1)
    cycle_end_s: float  #: the end of that LF cycle (LF's next touch-down)


def _rises(t: np.ndarray, stance: np.ndarray) -> np.ndarray:
    on = stance > 0.5
    return t[1:][on[1:] & ~on[:-1]]


def touchdown_lags(record: Record) -> list[Touchdown]:
    """Every leg's commanded touch-down within a complete LF cycle, in time order, with its lag."""
    t = record.time
    rises = [_rises(t, record[f"{leg}.stance"]) for leg in LEGS]
    ref = rises[0]
    out = []
    for i, times in enumerate(rises):
        for te in times:
            k = int(np.searchsorted(ref, te, side="right")) - 1  # LF's last touch-down at or before te
            if k < 0 or k + 1 >= ref.size:
                continue
            period = ref[k + 1] - ref[k]
            out.append(Touchdown(float(te), i, float(((te - ref[k]) / period) % 1.0), float(ref[k + 1])))
    return sorted(out, key=lambda d: d.time_s)


def lag_error(lag: float, target: float) -> float:
    """The circular distance of two lags (shares of a period), in [0, 0.5]."""
    d = abs(lag - target) % 1.0
    return min(d, 1.0 - d)


def _within(touchdowns: Sequence[Touchdown], start_s: float, end_s: float) -> list[Touchdown]:
    """The touch-downs from ``start_s`` whose LF cycle ends by ``end_s``."""
    return [d for d in touchdowns if start_s <= d.time_s and d.cycle_end_s <= end_s]


def settling_time(touchdowns: Sequence[Touchdown], target: Sequence[float], change_s: float,
                  end_s: float = math.inf, tolerance: float = LAG_TOLERANCE) -> Optional[float]:
    """s from ``change_s`` to the first touch-down from which every touch-down whose LF cycle ends by
    ``end_s`` is within ``tolerance`` of ``target`` (one lag per leg, LEGS' order); None if none is (or
    none follow)."""
    window = _within(touchdowns, change_s, end_s)
    if not window:
        return None
    bad = [k for k, d in enumerate(window) if lag_error(d.lag, target[d.leg]) > tolerance]
    if not bad:
        return window[0].time_s - change_s
    if bad[-1] == len(window) - 1:
        return None
    return window[bad[-1] + 1].time_s - change_s


def largest_lag_error(touchdowns: Sequence[Touchdown], target: Sequence[float], start_s: float,
                      end_s: float = math.inf) -> float:
    """The largest lag error of the touch-downs from ``start_s`` whose LF cycle ends by ``end_s`` (NaN if
    none)."""
    errors = [lag_error(d.lag, target[d.leg]) for d in _within(touchdowns, start_s, end_s)]
    return max(errors) if errors else float("nan")
