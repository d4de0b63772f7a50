"""The walk's gait quality across settings and robots, and the walking options (issues 9, 23):
the co-simulation's defaults (the walking controller on the floor that cannot pull), and the paper's
CPG on the adhesive floor of the earlier results where an option was measured there.

Real parts only: the packaged FMU through fmpy and Exudyn's dynamics with contact.
Walks are shortened for CI (8 s, the gait figures over t >= 3 s); the 12 s
figures of the docs come from `results/` and the study in docs/walking.md.
"""

import math

import numpy as np
import pytest

from cosim.analysis.metrics import expected_speed, walk_summary
from cosim.coupling.master import CosimConfig, HeadingHold, run_cosim
from cosim.experiments.presets import robot_with_contact
from cosim.fmi.contract import GAITS, LEGS, gait_frequencies
from cosim.fmi.description import DEFAULT_FMU
from cosim.plant.robot import RobotParams

DURATION = 8.0
SETTLE = 3.0
ADHESIVE = robot_with_contact("linear")


def walk(parameters=None, robot=None, mode="position", duration=None, controller="walking"):
    """An 8 s walk (or ``duration`` s) with the heading hold; its summary (gait figures over
    t >= 3 s) and result."""
    assert DEFAULT_FMU.is_file(), f"{DEFAULT_FMU} is missing: run `make fmu` (make test does)"
    params = dict(parameters or {})
    r = run_cosim(CosimConfig(duration=duration or DURATION, fmu_path=DEFAULT_FMU, parameters=params, mode=mode,
                              robot=robot or RobotParams(), heading=HeadingHold(), progress=False,
                              controller=controller))
    v = expected_speed(params.get("mu", 0.0225), params.get("omegaStance", 4 * math.pi / 3))
    s = walk_summary(r.record, settle=SETTLE, expected=v)
    print({k: round(x, 4) if isinstance(x, float) else x for k, x in s.items()})
    return s, r


@pytest.fixture(scope="module")
def default_walk():
    return walk()


@pytest.fixture(scope="module")
def paper_walk():
    """The paper's CPG on the adhesive floor, where its options were measured."""
    return walk(robot=ADHESIVE, controller="paper")


# Walks across the envelope with the co-simulation's defaults (docs/walking.md; the trot at T 0.8 s is
# too slow on this floor, a measured gap: test_the_slow_trot_at_duty_0_5_is_a_measured_gap).
TROT = GAITS["trot"]
ENVELOPE = {
    "trot, T 0.6 s, duty 0.5": ({"gait": TROT, **gait_frequencies(0.6, 0.5)}, None, "position"),
    "trot, T 0.8 s, duty 0.7": ({"gait": TROT, **gait_frequencies(0.8, 0.7)}, None, "position"),
    "torque mode": ({}, None, "torque"),
    "trunk mass +20 %": ({}, RobotParams(trunk_mass=1.2 * RobotParams().trunk_mass), "position"),
    "friction 0.5": ({}, RobotParams(friction=0.5), "position"),
    "A 0.10 rad": ({"mu": 0.01}, None, "position"),
}


@pytest.mark.parametrize("name", list(ENVELOPE))
def test_the_walk_goes_forward_at_its_expected_speed(name):
    params, robot, mode = ENVELOPE[name]
    s, r = walk(params, robot, mode)
    assert r.completed, f"{name}: fell at {r.fell_at} s"
    assert 0.75 <= s["speed_ratio"] <= 1.25, f"{name}: {s['speed_ratio']:.2f} of the kinematic speed"
    assert s["cog_setback_m"] < 0.02, f"{name}: stepped back {s['cog_setback_m']:.3f} m"
    assert s["max_abs_pitch_rad"] < 0.15 and s["max_abs_roll_rad"] < 0.15


