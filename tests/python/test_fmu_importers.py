"""The packaged FMU run by two independent importers.

- fmpy `simulate_fmu` alone (every input has a start value): the oscillator of LF has the paper's
  period pi/omega_swing + pi/omega_stance (DESIGN.md errata, eq. 3) within 2 %.
- libcosimpy (libcosim of the Open Simulation Platform) runs it and agrees with fmpy on every Real
  output. Facts: its times are integer nanoseconds, it ignores Enumeration variables, inputs go through
  an override manipulator.
"""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu

from fmu_support import H, initialized, real_outputs, require_fmu, vr


def hip_maxima_times(t, x):
    """Times of the maxima of x, refined by a parabola through the three samples around each."""
    i = np.where((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]))[0] + 1
    a, b, c = x[i - 1], x[i], x[i + 1]
    return t[i] + 0.5 * (a - c) / (a - 2 * b + c) * (t[1] - t[0])


@pytest.mark.parametrize(
    "omega_swing, omega_stance",
    [(4 * math.pi, 4 * math.pi / 3), (3 * math.pi, 1.5 * math.pi)],
    ids=["default walk T=1s", "T=1s duty 2/3"],
)
def test_simulate_fmu_alone_has_the_papers_period(omega_swing, omega_stance):
    result = simulate_fmu(
        str(require_fmu()), stop_time=8.0, output_interval=H, step_size=H,
        start_values={"omegaSwing": omega_swing, "omegaStance": omega_stance},
        output=["LF.x", "LF.z", "LF.stance", "LF.hip.command"],
    )
    t, x = result["time"], result["LF.x"]
    assert t[-1] == pytest.approx(8.0)
    settled = t > 3.0
    maxima = hip_maxima_times(t[settled], x[settled])
    period = np.mean(np.diff(maxima))
    expected = math.pi / omega_swing + math.pi / omega_stance
    assert period == pytest.approx(expected, rel=0.02), f"period {period:.4f} s, expected {expected:.4f} s"
    duty = np.mean(result["LF.stance"][settled])
    assert duty == pytest.approx((math.pi / omega_stance) / expected, abs=0.03)
    assert np.all(np.isfinite(result["LF.hip.command"]))


def run_fmpy(n_steps, pitch_from_step_1):
    """mu = 0.0225 set at initialization, pitch set from the second step on, like the libcosim run."""
    refs = vr()
    s = initialized("fmpy", reals={"mu": 0.0225})
    names = real_outputs()
    for k in range(n_steps):
        if k == 1:
            s.setReal([refs["pitch"]], [pitch_from_step_1])
        s.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
    out = s.getReal([refs[n] for n in names])
    s.terminate()
    s.freeInstance()
    return dict(zip(names, out))


def run_libcosim(n_steps, pitch_from_step_1):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(step_size=int(round(H * 1e9)))
    i = ex.add_local_slave(CosimLocalSlave(fmu_path=str(require_fmu()), instance_name="ctl"))
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(i)}
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    manipulator = CosimManipulator.create_override()
    ex.add_manipulator(manipulator)
    assert ex.real_initial_value(i, refs["mu"], 0.0225)
    assert ex.step(1)
    assert manipulator.slave_real_values(i, [refs["pitch"]], [pitch_from_step_1])
    assert ex.step(n_steps - 1)
    names = real_outputs()
    values = observer.last_real_values(i, [refs[n] for n in names])
    return dict(zip(names, values))


def test_libcosim_agrees_with_fmpy():
    n = 1000
    a = run_fmpy(n, 0.1)
    b = run_libcosim(n, 0.1)
    assert a.keys() == b.keys()
    for name in a:
        assert b[name] == pytest.approx(a[name], rel=1e-9, abs=1e-12), f"{name}: fmpy {a[name]}, libcosim {b[name]}"
    # The pitch reached the hip commands (bias compensation on by default): not a trivially equal run.
    assert a["LF.hip.command"] != pytest.approx(a["LF.hip.medium"] + a["LF.x"], abs=1e-6)
