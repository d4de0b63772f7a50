"""Gait transitions (issue 22): the phase lags measured from the commanded stance, the stages and their
events, and a short walk -> trot -> walk on the robot through the FMU."""

import numpy as np
import pytest

from cosim.analysis.phase_lags import LAG_TOLERANCE, lag_error, settling_time, touchdown_lags
from cosim.coupling.controllers import TROT
from cosim.coupling.records import Record
from cosim.experiments.gait_stages import GaitStage, parse_stages
from cosim.fmi.contract import GAIT_LAGS, GAITS, LEGS, gait_frequencies
from fmu_support import require_fmu


def stance_record(phase_of_leg, t_end=8.0, dt=1e-3):
    """A record whose ``<leg>.stance`` is 1 while ``phase_of_leg(leg_index, t)`` mod 1 is below 0.6."""
    t = np.arange(0.0, t_end, dt)
    cols = {"time": t}
    for i, leg in enumerate(LEGS):
        cols[f"{leg}.stance"] = (np.array([phase_of_leg(i, ti) % 1.0 for ti in t]) < 0.6).astype(float)
    names = list(cols)
    return Record(columns=names, data=np.column_stack([cols[n] for n in names]))


def test_steady_lags_are_the_gaits_and_a_change_settles_when_its_touchdowns_reach_the_new_ones():
    trot, walk = GAIT_LAGS["trot"], GAIT_LAGS["walk"]
    period = 0.8

    def phase(i, t):  # each leg's phase: the walk's lags until 4 s, then the trot's
        lag = walk[i] if t < 4.0 else trot[i]
        return t / period - lag

    rec = stance_record(phase)
    touchdowns = touchdown_lags(rec)
    steady = [d for d in touchdowns if 1.0 < d.time_s < 3.9]
    assert steady and all(lag_error(d.lag, walk[d.leg]) < 0.01 for d in steady)
    after = [d for d in touchdowns if d.time_s > 5.0]
    assert after and all(lag_error(d.lag, trot[d.leg]) < 0.01 for d in after)
    settled = settling_time(touchdowns, trot, 4.0, tolerance=LAG_TOLERANCE)
    assert settled is not None and 0.0 <= settled <= period
    assert settling_time(touchdowns, trot, 0.0, 3.9) is None  # the walk never has the trot's lags


def test_lag_error_is_circular():
    assert lag_error(0.98, 0.0) == pytest.approx(0.02)
    assert lag_error(0.25, 0.75) == pytest.approx(0.5)


def test_stages_parse_and_bad_ones_are_refused_by_name():
    stages = parse_stages("walk:1:0.75:6, trot:0.6:0.6:8")
    assert stages == (GaitStage("walk", 1.0, 0.75, 6.0), GaitStage("trot", 0.6, 0.6, 8.0))
    assert stages[1].inputs() == {"gait": GAITS["trot"], **gait_frequencies(0.6, 0.6)}
    for text, named in (("walk:1:0.75:6", "two stages"), ("gallop:1:0.5:2,walk:1:0.75:2", "'gallop'"),
                        ("walk:1:1.2:2,trot:0.6:0.6:2", "duty factor 1.2"), ("walk:1:0.75,trot:0.6:0.6:2", "expected"),
                        ("walk:x:0.75:2,trot:0.6:0.6:2", "numbers"), ("walk:1:0.75:0,trot:0.6:0.6:2", "duration 0")):
        with pytest.raises(ValueError, match=named):
            parse_stages(text)


def test_a_change_sets_the_gait_its_frequencies_and_the_tunable_additions_only():
    from cosim.experiments.transitions import transition_plan
    from cosim.fmi.description import read_variables

    variables = read_variables(require_fmu())
    stages = parse_stages("walk:1:0.75:3,trot:0.6:0.6:4,walk:1:0.75:4")
    start, events = transition_plan(stages, "walking", variables)
    assert start["gait"] == GAITS["walk"] and [e.time for e in events] == [3.0, 7.0]
    to_trot, to_walk = (e.values for e in events)
    assert to_trot["gait"] == GAITS["trot"] and to_trot["omegaStance"] == gait_frequencies(0.6, 0.6)["omegaStance"]
    # the trot's stance-height compensation is tunable and follows the gait; its levelling on the pitch is
    # a fixed parameter, kept from the start
    tunable = {k for k in TROT if variables[k].variability == "tunable"}
    assert tunable and tunable == {k for k in TROT if k in to_trot} == {k for k in TROT if k in to_walk}
    assert all(to_trot[k] == TROT[k] for k in tunable)
    assert all(to_walk[k] != TROT[k] for k in tunable)
    assert not any(variables[k].variability == "fixed" for k in to_trot)


