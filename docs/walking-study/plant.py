"""Plant candidates (foot contact, friction regularisation, servo), one at a time against the baseline.

Default walk (T 1 s, duty 0.75, A 0.15 rad), 12 s, position mode, heading hold.
Physical bases of the values:
- d_crit: linear damping that critically damps the shank (1.2 kg) on the contact spring: 2*sqrt(k*m) = 693 N s/m.
- hc*: Hunt-Crossley / Gonthier damping (proportional to the penetration: no pull at separation, as a rubber
  foot cannot pull on the floor), restitution e of a rubber sole on a hard floor (0.3-0.5), linear damping 0.
- fz1e-3: Coulomb friction regularised over 1 mm/s instead of 10 mm/s (creep below it).
"""
import sys
from dataclasses import replace

from cosim.model import RobotParams
from study.common import HEADER, gait_params, row, run_case

R0 = RobotParams()
CASES = {
    "plant_fz1e-3": replace(R0, friction_zone=1e-3),
    "plant_dcrit": replace(R0, contact_damping=693.0),
    "plant_hc_e05": replace(R0, contact_damping=0.0, contact_impact_model=1, contact_restitution=0.5, contact_min_impact_velocity=0.05),
    "plant_gon_e03": replace(R0, contact_damping=0.0, contact_impact_model=2, contact_restitution=0.3, contact_min_impact_velocity=0.05),
    "plant_hc_e05_fz1e-3": replace(R0, contact_damping=0.0, contact_impact_model=1, contact_restitution=0.5, contact_min_impact_velocity=0.05, friction_zone=1e-3),
    "plant_k3e5_hc": replace(R0, contact_stiffness=3e5, contact_damping=0.0, contact_impact_model=1, contact_restitution=0.5, contact_min_impact_velocity=0.05, friction_zone=1e-3),
}
GAITS_ = {"": gait_params("walk", 1.0, 0.75, 0.15), "_T08": gait_params("walk", 0.8, 0.75, 0.15)}

if __name__ == "__main__":
    names = sys.argv[1:] or list(CASES)
    print(HEADER)
    for n in names:
        for suffix, g in GAITS_.items():
            if suffix and "--T08" not in sys.argv:
                continue
            if n.startswith("--"):
                continue
            print(row(run_case(n + suffix, g, robot=CASES[n])), flush=True)