def test_the_default_walks_gait_figures(default_walk):
    # The walking controller on the floor that cannot pull: at its speed, the slip within the goal's
    # 5 mm, but its stance loaded 87 % of the commanded time (12 s, docs/walking.md), short of the
    # goal's 90 %: these bounds hold today's measured state.
    s, r = default_walk
    assert r.completed
    assert 0.9 <= s["speed_ratio"] <= 1.1
    assert 0.80 <= s["stance_loaded_share"] <= 0.95
    assert s["slip_per_stance_mean_m"] <= 0.005
    assert s["max_abs_pitch_rad"] < 0.05 and s["max_abs_roll_rad"] < 0.05
    assert abs(s["lateral_drift_m"]) < 0.05 and s["cog_setback_m"] < 0.01
    assert s["swing_clearance_min_m"] > -0.01
    assert abs(s["duty_commanded"] - 0.75) < 0.02
    assert s["duty_measured"] < s["duty_commanded"]
    assert r.record.stack([f"{leg}.footForce" for leg in LEGS]).min() >= 0.0


def test_on_the_floor_that_cannot_pull_the_paper_cpg_steps_in_place(default_walk):
    # Without a pull to hold the trunk when the COG leaves the support triangle, the paper's CPG
    # steps back and in place (-0.09 of its speed over 12 s, 44 % loaded; over these 8 s 0.54 with a
    # 30 cm step back, 49 % loaded): the walking controller's reflexes are what makes this robot walk
    # (docs/walking.md).
    paper, _ = walk(controller="paper")
    s, _ = default_walk
    assert paper["speed_ratio"] < 0.75 and paper["cog_setback_m"] > 0.1
    assert paper["stance_loaded_share"] < s["stance_loaded_share"] - 0.2


def test_a_trot_at_duty_0_5_goes_at_its_speed_with_the_trunk_level():
    # Issue 23's trot goals at T 0.6 s, duty 0.5: measured over 12 s 0.91 of the speed, 0.02 m of drift,
    # pitch 0.03 and roll 0.04 rad, with the walking controller's trot parts (docs/walking.md, "The trot")
    s, r = walk({"gait": TROT, **gait_frequencies(0.6, 0.5)})
    assert r.completed
    assert s["speed_ratio"] >= 0.85
    assert s["max_abs_pitch_rad"] < 0.1 and s["max_abs_roll_rad"] < 0.1 and abs(s["lateral_drift_m"]) < 0.2
    assert r.config.fmu_parameters["stanceHeightCompensation"] is True


def test_the_slow_trot_at_t_0_8_s_is_a_measured_gap():
    # Issue 23's trot goal (>= 0.85 of the kinematic speed) is not met at T 0.8 s: duty 0.5 goes at
    # 0.78-0.80 over 12 s, level and without drift, its hind feet landing early (docs/walking.md, "The
    # trot"). This holds the gap as measured, so that a change that closes it (or makes it worse) shows.
    s, r = walk({"gait": TROT, **gait_frequencies(0.8, 0.5)})
    assert r.completed
    assert 0.6 < s["speed_ratio"] < 0.85
    assert s["max_abs_pitch_rad"] < 0.1 and s["max_abs_roll_rad"] < 0.1


def test_contact_feedback_loads_more_of_the_commanded_stance(paper_walk):
    off, _ = paper_walk
    on, r = walk({"contactFeedback": True}, ADHESIVE, controller="paper")
    assert r.completed
    # Righetti & Ijspeert's holds keep a leg in stance while loaded and wait for the
    # touch-down: measured 68 % -> 88 % over 12 s.
    assert on["stance_loaded_share"] > off["stance_loaded_share"] + 0.08, (on, off)
    assert np.mean(r.record["LF.held"]) > 0.0  # the holds do happen
    assert on["speed_ratio"] > 0.4 and on["cog_setback_m"] < 0.02


def test_constant_speed_sweep_halves_the_slip(paper_walk):
    off, _ = paper_walk
    on, r = walk({"constantSpeedSweep": True}, ADHESIVE, controller="paper")
    assert r.completed
    # Every stance foot asked for the same speed: 21 mm -> 11 mm per stance over 12 s.
    assert on["slip_per_stance_mean_m"] < 0.75 * off["slip_per_stance_mean_m"], (on, off)
    assert 0.75 <= on["speed_ratio"] <= 1.25


