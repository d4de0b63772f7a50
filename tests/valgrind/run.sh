#!/usr/bin/env bash
# valgrind memcheck of a short fmpy run of the packaged FMU (tests/valgrind/fmu_run.py).
#
# Fails if any memcheck error, or any definitely or indirectly lost block, has a frame in
# QuadrupedCpg.so. Python's and the libraries' own reports are ignored (they are not the FMU's),
# so no suppression file has to follow Python's versions. Needs target/fmu/QuadrupedCpg.fmu
# (make fmu) and valgrind (apt-get install valgrind).
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=${PY:-.venv/bin/python}
command -v valgrind >/dev/null || { echo "valgrind is not installed (apt-get install valgrind)" >&2; exit 1; }
[ -f target/fmu/QuadrupedCpg.fmu ] || { echo "target/fmu/QuadrupedCpg.fmu is missing: run make fmu" >&2; exit 1; }
out=target/valgrind
mkdir -p "$out"
start=$(date +%s)
PYTHONMALLOC=malloc valgrind --tool=memcheck --leak-check=full --show-leak-kinds=definite,indirect \
    --errors-for-leak-kinds=definite,indirect --num-callers=40 \
    --xml=yes --xml-file="$out/memcheck.xml" --log-file="$out/valgrind.log" \
    "$PY" tests/valgrind/fmu_run.py
"$PY" - "$out/memcheck.xml" "$(( $(date +%s) - start ))" <<'PYEOF'
import sys
import xml.etree.ElementTree as ET

root = ET.parse(sys.argv[1]).getroot()
errors = root.findall("error")
ours = []
for e in errors:
    objs = [f.findtext("obj") or "" for f in e.iter("frame")]
    if any("QuadrupedCpg.so" in o for o in objs):
        fns = [f.findtext("fn") or "?" for f in e.iter("frame")][:8]
        ours.append(f"{e.findtext('kind')}: {e.findtext('what') or e.findtext('xwhat/text')}\n    " + "\n    ".join(fns))
print(f"valgrind memcheck: {len(errors)} reports in the whole process, {len(ours)} from QuadrupedCpg.so "
      f"({sys.argv[2]} s)")
if ours:
    print("\n".join(ours))
    sys.exit(1)
PYEOF
