"""The trunk's response to a fixed steer, crouched and standing (docs/traversal.md, "The heading hold in the
traversal"): 16 s walks with the walking controller in the traversal's crouch parts, A 0.10 rad, no heading hold;
from 1 s the legs crouch over 3 s to the plan's posture for a hole of --hole-height (none for standing), at 6 s
``steer`` is set; the yaw rate and the sideways velocity in the trunk's frame are fitted over t >= 8 s.

    .venv/bin/python studies/steer_response.py [--hole-height 0.5] [--steer -0.2,0,0.2] [--standing]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from cosim.coupling.master import CosimConfig, Event, run_cosim  # noqa: E402
from cosim.experiments.planner import Obstacle, PlannerSettings, plan_traversal  # noqa: E402
from cosim.experiments.scenarios import STRUCTURES, TRAVERSAL_PARAMETERS  # noqa: E402
from cosim.fmi.contract import LEGS, posture_targets  # noqa: E402


def response(steer: float, crouch: tuple[float, float] | None) -> dict:
    """The fitted response to ``steer`` with the legs crouched to (hip, knee) rad, or standing (None)."""
    events = [Event(1.0, posture_targets(LEGS, *crouch, 3.0), label="crouch")] if crouch else []
    events.append(Event(6.0, {"steer": steer}, label="steer"))
    config = CosimConfig(duration=16.0, scenario="traverse", parameters={**STRUCTURES["complete"],
                                                                         **TRAVERSAL_PARAMETERS},
                         events=events, progress=False)
    r = run_cosim(config).record
    t = r.time
    late = t >= 8.0
    vx = np.polyfit(t[late], r["trunk.x"][late], 1)[0]
    vy = np.polyfit(t[late], r["trunk.y"][late], 1)[0]
    yaw_rate = np.polyfit(t[late], r["yaw"][late], 1)[0]
    return {"steer": steer, "forward_m_s": vx, "yaw_rate_rad_s": yaw_rate,
            "sideways_m_s": vy - vx * float(np.mean(r["yaw"][late]))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hole-height", type=float, default=0.5, help="m, the hole whose crouch is taken (default 0.5)")
    ap.add_argument("--steer", default="-0.2,0,0.2", help="the steer values, comma-separated (default -0.2,0,0.2)")
    ap.add_argument("--standing", action="store_true", help="do not crouch")
    args = ap.parse_args(argv)
    plan = plan_traversal(Obstacle(hole_height=args.hole_height), mu=TRAVERSAL_PARAMETERS["mu"],
                          settings=PlannerSettings(margins="fixed"))
    crouch = None if args.standing else (plan.crouch_hip, plan.crouch_knee)
    posture = "standing" if args.standing else f"crouched (hip height {plan.crouch_hip_height:.3f} m)"
    print("| posture | steer | yaw rate (rad/s) | sideways, trunk frame (mm/s) | forward (m/s) |")
    print("|---|---|---|---|---|")
    for s in (float(v) for v in args.steer.split(",")):
        r = response(s, crouch)
        print(f"| {posture} | {s:+.2f} | {r['yaw_rate_rad_s']:+.4f} | {r['sideways_m_s'] * 1e3:+.1f} | "
              f"{r['forward_m_s']:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
