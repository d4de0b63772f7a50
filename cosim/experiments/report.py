"""The Markdown report of the paper's experiments (``results/report.md``)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional, Sequence

from ..fmi.contract import STANDING_HIP_HEIGHT
from .scenarios import STAND_TOLERANCE


def _fmt(v, digits: int = 4) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isinf(v):
            return "∞"
        return f"{v:.{digits}f}"
    return str(v)


def _table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


#: Experiment 1's goals for the complete approach (issue 23): m RMS from the preset height and from the
#: constant-speed line, and the largest step back
COG_GOALS = {"height_rms_m": 0.007, "forward_rms_m": 0.03, "setback_max_m": 0.01}

#: The walking goals of the project (issue 9): stance loaded share, slip per stance (m), speed ratio band.
GAIT_GOALS = {"stance_loaded_share": 0.90, "slip_per_stance_mean_m": 0.005, "speed_ratio": (0.9, 1.1)}


def _gait_section(gait: dict, paper: Optional[dict] = None) -> list[str]:
    """The default walk's section; ``paper``: the same walk with the paper's CPG, beside it."""
    s, legs = gait["summary"], gait["legs"]
    lo, hi = GAIT_GOALS["speed_ratio"]
    goals = [
        ("stance loaded ≥ 90 % of the commanded stance", s["stance_loaded_share"] >= GAIT_GOALS["stance_loaded_share"],
         f"{s['stance_loaded_share'] * 100:.0f} %"),
        ("mean slip ≤ 5 mm per stance", s["slip_per_stance_mean_m"] <= GAIT_GOALS["slip_per_stance_mean_m"],
         f"{s['slip_per_stance_mean_m'] * 1e3:.1f} mm"),
        ("speed within ±10 % of 2·L·sin(A)/T_stance", lo <= s["speed_ratio"] <= hi,
         f"{s['speed_ratio']:.2f} × {s['expected_speed_m_s']:.3f} m/s"),
    ]
    beside = [] if paper is None else [
        "The same walk with the paper's CPG (`--controller paper`, `walk_paper/`), on the same floor:", "",
        _table(["controller", "speed / kinematic", "stance loaded", "slip/stance (mm)", "lateral drift (m)",
                "max \\|pitch\\| (rad)", "max \\|roll\\| (rad)", "fell at (s)"],
               [[name, r["summary"]["speed_ratio"], r["summary"]["stance_loaded_share"],
                 r["summary"]["slip_per_stance_mean_m"] * 1e3, r["summary"]["lateral_drift_m"],
                 r["summary"]["max_abs_pitch_rad"], r["summary"]["max_abs_roll_rad"], r["summary"]["fell_at_s"]]
                for name, r in (("walking", gait), ("paper", paper))]), ""]
    return ["## The walk's gait (the FMU's walk, the walking controller, heading hold)", "",
            "Commanded stance (the CPG's z > 0) beside measured contact (ground normal force > 5 N); "
            "slip is the travel of the foot sphere's material point at the contact while loaded (the sphere's "
            "rolling excluded: the geometric contact point, centre − r·ẑ, moves by r·Δθ as the shank turns over a "
            "foot that does not slide).", "",
            "![footfall diagram](walk/footfall.png)", "",
            _table(["leg", "stance loaded", "statically loadable", "slip/stance (mm)",
                    "contact point's travel, rolling included (mm)", "swing clearance min (mm)",
                    "touch-down delay (s)", "lift-off delay (s)", "duty commanded", "duty measured"],
                   [[leg, g["loaded_stance_share"], g["static_loaded_share"], g["slip_mean"] * 1e3,
                     g["contact_travel_mean"] * 1e3, g["clearance_min"] * 1e3, g["touchdown_delay"],
                     g["liftoff_delay"], g["duty_commanded"], g["duty_measured"]]
                    for leg, g in legs.items()]), "",
            *[f"- Goal: {name}: {'met' if ok else 'not met'} ({value})." for name, ok, value in goals],
            f"- Statics (`cosim/analysis/support.py`): with the feet where they stood and the COG where it was, a "
            f"rigid trunk could load the commanded stance {s['static_loaded_share'] * 100:.0f} % of the time (a foot "
            f"whose static load is below 5 N is unloaded by geometry, not by the controller); support margin (the "
            f"COG's distance inside the support polygon) mean {s['support_margin_mean_m'] * 100:.1f} cm, "
            f"min {s['support_margin_min_m'] * 100:.1f} cm.",
            f"- Lateral drift {s['lateral_drift_m']:.3f} m, |pitch| ≤ {s['max_abs_pitch_rad']:.3f} rad, "
            f"|roll| ≤ {s['max_abs_roll_rad']:.3f} rad, COG setback {s['cog_setback_m'] * 100:.1f} cm.", "",
            *beside]


def _cog_section(cog: dict, folder: str, plant: str, level: str = "##",
                 title: str = "Experiment 1: COG adjustment with the control structures (Figs. 4–5)") -> list[str]:
    """Experiment 1's section: the figures in ``folder``, the table, the goals and the findings."""
    parts = [f"{level} {title}", "",
             f"On {plant}. "
             "Walking, the front legs bend, then the hind legs, then the front and the hind legs extend again; "
             "each structure of the paper (and, where run, each with the contact feedback into the CPG). "
             "Reference height: the COG height of the posture the medium values ask for "
             "(leg kinematics and masses); "
             "reference forward position: the constant-speed line of the walk before the modulation. "
             "Errors from the start of the modulation to the end.", "",
             f"![Fig. 4]({folder}/fig4_hip_signals.png)", "", f"![Fig. 5]({folder}/fig5_cog.png)", "",
             _table(["structure", "height RMS (m)", "height max (m)", "forward RMS (m)", "forward max (m)",
                     "COG RMS (m)", "setback max (m)", "pitch min (rad)", "pitch max (rad)", "completed"],
                    [[name, m["height_rms_m"], m["height_max_m"], m["forward_rms_m"], m["forward_max_m"],
                      m["cog_rms_m"], m["setback_max_m"], m["pitch_min_rad"], m["pitch_max_rad"],
                      m["completed"]]
                     for name, m in cog.items()]), ""]
    if "basic" in cog and "complete" in cog:
        b, c = cog["basic"], cog["complete"]
        goal_h = c["height_rms_m"] <= COG_GOALS["height_rms_m"]
        goal_x = c["forward_rms_m"] <= COG_GOALS["forward_rms_m"]
        goal_s = c["setback_max_m"] <= COG_GOALS["setback_max_m"]
        ratio_h = b["height_rms_m"] / max(c["height_rms_m"], 1e-12)
        ratio_x = b["forward_rms_m"] / max(c["forward_rms_m"], 1e-12)
        parts += [f"- Goal: complete approach within {COG_GOALS['height_rms_m'] * 100:g} cm RMS of the reference "
                  f"height: {'met' if goal_h else 'not met'} ({c['height_rms_m'] * 100:.2f} cm).",
                  f"- Goal: complete approach within {COG_GOALS['forward_rms_m'] * 100:g} cm RMS of the "
                  f"constant-speed line: {'met' if goal_x else 'not met'} (RMS {c['forward_rms_m'] * 100:.2f} cm, "
                  f"max {c['forward_max_m'] * 100:.2f} cm).",
                  f"- Goal: complete approach without a step back over {COG_GOALS['setback_max_m'] * 100:g} cm: "
                  f"{'met' if goal_s else 'not met'} ({c['setback_max_m'] * 100:.2f} cm).",
                  f"- Basic / complete error ratio: height RMS {ratio_h:.2f}×, forward RMS {ratio_x:.2f}×.", ""]
        best = min(cog, key=lambda name: cog[name]["cog_rms_m"])
        setback = max(cog, key=lambda name: cog[name]["setback_max_m"])
        parts += [f"- Smallest COG error (RMS of the distance to the preset course): **{best}** "
                  f"({cog[best]['cog_rms_m'] * 100:.2f} cm). Largest step back below the running maximum "
                  f"of the COG's x during the posture changes: {setback}, "
                  f"{cog[setback]['setback_max_m'] * 100:.1f} cm.", ""]
        if "basic+RBC" in cog:
            r = cog["basic+RBC"]
            worse = r["forward_rms_m"] > b["forward_rms_m"]
            parts += [f"- The paper reports basic + bias compensation *worse* than basic. Here it is "
                      f"{'worse' if worse else 'better'} in forward error "
                      f"({r['forward_rms_m'] * 100:.2f} vs {b['forward_rms_m'] * 100:.2f} cm RMS) and "
                      f"{'worse' if r['height_rms_m'] > b['height_rms_m'] else 'better'} in height error "
                      f"({r['height_rms_m'] * 100:.2f} vs {b['height_rms_m'] * 100:.2f} cm RMS).", ""]
    return parts