def change_values(stages: str):
    """The FMU's variables and the values each change of the walking controller's run through ``stages`` sets."""
    from cosim.experiments.transitions import transition_plan
    from cosim.fmi.description import read_variables

    variables = read_variables(require_fmu())
    _, events = transition_plan(parse_stages(stages), "walking", variables)
    return variables, [e.values for e in events]


def test_a_change_into_the_bound_sets_its_hip_medium_values_and_a_change_out_restores_them():
    from cosim.coupling.controllers import BOUND
    from cosim.fmi.contract import STANDING_HIP

    variables, (to_bound, to_walk) = change_values("walk:1:0.75:3,bound:0.6:0.5:4,walk:1:0.75:4")
    hips = {k for k in BOUND if variables[k].causality == "input"}
    assert hips and all(to_bound[k] == BOUND[k] for k in hips)
    assert all(to_walk[k] == pytest.approx(STANDING_HIP) for k in hips)
    # the swing's flexion and the levelling on the pitch are fixed: they keep the walk's values
    assert "kneeSwing" not in to_bound and "levellingPitchGain" not in to_bound


def test_a_change_of_the_bounds_period_across_half_a_second_moves_between_the_set_and_the_crouch():
    from cosim.coupling.controllers import BOUND, BOUND_CROUCH
    from cosim.fmi.contract import STANDING_KNEE

    variables, (to_crouch, to_trot) = change_values("bound:0.6:0.5:3,bound:0.4:0.5:3,trot:0.6:0.6:3")
    inputs = {k for k in BOUND_CROUCH if variables[k].causality == "input"}
    knees = {k for k in inputs if ".knee." in k}
    assert knees and all(to_crouch[k] == BOUND_CROUCH[k] for k in inputs)
    assert all(to_trot[k] == pytest.approx(STANDING_KNEE) for k in knees)
    assert all(to_trot[k] != BOUND[k] for k in BOUND if k in inputs)
    # kneeSwingExponent is fixed: the first stage's value stays
    assert "kneeSwingExponent" not in to_crouch


def test_a_stage_the_fmu_would_refuse_mid_run_is_refused_before_the_run_by_name(tmp_path):
    from cosim.experiments.transitions import run_gait_transitions

    # a trot at T 0.3 s, duty 0.7: the swing's 35 rad/s are too stiff for the FMU's default internal step
    with pytest.raises(ValueError, match="the change walk to trot at 2 s: .*too stiff"):
        run_gait_transitions(tmp_path, parse_stages("walk:1:0.75:2,trot:0.3:0.7:2"), fmu_path=require_fmu(),
                             progress=False)
    assert not (tmp_path / "record.csv").exists()


def test_a_short_walk_trot_walk_on_the_robot_changes_its_lags_within_the_transition_time(tmp_path):
    from cosim.experiments.transitions import run_gait_transitions

    stages = parse_stages("walk:1:0.75:3,trot:0.6:0.6:4,walk:1:0.75:4")
    s = run_gait_transitions(tmp_path, stages, fmu_path=require_fmu(), progress=False)
    assert s["completed"], s
    assert s["largest_step_back_m"] < 0.05  # issue 22: no step back over 5 cm
    walk1, trot, walk2 = s["stages"]
    for stage in (trot, walk2):  # every touch-down after the FMU's blend is in the new gait
        assert stage["lag_error_after_blend"] <= LAG_TOLERANCE, stage
        assert stage["lags_settled_after_s"] is not None
    assert trot["max_abs_pitch_rad"] < 0.15 and trot["max_abs_roll_rad"] < 0.15
    for stage in s["stages"]:
        assert 0.75 <= stage["speed_ratio"] <= 1.25, stage
    assert all((tmp_path / n).is_file() for n in ("record.csv", "summary.json", "lags.png", "footfall.png"))


