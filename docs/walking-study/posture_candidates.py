"""Posture-change candidates against posture_base (see study/posture.py)."""
import sys
from dataclasses import replace

from cosim.model import RobotParams
from study.hooks import compose, linear_stance, stance_height_compensation
from study.posture import HEADER, run_posture

R0 = RobotParams()
CANDIDATES = {
    "posture_noRBC": dict(extra_params={"biasCompensation": False}),
    "posture_basic": dict(extra_params={"biasCompensation": False, "amplitudeAdjustment": False}),
    "posture_rawpitch": dict(extra_params={"pitchFilterTime": 0.0}),
    "posture_pf005": dict(extra_params={"pitchFilterTime": 0.05}),
    "posture_lin": dict(hook=linear_stance()),
    "posture_ik": dict(hook=stance_height_compensation()),
}

if __name__ == "__main__":
    print(HEADER)
    for n in (sys.argv[1:] or list(CANDIDATES)):
        run_posture(n, **CANDIDATES[n])
