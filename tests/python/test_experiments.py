"""The paper's experiments and the planning layer (issue 5), shortened for CI
where the text says so."""

import json
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from cosim.experiments.planner import (  # noqa: E402
    Obstacle,
    PlanError,
    PlannerSettings,
    crouch_amplitude,
    leg_length,
    plan_traversal,
    trunk_pose,
)
from cosim.experiments.report import amplitude_section  # noqa: E402
from cosim.experiments.scenarios import run_cog_study, run_fig2, run_traversal  # noqa: E402
from cosim.plant.model import RobotParams, trunk_clearance  # noqa: E402

#: the earlier planner's fixed margins, which the tests of its geometry use
FIXED = PlannerSettings(margins="fixed")


@pytest.fixture(scope="module")
def traversal(tmp_path_factory):
    out = tmp_path_factory.mktemp("traversal")
    return out, run_traversal(out, progress=False, animate=True)


def test_planner_crouches_by_inverse_kinematics_below_the_hole():
    plan = plan_traversal(settings=FIXED)
    robot = RobotParams()
    top = plan.crouch_hip_height + robot.trunk_height / 2
    assert top == pytest.approx(0.4 - 0.08)  # the preferred margin, which the legs allow in this hole
    assert leg_length(0.35, 0.38, plan.crouch_knee) == pytest.approx(plan.crouch_hip_height, abs=1e-12)
    assert [p.number for p in plan.phases] == [1, 2, 3, 4, 5]
    triggers = [p.trigger_x for p in plan.phases]
    assert triggers == sorted(triggers)
    assert plan.predicted_min_top_clearance > 0
    # Crouched and level inside the hole, the trunk top is the margin below its top.
    wall = plan.obstacle.wall(robot, plan.x_front0)
    pos, rot = trunk_pose(robot, plan.phases[2].trigger_x + 0.3, plan.crouch_hip_height, plan.crouch_hip_height)
    c = trunk_clearance(wall, pos, rot, robot)
    assert c.in_wall and c.top == pytest.approx(0.08) and c.side == pytest.approx(0.04)


def test_planner_stands_up_level_and_slowly_behind_the_wall():
    plan = plan_traversal()
    robot = RobotParams()
    p4, p5 = plan.phases[3], plan.phases[4]
    x_exit = plan.obstacle.wall(robot, plan.x_front0).x_back + robot.trunk_length / 2
    assert p4.trigger_x == p5.trigger_x == pytest.approx(x_exit + PlannerSettings().entry_margin)
    assert p4.transition_time == p5.transition_time == 6.0
    assert plan.phases[0].transition_time <= 3.0  # the crouches are as fast as the approach needs


def test_planner_keeps_the_papers_staged_extension_and_its_margin_on_request():
    settings = PlannerSettings(level_stand_up=False, extension_time=None, preferred_top_margin=None,
                               margins="fixed")
    plan = plan_traversal(settings=settings)
    assert plan.crouch_hip_height + RobotParams().trunk_height / 2 == pytest.approx(0.4 - 0.05)
    p4, p5 = plan.phases[3], plan.phases[4]
    assert p4.trigger_x < p5.trigger_x
    assert p4.transition_time == p5.transition_time == plan.phases[0].transition_time


@pytest.mark.parametrize("height", [0.343, 0.35, 0.37])
def test_planner_crouches_deeper_only_as_far_as_the_knee_allows(height):
    settings = FIXED
    plan = plan_traversal(Obstacle(hole_height=height), settings=settings)
    margin = height - plan.crouch_hip_height - RobotParams().trunk_height / 2
    assert settings.top_margin <= margin <= settings.preferred_top_margin + 1e-12
    assert plan.crouch_knee <= settings.max_knee + 1e-12
    # either the preferred margin or the deepest crouch
    deepest = plan.crouch_knee == pytest.approx(settings.max_knee)
    assert margin == pytest.approx(settings.preferred_top_margin) or deepest


