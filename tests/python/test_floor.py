"""The foot contact that cannot pull (the model's default, ``--contact rubber``): its parameters follow
from the foot's properties, it never pulls a foot in a walk or a trot, and the solvers that cannot apply
it refuse it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cosim.analysis.metrics import expected_speed, walk_summary
from cosim.coupling.controllers import WALKING
from cosim.coupling.master import CosimConfig, HeadingHold, run_cosim, run_on_grid
from cosim.experiments.presets import CONTACTS, DEFAULT_CONTACT, RUBBER_FOOT, robot_with_contact
from cosim.fmi.contract import GAITS, LEGS, OMEGA_STANCE, gait_frequencies
from cosim.plant.model import QuadrupedModel
from cosim.plant.robot import RobotParams

RUBBER = robot_with_contact("rubber")


def test_the_default_robot_stands_on_the_rubber_foot():
    assert DEFAULT_CONTACT == "rubber" and CONTACTS["rubber"] == {} and RUBBER == RobotParams()
    assert RobotParams().contact_no_tension and not robot_with_contact("linear").contact_no_tension


def test_the_rubber_law_is_the_rubber_foots():
    law = {f: getattr(RUBBER, f) for f in ("contact_stiffness", "contact_damping", "contact_exponent",
                                            "contact_no_tension", "contact_damping_depth")}
    # Gent: Shore A 60 is 3.6 MPa; Hertz for a 3 cm sphere of it: 1.11e6 N/m^1.5
    assert RUBBER_FOOT.youngs_modulus_pa == pytest.approx(3.6e6, rel=0.01)
    assert law["contact_stiffness"] == pytest.approx(RUBBER_FOOT.hertz_stiffness, rel=0.02)
    assert law["contact_damping"] == pytest.approx(RUBBER_FOOT.damping, rel=0.02)
    assert law["contact_exponent"] == 1.5 and law["contact_no_tension"] is True
    # under a third of the robot's weight the sole gives 2.7 mm, a tenth of the sphere's radius
    assert RUBBER_FOOT.static_depth_m == pytest.approx(2.7e-3, rel=0.02)
    assert law["contact_damping_depth"] < RUBBER_FOOT.static_depth_m


def test_exudyns_contact_objects_refuse_what_they_cannot_apply():
    with pytest.raises(ValueError, match="contact_exponent, contact_damping_depth, contact_no_tension need "
                                         "foot_contact_solver='linearized'"):
        QuadrupedModel(replace(RUBBER, foot_contact_solver="exudyn"))
    with pytest.raises(ValueError, match="contact_exponent must be at least 1"):
        QuadrupedModel(replace(RUBBER, contact_exponent=0.5))
    with pytest.raises(ValueError, match="contact_damping_depth must be >= 0"):
        QuadrupedModel(replace(RUBBER, contact_damping_depth=-1e-3))


def test_the_robot_stands_on_it_in_equilibrium():
    m = QuadrupedModel(RUBBER)
    q0 = m.initial_joint_angles()
    cog, forces = [], []

    def at_point(model, t):
        state = model.measure()
        cog.append(state.cog)
        forces.append(state.foot_forces.sum())
        model.set_position_targets(q0, np.zeros(8))

    run_on_grid(m, 1.0, at_point)
    assert np.abs(np.array(cog) - cog[0]).max() < 2e-4  # started at the Hertz depth, not the linear one
    weight = RUBBER.total_mass * RUBBER.gravity
    assert forces[0] == pytest.approx(weight, rel=0.02)


def test_a_walk_on_it_never_pulls_a_foot():
    """Every communication point recorded: the ground's normal force on each foot is never below zero,
    also at the fast lift-offs that the linear law pulls back (it does, at the same points: -100 N and
    less), and the walk with the walking controller goes forward at its speed."""
    config = CosimConfig(duration=4.0, heading=HeadingHold(), record_every=1, progress=False)
    assert config.robot == RUBBER and config.fmu_parameters == dict(WALKING)
    result = run_cosim(config)
    assert result.completed
    forces = result.record.stack([f"{leg}.footForce" for leg in LEGS]).T
    assert forces.min() >= 0.0
    assert (forces == 0.0).any(axis=1).all()  # every foot lifts off
    speed = walk_summary(result.record)["steady_speed_m_s"] / expected_speed(0.0225, OMEGA_STANCE)
    assert 0.85 < speed < 1.15

    adhesive = run_cosim(replace(config, robot=robot_with_contact("linear"), controller="paper"))
    pulled = adhesive.record.stack([f"{leg}.footForce" for leg in LEGS])
    assert pulled.min() < -100.0


def test_a_trot_on_it_never_pulls_a_foot():
    """A trot lifts two feet at once, faster than the walk lifts one: still never below zero."""
    trot = {"gait": GAITS["trot"], **gait_frequencies(0.8, 0.5)}
    result = run_cosim(CosimConfig(duration=3.0, heading=HeadingHold(), parameters=trot, record_every=1,
                                   progress=False))
    assert result.completed
    forces = result.record.stack([f"{leg}.footForce" for leg in LEGS])  # (time, leg)
    assert forces.min() >= 0.0
    assert (forces[:, [0, 3]] == 0.0).all(axis=1).any()  # the LF-RH diagonal lifts off together
