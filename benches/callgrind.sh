#!/usr/bin/env bash
# Instructions per controller step under callgrind (valgrind), for this code and
# for commit c9ab64f (issue 11's "today"), in the same run: stable on a shared,
# noisy machine, where timings are not.
#
# Runs examples/callgrind_step.rs (one 1 ms step of two RK4 substeps plus the
# outputs, as benches/controller_step.rs) for N1 and N2 steps and divides the
# difference of the totals by N2 - N1, so that the set-up cancels out. The base
# is built from the same example file in a git worktree under target/.
# Writes results/controller_bench.json (or $1) and prints the figures, with the
# criterion time of the last `cargo bench --bench controller_step` if there is one.
set -euo pipefail
cd "$(dirname "$0")/.."
BASE=${BASE:-c9ab64f}
N1=1000
N2=3000
OUT=${1:-results/controller_bench.json}
GOAL_RATIO=2.5
# bindgen (through fmi-sys) needs libclang, as in the Makefile (the same values,
# so that a run from make and one from the shell share one build).
export LIBCLANG_PATH=${LIBCLANG_PATH:-$(ls -d "$PWD"/.venv/lib/python3*/site-packages/clang/native 2>/dev/null | head -n 1)}
export BINDGEN_EXTRA_CLANG_ARGS=${BINDGEN_EXTRA_CLANG_ARGS:--I$(gcc -print-file-name=include)}
command -v valgrind >/dev/null || { echo "valgrind is not installed (apt-get install valgrind)" >&2; exit 1; }
work=target/callgrind
mkdir -p "$work" "$(dirname "$OUT")"

cargo build --release --quiet --example callgrind_step
cp target/release/examples/callgrind_step "$work/step_head"

base_tree=$work/base-$BASE
if [ ! -x "$work/step_base" ] || [ "$(cat "$work/step_base.rev" 2>/dev/null)" != "$BASE" ]; then
    [ -d "$base_tree" ] || git worktree add --detach --quiet "$base_tree" "$BASE"
    cp examples/callgrind_step.rs "$base_tree/examples/"
    # Its own target directory: the base's dependencies may differ from ours.
    (cd "$base_tree" && cargo build --release --quiet --example callgrind_step)
    cp "$base_tree/target/release/examples/callgrind_step" "$work/step_base"
    echo "$BASE" >"$work/step_base.rev"
    git worktree remove --force "$base_tree"
fi

# Instructions of one run of N steps.
count() {
    valgrind --tool=callgrind --callgrind-out-file="$work/$1.$2.out" "$work/$1" "$2" 2>&1 |
        sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
per_step() {
    local a b
    a=$(count "$1" $N1)
    b=$(count "$1" $N2)
    echo $(( (b - a) / (N2 - N1) ))
}
head_ir=$(per_step step_head)
base_ir=$(per_step step_base)
rev=$(git rev-parse --short HEAD)
python3 - "$OUT" "$head_ir" "$base_ir" "$BASE" "$rev" "$GOAL_RATIO" <<'PYEOF'
import json
import pathlib
import sys

out, head, base, base_rev, rev, goal = sys.argv[1:]
head, base, goal = int(head), int(base), float(goal)
ratio = base / head
figures = {
    "benchmark": "controller: one 1 ms step (two RK4 substeps) + outputs, under callgrind",
    "instructions_per_step": head,
    "commit": rev,
    "base_commit": base_rev,
    "base_instructions_per_step": base,
    "ratio_base_over_this": round(ratio, 3),
    "goal_ratio": goal,
    "goal_met": ratio >= goal,
}
estimates = pathlib.Path("target/criterion/controller step 1 ms + outputs/new/estimates.json")
if estimates.exists():
    # The figure criterion prints: the slope of its linear sampling, else the mean.
    est = json.loads(estimates.read_text())
    typical = (est.get("slope") or est["mean"])["point_estimate"]
    figures["criterion_us"] = round(typical / 1000.0, 4)
    figures["goal_us"] = 0.5
with open(out, "w") as f:
    json.dump(figures, f, indent=2)
    f.write("\n")
print(f"controller step under callgrind: {head} instructions ({rev}), {base} at {base_rev}: "
      f"{ratio:.2f}x fewer (goal >= {goal}x: {'met' if ratio >= goal else 'not met'}) -> {out}")
PYEOF
