"""The linearized foot contact (``RobotParams.foot_contact_solver="linearized"``,
cosim.plant.foot_contact and the native contact/ crate) against Exudyn's own contact: the same
law at a state, the same motion within what the 1 ms step itself leaves, the same walk. Exudyn's
contact object applies the laws that pull (the adhesive ``linear`` and ``hunt-crossley``), so the
comparison is made on them."""

from dataclasses import replace

import numpy as np
import pytest
from model_support import replay

import cosim.plant.foot_contact as foot_contact
from cosim.analysis.metrics import walk_summary
from cosim.coupling.master import CosimConfig, HeadingHold, run_cosim, run_on_grid
from cosim.experiments.presets import robot_with_contact
from cosim.fmi.description import DEFAULT_FMU
from cosim.plant.model import QuadrupedModel
from cosim.plant.robot import RobotParams

ADHESIVE = robot_with_contact("linear")
LINEARIZED = replace(ADHESIVE, foot_contact_solver="linearized")


@pytest.fixture(scope="module")
def walk_commands() -> np.ndarray:
    """1.5 s of the closed-loop walk's joint commands (Exudyn's contact)."""
    assert DEFAULT_FMU.is_file(), f"{DEFAULT_FMU} is missing: run `make fmu` (make test does)"
    commands = []
    run_cosim(CosimConfig(duration=1.5, heading=HeadingHold(), robot=ADHESIVE, controller="paper", progress=False),
              on_step=lambda t, c, r, tau: commands.append(np.concatenate([c, r])))
    return np.asarray(commands)


def test_forces_at_rest_are_exudyns():
    exudyn = QuadrupedModel(replace(ADHESIVE, foot_contact_solver="exudyn")).measure()
    linearized = QuadrupedModel(LINEARIZED).measure()
    assert exudyn.foot_forces.min() > 50.0
    np.testing.assert_allclose(linearized.foot_contact_forces, exudyn.foot_contact_forces, rtol=1e-9, atol=1e-9)


def test_motion_follows_exudyns_contact_within_the_steps_own_error(walk_commands):
    """Over 1.5 s of the walk's commands the COG of the linearized contact stays as close to
    Exudyn's contact's as Exudyn's does to itself at half the step (measured 0.07 mm both)."""
    exudyn = replay(walk_commands, "linear", foot_contact_solver="exudyn").measure()
    half_step = replay(walk_commands, "linear", foot_contact_solver="exudyn", step_size=5e-4).measure()
    linearized_model = replay(walk_commands, "linear", foot_contact_solver="linearized")
    linearized = linearized_model.measure()
    step_error = np.abs(half_step.cog - exudyn.cog).max()
    assert step_error > 1e-5  # the walk moves the COG enough to compare
    assert np.abs(linearized.cog - exudyn.cog).max() < 3.0 * step_error
    assert np.abs(linearized.foot_forces - exudyn.foot_forces).max() < 0.05 * exudyn.foot_forces.max()
    assert linearized_model._linear_feet.redone_steps > 0  # touch-downs and lift-offs were solved again


def test_hunt_crossley_walk_is_exudyns():
    """The physical contact with the reflexes (the walking goals' configuration), 4 s: the same
    speed, load and slip (12 s measured: 0.2467 m/s both, 81.1 and 81.2 % loaded, 1.8 and 1.9 mm)."""
    summaries = []
    for solver in ("exudyn", "linearized"):
        robot = replace(robot_with_contact("hunt-crossley"), foot_contact_solver=solver)
        result = run_cosim(
            CosimConfig(duration=4.0, heading=HeadingHold(), robot=robot, progress=False)
        )
        assert result.completed
        summaries.append(walk_summary(result.record))
    exudyn, linearized = summaries
    assert linearized["steady_speed_m_s"] == pytest.approx(exudyn["steady_speed_m_s"], rel=0.02)
    assert linearized["stance_loaded_share"] == pytest.approx(exudyn["stance_loaded_share"], abs=0.02)
    assert linearized["slip_per_stance_mean_m"] == pytest.approx(exudyn["slip_per_stance_mean_m"], abs=1e-3)


def test_standing_still():
    m = QuadrupedModel(LINEARIZED)
    q0 = m.initial_joint_angles()
    cog = []

    def at_point(model, t):
        cog.append(model.measure().cog)
        model.set_position_targets(q0, np.zeros(8))

    run_on_grid(m, 2.0, at_point)
    drift = np.abs(np.array(cog) - cog[0]).max()
    assert drift < 1e-4  # Exudyn's contact: 0.012 mm in 5 s


def test_bad_settings_are_refused_with_the_choices():
    with pytest.raises(ValueError, match="exudyn, linearized"):
        QuadrupedModel(RobotParams(foot_contact_solver="native"))
    with pytest.raises(ValueError, match="0, 1 or 2"):
        QuadrupedModel(replace(LINEARIZED, contact_impact_model=3))


def test_a_non_finite_state_is_an_error_and_the_contact_stays_usable():
    m = QuadrupedModel(LINEARIZED)
    q, qd = (np.array(a) for a in m.coordinates())
    feet = m._linear_feet
    bad = q.copy()
    bad[4] = np.nan
    with pytest.raises(FloatingPointError, match="non-finite"):
        feet.update(bad, qd)
    feet.update(q, qd)
    assert feet.forces[:, 2].min() > 50.0


def test_a_missing_library_says_how_to_build_it(monkeypatch, tmp_path):
    monkeypatch.setattr(foot_contact, "LIBRARY", tmp_path / "libfoot_contact.so")
    monkeypatch.setattr(foot_contact, "_library", None)
    with pytest.raises(FileNotFoundError, match="make native"):
        QuadrupedModel(LINEARIZED)