def write_report(out_dir: Path | str, fig2: Optional[dict], cog: Optional[dict], traversal: Optional[dict],
                 gait: Optional[dict] = None, cog_paper: Optional[dict] = None,
                 traversal_default_amplitude: Optional[dict] = None, sweeps: Sequence[str] = (),
                 gait_paper: Optional[dict] = None, traversal_paper: Optional[dict] = None,
                 plant: str = "") -> Path:
    """Writes report.md with the figures and the metrics of both experiments, each run with the
    walking controller on the floor ``plant`` describes, and the paper's CPG beside it on the same floor
    (``gait_paper``, ``cog_paper``: experiment 1's three structures in ``cog_study_paper``,
    ``traversal_paper``); ``traversal_default_amplitude``: experiment 2 again at the FMU's default hip
    amplitude, in the folder ``traversal_default_amplitude``; ``sweeps``: the studies' sections, appended
    as they are, :func:`cosim.sweep.study.sweep_sections` of ``out_dir``: the sweeps are a layer above
    this one)."""
    out = Path(out_dir)
    parts = ["# QuadrupedCpg: the paper's experiments, reproduced",
             "",
             "Wu, Shao, Wang, *Stable Quadruped Walking with the Adjustment of the Center of Gravity*, section IV, "
             "on this project's Exudyn model driven by the QuadrupedCpg FMU through fmpy. "
             "Every figure below was measured in this run; the goals are the project's, "
             "the paper shows curves only.",
             "",
             "Every run is the co-simulation's default: **the walking controller** (the paper's CPG with the "
             "reflexes, `--controller walking`; docs/walking.md) on **the floor that cannot pull** "
             f"(`--contact rubber`: {plant or 'the model default'}; docs/model.md), and each experiment "
             "shows **the paper's CPG** (`--controller paper`, the FMU's defaults) beside it on the same floor.",
             ""]
    if fig2 is not None:
        parts += ["## Fig. 2: rhythmic medium value transition (FMU alone)", "",
                  "![Fig. 2](fig2/fig2_transition.png)", "",
                  _table(["step at (s)", "target (rad)", "T (s)", "y(t+T) / step"],
                         [[s["time_s"], s["target_rad"], s["transition_time_s"], s["share_at_T"]]
                          for s in fig2["steps"]]),
                  "", f"Eq. (7) (corrected) gives 1 − 9·e⁻⁸ = {fig2['eq7_share_at_T']:.5f}.", ""]
    if gait is not None:
        parts += _gait_section(gait, gait_paper)
    if cog is not None:
        parts += _cog_section(cog, "cog_study", "the walking controller (its bias compensation on the posture's "
                              "pitch)")
    if cog_paper is not None:
        parts += _cog_section(cog_paper, "cog_study_paper", "the paper's CPG (`--controller paper`: the bias "
                              "compensation on the measured pitch), the same floor", level="###",
                              title="Experiment 1 with the paper's CPG")
    if traversal is not None:
        plan, m = traversal["plan"], traversal["metrics"]
        o = plan.obstacle
        parts += ["## Experiment 2: traversing a hole in a wall (Figs. 6–9)", "",
                  f"Wall {o.wall_thickness} m thick, its face {o.wall_distance} m ahead of the robot, "
                  f"hole {o.hole_width} m wide and {o.hole_height} m high at ground level. "
                  f"Planned crouch: hip height {plan.crouch_hip_height:.3f} m (knee {plan.crouch_knee:.3f} rad, "
                  f"hip {plan.crouch_hip:.3f} rad); predicted speed {plan.speed:.3f} m/s; side margin "
                  f"{plan.side_margin * 100:.1f} cm each side.", "",
                  _table(["phase", "trigger: trunk centre x (m)", "predicted time (s)", "transition time (s)"],
                         [[f"{p.number}. {p.name}", p.trigger_x, p.predicted_time, p.transition_time]
                          for p in plan.phases]),
                  "", "![Fig. 7](traversal/fig7_snapshots.png)", "", "![traversal](traversal/traversal.gif)", "",
                  "![Fig. 8](traversal/fig8_joint_signals.png)", "", "![Fig. 9](traversal/fig9_cog.png)", "",
                  "![clearance](traversal/clearance.png)", "",
                  *prediction_section(m),
                  _table(["metric", "value"], [[k, _traversal_value(k, v)] for k, v in m.items()
                                               if k not in ("events_fired", "predicted_excursion",
                                                            "measured_excursion")]), "",
                  f"FMU settings beside the defaults: {_settings_text(traversal)}.", "",
                  ("Result: **success** (no body touched the wall, the robot came out and stands at "
                   f"{STANDING_HIP_HEIGHT:.3f} ± {STAND_TOLERANCE} m)." if m["success"]
                   else "Result: **not a success**: see the metrics above."), ""]
    if traversal_default_amplitude is not None or traversal_paper is not None:
        parts += amplitude_section(traversal, traversal_default_amplitude, traversal_paper)
    parts += list(sweeps)
    path = out / "report.md"
    path.write_text("\n".join(parts))
    return path


