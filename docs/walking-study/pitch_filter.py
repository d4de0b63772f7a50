"""Bias compensation's pitch filter: the raw pitch (paper, pitchFilterTime 0) and shorter filters
against the default two-stage 0.25 s low-pass, on the baseline gaits."""
import sys

from study.baseline import CASES as GAITS_
from study.common import HEADER, row, run_case

if __name__ == "__main__":
    taus = [float(a[2:]) for a in sys.argv[1:] if a.startswith("--")] or [0.0]
    names = [a for a in sys.argv[1:] if not a.startswith("--")] or list(GAITS_)
    print(HEADER)
    for tau in taus:
        for g in names:
            name = g.replace("base", f"pf{tau:g}")
            print(row(run_case(name, {**GAITS_[g], "pitchFilterTime": tau})), flush=True)