@pytest.mark.parametrize(
    "obstacle, reason",
    [
        (Obstacle(hole_height=0.25), "the lowest crouch"),
        (Obstacle(hole_width=0.70), "the robot is 0.720 m wide"),
        (Obstacle(wall_distance=0.3), "too close"),
        (Obstacle(hole_height=-0.1), "out of its valid range"),
        # passable, but outside the envelope the traversal is made for and measured on
        (Obstacle(hole_height=0.33), r"hole height = 0.330 m is outside the traversal's envelope \[0.342, 0.600\]"),
        (Obstacle(hole_height=0.65), r"hole height = 0.650 m is outside the traversal's envelope"),
        (Obstacle(hole_width=1.3), r"hole width = 1.300 m is outside the traversal's envelope \[0.760, 1.200\]"),
        (Obstacle(wall_distance=3.5), r"wall distance = 3.500 m is outside"),
        (Obstacle(wall_thickness=0.05), r"wall thickness = 0.050 m is outside"),
    ],
)
def test_planner_refuses_impossible_holes(obstacle, reason):
    with pytest.raises(PlanError, match=reason):
        plan_traversal(obstacle, settings=FIXED)


def test_planner_narrows_the_crouched_sweep_to_keep_the_knees_below_the_hole():
    robot, settings = RobotParams(), FIXED
    low = plan_traversal(Obstacle(hole_height=0.345), mu=0.15**2, settings=FIXED)
    # eq. (8) would sweep the crouched hips by 0.5 rad: at its front the knee would rise above the hole's top
    assert crouch_amplitude(0.632, low.crouch_hip_height, 0.15**2) > 0.45
    assert low.amplitude_limit == pytest.approx(0.342, abs=1e-3)
    thigh = low.crouch_hip + low.amplitude_limit
    knee_top = low.crouch_hip_height - robot.thigh_length * math.cos(thigh) + robot.link_radius
    assert knee_top == pytest.approx(0.345 - settings.top_margin)
    # the main job's hole and amplitude need no limit
    assert plan_traversal(mu=0.01, settings=FIXED).amplitude_limit is None
    assert plan_traversal(Obstacle(hole_height=0.345), mu=0.01, settings=FIXED).amplitude_limit is None


def test_planner_keeps_the_crouched_stance_feet_within_the_rise_of_a_standing_walk():
    settings = FIXED
    standing_rise = 0.632 * (1 - math.cos(0.20))  # the walking envelope's widest sweep, standing
    assert settings.max_stance_rise == pytest.approx(standing_rise, abs=1e-4)
    plan = plan_traversal(mu=0.15**2, settings=FIXED)  # the paper's wall at the FMU's default amplitude
    crouched = plan.crouch_hip_height
    # eq. (8) would sweep the crouched legs by 0.40 rad: 19 mm of rise at the stroke's ends
    assert crouched * (1 - math.cos(crouch_amplitude(0.632, crouched, 0.15**2))) > 0.018
    assert crouched * (1 - math.cos(plan.amplitude_limit)) == pytest.approx(settings.max_stance_rise)
    assert plan.amplitude_limit > 0.15  # wider than the standing sweep: a limit on eq. (8) only
    # the paper's sweep on request, and no limit where eq. (8)'s own sweep stays within the rise (A 0.10 rad)
    assert plan_traversal(mu=0.15**2, settings=replace(FIXED, max_stance_rise=None)).amplitude_limit is None
    assert plan_traversal(mu=0.01, settings=FIXED).amplitude_limit is None
    # never narrower than the standing sweep, even for a rise that a standing leg exceeds
    wide = plan_traversal(mu=0.15**2, settings=replace(FIXED, max_stance_rise=0.001))
    assert wide.amplitude_limit == pytest.approx(0.15)


@pytest.mark.parametrize("settings, words", [
    ({"max_stance_rise": -0.01}, "max_stance_rise = -0.01 is out of its valid range (0, 1]"),
    ({"top_margin": 0.0}, "top_margin = 0.0 is out of its valid range (0, 1]"),
    ({"extension_time": float("inf")}, "extension_time = inf"),
    ({"stage_overlap": 2}, "stage_overlap = 2 is out of its valid range [0, 1]"),
    ({"level_stand_up": "yes"}, "level_stand_up = 'yes': true or false"),
])
def test_planner_settings_out_of_range_are_refused(settings, words):
    with pytest.raises(PlanError) as e:
        PlannerSettings(**settings)
    assert words in str(e.value)


