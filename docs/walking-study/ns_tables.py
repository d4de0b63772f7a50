"""Markdown tables of the non-sticky-contact study from study/results/ns_*.json."""
import json
import sys
from pathlib import Path

from study.common import HEADER, RESULTS, row

CASES = ("default", "A010", "A020", "T08", "T14", "trot_T08", "torque", "duty08")

if __name__ == "__main__":
    print(HEADER)
    for v in sys.argv[1:]:
        for c in CASES:
            p = RESULTS / f"ns_{v}_{c}.json"
            if not p.exists():
                continue
            o = json.loads(p.read_text())
            if "speed_ratio" not in o:
                print(f"| {o['name']} | diverged (joint angle out of range) | | | | | | | | | |")
            else:
                print(row(o))
