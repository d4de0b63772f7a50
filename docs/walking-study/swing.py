"""Swing clearance: kneeSwing (knee flexion at mid-swing, an FMU parameter) raised from 0.35 rad,
with the current contact and with a tensile-free (Hunt-Crossley) contact, raw pitch or default filter."""
import sys
from dataclasses import replace

from cosim.model import RobotParams
from study.baseline import CASES as GAITS_
from study.common import HEADER, row, run_case

R0 = RobotParams()
HC = replace(R0, contact_damping=0.0, contact_impact_model=1, contact_restitution=0.5, contact_min_impact_velocity=0.05)
VARIANTS = {
    "ks06": ({"kneeSwing": 0.6}, R0),
    "ks06pf0": ({"kneeSwing": 0.6, "pitchFilterTime": 0.0}, R0),
    "ks06hc": ({"kneeSwing": 0.6}, HC),
    "ks06pf0hc": ({"kneeSwing": 0.6, "pitchFilterTime": 0.0}, HC),
}

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    variants = [a[2:] for a in sys.argv[1:] if a.startswith("--")] or list(VARIANTS)
    print(HEADER)
    for v in variants:
        p, robot = VARIANTS[v]
        for g in (args or list(GAITS_)):
            print(row(run_case(g.replace("base", v), {**GAITS_[g], **p}, robot=robot)), flush=True)
