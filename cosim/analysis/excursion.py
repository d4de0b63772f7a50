"""The trunk's excursion from its planned pose while it is in a wall's hole: what the traversal's margins must
cover (issue 20). :func:`measured_excursion` takes it from a record, and the planner predicts it
(:mod:`cosim.experiments.excursion_model`). :meth:`Excursion.top_rise` and :meth:`Excursion.side_intrusion` bound
the clearance an excursion can cost; the plan's clearances come from the model of the clearance lost itself, which
stays 15-20 % inside that bound (docs/traversal.md)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Optional

import numpy as np

from ..coupling.records import Record
from ..plant.obstacle import Wall
from ..plant.robot import RobotParams

__all__ = ["Excursion", "measured_excursion"]


@dataclass(frozen=True)
class Excursion:
    """The trunk's largest departures from its planned crouched pose while part of it is in the wall, all ≥ 0."""

    heave_m: float  #: m, the trunk centre above the planned hip height
    pitch_rad: float  #: rad, |pitch|
    roll_rad: float  #: rad, |roll|
    sway_m: float  #: m, the trunk centre's |y| off the hole's centre line
    yaw_rad: float  #: rad, |yaw|

    def top_rise(self, robot: RobotParams) -> float:
        """m, the most the trunk's highest corner can stand above the planned pose's top, the excursions taken
        together: heave + L/2·sin(pitch) + W/2·sin(roll) (a bound: their peaks need not coincide)."""
        return (self.heave_m + robot.trunk_length / 2 * math.sin(self.pitch_rad)
                + robot.trunk_width / 2 * math.sin(self.roll_rad))

    def side_intrusion(self, robot: RobotParams) -> float:
        """m, the most a corner of the trunk can stand beyond the centred, straight trunk's side:
        sway + L/2·sin(yaw) + H/2·sin(roll) (a bound, as :meth:`top_rise`)."""
        return (self.sway_m + robot.trunk_length / 2 * math.sin(self.yaw_rad)
                + robot.trunk_height / 2 * math.sin(self.roll_rad))

    def to_json(self) -> dict:
        return asdict(self)


def measured_excursion(record: Record, wall: Wall, planned_hip_height: float,
                       robot: Optional[RobotParams] = None) -> Optional[Excursion]:
    """The excursion over the record's points where part of the trunk is in ``wall`` (its finite
    ``clearance.top``); None when the trunk never entered it. ``planned_hip_height``: m, the plan's crouch."""
    robot = robot or RobotParams()
    inside = np.isfinite(record["clearance.top"])
    if not inside.any():
        return None
    hip_height = record["trunk.z"][inside] - robot.hip_z
    return Excursion(
        heave_m=max(0.0, float(np.max(hip_height)) - planned_hip_height),
        pitch_rad=float(np.max(np.abs(record["pitch"][inside]))),
        roll_rad=float(np.max(np.abs(record["roll"][inside]))),
        sway_m=float(np.max(np.abs(record["trunk.y"][inside] - wall.hole_center_y))),
        yaw_rad=float(np.max(np.abs(record["yaw"][inside]))),
    )
