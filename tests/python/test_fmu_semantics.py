"""Behaviour of the packaged FMU at the FMI 2.0 interface, through fmpy's FMU2Slave.

The contract (fmu/ documentation, issue 3): a call in the wrong state is an error that names the call
and the state; unknown value references are errors; a bad value is an error whose message names the
variable, the value and the valid range, it is not applied, and the instance goes on working; instances
are independent; reset works; FMU states round-trip bit for bit, in the same and in another instance,
and a corrupt or foreign buffer is refused; logging honours fmi2SetDebugLogging.
"""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2DoStepStatus, fmi2LastSuccessfulTime, fmi2Terminated

from cosim.fmi.contract import LEGS, is_left
from fmu_support import H, Log, initialized, model_description, real_outputs, slave, step_many, varying_inputs, vr

REFS = None


def refs():
    global REFS
    REFS = REFS or vr()
    return REFS


def rejects(call, *args):
    with pytest.raises(FMICallException) as e:
        call(*args)
    return e.value.status


# ---- call sequences ----------------------------------------------------------------


def test_calls_in_the_wrong_state_are_errors_naming_call_and_state():
    log = Log()
    s = slave("seq", log)
    assert rejects(s.doStep, 0.0, H) == 3
    assert any("fmi2DoStep" in m and "Instantiated" in m for m in log.errors()), log.text()
    assert rejects(s.exitInitializationMode) == 3
    assert rejects(s.getReal, [refs()["LF.x"]]) == 3
    assert rejects(s.terminate) == 3
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    log.clear()
    assert rejects(s.setupExperiment, None, 0.0) == 3
    assert any("fmi2SetupExperiment" in m and "Initialization Mode" in m for m in log.errors()), log.text()
    assert rejects(s.doStep, 0.0, H) == 3
    s.exitInitializationMode()
    assert rejects(s.enterInitializationMode) == 3
    s.doStep(0.0, H)  # still usable after all those errors
    s.terminate()
    log.clear()
    assert rejects(s.doStep, H, H) == 3
    assert any("Terminated" in m for m in log.errors()), log.text()
    s.getReal([refs()["LF.x"]])  # final values can be read
    s.freeInstance()


def test_unknown_value_references_and_wrong_types_are_errors():
    log = Log()
    s = initialized("vr", log)
    assert rejects(s.getReal, [4711]) == 3
    assert any("4711" in m for m in log.errors()), log.text()
    assert rejects(s.getReal, [refs()["gait"]]) == 3  # an Enumeration, read with fmi2GetInteger
    assert rejects(s.getInteger, [refs()["mu"]]) == 3
    assert rejects(s.getBoolean, [refs()["LF.x"]]) == 3
    assert rejects(s.getString, [1]) == 3
    assert rejects(s.setReal, [refs()["LF.hip.command"]], [0.0]) == 3
    assert any("output" in m for m in log.errors())
    assert s.getInteger([refs()["gait"]]) == [1]
    s.doStep(0.0, H)
    s.freeInstance()


def test_do_step_checks_time_and_step_size():
    log = Log()
    s = initialized("time", log)
    assert rejects(s.doStep, 0.5, H) == 3
    assert any("currentCommunicationPoint = 0.5" in m for m in log.errors()), log.text()
    assert rejects(s.doStep, 0.0, 0.0) == 3
    assert rejects(s.doStep, 0.0, -H) == 3
    assert rejects(s.doStep, 0.0, math.nan) == 3
    for k in range(10):  # fmpy's communication points: 0.1 is sent as 0.10000000000000003
        s.doStep(k * 0.1 + (3e-17 if k == 1 else 0.0), 0.1)
    assert s.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(1.0)
    assert s.getBooleanStatus(fmi2Terminated) is False
    assert rejects(s.getStatus, fmi2DoStepStatus) == 2  # discard: no asynchronous step
    s.doStep(1.0, 0.0123)  # variable communication step size
    s.freeInstance()


def test_stop_time_is_enforced():
    s = slave("stop")
    s.setupExperiment(startTime=0.0, stopTime=0.01)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.doStep(0.0, 0.01)
    assert rejects(s.doStep, 0.01, H) == 3
    s.freeInstance()


