"""Posture changes while walking (experiment 1 compressed into 13 s): the COG's setback
(drop below its running maximum) in each transition, per candidate.

Events (transition time 2 s): bend front legs to knee 1.9 rad at 3 s, hind at 5.5 s,
extend front at 8 s, extend hind at 10.5 s; complete structure (RBC + eq. 8), heading hold.
"""
import json
import sys

import numpy as np

from cosim.master import Event
from cosim.model import RobotParams
from cosim.records import Record
from cosim.scenarios import STRUCTURES, cog_study_events
from cosim import gait
from study.common import RESULTS, RUNS, gait_params, run_case

TIMES = (3.0, 5.5, 8.0, 10.5)
T_TR = 2.0
DURATION = 13.0


def events(robot, times=TIMES):
    return cog_study_events(robot, transition_time=T_TR, times=times)


def setbacks(rec: Record, times=TIMES):
    t, x = rec.time, rec["cog.x"]
    return [gait.cog_setback(t, x, te, te + T_TR + 0.5) for te in times]


def run_posture(name, extra_params=None, hook=None, robot=None):
    robot = robot or RobotParams()
    params = {**gait_params("walk", 1.0, 0.75, 0.15), **STRUCTURES["complete"], **(extra_params or {})}
    o = run_case(name, params, robot=robot, duration=DURATION, events=events(robot), hook_factory=hook)
    rec = Record.from_csv(RUNS / name / "record.csv")
    sb = setbacks(rec)
    t = rec.time
    x = rec["cog.x"]
    pre = (t >= 1.5) & (t <= TIMES[0])
    v_pre = np.polyfit(t[pre], x[pre], 1)[0]
    x_ref = x[pre][0] + v_pre * (t - t[pre][0])
    fwd = x - x_ref
    sel = t >= TIMES[0]
    o.update(setbacks_m=sb, max_setback_m=max(sb), speed_pre_m_s=float(v_pre),
             forward_rms_m=float(np.sqrt(np.mean(fwd[sel] ** 2))), forward_end_m=float(fwd[-1]),
             pitch_min=float(rec["pitch"].min()), pitch_max=float(rec["pitch"].max()))
    with open(RESULTS / f"{name}.json", "w") as f:
        json.dump(o, f, indent=1, default=float)
    print(f"| {name} | " + " | ".join(f"{100 * s:.1f}" for s in sb)
          + f" | {100 * o['forward_rms_m']:.0f} cm | {100 * o['forward_end_m']:+.0f} cm | {o['pitch_min']:+.2f}/{o['pitch_max']:+.2f} "
          f"| {100 * o['loaded_share']:.0f} % | {o['slip_mm_mean']:.0f} mm | {'' if o['completed'] else 'FELL'} |", flush=True)
    return o


HEADER = ("| case | setback bend front (cm) | bend hind | extend front | extend hind | forward RMS vs pre-speed line | forward at end | pitch min/max | loaded | slip | |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|")

if __name__ == "__main__":
    print(HEADER)
    run_posture(sys.argv[1] if len(sys.argv) > 1 else "posture_base")
