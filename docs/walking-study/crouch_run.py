"""Crouched-walk experiments (no wall). Usage: python run.py NAME [json overrides]"""
import sys, json, math, time
sys.path.insert(0, '/work/main')
import numpy as np
from cosim.master import CosimConfig, Event, HeadingHold, run_cosim
from cosim.presets import REFLEXES, robot_with_contact
from cosim.scenarios import STRUCTURES
from cosim.planner import hip_for_knee
from cosim.contract import LEGS, posture_targets, joint_var, leg_var, OMEGA_STANCE, leg_length
from cosim.metrics import walk_summary, expected_speed
from cosim.robot import RobotParams

name = sys.argv[1]
cfg = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
knee = cfg.get("knee", 2.373)
hip = cfg.get("hip", hip_for_knee(RobotParams(), knee) if knee is not None else None)
mu = cfg.get("mu", 0.0225)
contact = cfg.get("contact", "hunt-crossley")
reflexes = dict(REFLEXES) if cfg.get("reflexes", True) else {}
for k in cfg.get("off", []):
    reflexes[k] = False
params = {**STRUCTURES["complete"], **reflexes, "mu": mu, **cfg.get("params", {})}
duration = cfg.get("duration", 14.0)
settle = cfg.get("settle", 5.0)
events = []
if knee is not None:
    events.append(Event(1.0, posture_targets(LEGS, hip, knee, 2.0), label="crouch"))
if "steer" in cfg:
    events.append(Event(cfg.get("steer_t", 5.0), {"steer": cfg["steer"]}, label="steer"))
robot = robot_with_contact(contact) if contact != "linear" else RobotParams()

diag_names = ["compensationPitch"] + [f"{l}.{f}" for l in LEGS for f in ("levellingOffset", "searchDepth", "amplitude", "amplitudeClamped")]
diag_names += [joint_var(l, "knee", "command") for l in LEGS] + [joint_var(l, "hip", "command") for l in LEGS]
diag_t, diag = [], []

def on_record(model, fmu, t):
    diag_t.append(t)
    diag.append([float(v) for v in fmu.get(diag_names)])

t0 = time.time()
res = run_cosim(CosimConfig(duration=duration, parameters=params, events=events, robot=robot,
                            heading=(HeadingHold() if cfg.get("hold", True) else None), progress=False), on_record=on_record)
wall = time.time() - t0
rec = res.record
exp = expected_speed(mu, OMEGA_STANCE)
s = walk_summary(rec, settle=settle, expected=exp)
D = np.array(diag); T = np.array(diag_t)
sel = T >= settle
col = {n: D[:, i] for i, n in enumerate(diag_names)}
lim = params.get("levellingLimit", 0.03)
depth = params.get("searchDepth", 0.025)
stance = rec.stack([leg_var(l, "stance") for l in LEGS])
rsel = rec.time >= settle
out = {
    "name": name, "cfg": cfg, "completed": res.completed, "fell_at": res.fell_at, "wall_s": wall,
    "summary": s,
    "comp_pitch_mean": float(np.mean(col["compensationPitch"][sel])),
    "pitch_mean": float(np.mean(rec["pitch"][rsel])),
    "roll_mean": float(np.mean(rec["roll"][rsel])), "roll_rms": float(np.sqrt(np.mean(rec["roll"][rsel] ** 2))),
    "trunk_z_mean": float(np.mean(rec["trunk.z"][rsel])),
    "lev_sat_share": float(np.mean([np.mean(np.abs(col[f"{l}.levellingOffset"][sel]) >= lim - 1e-6) for l in LEGS])),
    "lev_abs_mean": float(np.mean([np.mean(np.abs(col[f"{l}.levellingOffset"][sel])) for l in LEGS])),
    "search_at_depth_share": float(np.mean([np.mean(col[f"{l}.searchDepth"][sel] >= depth - 1e-6) for l in LEGS])),
    "search_mean": float(np.mean([np.mean(col[f"{l}.searchDepth"][sel]) for l in LEGS])),
    "amp_max": float(max(np.max(col[f"{l}.amplitude"][sel]) for l in LEGS)),
    "amp_mean": float(np.mean([np.mean(col[f"{l}.amplitude"][sel]) for l in LEGS])),
    "amp_clamped_share": float(np.mean([np.mean(col[f"{l}.amplitudeClamped"][sel]) for l in LEGS])),
    "knee_cmd_max": float(max(np.max(col[joint_var(l, "knee", "command")][sel]) for l in LEGS)),
    "knee_cmd_min": float(min(np.min(col[joint_var(l, "knee", "command")][sel]) for l in LEGS)),
    "hip_cmd_max": float(max(np.max(col[joint_var(l, "hip", "command")][sel]) for l in LEGS)),
    "hip_cmd_min": float(min(np.min(col[joint_var(l, "hip", "command")][sel]) for l in LEGS)),
    "knee_track_rms": float(np.sqrt(np.mean([(rec[joint_var(l, "knee", "angle")][rsel] - rec[joint_var(l, "knee", "commandIn")][rsel]) ** 2 for l in LEGS]))),
    "hip_track_rms": float(np.sqrt(np.mean([(rec[joint_var(l, "hip", "angle")][rsel] - rec[joint_var(l, "hip", "commandIn")][rsel]) ** 2 for l in LEGS]))),
    "leg_len_cmd": leg_length(0.35, 0.38, knee) if knee else None,
}
# per-leg foot x in stance (hip frame) & per-leg loaded share & slip
from cosim.gait import gait_metrics
g = gait_metrics(rec, settle=settle)
out["gait_per_leg"] = {k: v for k, v in g.items() if isinstance(v, (list, dict))} if isinstance(g, dict) else None
json.dump(out, open(f"/tmp/crouch/{name}.json", "w"), indent=1, default=float)
np.savez_compressed(f"/tmp/crouch/{name}.npz", T=T, D=D, names=np.array(diag_names), rec=rec.data, cols=np.array(rec.columns))
keys = ["speed_ratio", "steady_speed_m_s", "stance_loaded_share", "slip_per_stance_mean_m", "max_abs_roll_rad", "max_abs_pitch_rad", "lateral_drift_m", "cog_setback_m", "swing_clearance_min_m", "dragged_swings"]
print(name, "completed", res.completed, "fell", res.fell_at, f"wall {wall:.0f}s")
print({k: round(s[k], 4) if isinstance(s[k], float) else s[k] for k in keys})
print({k: round(v, 4) for k, v in out.items() if isinstance(v, float) and k != "wall_s"})