def test_wrong_guid_and_unsupported_functions():
    with pytest.raises(Exception):
        slave("guid", guid="{00000000-0000-0000-0000-000000000000}")
    log = Log()
    s = initialized("unsupported", log)
    assert rejects(s.getDirectionalDerivative, [refs()["LF.x"]], [refs()["pitch"]], [1.0]) == 3
    assert any("not supported" in m for m in log.errors())
    s.doStep(0.0, H)
    s.freeInstance()


# ---- bad values ------------------------------------------------------------------------


@pytest.mark.parametrize("name, value, value_text, range_text", [
    ("mu", 2.0, "= 2 ", "[0, 1] rad2"),
    ("mu", math.nan, "= NaN ", "[0, 1] rad2"),
    ("maxStep", 0.5, "= 0.5 ", "[0.00001, 0.01] s"),
    ("steer", 1.5, "= 1.5 ", "[-0.9, 0.9]"),
    ("LF.hip.transitionTime", 0.0, "= 0 ", "[0.001, 1000] s"),
    ("omegaSwing", math.inf, "= inf ", "[0.01, 100] rad/s"),
])
def test_bad_real_is_rejected_named_and_not_applied(name, value, value_text, range_text):
    log = Log()
    s = slave("bad", log)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    before = s.getReal([refs()[name]])
    assert rejects(s.setReal, [refs()[name]], [value]) == 3
    message = " ".join(log.errors())
    assert f"`{name}` {value_text}" in message and range_text in message, message
    assert s.getReal([refs()[name]]) == before, "the bad value was applied"
    s.exitInitializationMode()
    rows = step_many(s, 5)  # the instance still works
    assert np.all(np.isfinite(rows))
    s.freeInstance()


def test_a_call_with_one_bad_value_applies_none():
    s = initialized("atomic")
    names = ["pitch", "steer"]
    before = s.getReal([refs()[n] for n in names])
    assert rejects(s.setReal, [refs()["pitch"], refs()["steer"]], [0.2, 5.0]) == 3
    assert s.getReal([refs()[n] for n in names]) == before
    s.setReal([refs()["pitch"], refs()["steer"]], [0.2, 0.5])
    assert s.getReal([refs()[n] for n in names]) == [0.2, 0.5]
    s.freeInstance()


def test_bad_boolean_enumeration_and_fixed_parameters():
    log = Log()
    s = initialized("kinds", log)
    assert rejects(s.setBoolean, [refs()["biasCompensation"]], [2]) == 3
    assert any("`biasCompensation` = 2" in m for m in log.errors()), log.text()
    assert rejects(s.setInteger, [refs()["gait"]], [7]) == 3
    assert any("`gait` = 7" in m and "1 (walk)" in m for m in log.errors()), log.text()
    assert s.getInteger([refs()["gait"]]) == [1]
    log.clear()
    assert rejects(s.setReal, [refs()["mu"]], [0.01]) == 3  # fixed: only before the end of initialization
    assert any("`mu` is a fixed parameter" in m for m in log.errors()), log.text()
    # Tunable parameters and inputs can be set between steps.
    s.setBoolean([refs()["biasCompensation"]], [False])
    s.setInteger([refs()["gait"]], [2])
    assert s.getBoolean([refs()["biasCompensation"]]) == [False]
    step_many(s, 3)
    s.freeInstance()


def test_invalid_parameter_combination_is_reported_at_exit_initialization():
    log = Log()
    s = slave("combo", log)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([refs()["mu"], refs()["amplitudeLimit"]], [0.25, 0.3])  # sqrt(mu) = 0.5 > 0.3
    assert rejects(s.exitInitializationMode) == 3
    assert any("fmi2ExitInitializationMode" in m and "amplitudeLimit" in m for m in log.errors()), log.text()
    s.setReal([refs()["amplitudeLimit"]], [0.6])  # still in Initialization Mode: fix and go on
    s.exitInitializationMode()
    step_many(s, 3)
    s.freeInstance()


