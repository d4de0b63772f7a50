"""Figures of merit of a run, from its record (SI units)."""

from __future__ import annotations

import math
from typing import Mapping, Optional

import numpy as np

from .contract import STANDING_LEG_LENGTH
from .records import Record


def expected_speed(mu: float, omega_stance: float, leg_length: float = STANDING_LEG_LENGTH) -> float:
    """m/s, the walking speed the paper's amplitude adjustment preserves.

    In stance a foot sweeps from +A to −A about the vertical (A = √μ), so the
    body advances 2·L·sin(A) per stance phase of duration T_stance = π/ω_stance;
    L defaults to the leg length of the initial posture (0.632 m).
    """
    return 2.0 * leg_length * math.sin(math.sqrt(mu)) / (math.pi / omega_stance)


def fit_speed(t: np.ndarray, x: np.ndarray) -> float:
    """m/s, least-squares slope of x(t)."""
    if len(t) < 2:
        return float("nan")
    return float(np.polyfit(t, x, 1)[0])


def walk_summary(record: Record, settle: float = 2.0) -> dict:
    """Distance, speeds, drift and attitude extremes of a walk.

    ``settle`` (s) is left out of the speed fit (the start-up of the gait).
    """
    t = record.time
    x, y, z = record["cog.x"], record["cog.y"], record["cog.z"]
    steady = t >= min(settle, t[-1] * 0.5)
    return {
        "duration_s": float(t[-1] - t[0]),
        "distance_m": float(x[-1] - x[0]),
        "mean_speed_m_s": float((x[-1] - x[0]) / max(t[-1] - t[0], 1e-12)),
        "steady_speed_m_s": fit_speed(t[steady], x[steady]),
        "lateral_drift_m": float(y[-1] - y[0]),
        "heading_change_rad": float(record["yaw"][-1] - record["yaw"][0]),
        "max_abs_pitch_rad": float(np.max(np.abs(record["pitch"]))),
        "max_abs_roll_rad": float(np.max(np.abs(record["roll"]))),
        "cog_height_min_m": float(np.min(z)),
        "cog_height_max_m": float(np.max(z)),
    }


def format_summary(summary: Mapping[str, float], extra: Optional[Mapping[str, object]] = None) -> str:
    """A one-screen text table."""
    rows = list(summary.items()) + list((extra or {}).items())
    width = max(len(k) for k, _ in rows)
    lines = []
    for k, v in rows:
        if isinstance(v, float):
            lines.append(f"  {k:<{width}}  {v:10.4f}")
        else:
            lines.append(f"  {k:<{width}}  {v!s:>10}")
    return "\n".join(lines)
