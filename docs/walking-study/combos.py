"""Combinations on top of the raw pitch (pitchFilterTime 0): stance shape, height IK, contact model."""
import sys
from dataclasses import replace

from cosim.model import RobotParams
from study.baseline import CASES as GAITS_
from study.common import HEADER, row, run_case
from study.hooks import compose, linear_stance, stance_height_compensation

R0 = RobotParams()
HC = replace(R0, contact_damping=0.0, contact_impact_model=1, contact_restitution=0.5, contact_min_impact_velocity=0.05)
VARIANTS = {
    "pf0lin": dict(hook_factory=linear_stance()),
    "pf0ik": dict(hook_factory=stance_height_compensation()),
    "pf0hc": dict(robot=HC),
    "pf0hclin": dict(robot=HC, hook_factory=linear_stance()),
}

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    variants = [a[2:] for a in sys.argv[1:] if a.startswith("--")] or list(VARIANTS)
    print(HEADER)
    for v in variants:
        for g in (args or list(GAITS_)):
            name = g.replace("base", v)
            print(row(run_case(name, {**GAITS_[g], "pitchFilterTime": 0.0}, **VARIANTS[v])), flush=True)
