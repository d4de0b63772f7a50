"""The co-simulation's controllers (cosim.coupling.controllers): the walking controller by default, the
paper's CPG by name, and what each adds in a gait or a scenario; the same defaults wherever a user meets
them (the Python API, the command line, the sweep)."""

from __future__ import annotations

import pytest

from cosim.coupling.controllers import BOUND, CONTROLLERS, CROUCH, TROT, WALKING, controller_parameters
from cosim.coupling.master import CosimConfig
from cosim.fmi.contract import FRONT_LEGS, GAITS, HIND_LEGS, STANDING_HIP, joint_var
from cosim.fmi.description import DEFAULT_FMU, read_variables, start_value
from cosim.plant.robot import RobotParams
from cosim.sweep.spec import FACTORS


def test_the_papers_cpg_is_the_fmus_defaults_in_every_gait_and_scenario():
    for gait in GAITS.values():
        for scenario in ("walk", "traverse"):
            assert controller_parameters("paper", gait, scenario) == {}


def test_the_walking_controller_adds_the_trots_the_bounds_and_the_traversals_parts():
    assert controller_parameters("walking") == dict(WALKING)
    assert controller_parameters("walking", GAITS["trot"]) == {**WALKING, **TROT}
    assert controller_parameters("walking", GAITS["bound"]) == {**WALKING, **BOUND}
    assert controller_parameters("walking", GAITS["pace"]) == dict(WALKING)
    assert controller_parameters("walking", scenario="traverse") == {**WALKING, **CROUCH}
    # every part is an FMU switch or parameter whose default is the paper's (off or 0)
    variables = read_variables(DEFAULT_FMU)
    for name in {**WALKING, **TROT, **CROUCH}:
        assert start_value(variables, name) in (False, 0.0), name
    # the bound's: its feet gathered under the trunk (hind forward, front back), a lower swing than the
    # paper's and a little levelling on the pitch, within the FMU's ranges
    hind = {BOUND[joint_var(leg, "hip", "target")] for leg in HIND_LEGS}
    front = {BOUND[joint_var(leg, "hip", "target")] for leg in FRONT_LEGS}
    assert len(hind) == len(front) == 1 and min(hind) > STANDING_HIP > max(front)
    assert 0 < BOUND["kneeSwing"] < start_value(variables, "kneeSwing")
    assert 0 < BOUND["levellingPitchGain"] < TROT["levellingPitchGain"]
    from cosim.fmi.description import check_values
    check_values(variables, dict(BOUND))


def test_below_half_a_second_the_walking_controllers_bound_crouches_instead():
    """The bound's additions by its period (docs/walking.md, "The bound at T 0.4 s"): below
    BOUND_CROUCH_BELOW_S the crouch (the hind knees flexed, a lower and later swing, no levelling on the
    pitch) instead of the set; a run's period comes from its frequencies, the FMU's defaults otherwise."""
    from cosim.coupling.controllers import BOUND_CROUCH, BOUND_CROUCH_BELOW_S
    from cosim.fmi.contract import STANDING_KNEE, gait_frequencies, gait_period
    from cosim.fmi.description import check_values

    bound = GAITS["bound"]
    assert controller_parameters("walking", bound, period_s=0.4) == {**WALKING, **BOUND_CROUCH}
    assert controller_parameters("walking", bound, period_s=BOUND_CROUCH_BELOW_S) == {**WALKING, **BOUND}
    assert controller_parameters("walking", GAITS["trot"], period_s=0.4) == {**WALKING, **TROT}
    assert controller_parameters("paper", bound, period_s=0.4) == {}
    variables = read_variables(DEFAULT_FMU)
    check_values(variables, dict(BOUND_CROUCH))
    hind_knee = {BOUND_CROUCH[joint_var(leg, "knee", "target")] for leg in HIND_LEGS}
    assert len(hind_knee) == 1 and min(hind_knee) > STANDING_KNEE + 0.1
    assert BOUND_CROUCH["kneeSwing"] < BOUND["kneeSwing"]
    assert BOUND_CROUCH["kneeSwingExponent"] > start_value(variables, "kneeSwingExponent")
    assert BOUND_CROUCH["levellingPitchGain"] == 0.0
    # the run's period from its frequencies: T = pi/omegaStance + pi/omegaSwing
    for period in (0.4, 0.6):
        freqs = gait_frequencies(period, 0.4)
        assert gait_period(freqs["omegaStance"], freqs["omegaSwing"]) == pytest.approx(period)
        config = CosimConfig(controller="walking", parameters={"gait": bound, **freqs})
        expected = BOUND_CROUCH if period < BOUND_CROUCH_BELOW_S else BOUND
        assert all(config.fmu_parameters[k] == v for k, v in expected.items())
    assert gait_period(0.0, 5.0) is None and gait_period(float("nan"), 5.0) is None
    # the FMU's default frequencies are the walk's T 1 s: no crouch in a bound at those
    assert CosimConfig(parameters={"gait": bound}).fmu_parameters["kneeSwing"] == BOUND["kneeSwing"]


def test_the_defaults_are_the_same_wherever_a_user_meets_them():
    config = CosimConfig()
    assert config.controller == "walking" and config.robot == RobotParams() and RobotParams().contact_no_tension
    assert config.fmu_parameters == dict(WALKING)
    assert FACTORS["controller"].default == "walking" and FACTORS["contact"].default == "rubber"
    # a run's own parameters win over its controller's
    own = CosimConfig(parameters={"levelling": False, "gait": GAITS["trot"]}).fmu_parameters
    assert own["levelling"] is False and own["stanceHeightCompensation"] is True


def test_an_unknown_controller_or_scenario_is_refused_with_the_choices():
    with pytest.raises(ValueError, match="unknown controller 'reflexes': one of walking, paper"):
        CosimConfig(controller="reflexes").validate()
    with pytest.raises(ValueError, match="scenario 'run' is not one of walk, traverse"):
        CosimConfig(scenario="run").validate()
    assert set(CONTROLLERS) == {"walking", "paper"}


def test_the_cli_warns_of_an_unheld_gait_unless_the_controller_adds_its_own_set(capsys):
    from cosim.cli import _warn_unheld

    _warn_unheld(["bound", "pace"], "walking")  # the walking controller has a bound set, no pace set
    err = capsys.readouterr().err
    assert "the pace is not held" in err and "the bound" not in err
    _warn_unheld(["bound"], "paper")
    assert "the bound is not held: with the paper's CPG alone" in capsys.readouterr().err
