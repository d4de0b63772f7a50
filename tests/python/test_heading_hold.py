"""The heading and lateral hold (cosim/coupling/master.py HeadingHold): its control law on
synthetic inputs, where the answer is known by construction."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from cosim.coupling.master import HeadingHold  # noqa: E402

DT = 1e-3


def hold_for(hold: HeadingHold, seconds: float, yaw: float, y: float) -> float:
    s = 0.0
    for _ in range(int(round(seconds / DT))):
        s = hold.steer(yaw, y, DT)
    return s


def test_proportional_terms_without_integral():
    hold = HeadingHold(filter_time=0.0)
    # 2 cm left of the line, heading straight: steer right by k_lateral * 0.02, constant in time
    assert hold_for(hold, 1.0, 0.0, 0.02) == pytest.approx(-5.0 * 0.02)
    assert hold_for(hold, 5.0, 0.0, 0.02) == pytest.approx(-5.0 * 0.02)
    assert hold_for(hold, 1.0, 0.01, 0.0) == pytest.approx(-2.0 * 0.01)


def test_integral_grows_on_a_steady_offset_and_does_not_wind_up():
    hold = HeadingHold(filter_time=0.0, k_lateral_integral=2.0)
    # a steady 2 cm offset: the integral adds k_i * e * t
    assert hold_for(hold, 1.0, 0.0, 0.02) == pytest.approx(-0.1 - 2.0 * 0.02 * 1.0, rel=1e-3)
    assert hold_for(hold, 1.0, 0.0, 0.02) == pytest.approx(-0.1 - 2.0 * 0.02 * 2.0, rel=1e-3)
    # held far off for long: saturated at the limit, and the integral stops growing there
    assert hold_for(hold, 60.0, 0.0, 0.02) == pytest.approx(-hold.limit)
    wound = hold._integral
    assert -5.0 * 0.02 + 2.0 * wound >= -hold.limit - 1e-9
    # back on the line: the output leaves the limit at once (no wound-up integral to unwind)
    assert abs(hold_for(hold, 0.01, 0.0, 0.0)) < hold.limit
    hold.reset()
    assert hold_for(hold, DT, 0.0, 0.0) == 0.0


def test_the_bound_holds_with_gentler_gains_the_other_gaits_with_the_defaults():
    from cosim.fmi.contract import GAITS

    default = HeadingHold()
    for gait in ("walk", "trot", "pace"):
        hold = HeadingHold.for_gait(GAITS[gait])
        assert (hold.k_yaw, hold.k_lateral) == (default.k_yaw, default.k_lateral)
    bound = HeadingHold.for_gait(GAITS["bound"])
    assert bound.k_yaw < default.k_yaw and bound.k_lateral < default.k_lateral
    assert HeadingHold.for_gait(GAITS["bound"]) is not bound  # a new hold per run: it keeps state


def test_a_staged_hold_takes_each_stages_gains_from_its_start():
    from cosim.experiments.gait_stages import parse_stages
    from cosim.experiments.transitions import staged_hold
    from cosim.fmi.contract import GAITS

    hold = staged_hold(parse_stages("walk:1:0.75:2,bound:0.6:0.5:1,walk:1:0.75:2"))
    hold.reset()
    walk, bound = HeadingHold.for_gait(GAITS["walk"]), HeadingHold.for_gait(GAITS["bound"])
    # a constant 0.1 rad heading error, unfiltered after the first call: steer = -k_yaw * 0.1
    hold.filter_time = 0.0
    assert hold_for(hold, 1.9, 0.1, 0.0) == pytest.approx(-walk.k_yaw * 0.1)
    assert hold_for(hold, 0.5, 0.1, 0.0) == pytest.approx(-bound.k_yaw * 0.1)  # t = 2.4 s: the bound
    assert hold_for(hold, 1.0, 0.1, 0.0) == pytest.approx(-walk.k_yaw * 0.1)  # t = 3.4 s: the walk again
