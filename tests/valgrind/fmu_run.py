"""A short fmpy run of the packaged FMU for valgrind memcheck (tests/valgrind/run.sh).

Exercises every path that allocates in the FMU: instantiation (and a refused one), logging, bad
values, stepping with inputs, FMU states (get, serialize, deserialize, set, free, corrupt buffer),
reset, two instances, termination and freeing.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python"))

from fmpy.fmi1 import FMICallException  # noqa: E402

from fmu_support import H, Log, initialized, slave, step_many, varying_inputs, vr  # noqa: E402


def expect_error(call, *args):
    try:
        call(*args)
    except FMICallException:
        return
    raise AssertionError(f"{call.__name__} did not fail")


def main():
    refs = vr()
    log = Log()
    try:
        slave("refused", guid="{00000000-0000-0000-0000-000000000000}")
    except Exception:
        pass
    a = initialized("a", log, logging_on=True, integers={"gait": 2})
    b = initialized("b")
    a.setDebugLogging(True, ["logAll"])
    step_many(a, 50, inputs=varying_inputs)
    a.setDebugLogging(False, ["logAll"])
    step_many(b, 50, inputs=varying_inputs)
    expect_error(a.setReal, [refs["steer"]], [7.0])
    expect_error(a.getReal, [4711])
    expect_error(a.doStep, 5.0, H)
    state = a.getFMUstate()
    a.fmi2GetFMUstate(a.component, __import__('ctypes').byref(state))  # re-use of an existing state
    blob = a.serializeFMUstate(state)
    step_many(a, 20, t0=50 * H)
    a.setFMUstate(state)
    a.freeFMUstate(state)
    restored = b.deSerializeFMUstate(blob)
    b.setFMUstate(restored)
    b.freeFMUstate(restored)
    expect_error(b.deSerializeFMUstate, blob[:-1])
    step_many(b, 20, t0=50 * H)
    b.reset()
    b.setupExperiment(startTime=0.0)
    b.enterInitializationMode()
    b.exitInitializationMode()
    step_many(b, 20)
    for s in (a, b):
        s.terminate()
        s.freeInstance()
    assert log.records, "logging ran"
    print(f"valgrind run: ok ({len(log.records)} log messages)")


if __name__ == "__main__":
    main()
