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
from typing import Mapping, Optional

from ..fmi.contract import FRONT_LEGS, HIND_LEGS, STANDING_HIP, STANDING_KNEE, joint_var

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

#: rad, the short-period bound's medium values from the standing posture's (positive: the thigh forward,
#: the knee flexed): a crouch on the hind legs, the feet near under the hips
BOUND_CROUCH_SHIFT: Mapping[str, Mapping[str, float]] = MappingProxyType({
    "hip": MappingProxyType({"front": 0.03, "hind": 0.39}),
    "knee": MappingProxyType({"front": -0.03, "hind": 0.23}),
})
#: s, the bound's period below which the walking controller crouches (:data:`BOUND_CROUCH`): at T 0.4-0.475 s
#: the crouch met the bound's goal in all 18 runs and the set (:data:`BOUND`) fell in 11; from T 0.5 s the set
#: met it and the crouch slowed, to 0.25-0.51 of the speed at T 0.8 s
BOUND_CROUCH_BELOW_S = 0.5

#: FMU parameters (and inputs' start values) the walking controller adds in a bound of a period below
#: :data:`BOUND_CROUCH_BELOW_S`, instead of :data:`BOUND`. At the short periods the set's bound vaults over a
#: front foot that its hip still swings forward while it carries the front's load; the crouch (the hind knees
#: flexed, :data:`BOUND_CROUCH_SHIFT`), a lower, later swing (``kneeSwing`` 0.13 rad, ``kneeSwingExponent``
#: 3.7) and no levelling on the pitch hold it. Found by a search (studies/bound_short_periods.py;
#: docs/walking.md, "The bound at T 0.4 s").
BOUND_CROUCH: Mapping[str, object] = MappingProxyType({
    "kneeSwing": 0.13,
    "kneeSwingExponent": 3.7,
    "levellingPitchGain": 0.0,
    **{joint_var(leg, joint, "target"): standing + BOUND_CROUCH_SHIFT[joint][pair]
       for joint, standing in (("hip", STANDING_HIP), ("knee", STANDING_KNEE))
       for pair, legs in (("front", FRONT_LEGS), ("hind", HIND_LEGS)) for leg in legs},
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
#: what a controller adds in a gait below a period instead of its ``GAIT_ADDITIONS``: (period s, additions)
SHORT_PERIOD_ADDITIONS: Mapping[str, Mapping[int, tuple[float, Mapping[str, object]]]] = MappingProxyType(
    {"walking": {4: (BOUND_CROUCH_BELOW_S, BOUND_CROUCH)}})
#: what a controller adds in a scenario ("walk", "traverse")
SCENARIO_ADDITIONS: Mapping[str, Mapping[str, Mapping[str, object]]] = MappingProxyType(
    {"walking": {"traverse": CROUCH}})
DEFAULT_CONTROLLER = "walking"

#: one line each, for summaries and --help
DESCRIPTIONS: Mapping[str, str] = MappingProxyType({
    "walking": "the walking controller: the paper's CPG with the levelling and touch-down search reflexes, the "
               "constant-speed sweep, the posture-pitch compensation and the swing-lift scaling; in a trot also "
               "the levelling on the pitch and the stance-height compensation; in a bound the feet gathered under "
               "the trunk, a low swing and a little levelling on the pitch (below T 0.5 s a crouch on the hind "
               "legs and a later swing instead); in the traversal the search's "
               "hold time and the levelling on the pitch",
    "paper": "the paper's CPG: the FMU's defaults, no addition",
})


def gait_additions(name: str, gait: int, period_s: Optional[float] = None) -> Mapping[str, object]:
    """What the controller ``name`` adds in the gait ``gait`` (the FMU's value) of the period ``period_s``
    (s; None: the gait's own additions, whatever its period)."""
    short = SHORT_PERIOD_ADDITIONS.get(name, {}).get(int(gait))
    if short is not None and period_s is not None and period_s < short[0]:
        return short[1]
    return GAIT_ADDITIONS.get(name, {}).get(int(gait), {})


def controller_parameters(name: str, gait: int = 1, scenario: str = "walk", period_s: Optional[float] = None) -> dict:
    """The FMU parameters of the controller ``name`` in the gait ``gait`` (the FMU's value) of the period
    ``period_s`` (s) and the scenario ``scenario``; ValueError naming the controllers otherwise."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}: one of {', '.join(CONTROLLERS)}")
    return {**CONTROLLERS[name], **gait_additions(name, gait, period_s),
            **SCENARIO_ADDITIONS.get(name, {}).get(scenario, {})}