def bound_on_the_robot(controller: str, parameters=None, hold=None, duration: float = 8.0, period: float = 0.6,
                       duty: float = 0.5):
    """A bound (default T 0.6 s, duty 0.5) on the default floor, with ``hold`` (default: the heading hold a
    user gets in a bound), and its summary."""
    from cosim.analysis.metrics import expected_speed, walk_summary
    from cosim.coupling.master import CosimConfig, HeadingHold, run_cosim
    from cosim.fmi.description import read_variables, start_value

    freqs = gait_frequencies(period, duty)
    params = {"gait": GAITS["bound"], **freqs, **(parameters or {})}
    hold = hold if hold is not None else HeadingHold.for_gait(GAITS["bound"])
    r = run_cosim(CosimConfig(duration=duration, fmu_path=require_fmu(), controller=controller, parameters=params,
                              heading=hold, progress=False))
    mu = start_value(read_variables(require_fmu()), "mu")
    return r, walk_summary(r.record, expected=expected_speed(mu, freqs["omegaStance"]))


def test_the_walking_controllers_bound_goes_forward_level_in_the_bounds_footfalls_and_the_fmu_warns():
    """Issue 22's short bound: 8 s. With the walking controller's bound set (the feet gathered under the
    trunk, a low swing, the bound's gentler heading hold; docs/walking.md, "The bound") the robot bounds
    forward near its kinematic speed with |pitch| < 0.25 rad, the FMU commands the bound's footfalls (front
    pair together, hind pair half a period later), and it warns that its paper's CPG alone does not hold
    the gait."""
    r, s = bound_on_the_robot("walking")
    assert r.completed and r.fell_at is None and r.solver_failure is None
    assert 0.75 <= s["speed_ratio"] <= 1.25, s
    assert s["max_abs_pitch_rad"] < 0.25, s
    warnings = [m for status, _, m in r.messages if status == "Warning" and "the bound is chosen" in m]
    assert len(warnings) == 1, r.messages
    touchdowns = [d for d in touchdown_lags(r.record) if d.time_s > 1.0]
    assert len(touchdowns) >= 16
    bound = GAIT_LAGS["bound"]
    assert all(lag_error(d.lag, bound[d.leg]) <= LAG_TOLERANCE for d in touchdowns), touchdowns


def test_at_a_short_period_the_walking_controller_crouches_and_holds_the_bound_where_the_set_falls():
    """Issue 22 at T 0.4 s, duty 0.4 (8 s): the walking controller's crouch (below T 0.5 s) bounds forward
    near its kinematic speed, level within 0.25 rad; the set it takes from T 0.5 s vaults over a front foot
    and falls within the 8 s (docs/walking.md, "The bound at T 0.4 s")."""
    from cosim.coupling.controllers import BOUND, BOUND_CROUCH
    from cosim.fmi.description import read_variables, start_value

    r, s = bound_on_the_robot("walking", period=0.4, duty=0.4)
    assert r.completed and r.fell_at is None, s
    assert 0.75 <= s["speed_ratio"] <= 1.25, s
    assert s["max_abs_pitch_rad"] < 0.25, s
    variables = read_variables(require_fmu())
    the_set = {**{k: start_value(variables, k) for k in BOUND_CROUCH if k not in BOUND}, **BOUND}
    r, s = bound_on_the_robot("walking", the_set, period=0.4, duty=0.4)
    assert r.fell_at is not None, s


def test_without_the_bound_set_the_same_bound_goes_backwards():
    """The alternative the set is measured against: the walking controller with the set's values at the
    FMU's defaults and the default heading hold does not move the robot forward."""
    from cosim.coupling.controllers import BOUND
    from cosim.coupling.master import HeadingHold
    from cosim.fmi.description import read_variables, start_value

    variables = read_variables(require_fmu())
    r, s = bound_on_the_robot("walking", {name: start_value(variables, name) for name in BOUND}, HeadingHold())
    assert r.fell_at is not None or s["speed_ratio"] < 0.3, s
