"""Helpers for the model's tests: a model replaying recorded joint commands."""

from dataclasses import replace

import numpy as np

from cosim.coupling.master import CommunicationGrid
from cosim.experiments.presets import robot_with_contact
from cosim.plant.model import QuadrupedModel

H = 1e-3  #: s, the communication step of the replays


def replay(table: np.ndarray, contact: str = "rubber", **params) -> QuadrupedModel:
    """A model with the foot contact ``contact`` (cosim.experiments.presets.CONTACTS) and ``params``
    (RobotParams fields) replaying a table of commands (angles then rates, 8 each, one row per 1 ms),
    measured at every point as the master measures."""
    model = QuadrupedModel(replace(robot_with_contact(contact), **params))
    rows = iter(table)

    def at_point(m, t):
        command = next(rows, None)
        if command is None:
            return False
        m.measure()
        m.set_position_targets(command[:8], command[8:])
        return True

    CommunicationGrid(H, at_point).run(model, len(table) * H + 0.5 * H)
    return model
