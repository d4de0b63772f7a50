"""Stance-knee (height) compensation by the leg's IK, prototyped in the master (study/hooks.py)."""
import sys
from dataclasses import replace

from cosim.model import RobotParams
from study.baseline import CASES as GAITS_
from study.common import HEADER, row, run_case
from study.hooks import stance_height_compensation

R0 = RobotParams()
HC = replace(R0, contact_damping=0.0, contact_impact_model=1, contact_restitution=0.5, contact_min_impact_velocity=0.05)

if __name__ == "__main__":
    print(HEADER)
    plant = {"": R0, "_hc": HC}
    for gname in (sys.argv[1:] or list(GAITS_)):
        for pn, robot in plant.items():
            if pn and "--hc" not in sys.argv:
                continue
            name = gname.replace("base", "ikcomp") + pn
            print(row(run_case(name, GAITS_[gname], robot=robot, hook_factory=stance_height_compensation())), flush=True)
