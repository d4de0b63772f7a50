"""A failed solver step ends the run with its own error (issue 22, item 4).

Real parts only: Exudyn's solver made to fail by a Newton tolerance it cannot meet, a diverged state written
into the model, the packaged FMU through fmpy, a study case through the sweep's worker function.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from cosim.coupling.failure import IMPOSSIBLE_STATE, SOLVER_ERROR, SOLVER_FAILED, cause_in, impossible_state
from cosim.coupling.master import ClosedLoop, CosimConfig, run_cosim
from cosim.coupling.records import Recorder
from cosim.fmi.contract import JOINT_NAMES
from cosim.fmi.description import DEFAULT_FMU
from cosim.fmi.fmu import ControllerFmu
from cosim.plant.model import QuadrupedModel
from cosim.plant.robot import RobotParams
from cosim.sweep.spec import normalise
from cosim.sweep.study import _cause_class
from cosim.sweep.task import FmuRef, run_case

pytestmark = pytest.mark.skipif(not DEFAULT_FMU.is_file(), reason="build the FMU first (make fmu)")

#: Newton tolerances no step of the robot meets (relative, and absolute in N; robot.py: 1e-10 N fails at rest)
UNREACHABLE = {"relative_tolerance": 1e-14, "absolute_tolerance": 1e-14}


def test_exudyns_failure_ends_the_run_as_the_solvers_failure_and_no_further_step_reaches_the_fmu():
    steps = []
    config = CosimConfig(duration=0.5, robot=RobotParams(**UNREACHABLE),
                         progress=False)
    r = run_cosim(config, on_step=lambda t, *_: steps.append(t))
    f = r.solver_failure
    assert f is not None, "the solver did not fail: the test's tolerances no longer break it"
    print(f.message)
    assert not r.completed and r.fell_at is None
    assert f.cause == SOLVER_ERROR and f.message.startswith(f"{SOLVER_FAILED} at ")
    assert 0.0 <= f.time_s < 0.5 and "; " not in f.message  # a study splits a row's causes on "; "
    assert f.state["trunk_z_m"] > 0.5  # the state before the failed step: standing
    # The FMU stepped at the points before the failure and never after it.
    assert steps and max(steps) <= f.time_s + 1e-9
    assert r.settings_json()["solver_failure"]["cause"] == SOLVER_ERROR


def _loop_at_rest(**params) -> tuple[ClosedLoop, QuadrupedModel, ControllerFmu]:
    config = CosimConfig(duration=0.1, progress=False)
    fmu = ControllerFmu(DEFAULT_FMU, parameters=config.fmu_parameters)
    model = QuadrupedModel(config.robot)
    loop = ClosedLoop(config, fmu, Recorder(capacity=10, fmu=fmu, walls=model.walls), n_steps=100)
    return loop, model, fmu


def test_an_impossible_state_is_refused_before_the_fmu_sees_it():
    loop, model, fmu = _loop_at_rest()
    try:
        qd = np.zeros(8)
        knee = JOINT_NAMES.index("LF.knee")
        qd[knee] = 1452.7  # what the diverged bound fed the FMU
        model.reset_state(qd=qd)
        assert loop.at_point(model, 0.0) is False
        f = loop.failure
        assert f is not None and f.cause == IMPOSSIBLE_STATE and not loop.completed
        assert "LF.knee velocity 1452.7 rad/s" in f.detail and "[-1000, 1000] rad/s" in f.detail
        assert f.state["fastest_joint"] == "LF.knee" and f.state["fastest_joint_velocity_rad_s"] == 1452.7
        assert loop.points == 0 and fmu.time == 0.0  # no doStep
        assert not [m for m in fmu.messages if m[0] in ("Error", "Fatal")]  # no value reached its range check
    finally:
        fmu.close()


def test_impossible_state_names_what_is_not_finite_or_out_of_range():
    loop, model, fmu = _loop_at_rest()
    fmu.close()
    limits = loop.limits
    assert limits.angle == pytest.approx((-2 * math.pi, 2 * math.pi)) and limits.velocity == (-1000.0, 1000.0)
    m = model.measure()
    assert impossible_state(m, limits) is None  # the robot at rest
    assert impossible_state(replace(m, roll=float("nan")), limits) == "not finite: roll and pitch"
    assert impossible_state(replace(m, trunk_velocity=np.array([0.0, math.inf, 0.0])), limits) == \
        "not finite: trunk velocity"
    qd = np.array(m.qd)
    qd[0] = float("nan")
    assert impossible_state(replace(m, qd=qd), limits) == "not finite: joint velocities"
    q = np.array(m.q)
    q[JOINT_NAMES.index("RH.hip")] = 7.0
    assert impossible_state(replace(m, q=q), limits).startswith("RH.hip angle 7.0 rad is outside [-6.28319")
    assert impossible_state(replace(m, q=q), replace(limits, angle=(-8.0, 8.0))) is None


def test_a_study_records_the_solvers_failure_as_its_cause(tmp_path):
    case = normalise({"scenario": "walk", "duration_s": 0.5, **{f"robot.{k}": v for k, v in UNREACHABLE.items()}})
    row = run_case(case, FmuRef.of(DEFAULT_FMU), keep_dir=str(tmp_path))
    print(row["status"], row["reason"])
    assert row["status"] == "failure" and row["reason"].startswith(f"{SOLVER_FAILED} at ")
    assert _cause_class(row["status"], row["reason"]) == f"{SOLVER_FAILED}: {SOLVER_ERROR}"
    assert cause_in(row["reason"]) == SOLVER_ERROR and cause_in("fell at 2.00 s") is None

