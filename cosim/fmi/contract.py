"""The FMU's contract in Python: legs, joints, gaits, variable names and the
defaults the co-simulation needs, all read from the repository's
``modelDescription.xml``.

That file is generated from ``src/fmi2/variables.rs``, the one definition of
every FMU variable, and packaged as it is in the FMU (a test checks both), so
nothing here is typed a second time: the legs and joints are those of the
``<leg>.<joint>.angle`` inputs in the description's order, the gait names the
items of the ``gait`` Enumeration, the defaults the variables' start values.
Conventions (DESIGN.md): leg names are ``L``/``R`` (left, right) followed by
``F``/``H`` (front, hind).
"""

from __future__ import annotations

import math
from typing import Optional

from .description import MODEL_DESCRIPTION, read_model, start_value, variables_of

_MODEL = read_model(MODEL_DESCRIPTION)
#: every variable of the contract by name, in the description's order
VARIABLES = variables_of(_MODEL)

_angle_inputs = [v.name.split(".") for v in VARIABLES.values()
                 if v.causality == "input" and v.name.endswith(".angle") and v.name.count(".") == 2]
#: leg names in the contract's order (LF, RF, LH, RH)
LEGS: tuple[str, ...] = tuple(dict.fromkeys(leg for leg, _, _ in _angle_inputs))
#: driven joints of a leg (hip pitch, knee); hip yaw is locked and not in the contract
JOINTS: tuple[str, ...] = tuple(dict.fromkeys(joint for _, joint, _ in _angle_inputs))
#: ``<leg>.<joint>`` in the order of every 8-vector exchanged with the FMU
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}.{joint}" for leg in LEGS for joint in JOINTS)
if [f"{leg}.{joint}" for leg, joint, _ in _angle_inputs] != list(JOINT_NAMES):
    raise RuntimeError(f"{MODEL_DESCRIPTION}: the joint angle inputs are not in leg-major order")

_GAIT_ITEMS = next(v for v in _MODEL.modelVariables if v.name == "gait").declaredType.items
#: gait name -> value of the ``gait`` Enumeration (walk, trot, pace, bound)
GAITS: dict[str, int] = {item.name: int(item.value) for item in _GAIT_ITEMS}
#: the items' descriptions: "lags <one per leg>", then for a gait the co-simulated robot does not hold
#: "; not held: <what it does>"
_NOT_HELD = "; not held: "


def _lags(description: str) -> tuple[float, ...]:
    head = description.split(";")[0]
    if not head.startswith("lags "):
        raise RuntimeError(f"{MODEL_DESCRIPTION}: a gait item's description {description!r} does not start 'lags '")
    return tuple(float(v) for v in head.removeprefix("lags ").split(","))


#: gait name -> each leg's lag behind LEGS[0] as a share of the period, in LEGS' order
GAIT_LAGS: dict[str, tuple[float, ...]] = {item.name: _lags(item.description) for item in _GAIT_ITEMS}
#: gait name -> what the co-simulated robot does in it, for the gaits it does not hold (pace, bound)
GAIT_CAVEATS: dict[str, str] = {item.name: item.description.split(_NOT_HELD, 1)[1]
                                for item in _GAIT_ITEMS if _NOT_HELD in item.description}


def is_front(leg: str) -> bool:
    return leg.endswith("F")


def is_left(leg: str) -> bool:
    return leg.startswith("L")


FRONT_LEGS: tuple[str, ...] = tuple(leg for leg in LEGS if is_front(leg))
HIND_LEGS: tuple[str, ...] = tuple(leg for leg in LEGS if not is_front(leg))


def leg_var(leg: str, field: str) -> str:
    """The name of a leg's variable, e.g. ``leg_var("LF", "stance")`` = ``"LF.stance"``."""
    return f"{leg}.{field}"


def joint_var(leg: str, joint: str, field: str) -> str:
    """The name of a joint's variable, e.g. ``joint_var("LF", "hip", "angle")`` = ``"LF.hip.angle"``."""
    return f"{leg}.{joint}.{field}"


