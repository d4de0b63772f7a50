"""Baseline: the issue's table on the current code (12 s walks, position mode, heading hold)."""
from study.common import HEADER, gait_params, row, run_case

CASES = {
    "base_default": gait_params("walk", 1.0, 0.75, 0.15),
    "base_A010": gait_params("walk", 1.0, 0.75, 0.10),
    "base_A020": gait_params("walk", 1.0, 0.75, 0.20),
    "base_T08": gait_params("walk", 0.8, 0.75, 0.15),
    "base_trot_T08": gait_params("trot", 0.8, 0.5, 0.15),
}

if __name__ == "__main__":
    import sys
    names = sys.argv[1:] or list(CASES)
    print(HEADER)
    for n in names:
        print(row(run_case(n, CASES[n])), flush=True)
