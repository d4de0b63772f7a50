"""Prints the markdown rows of every walk result in study/results (for FINDINGS.md)."""
import json
import sys
from pathlib import Path

from study.common import HEADER, row

names = sys.argv[1:]
res = {p.stem: json.load(open(p)) for p in sorted(Path("study/results").glob("*.json"))}
print(HEADER)
for n in (names or sorted(res)):
    if n in res and "setbacks_m" not in res[n]:
        print(row(res[n]))