def leg_vars(field: str) -> list[str]:
    """``leg_var`` of every leg, in the contract's order."""
    return [leg_var(leg, field) for leg in LEGS]


def joint_vars(field: str) -> list[str]:
    """``joint_var`` of every joint, in the contract's order (that of every 8-vector)."""
    return [f"{name}.{field}" for name in JOINT_NAMES]


def posture_targets(legs, hip: float, knee: float, transition_time: float | None = None) -> dict[str, float]:
    """FMU inputs that move the medium values of ``legs`` to (hip, knee) rad,
    over ``transition_time`` s if given (eq. 6)."""
    values = {}
    for leg in legs:  # per leg the targets, then their transition times
        values[joint_var(leg, "hip", "target")] = hip
        values[joint_var(leg, "knee", "target")] = knee
        if transition_time is not None:
            values.update({joint_var(leg, joint, "transitionTime"): transition_time for joint in JOINTS})
    return values


def default(name: str) -> float:
    """The start value of FMU variable ``name`` in the model description."""
    return start_value(VARIABLES, name)


# The FMU defaults the planner and the scenarios need.
TC = default("Tc")  #: T_c of eqs. (6)-(7)
AMPLITUDE_LIMIT = default("amplitudeLimit")  #: rad, largest hip amplitude of eq. (8)
MU = default("mu")  #: rad², the hip amplitude is √μ
OMEGA_STANCE = default("omegaStance")  #: rad/s
OMEGA_SWING = default("omegaSwing")  #: rad/s
THIGH_LENGTH = default("thighLength")  #: m, l1
SHANK_LENGTH = default("shankLength")  #: m, l2
#: rad, the paper's initial posture: the start value of every leg's hip and knee target
STANDING_HIP = default(joint_var(LEGS[0], "hip", "target"))
STANDING_KNEE = default(joint_var(LEGS[0], "knee", "target"))


def gait_frequencies(period: float, duty: float) -> dict[str, float]:
    """The FMU inputs ``omegaStance``, ``omegaSwing`` (rad/s) of a gait of period ``period`` (s) and duty
    factor ``duty``: eq. (3)'s T = π/ω_swing + π/ω_stance with the stance π/ω_stance = duty·T (DESIGN.md)."""
    return {"omegaStance": math.pi / (duty * period), "omegaSwing": math.pi / ((1.0 - duty) * period)}


def gait_period(omega_stance: float, omega_swing: float) -> Optional[float]:
    """The period T = π/ω_stance + π/ω_swing (s) of the FMU's frequencies (rad/s), eq. (3); None unless both
    are finite and positive (the FMU refuses them then)."""
    if not all(isinstance(w, (int, float)) and math.isfinite(w) and w > 0 for w in (omega_stance, omega_swing)):
        return None
    return math.pi / omega_stance + math.pi / omega_swing


def leg_length(l1: float, l2: float, knee: float) -> float:
    """m, hip–foot distance for knee flexion ``knee`` (DESIGN.md; the FMU's L_cur)."""
    return math.sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * math.cos(knee))


def contract_foot_offset(
    hip: float, knee: float, l1: float = THIGH_LENGTH, l2: float = SHANK_LENGTH
) -> tuple[float, float]:
    """Contract kinematics: shank tip relative to the hip in the trunk's x-z plane.

    Args:
        hip: rad, contract hip angle; knee: rad, contract knee angle; l1, l2: m.
    Returns:
        (dx, dz) in m: dx forward, dz up (negative below the hip).
    """
    dx = l1 * math.sin(hip) + l2 * math.sin(hip - knee)
    dz = -l1 * math.cos(hip) - l2 * math.cos(hip - knee)
    return dx, dz


#: m, hip–foot distance in the initial posture (L_org of eq. 8): 0.632 m
STANDING_LEG_LENGTH = leg_length(THIGH_LENGTH, SHANK_LENGTH, STANDING_KNEE)
#: m, hip height above the foot in the initial posture, trunk level: 0.632 m (the foot 1.5 cm behind)
STANDING_HIP_HEIGHT = -contract_foot_offset(STANDING_HIP, STANDING_KNEE)[1]