def test_envelope_can_be_left_on_request():
    plan = plan_traversal(Obstacle(hole_height=0.65), envelope=None)
    assert plan.crouch_hip_height > 0.45


def test_cli_refuses_an_impossible_hole_before_simulating(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "cosim", "traverse", "--hole-height", "0.25", "--out", str(tmp_path / "o")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "cannot pass" in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()


def test_traversal_passes_the_hole_without_touching_it(traversal):
    out, r = traversal
    m = r["metrics"]
    print(json.dumps({k: v for k, v in m.items() if k != "events_fired"}, indent=1))
    assert m["completed"] and m["came_out"]
    # issue 20's margins: 2 cm at the lintel, 1 cm at each side (measured 28.0, 13.9, 18.0 mm)
    assert m["min_top_clearance_m"] >= 0.02
    assert m["min_left_clearance_m"] >= 0.01 and m["min_right_clearance_m"] >= 0.01
    assert not m["trunk_touched_wall"]
    assert m["wall_contact"]["steps"] == 0  # no body (trunk or leg) touched the wall
    # issue 9: no posture change walks the COG back by more than 2 cm (the paper's RBC with the
    # measured pitch walked it back 0.26-0.28 m after the stand-up; TRAVERSAL_PARAMETERS)
    assert m["cog_setback_m"] <= 0.01  # issue 20: a step back of at most 1 cm
    assert abs(m["final_hip_height_m"] - 0.632) <= 0.02
    assert m["max_abs_pitch_rad"] < 0.6 and m["max_abs_roll_rad"] < 0.2
    assert [e["label"][:7] for e in m["events_fired"]] == ["phase 1", "phase 2", "phase 4", "phase 5"]


def test_traversal_passes_at_the_fmus_default_amplitude(traversal, tmp_path):
    """Issue 9: the traversal succeeds at A 0.15 rad as well as at the main job's 0.10 rad. Eq. (8) would
    sweep the crouched legs by 0.40 rad, whose yaw rocking swept the trunk into the hole's side; the
    planner narrows it so that a crouched stance foot rises no more than in a walk of the envelope."""
    r = run_traversal(tmp_path, parameters={"mu": 0.15**2}, progress=False, animate=False)
    m = r["metrics"]
    assert r["plan"].amplitude_limit == pytest.approx(0.322, abs=2e-3)
    assert r["result"].config.parameters["amplitudeLimit"] == r["plan"].amplitude_limit
    assert m["success"] and m["wall_contact"]["steps"] == 0
    # issue 20's margins (measured 29.2, 16.9, 14.5 mm) and step back (at most 1 cm)
    assert m["min_top_clearance_m"] >= 0.02 and min(m["min_left_clearance_m"], m["min_right_clearance_m"]) >= 0.01
    assert m["cog_setback_m"] <= 0.01
    text = "\n".join(amplitude_section(traversal[1], r))
    assert text.count("**success**") == 2 and "| 0.150 | 0.322 |" in text and "| 0.100 | eq. (8) |" in text


def test_the_traversal_reports_its_predicted_clearance_beside_the_measured(traversal):
    """Issue 20: the plan's predicted clearances and excursion beside the measured ones; and the measured
    excursion bounds the clearance the trunk lost (top_rise, side_intrusion)."""
    from cosim.analysis.excursion import Excursion
    from cosim.experiments.report import prediction_section

    out, r = traversal
    m, plan = r["metrics"], r["plan"]
    saved = json.loads((out / "traversal.json").read_text())
    for k in ("predicted_top_clearance_m", "predicted_side_clearance_m", "predicted_excursion", "measured_excursion"):
        assert saved[k] == m[k] and m[k] is not None, k
    assert m["predicted_top_clearance_m"] == plan.predicted_top_clearance
    assert m["predicted_side_clearance_m"] == plan.predicted_side_clearance
    # the plan's 90 % bound holds here (predicted 16.7 mm at the lintel and -27.0 mm at a side; measured 28.0, 13.9)
    assert m["min_top_clearance_m"] >= plan.predicted_top_clearance
    assert min(m["min_left_clearance_m"], m["min_right_clearance_m"]) >= plan.predicted_side_clearance
    robot = RobotParams()
    measured = Excursion(**m["measured_excursion"])
    planned_top = plan.obstacle.hole_height - plan.crouch_hip_height - robot.trunk_height / 2
    assert m["min_top_clearance_m"] >= planned_top - measured.top_rise(robot) - 1e-9
    side = min(m["min_left_clearance_m"], m["min_right_clearance_m"])
    assert side >= plan.side_margin - measured.side_intrusion(robot) - 1e-9
    text = "\n".join(prediction_section(m))
    assert "| lintel clearance (mm) |" in text and "| sway (mm) |" in text and "predicted margins" in text


def test_traversal_writes_its_figures(traversal):
    out, _ = traversal
    for name in (
        "fig7_snapshots.png",
        "fig8_joint_signals.png",
        "fig9_cog.png",
        "clearance.png",
        "traversal.gif",
        "record.csv",
        "settings.json",
        "plan.json",
        "traversal.json",
    ):
        assert (out / name).stat().st_size > 1000, name


def test_fig2_transition_reaches_0_997_at_T(tmp_path):
    r = run_fig2(tmp_path)
    shares = [s["share_at_T"] for s in r["steps"] if s["share_at_T"] is not None]
    assert len(shares) >= 3
    for s in shares:
        assert s == pytest.approx(1.0 - 9.0 * math.exp(-8.0), abs=1e-6)
    assert (tmp_path / "fig2_transition.png").stat().st_size > 1000


def test_complete_approach_beats_the_basic_structure_on_cog_error(tmp_path):
    # Shortened for CI: bend and extend the legs faster than the report's run.
    r = run_cog_study(
        tmp_path, duration=13.0, structures=("basic", "complete"), progress=False, times=(3.0, 5.0, 7.0, 9.0)
    )
    b, c = r["basic"], r["complete"]
    print(json.dumps(r, indent=1))
    assert b["completed"] and c["completed"]
    # The COG error: the RMS of its distance to the preset trajectory, forward and height together.
    assert c["cog_rms_m"] < b["cog_rms_m"]
    # issue 23's goals for the complete approach, on the defaults (18 s in the report: 3.03 cm, 0.48 cm,
    # 0.56 cm; docs/experiments.md)
    assert c["forward_rms_m"] <= 0.03 * 1.3 and c["height_rms_m"] <= 0.007 and c["setback_max_m"] <= 0.01
    for name in ("fig4_hip_signals.png", "fig5_cog.png", "cog_study.json"):
        assert (tmp_path / name).stat().st_size > 100


def test_progress_timed_phases_cover_the_planned_distance_at_the_measured_speed():
    from cosim.coupling.master import ForwardSpeed
    from cosim.experiments.scenarios import PROGRESS_TIME_LIMIT, traversal_events

    plan = plan_traversal()
    clock = traversal_events(plan, "clock")
    progress = traversal_events(plan, "progress")
    assert [e.distance for e in clock] == [None] * 4
    p1 = plan.phases[0]
    e = progress[0]
    assert e.distance == pytest.approx(plan.speed * p1.transition_time)
    def times(values):  # the one transition time of the event's joints
        (t,) = {round(v, 12) for k, v in values.items() if k.endswith(".transitionTime")}
        return t

    # at the planned speed the plan's own time; 20 % slower, 1/0.8 of it; stalled, the limit
    assert times(e.values_at(plan.speed)) == pytest.approx(p1.transition_time)
    assert times(e.values_at(0.8 * plan.speed)) == pytest.approx(p1.transition_time / 0.8)
    assert times(e.values_at(0.0)) == pytest.approx(PROGRESS_TIME_LIMIT * p1.transition_time)
    assert times(e.values_at(10.0)) == pytest.approx(e.time_range[0])
    assert times(clock[0].values_at(0.1)) == pytest.approx(p1.transition_time)  # clock timing ignores the speed
    with pytest.raises(ValueError, match="unknown transition timing"):
        traversal_events(plan, "sundial")
    # the speed over the window: 0.2 m/s with a stride's rocking averaged out
    s = ForwardSpeed(window=1.0, step=1e-3)
    for k in range(3001):
        t = k * 1e-3
        s.add(t, 0.2 * t + 0.01 * np.sin(2 * np.pi * t))
    assert s.speed == pytest.approx(0.2, abs=1e-6)