def test_inputs_that_make_the_network_too_stiff_are_rejected_between_steps():
    log = Log()
    s = initialized("stiff", log)
    step_many(s, 2)
    assert rejects(s.setReal, [refs()["omegaSwing"]], [100.0]) == 3  # in range, but too fast for maxStep
    assert any("too stiff" in m and "not applied" in m for m in log.errors()), log.text()
    assert s.getReal([refs()["omegaSwing"]]) == [4 * math.pi]
    step_many(s, 2, t0=2 * H)
    s.freeInstance()


def test_amplitude_clamp_is_a_warning():
    log = Log()
    s = initialized("clamp", log, reals={"mu": 0.04, "amplitudeLimit": 0.25})
    s.setDebugLogging(True, ["logStatusWarning"])
    assert s.fmi2DoStep(s.component, 0.0, H, 1) == 0
    s.setReal([refs()["steer"]], [0.5])  # right hips asked for 0.3 rad > 0.25
    assert s.fmi2DoStep(s.component, H, H, 1) == 1  # fmi2Warning
    warnings = [(c, m) for st, c, m in log.records if st == "WARNING"]
    assert warnings and warnings[0][0] == "logStatusWarning" and "amplitudeLimit" in warnings[0][1], log.text()
    clamped = s.getBoolean([refs()[f"{leg}.amplitudeClamped"] for leg in LEGS])
    assert clamped == [not is_left(leg) for leg in LEGS]  # the right legs
    assert s.getReal([refs()["RF.amplitude"]]) == [0.25]
    assert s.fmi2DoStep(s.component, 2 * H, H, 1) == 0  # only the step where the clamp started warns
    s.freeInstance()


def test_choosing_a_gait_the_robot_does_not_hold_is_a_warning_naming_it():
    """The pace and the bound warn, at initialization and at a change to them (docs/walking.md, "The
    bound and the pace"); the walk and the trot do not."""
    log = Log()
    s = slave("pace", log, logging_on=True)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setInteger([refs()["gait"]], [3])
    assert s.fmi2ExitInitializationMode(s.component) == 1  # fmi2Warning
    warnings = [m for st, c, m in log.records if st == "WARNING" and c == "logStatusWarning"]
    assert len(warnings) == 1, log.text()
    assert "the pace is chosen at t = 0 s" in warnings[0] and "abduction" in warnings[0], log.text()
    log.clear()
    s.setInteger([refs()["gait"]], [2])
    assert s.fmi2DoStep(s.component, 0.0, H, 1) == 0
    s.setInteger([refs()["gait"]], [4])
    assert s.fmi2DoStep(s.component, H, H, 1) == 1
    assert s.fmi2DoStep(s.component, 2 * H, H, 1) == 0  # only the step of the change warns
    warnings = [m for st, _, m in log.records if st == "WARNING"]
    assert len(warnings) == 1 and "the bound is chosen" in warnings[0] and "walking.md" in warnings[0], log.text()
    s.freeInstance()


# ---- logging ---------------------------------------------------------------------------


def test_logging_honours_set_debug_logging():
    log = Log()
    s = initialized("quiet", log)
    step_many(s, 20, inputs=varying_inputs)
    assert log.records == [], "nothing is logged on the normal path unless asked"
    s.setDebugLogging(True, ["logAll"])
    step_many(s, 1, t0=20 * H)
    assert any(c == "logAll" and "fmi2DoStep" in m for _, c, m in log.records), log.text()
    s.setDebugLogging(False, [])
    log.clear()
    assert rejects(s.getReal, [4711]) == 3
    assert log.records == [], "all categories off, errors included"
    assert rejects(s.setDebugLogging, True, ["logNothing"]) == 3
    s.setDebugLogging(True, ["logEvents"])
    s.terminate()
    assert any(c == "logEvents" and "fmi2Terminate" in m for _, c, m in log.records), log.text()
    s.freeInstance()


# ---- instances, reset, FMU states -------------------------------------------------------


