"""The foot contact models of the co-simulation (docs/model.md).

:data:`CONTACTS`: ``rubber``, the model's default, is a floor that cannot pull:
a rubber sphere's Hertz spring, its damping ramped from zero at zero depth as
MSC Adams' IMPACT function ramps it (the paper's plant), the normal force never
below zero and the friction never above μ times it (:data:`RUBBER_FOOT` derives
its figures). ``linear`` is the adhesive spring-damper of the earlier results,
which pulls a lifting foot down (to about −580 N in a walk); ``hunt-crossley``
is Exudyn's Hunt–Crossley model with a rubber sole's restitution and no linear
damper, which pulls less (to about −260 N: its damping grows as the recorded
impact velocity falls). The two are kept for comparing with earlier results.

The controllers (the walking controller, the paper's CPG) are
:mod:`cosim.coupling.controllers`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..plant.robot import RobotParams


@dataclass(frozen=True)
class RubberFoot:
    """A solid rubber sphere on a hard floor, and the contact law its properties give."""

    radius_m: float = RobotParams.foot_radius  #: the model's foot sphere
    shore_a: float = 60.0  #: durometer of a common rubber sole (Shore A 50-70)
    poisson: float = 0.5  #: rubber is nearly incompressible
    restitution: float = 0.5  #: a rubber sole on concrete (the Hunt-Crossley preset's, too)
    load_share_kg: float = RobotParams().total_mass / 3  #: the robot's 48 kg on the three feet of a walk's support
    damping_depth_m: float = 5e-4  #: a fifth of the static depth: full damping over most of a stance

    @property
    def youngs_modulus_pa(self) -> float:
        """Gent's relation (1958) of Shore A hardness to Young's modulus."""
        s = self.shore_a
        return 0.0981e6 * (56.0 + 7.62336 * s) / (0.137505 * (254.0 - 2.54 * s))

    @property
    def hertz_stiffness(self) -> float:
        """k of F = k depth^1.5 (N/m^1.5): Hertz, an elastic sphere on a rigid plane, 4/3 E* sqrt(R)."""
        return 4.0 / 3.0 * self.youngs_modulus_pa / (1.0 - self.poisson**2) * math.sqrt(self.radius_m)

    @property
    def static_depth_m(self) -> float:
        """The sphere's depth under its share of the robot's weight."""
        return (self.load_share_kg * RobotParams.gravity / self.hertz_stiffness) ** (2.0 / 3.0)

    @property
    def damping(self) -> float:
        """N s/m: the damping ratio of the restitution, exp(-pi z / sqrt(1 - z^2)) = e, at the spring's
        stiffness under the static load, for the load's share of the mass."""
        ln_e = math.log(self.restitution)
        zeta = -ln_e / math.sqrt(math.pi**2 + ln_e**2)
        k_static = 1.5 * self.hertz_stiffness * math.sqrt(self.static_depth_m)
        return 2.0 * zeta * math.sqrt(k_static * self.load_share_kg)


#: the ``rubber`` contact's foot; its law is rounded below (k 1.1e6 N/m^1.5, damping 500 N s/m)
RUBBER_FOOT = RubberFoot()

#: the adhesive spring-damper of the results before the floor that cannot pull (it pulls a lifting foot)
_ADHESIVE = {
    "contact_exponent": 1.0,
    "contact_stiffness": 1e5,  # N/m
    "contact_damping": 2e3,  # N s/m, at any depth: pulls a lifting foot down
    "contact_damping_depth": 0.0,
    "contact_no_tension": False,
}

#: RobotParams fields of each foot contact model (``rubber``: the model's defaults)
CONTACTS: dict[str, dict[str, float]] = {
    "rubber": {},
    "linear": _ADHESIVE,
    "hunt-crossley": {
        **_ADHESIVE,
        "contact_impact_model": 1,
        "contact_restitution": 0.5,  # a rubber sole on a hard floor
        "contact_damping": 0.0,
        "contact_min_impact_velocity": 0.05,  # m/s
        "friction_zone": 1e-3,  # m/s: Coulomb friction regularised over 1 mm/s
    },
}
#: the foot contact of RobotParams()
DEFAULT_CONTACT = "rubber"


def robot_with_contact(contact: str, robot: RobotParams | None = None) -> RobotParams:
    """``robot`` (default: the model's defaults) with the foot contact model ``contact``."""
    if contact not in CONTACTS:
        raise ValueError(f"unknown contact model {contact!r}: one of {', '.join(CONTACTS)}")
    return replace(robot or RobotParams(), **CONTACTS[contact])
