"""The model's fast paths give the results of the paths they replace (issue 11).

* servo='limited' (Exudyn's PD, the limit correction only on steps near the
  limit) against servo='python' (the user-function PD with the limit at every
  evaluation, the servo before the change);
* Exudyn's foot contacts switched off above the ground against always on;
* one solver step per 1 ms grid interval, whatever the duration;
* the default Newton tolerance (relative 1e-3) against a tight one (1e-8): its
  error is a small part of the 1 ms step's own discretization error.
"""

import numpy as np
import pytest
from model_support import H, replay

from cosim.coupling.master import CommunicationGrid, CosimConfig, HeadingHold, run_cosim
from cosim.fmi.description import DEFAULT_FMU
from cosim.plant.model import QuadrupedModel
from cosim.plant.robot import RobotParams


@pytest.fixture(scope="module")
def walk_commands():
    """3 s of the closed-loop walk's commands with the old servo (servo='python')."""
    assert DEFAULT_FMU.is_file(), f"{DEFAULT_FMU} is missing: run `make fmu` (make test does)"
    commands = []
    config = CosimConfig(duration=3.0, heading=HeadingHold(), robot=RobotParams(servo="python"), progress=False)
    result = run_cosim(config, on_step=lambda t, c, r, tau: commands.append(np.concatenate([c, r])))
    assert result.completed
    return np.asarray(commands), result


def test_limited_servo_is_the_python_servo(walk_commands):
    table, _ = walk_commands
    old = replay(table, servo="python", foot_contact_margin=0.0)
    new = replay(table, servo="limited", foot_contact_margin=0.0)
    assert new.servo_corrected_steps > 0  # the walk comes near the limit
    assert new.servo_limit_misses == 0  # and no step run without the correction ended beyond it
    a, b = old.measure(), new.measure()
    # the same dynamics to the Newton tolerance (measured: 1e-6 m over 8 s)
    assert np.abs(a.cog - b.cog).max() < 1e-5
    assert np.abs(a.q - b.q).max() < 1e-4
    assert np.abs(a.tau - b.tau).max() < 0.5


def test_foot_contacts_switched_off_in_the_air_change_nothing(walk_commands):
    table, _ = walk_commands  # Exudyn's contacts (the linearized contact has no marker to switch off)
    on = replay(table, "linear", foot_contact_margin=0.0, foot_contact_solver="exudyn")
    off = replay(table, "linear", foot_contact_solver="exudyn")  # the default margin
    assert off.foot_contact_off_steps > 0.1 * len(table)  # swing feet are switched off
    assert off.foot_contact_misses == 0
    a, b = on.measure(), off.measure()
    assert np.abs(a.cog - b.cog).max() < 1e-9
    assert np.abs(a.foot_contact_forces - b.foot_contact_forces).max() < 1e-6


def test_closed_loop_walk_new_servo_as_old(walk_commands):
    _, old = walk_commands
    new = run_cosim(CosimConfig(duration=3.0, heading=HeadingHold(), progress=False))
    assert new.completed
    for column in ("cog.x", "cog.y", "trunk.z", "pitch", "roll"):
        assert np.abs(new.record[column] - old.record[column]).max() < 1e-4, column


@pytest.mark.parametrize("duration", [0.2, 2.0, 2.3])  # t_end / 1 ms rounded up for 2.0 and 2.3 s
def test_one_solver_step_per_grid_interval(duration):
    model = QuadrupedModel()
    q0 = model.initial_joint_angles()
    grid = CommunicationGrid(H, lambda m, t: m.set_position_targets(q0))
    n = int(round(duration / H))
    grid.run(model, n * H + 0.5 * H)
    assert grid.points == n + 1
    assert grid.solver_steps <= 1.02 * grid.points  # not two steps per interval


#: the largest share of the step's own pitch error that the default tolerance adds, by contact: on the
#: rubber floor the 1 ms step leaves less in the pitch (1.2e-6 rad over 1.5 s, a fifth of the
#: adhesive floor's) and the tolerance about as much (1.01x measured; on the adhesive floor 5 %)
PITCH_SHARE = {"linear": 0.2, "rubber": 1.5}


@pytest.mark.parametrize("contact", list(PITCH_SHARE))
def test_newton_tolerance_error_is_below_the_step_error(walk_commands, contact):
    """The default relative tolerance (1e-3, issue 11) against 1e-8, both at the 1 ms step,
    measured against what the step itself leaves (1 ms against 0.5 ms, both at 1e-8):
    over 1.5 s of the walk's commands the tolerance moves the COG and the joints by under a
    fifth of that (measured on the adhesive floor: 4 % and 0.4 %), the pitch by PITCH_SHARE."""
    table = walk_commands[0][:1500]
    assert RobotParams().relative_tolerance == 1e-3
    default = replay(table, contact).measure()
    tight = replay(table, contact, relative_tolerance=1e-8).measure()
    half_step = replay(table, contact, relative_tolerance=1e-8, step_size=5e-4).measure()
    step_cog = np.abs(tight.cog - half_step.cog).max()
    assert step_cog > 1e-5  # the comparison has something to compare with
    assert np.abs(default.cog - tight.cog).max() < 0.2 * step_cog
    assert abs(default.pitch - tight.pitch) < PITCH_SHARE[contact] * abs(tight.pitch - half_step.pitch)
    assert np.abs(default.q - tight.q).max() < 0.2 * np.abs(tight.q - half_step.q).max()
