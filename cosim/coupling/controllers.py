"""The controllers a co-simulation runs: named sets of the FMU's switches.

The FMU's own defaults are the paper's CPG, bit for bit: it is the paper's
reference implementation for anyone's robot. The co-simulation's robot runs
the walking controller by default, the paper's CPG with the additions that
make this robot walk on a floor that cannot pull (docs/walking.md); the
paper's CPG is the controller named ``paper``. A run's own FMU parameters
come on top of its controller's.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Mapping

#: FMU switches of the walking controller, each an addition beyond the paper (docs/controller.md):
#: the roll levelling and the touch-down search reflexes, the constant-speed sweep, the bias
#: compensation on the posture's pitch and the swing-lift scaling (which the crouched walk of the
#: traversal needs). All are off in the FMU's defaults.
WALKING: Mapping[str, bool] = MappingProxyType({
    "levelling": True,
    "touchdownSearch": True,
    "constantSpeedSweep": True,
    "posturePitchCompensation": True,
    "swingLiftScaling": True,
})

#: the controllers by name: ``walking`` (the default) and ``paper``, the FMU's defaults
CONTROLLERS: Mapping[str, Mapping[str, bool]] = MappingProxyType({"walking": WALKING, "paper": MappingProxyType({})})
DEFAULT_CONTROLLER = "walking"

#: one line each, for summaries and --help
DESCRIPTIONS: Mapping[str, str] = MappingProxyType({
    "walking": "the walking controller: the paper's CPG with the levelling and touch-down search reflexes, the "
               "constant-speed sweep, the posture-pitch compensation and the swing-lift scaling",
    "paper": "the paper's CPG: the FMU's defaults, no addition",
})


def controller_parameters(name: str) -> dict:
    """The FMU parameters of the controller ``name``; ValueError naming the controllers otherwise."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}: one of {', '.join(CONTROLLERS)}")
    return dict(CONTROLLERS[name])