def amplitude_section(traversal: Optional[dict], other: Optional[dict], paper: Optional[dict] = None) -> list[str]:
    """Experiment 2 at the FMU's default hip amplitude beside the main run's (issue 9: both must pass), and
    with the paper's CPG (``paper``)."""
    runs = [(label, run) for label, run in (("main run", traversal), ("FMU's default amplitude", other),
                                            ("the paper's CPG", paper)) if run is not None]
    rows = []
    for label, run in runs:
        plan, m = run["plan"], run["metrics"]
        mu = dict(getattr(getattr(run.get("result"), "config", None), "parameters", {}) or {}).get("mu")
        a = f"{mu ** 0.5:.3f}" if mu is not None else "?"
        limit = f"{plan.amplitude_limit:.3f}" if plan.amplitude_limit is not None else "eq. (8)"
        rows.append([label, a, limit] + [_clearance_mm(m[k]) for k in
                                         ("min_top_clearance_m", "min_left_clearance_m", "min_right_clearance_m")]
                    + [f"{m['cog_setback_m'] * 100:.1f}", "**success**" if m["success"] else "not a success"])
    return ["### Experiment 2 at the FMU's default hip amplitude, and with the paper's CPG", "",
            "The same wall and plan at the FMU's default μ (`traversal_default_amplitude/`); the crouched sweep "
            "is eq. (8)'s, narrowed by the planner where it would raise a crouched stance foot more than "
            "`max_stance_rise` at the stroke's ends (and where the knees would rise into the hole's top). "
            "The paper's CPG (`traversal_paper/`) at the main run's amplitude, on the same floor.", "",
            _table(["run", "hip amplitude (rad)", "crouched sweep limit (rad)", "top (mm)", "left (mm)",
                    "right (mm)", "setback (cm)", "result"], rows),
            "", *[f"![clearance]({folder}/clearance.png)" for folder, run in (
                ("traversal_default_amplitude", other), ("traversal_paper", paper)) if run is not None], ""]


