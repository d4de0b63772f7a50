"""cosim.analysis.side_support on constructed records: shares of one-side, both-side and no support, the
COG's distance from the loaded side's line and the roll acceleration toward the free side."""

import numpy as np
import pytest

from cosim.analysis.side_support import LEFT, RIGHT, side_support
from cosim.coupling.records import Record
from cosim.fmi.contract import LEGS, is_left

#: the paper robot's hips: (±0.45, ±0.3) m
HIP_X, HIP_Y = 0.45, 0.3


def record(phase_of, roll_of, t_end=4.0, dt=1e-3, cog_y=0.0):
    """A record in which ``phase_of(t)`` names the loaded side ("left", "right", "both", "none") and
    ``roll_of(t)`` gives the roll; the feet stand under the hips, the COG at (0, cog_y)."""
    t = np.arange(0.0, t_end, dt)
    phases = [phase_of(ti) for ti in t]
    cols = {"time": t, "roll": np.array([roll_of(ti) for ti in t]), "cog.x": np.zeros_like(t),
            "cog.y": np.full_like(t, cog_y)}
    for leg in LEGS:
        side = "left" if is_left(leg) else "right"
        cols[f"{leg}.footForce"] = np.array([120.0 if p in (side, "both") else 0.0 for p in phases])
        cols[f"{leg}.footCentre.x"] = np.full_like(t, HIP_X if leg.endswith("F") else -HIP_X)
        cols[f"{leg}.footCentre.y"] = np.full_like(t, HIP_Y if is_left(leg) else -HIP_Y)
    names = list(cols)
    return Record(columns=names, data=np.column_stack([cols[n] for n in names]))


def test_the_sides_are_the_contracts_legs():
    assert set(LEFT) | set(RIGHT) == set(LEGS) and len(LEFT) == len(RIGHT) == 2
    assert all(is_left(leg) for leg in LEFT) and not any(is_left(leg) for leg in RIGHT)


def test_a_robot_falling_toward_its_free_side_is_measured_with_the_sign_toward_it():
    # 0.5 s on the left feet, 0.5 s on the right, repeating; the roll falls toward the free side at 6 rad/s²
    # (positive roll lowers the right side), restarting at each phase
    def phase(t):
        return "left" if int(t / 0.5) % 2 == 0 else "right"

    def roll(t):
        tau = t % 0.5
        return 0.5 * 6.0 * tau * tau * (1.0 if phase(t) == "left" else -1.0)

    s = side_support(record(phase, roll, cog_y=0.02), weight=120.0)
    assert s.one_side_share == pytest.approx(1.0)
    assert s.one_side_load_over_weight == pytest.approx(2.0)  # two feet of 120 N each
    assert s.both_sides_share == 0.0 and s.airborne_share == 0.0
    assert s.roll_acceleration_toward_free_rad_s2 == pytest.approx(6.0, rel=1e-6)
    # the COG 2 cm left of the centre: 0.28 m from the left feet's line, 0.32 m from the right's
    assert s.cog_offset_min_m == pytest.approx(HIP_Y - 0.02)
    assert s.cog_offset_median_m == pytest.approx(HIP_Y - 0.02, abs=0.04 + 1e-9)


def test_shares_count_double_support_and_flight_after_the_settling_only():
    def phase(t):
        return "none" if t < 2.0 else ("both" if t < 3.0 else ("none" if t < 3.5 else "left"))

    s = side_support(record(phase, lambda t: 0.0), settle=2.0)
    assert s.both_sides_share == pytest.approx(0.5, abs=1e-3)
    assert s.airborne_share == pytest.approx(0.25, abs=1e-3)
    assert s.one_side_share == pytest.approx(0.25, abs=1e-3)
    assert s.cog_offset_median_m == pytest.approx(HIP_Y) and s.roll_acceleration_toward_free_rad_s2 == 0.0


def test_no_single_side_support_gives_nan_figures_not_an_error():
    s = side_support(record(lambda t: "both", lambda t: 0.0))
    assert s.both_sides_share == pytest.approx(1.0)
    assert np.isnan(s.cog_offset_median_m) and np.isnan(s.roll_acceleration_toward_free_rad_s2)
