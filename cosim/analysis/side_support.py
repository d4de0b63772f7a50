"""How a gait on lateral pairs (the pace) stands on this robot (issue 22).

With the feet of one side alone on the ground, every ground force acts at a
point of the line through those two feet, so none has a moment about that
line; the legs turn only about the trunk's lateral axis and cannot move a foot
sideways. What turns the robot about the line is gravity's moment m·g·d, d
the COG's horizontal distance from it, and nothing any joint does changes d
much. This module measures that on a record: how long one side alone, both
sides and no foot carry load, d while one side alone carries it, and the roll
acceleration then, signed positive toward the free side.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..coupling.records import LOAD_THRESHOLD, Record
from ..fmi.contract import LEGS, is_left
from .support import DEFAULT_WEIGHT

LEFT = tuple(leg for leg in LEGS if is_left(leg))
RIGHT = tuple(leg for leg in LEGS if not is_left(leg))


@dataclass(frozen=True)
class SideSupport:
    """Shares of the time after the settling (sum 1), and the single-side support's figures."""

    one_side_share: float  #: feet of one side loaded, none of the other
    both_sides_share: float  #: at least one foot of each side loaded
    airborne_share: float  #: no foot loaded
    #: m, median and least horizontal distance of the COG from the line through the loaded side's two
    #: feet, over the samples with both feet of one side alone loaded (NaN if there are none)
    cog_offset_median_m: float
    cog_offset_min_m: float
    #: rad/s², median roll acceleration while one side alone is loaded, positive toward the free side
    roll_acceleration_toward_free_rad_s2: float
    #: mean ground normal force while one side alone is loaded, over the weight
    one_side_load_over_weight: float

    def to_dict(self) -> dict:
        return asdict(self)


def _line_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """m, horizontal distance of points p (n × 2) from the lines through a and b (n × 2 each)."""
    u = b - a
    cross = u[:, 0] * (p[:, 1] - a[:, 1]) - u[:, 1] * (p[:, 0] - a[:, 0])
    return np.abs(cross) / np.maximum(np.hypot(u[:, 0], u[:, 1]), 1e-12)


def _feet_loaded(record: Record) -> dict[str, np.ndarray]:
    return {leg: record[f"{leg}.footForce"] > LOAD_THRESHOLD for leg in LEGS}


def _sides(loaded: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    return loaded[LEFT[0]] | loaded[LEFT[1]], loaded[RIGHT[0]] | loaded[RIGHT[1]]


def sides_loaded(record: Record) -> tuple[np.ndarray, np.ndarray]:
    """Per sample, whether a foot of the left side and whether one of the right side is loaded."""
    return _sides(_feet_loaded(record))


def side_support(record: Record, settle: float = 2.0, weight: float = DEFAULT_WEIGHT) -> SideSupport:
    """The side support of ``record`` over t ≥ ``settle`` s (roll positive lowers the right side) of a
    robot of ``weight`` N."""
    t = record.time
    keep = t >= settle
    loaded = _feet_loaded(record)
    left, right = _sides(loaded)
    left_alone, right_alone = left & ~right & keep, right & ~left & keep
    alone = left_alone | right_alone
    n = max(int(keep.sum()), 1)
    acc = np.gradient(np.gradient(record["roll"], t), t)
    toward_free = np.concatenate([acc[left_alone], -acc[right_alone]])
    cog = record.stack(["cog.x", "cog.y"])
    offsets = []
    for side, side_alone in ((LEFT, left_alone), (RIGHT, right_alone)):
        both_feet = side_alone & loaded[side[0]] & loaded[side[1]]
        a = record.stack([f"{side[0]}.footCentre.x", f"{side[0]}.footCentre.y"])[both_feet]
        b = record.stack([f"{side[1]}.footCentre.x", f"{side[1]}.footCentre.y"])[both_feet]
        offsets.append(_line_distance(cog[both_feet], a, b))
    d = np.concatenate(offsets)
    normal = sum(record[f"{leg}.footForce"] for leg in LEGS)
    return SideSupport(
        one_side_share=float(alone.sum() / n),
        both_sides_share=float((left & right & keep).sum() / n),
        airborne_share=float((~left & ~right & keep).sum() / n),
        cog_offset_median_m=float(np.median(d)) if d.size else float("nan"),
        cog_offset_min_m=float(np.min(d)) if d.size else float("nan"),
        roll_acceleration_toward_free_rad_s2=float(np.median(toward_free)) if toward_free.size else float("nan"),
        one_side_load_over_weight=float(np.mean(normal[alone]) / weight) if alone.any() else float("nan"),
    )
