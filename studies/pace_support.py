"""The pace on this robot, measured (docs/walking.md, "The bound and the pace").

Each row is one closed-loop pace on the default floor, position mode, the heading hold, A 0.15 rad, the
walking controller with the trot's two parts (cosim.coupling.controllers.TROT), its figures over
t >= 2 s: the speed as a share of the kinematic speed, the largest |roll|, and how it stands
(cosim.analysis.side_support): the time on one side's feet alone, on both sides, on none; the COG's
distance from the loaded side's line; the roll acceleration toward the free side, and the load then over
the weight. The rows run on a process pool; the table prints as markdown, and one run's roll and loaded
sides are drawn.

    .venv/bin/python studies/pace_support.py [--duration 20] [--out results/pace-support]
        [--figure docs/gaits/pace-roll.png]
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from cosim.analysis.metrics import expected_speed, walk_summary  # noqa: E402
from cosim.analysis.plots import plot_side_support  # noqa: E402
from cosim.analysis.side_support import side_support  # noqa: E402
from cosim.coupling.controllers import TROT  # noqa: E402
from cosim.coupling.master import CosimConfig, HeadingHold, run_cosim, save_result  # noqa: E402
from cosim.experiments.presets import DEFAULT_CONTACT, robot_with_contact  # noqa: E402
from cosim.fmi.contract import GAITS, gait_frequencies  # noqa: E402
from cosim.fmi.description import DEFAULT_FMU  # noqa: E402

#: (period s, duty factor); the shortest periods at duty 0.7 are too stiff for the FMU's internal step
ROWS = tuple((period, duty) for period in (0.3, 0.35, 0.4, 0.45, 0.5) for duty in (0.5, 0.6))
#: the row drawn, and the window
FIGURE_ROW, FIGURE_WINDOW = (0.4, 0.6), (10.0, 12.0)
MU = 0.0225  #: rad², A 0.15 rad


def run_row(args: tuple) -> dict:
    (period, duty), duration, out = args
    params = {"gait": GAITS["pace"], "mu": MU, **gait_frequencies(period, duty), **TROT}
    config = CosimConfig(duration=duration, mode="position", fmu_path=DEFAULT_FMU, parameters=params,
                         robot=robot_with_contact(DEFAULT_CONTACT), heading=HeadingHold(), progress=False,
                         controller="walking")
    result = run_cosim(config)
    summary = walk_summary(result.record, expected=expected_speed(MU, params["omegaStance"]))
    folder = Path(out) / f"T{period:g}-duty{duty:g}"
    save_result(result, folder)
    row = {"period_s": period, "duty": duty, "fell_at_s": result.fell_at, "speed_ratio": summary["speed_ratio"],
           "max_abs_roll_rad": summary["max_abs_roll_rad"], "max_abs_pitch_rad": summary["max_abs_pitch_rad"],
           **side_support(result.record).to_dict()}
    (folder / "summary.json").write_text(json.dumps({**summary, **row}, indent=2))
    return row


def markdown(rows: list[dict]) -> str:
    lines = ["| T, duty | speed | largest \\|roll\\| | one side alone, both, none | COG from the support line, "
             "median (least) | roll acceleration toward the free side | load / weight on one side |",
             "|" + "---|" * 7]
    for r in rows:
        speed = f"{r['speed_ratio']:+.2f}" if r["fell_at_s"] is None else f"falls at {r['fell_at_s']:.1f} s"
        lines.append(
            f"| {r['period_s']:g} s, {r['duty']:g} | {speed} | {r['max_abs_roll_rad']:.2f} rad | "
            f"{r['one_side_share'] * 100:.0f} %, {r['both_sides_share'] * 100:.0f} %, "
            f"{r['airborne_share'] * 100:.0f} % | {r['cog_offset_median_m']:.2f} m ({r['cog_offset_min_m']:.2f} m) | "
            f"{r['roll_acceleration_toward_free_rad_s2']:.1f} rad/s² | {r['one_side_load_over_weight']:.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=20.0, help="s per run (default 20)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "pace-support", help="records and summaries")
    ap.add_argument("--figure", type=Path, default=ROOT / "docs" / "gaits" / "pace-roll.png",
                    help="the roll and loaded sides of the run T 0.4 s, duty 0.6")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: the cores)")
    args = ap.parse_args(argv)
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run_row, [(row, args.duration, args.out) for row in ROWS]))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "rows.json").write_text(json.dumps(rows, indent=2))
    from cosim.coupling.records import Record

    period, duty = FIGURE_ROW
    record = Record.from_csv(args.out / f"T{period:g}-duty{duty:g}" / "record.csv")
    plot_side_support(record, args.figure, FIGURE_WINDOW,
                      title=f"pace, T {period:g} s, duty {duty:g}: roll and the loaded side")
    print(markdown(rows))
    print(f"wrote {args.out / 'rows.json'}, {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
