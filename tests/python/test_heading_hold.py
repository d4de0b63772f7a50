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


