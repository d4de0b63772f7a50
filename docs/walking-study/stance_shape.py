"""Stance sweep shape: linear (constant foot speed) vs the CPG's cosine, with/without the height IK."""
import sys

from study.baseline import CASES as GAITS_
from study.common import HEADER, row, run_case
from study.hooks import compose, linear_stance, stance_height_compensation

VARIANTS = {
    "lin": linear_stance(),
    "lin_ik": compose(linear_stance(), stance_height_compensation()),
}

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    variants = [a[2:] for a in sys.argv[1:] if a.startswith("--")] or list(VARIANTS)
    print(HEADER)
    for gname in (args or list(GAITS_)):
        for v in variants:
            name = gname.replace("base", v)
            print(row(run_case(name, GAITS_[gname], hook_factory=VARIANTS[v])), flush=True)