def test_two_instances_side_by_side_are_independent():
    a = initialized("a", integers={"gait": 2})
    b = initialized("b", reals={"mu": 0.01})
    rows_a, rows_b = [], []
    for k in range(300):
        rows_a += step_many(a, 1, t0=k * H, inputs=lambda _, k=k: varying_inputs(k))
        rows_b += step_many(b, 1, t0=k * H)
    alone = initialized("alone", integers={"gait": 2})
    rows_alone = step_many(alone, 300, inputs=varying_inputs)
    assert rows_a == rows_alone, "b's presence changed a"
    assert rows_a != rows_b
    for s in (a, b, alone):
        s.freeInstance()


def test_reset_gives_a_fresh_instance():
    s = initialized("r", reals={"mu": 0.0144}, integers={"gait": 3})
    step_many(s, 100, inputs=varying_inputs)
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    start = next(float(v.start) for v in model_description().modelVariables if v.name == "mu")
    assert s.getReal([refs()["mu"]]) == [start], "start values are back"
    s.exitInitializationMode()
    fresh = initialized("fresh")
    assert step_many(s, 200, inputs=varying_inputs) == step_many(fresh, 200, inputs=varying_inputs)
    s.freeInstance()
    fresh.freeInstance()


def test_state_round_trip_bit_for_bit_in_same_and_other_instance():
    a = initialized("a", integers={"gait": 4})
    step_many(a, 400, inputs=varying_inputs)
    a.setReal([refs()["pitch"]], [0.07])  # a value set after the last step belongs to the state too
    state = a.getFMUstate()
    blob = a.serializeFMUstate(state)
    later = lambda k: varying_inputs(k + 400)  # noqa: E731
    first = step_many(a, 300, t0=400 * H, inputs=lambda k: later(k) if k else {})

    a.setFMUstate(state)  # time goes back to 0.4 s
    assert a.getReal([refs()["pitch"]]) == [0.07]
    assert step_many(a, 300, t0=400 * H, inputs=lambda k: later(k) if k else {}) == first
    a.freeFMUstate(state)

    b = slave("b")  # only instantiated: the state brings it to Step Complete at 0.4 s
    b_state = b.deSerializeFMUstate(blob)
    b.setFMUstate(b_state)
    b.freeFMUstate(b_state)
    assert step_many(b, 300, t0=400 * H, inputs=lambda k: later(k) if k else {}) == first
    assert np.array(first).std() > 0
    a.freeInstance()
    b.freeInstance()


def test_corrupt_or_foreign_state_is_rejected_and_instance_goes_on():
    log = Log()
    s = initialized("c", log)
    step_many(s, 10)
    state = s.getFMUstate()
    blob = bytearray(s.serializeFMUstate(state))
    s.freeFMUstate(state)
    damaged = bytearray(blob)
    damaged[len(blob) // 2] ^= 0x01
    for bad, word in [(bytes(damaged), "corrupt"), (bytes(blob[:-3]), "length"), (b"not a state at all" * 4, "magic"),
                      (b"", "short")]:
        log.clear()
        assert rejects(s.deSerializeFMUstate, bad) == 3
        assert any(word in m for m in log.errors()), (word, log.text())
    rows = step_many(s, 5, t0=10 * H)
    assert np.all(np.isfinite(rows))
    s.freeInstance()


def test_state_taken_before_initialization():
    s = slave("early")
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([refs()["mu"]], [0.09])
    blob = s.serializeFMUstate(s.getFMUstate())
    t = slave("early2")
    t.setFMUstate(t.deSerializeFMUstate(blob))
    assert t.getReal([refs()["mu"]]) == [0.09]  # in Initialization Mode, with mu set
    t.exitInitializationMode()
    s.exitInitializationMode()
    assert step_many(s, 50) == step_many(t, 50)
    s.freeInstance()
    t.freeInstance()


def test_outputs_after_set_real_without_do_step_are_those_of_the_last_step():
    s = initialized("hold")
    step_many(s, 10)
    names = real_outputs()
    out_vrs = [refs()[n] for n in names]
    before = s.getReal(out_vrs)
    s.setReal([refs()["pitch"], refs()["LF.hip.angle"]], [0.3, 1.0])
    assert s.getReal(out_vrs) == before
    s.doStep(10 * H, H)
    assert s.getReal(out_vrs) != before
    s.freeInstance()
