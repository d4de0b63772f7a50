"""Trials toward a forward bound (issue 22), measured in position mode (torque mode with ``servo_kp``):
the FMU's commands reshaped in Python before they reach the servos, so that an idea is measured before
it is built into the FMU. None of the shapes is in the FMU; docs/walking.md ("The bound and the pace") gives
what they did. The search that found the walking controller's bound set (studies/bound_search.py) runs its
candidates through :func:`run_trial` too.

Each run: a bound on the default floor, position mode, the heading hold, A 0.15 rad, the walking controller
without its bound set and with the trot's two parts, 10 s by default, its figures over t >= 2 s. The shapes
(per run, any together):

* ``reach`` s: a swing hip that reaches its anterior extreme at the share s of the swing and holds it
  (x' = r cos(pi (1 - min(1, p/s))), p the swing's progress by the oscillator's phase), so that a foot
  landing early is no longer swinging forward;
* ``push`` rad: a stance push-off, the knee extended by up to ``push`` over the stance's last 40 % (from
  the share ``push_from``, default 0.6; the leg lengthens by about 0.18 m/rad), launching the end that lifts
  next;
* ``front_hip``, ``hind_hip`` rad: the front (hind) legs' hip medium values moved by this (negative: the
  feet back, positive: forward);
* ``kp``, ``kd``: a stance-hip attitude servo, hip += kp * pitch + kd * pitch rate;
* ``front_lift`` (p, rad): the front legs lift off early, the knee flexed by the angle from the share p of
  their stance on (and the flexion carried into the first 40 % of the swing): a shorter front stance;
* ``servo_kp`` N m/rad: torque mode with the FMU's PD gain ``kp`` at this (its ``kd`` scaled by the root of
  the ratio), softer joints in stance; the shapes then act on the PD torques.

And per run: ``fmu`` (FMU parameters over the above), ``torque`` (torque mode at the FMU's gains), ``hold``
(the heading hold's gains, :class:`HeadingHold` keywords) or ``no_heading``.

    .venv/bin/python studies/bound_trials.py [--duration 10] [--out results/bound-trials] [--only INDEX]

Each trial's record and settings go to OUT/trial-<index>/.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from cosim.analysis.metrics import expected_speed, walk_summary  # noqa: E402
from cosim.coupling import master  # noqa: E402
from cosim.coupling.controllers import BOUND, BOUND_CROUCH, TROT  # noqa: E402
from cosim.coupling.master import CosimConfig, HeadingHold, run_cosim, save_result  # noqa: E402
from cosim.experiments.presets import DEFAULT_CONTACT, robot_with_contact  # noqa: E402
from cosim.fmi.contract import FRONT_LEGS, GAITS, HIND_LEGS, LEGS, STANDING_HIP, gait_frequencies, joint_var  # noqa: E402
from cosim.fmi.description import DEFAULT_FMU, read_variables, start_value  # noqa: E402
from cosim.fmi.fmu import ControllerFmu  # noqa: E402

MU = 0.0225  #: rad², A 0.15 rad
#: the walking controller's bound additions (the set and, below T 0.5 s, the crouch) at the FMU's defaults
WITHOUT_BOUND_SET = {name: start_value(read_variables(DEFAULT_FMU), name) for name in {**BOUND, **BOUND_CROUCH}}
PUSH_FROM = 0.6  #: the push-off's start, as a share of the stance


class ShapedFmu(ControllerFmu):
    """The FMU with its hip and knee angle commands (and their rates) reshaped per :data:`SHAPE`."""

    shape: dict = {}

    def commands(self):
        cmd, rate, tau = super().commands()
        s = self.shape
        cmd0, rate0 = cmd.copy(), rate.copy()
        d = dict(zip(self.diagnostic_names, self.diagnostics()))
        w_swing, w_stance = s["omega_swing"], s["omega_stance"]
        pitch = prate = 0.0
        if s.get("kp") or s.get("kd"):
            pitch = self.get(["pitch"])[0]
            prate = 0.0 if getattr(self, "_pitch", None) is None else (pitch - self._pitch) / s["step"]
            self._pitch = pitch
        for i, leg in enumerate(LEGS):
            x, z = d[f"{leg}.x"], d[f"{leg}.z"]
            hip, knee = 2 * i, 2 * i + 1
            phi = math.atan2(z, x)
            if z < 0 and s.get("reach", 1.0) < 1.0:  # swing: phi from -pi to 0, x from -r to r
                r, p = math.hypot(x, z), (phi + math.pi) / math.pi
                q = min(1.0, p / s["reach"])
                cmd[hip] += r * math.cos(math.pi * (1 - q)) - x
                shaped = r * (w_swing / s["reach"]) * math.sin(math.pi * (1 - q)) if q < 1 else 0.0
                rate[hip] += shaped + r * w_swing * math.sin(phi)
            if z >= 0:
                cmd[hip] += s.get("kp", 0.0) * pitch + s.get("kd", 0.0) * prate
            lift = s.get("front_lift") if leg in FRONT_LEGS else None
            if lift is not None:
                start, flex = lift
                if z >= 0 and phi / math.pi > start:
                    f = min(1.0, (phi / math.pi - start) / 0.1)
                    cmd[knee] += flex * f
                    rate[knee] += flex / 0.1 * w_stance / math.pi if f < 1.0 else 0.0
                elif z < 0 and (phi + math.pi) / math.pi < 0.4:
                    cmd[knee] += flex * (1 - (phi + math.pi) / math.pi / 0.4)
                    rate[knee] -= flex / 0.4 * w_swing / math.pi
                continue  # a front leg that lifts early has no push-off
            if z >= 0:
                p = phi / math.pi
                start = s.get("push_from", PUSH_FROM)
                if s.get("push", 0.0) > 0 and p > start:
                    cmd[knee] -= s["push"] * (p - start) / (1 - start)
                    rate[knee] -= s["push"] / (1 - start) * w_stance / math.pi
        if "servo_kp" in s:  # torque mode: the FMU's PD law on the reshaped commands, within its limit
            tau = np.clip(tau + s["servo_kp"] * (cmd - cmd0) + s["servo_kd"] * (rate - rate0),
                          -s["torque_limit"], s["torque_limit"])
        return cmd, rate, tau


def run_trial(args: tuple) -> dict:
    index, trial, duration, out = args
    freqs = gait_frequencies(trial["period_s"], trial["duty"])
    # the walking controller without its bound set (the set's values at the FMU's defaults), with the trot's parts
    params = {"gait": GAITS["bound"], "mu": MU, **freqs, **WITHOUT_BOUND_SET, **TROT}
    if trial.get("front_hip"):
        params.update({joint_var(leg, "hip", "target"): STANDING_HIP + trial["front_hip"] for leg in FRONT_LEGS})
    params.update(trial.get("fmu", {}))
    if trial.get("hind_hip"):
        params.update({joint_var(leg, "hip", "target"): STANDING_HIP + trial["hind_hip"] for leg in HIND_LEGS})
    shape = {**trial, "omega_swing": freqs["omegaSwing"], "omega_stance": freqs["omegaStance"], "step": 1e-3}
    if "servo_kp" in trial:
        variables = read_variables(DEFAULT_FMU)
        kd = start_value(variables, "kd") * math.sqrt(trial["servo_kp"] / start_value(variables, "kp"))
        params.update(kp=trial["servo_kp"], kd=kd)
        shape.update(servo_kd=kd, torque_limit=start_value(variables, "torqueLimit"))
    ShapedFmu.shape = shape
    master.ControllerFmu = ShapedFmu  # the master builds its FMU by this name
    hold = None if trial.get("no_heading") else HeadingHold(**trial.get("hold", {}))
    config = CosimConfig(duration=duration, mode="torque" if "servo_kp" in trial or trial.get("torque") else "position",
                         fmu_path=DEFAULT_FMU, parameters=params,
                         robot=robot_with_contact(DEFAULT_CONTACT),
                         heading=hold, progress=False,
                         controller="walking")
    result = run_cosim(config)
    if out:
        save_result(result, Path(out) / f"trial-{index:02d}")
    s = walk_summary(result.record, expected=expected_speed(MU, freqs["omegaStance"]))
    return {**trial, "fell_at_s": result.fell_at, "speed_ratio": s["speed_ratio"],
            "max_abs_pitch_rad": s["max_abs_pitch_rad"], "swing_loaded_share": s["swing_loaded_share"]}


def cycle_table(record, settle: float = 3.0, bins: int = 20) -> str:
    """The stride cycle averaged over t >= settle, by LF's commanded touch-downs (phase 0): the trunk's
    forward speed, pitch, the front and hind pairs' normal and forward ground forces, and LF's and LH's foot
    ahead of its hip (m, world x; the hips ±half the trunk's length from its centre)."""
    import numpy as np

    from cosim.fmi.contract import HIND_LEGS, default

    t = record.time
    half = default("hipHalfLength")
    stance = record[f"{LEGS[0]}.stance"] > 0.5
    rises = t[1:][stance[1:] & ~stance[:-1]]
    phase = np.full_like(t, np.nan)
    for a, b in zip(rises[:-1], rises[1:]):
        sel = (t >= a) & (t < b)
        phase[sel] = (t[sel] - a) / (b - a)
    vx = np.gradient(record["trunk.x"], t)
    pair = {name: legs for name, legs in (("front", FRONT_LEGS), ("hind", HIND_LEGS))}
    lines = ["| phase | forward speed | pitch | front N, forward | hind N, forward | LF foot ahead of hip | "
             "LH foot ahead of hip |", "|" + "---|" * 7]
    for k in range(bins):
        sel = (t >= settle) & (phase >= k / bins) & (phase < (k + 1) / bins)
        c = np.cos(record["pitch"][sel])
        forces = {n: (sum(record[f"{leg}.footForce"][sel] for leg in legs).mean(),
                      sum(record[f"{leg}.footForce.x"][sel] for leg in legs).mean()) for n, legs in pair.items()}
        lf = (record[f"{FRONT_LEGS[0]}.foot.x"][sel] - record["trunk.x"][sel] - half * c).mean()
        lh = (record[f"{HIND_LEGS[0]}.foot.x"][sel] - record["trunk.x"][sel] + half * c).mean()
        lines.append(f"| {k / bins:.2f} | {vx[sel].mean():+.2f} m/s | {record['pitch'][sel].mean():+.3f} | "
                     f"{forces['front'][0]:.0f}, {forces['front'][1]:+.0f} | {forces['hind'][0]:.0f}, "
                     f"{forces['hind'][1]:+.0f} | {lf:+.3f} | {lh:+.3f} |")
    return "\n".join(lines)


#: the trials of docs/walking.md: each shape alone, then together, at duty 0.5
TRIALS = tuple(
    {"period_s": period, "duty": 0.5, **shape}
    for period in (0.5, 0.6, 0.8)
    for shape in ({}, {"reach": 0.4}, {"push": 0.4}, {"reach": 0.4, "push": 0.4},
                  {"reach": 0.4, "push": 0.4, "front_hip": -0.2},
                  {"reach": 0.4, "push": 0.4, "front_hip": -0.2, "kp": 0.5, "kd": 0.05})
) + tuple({"period_s": period, "duty": duty, "reach": 0.4, "push": 0.4, "front_hip": -0.2}
          for period in (0.4, 0.8) for duty in (0.4, 0.6)
) + tuple({"period_s": 0.8, "duty": duty, "reach": 0.4, "push": 0.4, "front_hip": front}
          for duty in (0.5, 0.6) for front in (-0.3, -0.4)
) + tuple({"period_s": period, "duty": 0.5, "reach": 0.4, "push": 0.4, "front_hip": -0.2, "front_lift": (start, 0.5)}
          for period in (0.6, 0.8) for start in (0.4, 0.6)
) + tuple({"period_s": period, "duty": 0.5, "reach": 0.4, "push": 0.4, "front_hip": -0.2, "servo_kp": kp}
          for period in (0.6, 0.8) for kp in (5000.0, 1500.0, 600.0))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=10.0, help="s per run (default 10)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "bound-trials", help="rows.json goes here")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: the cores)")
    ap.add_argument("--only", type=int, action="append", help="only the trial of this index (repeatable)")
    ap.add_argument("--cycle", type=int, help="print the stride cycle of this trial's saved record and stop")
    args = ap.parse_args(argv)
    if args.cycle is not None:
        from cosim.coupling.records import Record

        print(cycle_table(Record.from_csv(args.out / f"trial-{args.cycle:02d}" / "record.csv")))
        return 0
    jobs = [(i, t, args.duration, args.out) for i, t in enumerate(TRIALS) if not args.only or i in args.only]
    # one process per run: each sets the class-level shape
    with ProcessPoolExecutor(args.workers, max_tasks_per_child=1) as pool:
        rows = list(pool.map(run_trial, jobs))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "rows.json").write_text(json.dumps(rows, indent=2))
    print("| T, duty | shape | speed | largest \\|pitch\\| | swing loaded |\n|---|---|---|---|---|")
    for r in rows:
        shape = ", ".join(f"{k} {r[k]:g}" for k in ("reach", "push", "front_hip", "kp", "kd", "servo_kp")
                          if k in r) or "none"
        if "front_lift" in r:
            shape += f", front_lift {r['front_lift'][0]:g} / {r['front_lift'][1]:g} rad"
        speed = f"{r['speed_ratio']:+.2f}" if r["fell_at_s"] is None else f"falls at {r['fell_at_s']:.1f} s"
        print(f"| {r['period_s']:g} s, {r['duty']:g} | {shape} | {speed} | {r['max_abs_pitch_rad']:.2f} rad | "
              f"{r['swing_loaded_share'] * 100:.0f} % |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
