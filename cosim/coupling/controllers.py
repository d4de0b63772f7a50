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

from ..fmi.contract import FRONT_LEGS, HIND_LEGS, STANDING_HIP, joint_var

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

#: FMU parameters the walking controller adds in a trot (a run that starts in ``gait`` 2). A trot stands
#: on a diagonal line, balanced dynamically: the levelling acts on the pitch too, at full gain (as on the
#: roll), the trunk attitude control of HyQ's reactive controller (Barasuol et al., ICRA 2013), and the
#: stance-height compensation keeps each stance foot at its mid-stance height over the sweep, their
#: kinematic adjustment: the two legs of a diagonal sweep in phase, so the hips' arcs heave and pitch
#: the trunk as a whole, where a walk's three stance legs, in different phases, average them out. In a
#: walk the two cost speed and load (docs/walking.md): a trot's parts only. The FMU's parameters are
#: fixed at its start, so a run that changes its gait later keeps its first gait's set.
TROT: Mapping[str, object] = MappingProxyType({"levellingPitchGain": 1.0, "stanceHeightCompensation": True})

#: rad, the bound's hip medium values from the standing posture's (positive swings the thigh forward):
#: the hind feet about 25 cm forward, the front feet about 6 cm back (at the standing leg length)
BOUND_HIP_SHIFT: Mapping[str, float] = MappingProxyType({"front": -0.1, "hind": 0.4})

#: FMU parameters (and inputs' start values) the walking controller adds in a bound (a run that starts in
#: ``gait`` 4). A bound stands on one pair at a time, and gravity's moment about that pair's feet, m·g·d
#: with d the COG's distance from them, pitches the robot over them: 0.45 m with the feet under the hips.
#: The hips' medium values gather the feet under the trunk (:data:`BOUND_HIP_SHIFT`), the hind feet far
#: forward, which shortens d to a median 0.17 m (hind) and 0.32 m (front); the swing
#: is low (``kneeSwing`` 0.15 rad) and the levelling acts a little on the pitch (``levellingPitchGain``
#: 0.1, a tenth of the trot's). docs/walking.md, "The bound and the pace", has the search that found
#: them and what each does; the run's heading hold is gentler too (:meth:`HeadingHold.for_gait`). The hip
#: medium values are inputs: a gait transition sets them.
BOUND: Mapping[str, object] = MappingProxyType({
    "kneeSwing": 0.15,
    "levellingPitchGain": 0.1,
    **{joint_var(leg, "hip", "target"): STANDING_HIP + BOUND_HIP_SHIFT["front"] for leg in FRONT_LEGS},
    **{joint_var(leg, "hip", "target"): STANDING_HIP + BOUND_HIP_SHIFT["hind"] for leg in HIND_LEGS},
})

#: FMU parameters the walking controller adds in the traversal (``scenario`` "traverse"), for its crouched
#: walk (docs/traversal.md, "The crouched walk on the floor that cannot pull"): the touch-down search's
#: reach returns while held (``searchHoldTime``, a third of the walk's 0.75 s stance), which breaks the
#: search's ratchet that lifted the crouched trunk 13 mm above the plan, and the levelling on the pitch at
#: full gain, which halves the crouched trunk's pitching. Over the envelope of walks the two cost load and
#: slip, so they are the traversal's only.
CROUCH: Mapping[str, object] = MappingProxyType({"searchHoldTime": 0.25, "levellingPitchGain": 1.0})

#: the controllers by name: ``walking`` (the default) and ``paper``, the FMU's defaults
CONTROLLERS: Mapping[str, Mapping[str, object]] = MappingProxyType({"walking": WALKING, "paper": MappingProxyType({})})
#: what a controller adds in a gait (by the FMU's gait value: 1 walk, 2 trot, 3 pace, 4 bound)
GAIT_ADDITIONS: Mapping[str, Mapping[int, Mapping[str, object]]] = MappingProxyType(
    {"walking": {2: TROT, 4: BOUND}})
#: what a controller adds in a scenario ("walk", "traverse")
SCENARIO_ADDITIONS: Mapping[str, Mapping[str, Mapping[str, object]]] = MappingProxyType(
    {"walking": {"traverse": CROUCH}})
DEFAULT_CONTROLLER = "walking"

#: one line each, for summaries and --help
DESCRIPTIONS: Mapping[str, str] = MappingProxyType({
    "walking": "the walking controller: the paper's CPG with the levelling and touch-down search reflexes, the "
               "constant-speed sweep, the posture-pitch compensation and the swing-lift scaling; in a trot also "
               "the levelling on the pitch and the stance-height compensation; in a bound the feet gathered under "
               "the trunk, a low swing and a little levelling on the pitch; in the traversal the search's "
               "hold time and the levelling on the pitch",
    "paper": "the paper's CPG: the FMU's defaults, no addition",
})


def controller_parameters(name: str, gait: int = 1, scenario: str = "walk") -> dict:
    """The FMU parameters of the controller ``name`` in the gait ``gait`` (the FMU's value) and the
    scenario ``scenario``; ValueError naming the controllers otherwise."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}: one of {', '.join(CONTROLLERS)}")
    return {**CONTROLLERS[name], **GAIT_ADDITIONS.get(name, {}).get(int(gait), {}),
            **SCENARIO_ADDITIONS.get(name, {}).get(scenario, {})}
