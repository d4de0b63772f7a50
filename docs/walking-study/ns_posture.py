"""Posture changes (compressed experiment 1, study/posture.py) on the non-sticky contact NS, raw pitch,
with the best flat-walk configuration (levelling + searching reflex + linear stance), bias compensation
on (the complete structure) and off."""
import sys

from study.hooks import compose, linear_stance
from study import nshooks as H
from study.nonsticky import NS
from study.posture import HEADER, run_posture

HOOK = compose(linear_stance(), H.legs(ik=False, level=True, search=True))
CASES = {
    "ns_posture_base": ({"pitchFilterTime": 0.0}, None),
    "ns_posture_Lsearchlin_bc": ({"pitchFilterTime": 0.0}, HOOK),
    "ns_posture_Lsearchlin": ({"pitchFilterTime": 0.0, "biasCompensation": False}, HOOK),
    "ns_posture_Lsearchlin_ff": ({"pitchFilterTime": 0.0, "biasCompensation": False},
                                 compose(linear_stance(), H.legs(ik=False, level=True, search=True, posture_ff=True))),
    "ns_posture_Lsearch1lin_ff": ({"pitchFilterTime": 0.0, "biasCompensation": False},
                                  compose(linear_stance(), H.legs(ik=False, level=True, search=True, search_early_only=True, posture_ff=True))),
    "ns_posture_level_bc": ({"pitchFilterTime": 0.0}, H.legs(ik=False, level=True)),
}

if __name__ == "__main__":
    print(HEADER)
    for n in sys.argv[1:] or list(CASES):
        p, hook = CASES[n]
        run_posture(n, p, hook, robot=NS)