#: an excursion's components as the report names them, with their unit's scale
_EXCURSION_ROWS = (("heave_m", "heave (mm)", 1e3), ("pitch_rad", "pitch (rad)", 1.0), ("roll_rad", "roll (rad)", 1.0),
                   ("sway_m", "sway (mm)", 1e3), ("yaw_rad", "yaw (rad)", 1.0))


def prediction_section(m: dict) -> list[str]:
    """The traversal's clearances and the trunk's excursion in the hole, the plan's prediction beside the
    measurement (issue 20)."""
    predicted, measured = m.get("predicted_excursion"), m.get("measured_excursion")
    rows = [["lintel clearance (mm)", _clearance_mm(m.get("predicted_top_clearance_m")),
             _clearance_mm(m.get("min_top_clearance_m"))]]
    rows += [[f"{side} clearance (mm)", _clearance_mm(m.get("predicted_side_clearance_m")),
              _clearance_mm(m.get(f"min_{side}_clearance_m"))] for side in ("left", "right")]
    for key, label, scale in _EXCURSION_ROWS:
        rows.append([label] + [f"{d[key] * scale:.{1 if scale > 1 else 3}f}" if d else "none"
                               for d in (predicted, measured)])
    return [f"Predicted by the plan ({m.get('margins', 'predicted')} margins; its excursion model's bound) and "
            "measured while the trunk was in the wall:", "",
            _table(["", "predicted", "measured"], rows), ""]


def _clearance_mm(value) -> str:
    """A clearance in mm; a robot that never reached the hole has none."""
    return f"{value * 1e3:.1f}" if value is not None and math.isfinite(value) else "not at the hole"


def _traversal_value(key: str, value):
    """A traversal metric as the report shows it (the wall contacts in words)."""
    if key == "wall_contact" and isinstance(value, dict):
        bodies = ", ".join(f"{b} ({c['steps']} steps, {c['max_penetration_m'] * 1e3:.1f} mm)"
                           for b, c in value["bodies"].items())
        return f"{value['steps']} solver steps with contact" + (f": {bodies}" if bodies else "")
    return value


def _settings_text(traversal: dict) -> str:
    result = traversal.get("result")
    params = dict(getattr(getattr(result, "config", None), "fmu_parameters", {}) or {})
    return ", ".join(f"`{k}` = {v}" for k, v in params.items()) or "none"