def test_the_linear_damper_contact_pulls_the_foot_and_hunt_crossley_hardly_does():
    # A foot cannot pull on the floor. The default linear spring-damper (d 2e3 N s/m)
    # does at every lift-off; Exudyn's Hunt-Crossley model (damping proportional to the
    # penetration, no linear damper) only in rare fast separations, which is why it is
    # offered as the physical contact (docs/walking.md).
    def tensile(robot):
        r = run_cosim(CosimConfig(duration=3.0, fmu_path=DEFAULT_FMU, robot=robot, controller="paper",
                                  progress=False))
        forces = r.record.stack([f"{leg}.footForce" for leg in LEGS])
        return float(np.min(forces)), int(np.sum(forces < -1.0))

    linear_min, linear_count = tensile(ADHESIVE)
    hc_min, hc_count = tensile(robot_with_contact("hunt-crossley"))
    print(f"tensile samples in 3 s: linear {linear_count} (min {linear_min:.0f} N), "
          f"Hunt-Crossley {hc_count} (min {hc_min:.0f} N)")
    assert linear_min < -50.0
    assert 4 * hc_count < linear_count


def test_on_the_hunt_crossley_contact_the_paper_cpg_fails_and_the_reflexes_walk():
    # Without the linear damper's pull, the paper's CPG tips toward each swinging
    # front leg (the COG is outside the support triangle then) and falls or walks
    # back; the reflexes (levelling, touch-down search, constant-speed sweep,
    # posture-pitch compensation) walk it forward at its speed (docs/walking.md).
    robot = robot_with_contact("hunt-crossley")
    paper, paper_run = walk(robot=robot, duration=12.0, controller="paper")
    # fell, or well below its speed, or stepping back: over 12 s a step back of 22, 22 and 26 cm
    # (Exudyn's contact at Newton tolerance 1e-6 and 1e-3, the linearized contact; docs/model.md); over
    # 8 s whether it has stepped back yet depends on the solver's path
    assert not paper_run.completed or paper["speed_ratio"] < 0.75 or paper["cog_setback_m"] > 0.05, paper
    s, r = walk(robot=robot)
    assert r.completed
    assert 0.85 <= s["speed_ratio"] <= 1.15
    assert s["stance_loaded_share"] > 0.7
    # issue 9's slip goal (the material point at the contact: 2.0 mm per stance over 12 s; the
    # geometric contact point travels 7.9 mm, the sphere's rolling included)
    assert s["slip_per_stance_mean_m"] <= 0.005
    assert s["contact_travel_per_stance_mean_m"] > s["slip_per_stance_mean_m"] + 0.004
    assert s["max_abs_roll_rad"] < 0.1 and s["max_abs_pitch_rad"] < 0.1
    assert s["cog_setback_m"] < 0.02


def test_the_whole_stance_search_loads_the_hind_feet_at_duty_0_8():
    # At a duty factor of 0.8 with the feet 2 cm forward, the hind feet still lift early: swept back
    # with the knee held, the arc raises them before the switch. Searching over the whole stance
    # keeps them down (docs/walking.md, "Loading the stance": on the floor that cannot pull 87 % -> 95 %
    # over 12 s, slip 3.1 -> 4.2 mm: both walking goals).
    duty08 = {"omegaStance": math.pi / 0.8, "omegaSwing": math.pi / 0.2,
              **{f"{leg}.hip.target": math.pi / 6 + 0.03 for leg in LEGS}}
    off, _ = walk(duty08)
    on, r = walk({**duty08, "searchWholeStance": True})
    assert r.completed
    assert on["stance_loaded_share"] >= 0.9 and on["stance_loaded_share"] > off["stance_loaded_share"] + 0.05
    assert on["slip_per_stance_mean_m"] <= 0.005
    assert 0.9 <= on["speed_ratio"] <= 1.15 and on["cog_setback_m"] < 0.02
