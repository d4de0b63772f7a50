"""The QuadrupedCpg FMU seen from Python, through fmpy and the FMI 2.0 C ABI.

:class:`ControllerFmu` wraps one fmpy ``FMU2Slave`` instance: it checks names
and values against the model description *before* anything runs (so a bad
parameter is refused with its valid range), collects the FMU's log messages,
and exchanges the closed-loop signals as numpy arrays in the contract's joint
order (:data:`cosim.fmi.contract.JOINT_NAMES`). Reading descriptions and checking
values is :mod:`cosim.fmi.description`'s; its names are re-exported here.

The signals exchanged at every step go through :class:`VariableBlock` (ctypes
buffers made once, one fmi2SetReal/fmi2GetReal per block) and
:class:`RealInput` (one checked input without a look-up by name): fmpy's
``setReal``/``getReal`` build ctypes arrays from lists at every call.
"""

from __future__ import annotations

import itertools
import math
import shutil
import sys
from ctypes import byref
from pathlib import Path
from typing import Callable, Iterable, Mapping, Optional

import fmpy.fmi2 as _fmi2
import numpy as np
from fmpy import extract
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2Boolean,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Real,
    fmi2ValueReference,
)
from fmpy.logging import addLoggerProxy

from .contract import GAITS, JOINT_NAMES, LEGS, joint_vars, leg_vars
from .description import (
    DEFAULT_FMU,
    REPO_ROOT,
    FmuConfigurationError,
    FmuError,
    Variable,
    check_values,
    read_model,
    read_variables,
    start_value,
    variables_of,
)

__all__ = [
    "ControllerFmu",
    "LOG_CALLBACKS",
    "route_log",
    "STATUS",
    # defined in cosim.fmi.description and cosim.fmi.contract, kept importable from here
    "DEFAULT_FMU",
    "REPO_ROOT",
    "FmuError",
    "Variable",
    "check_values",
    "read_variables",
    "start_value",
    "variables_of",
    "LEGS",
    "JOINTS",
    "GAITS",
]

#: ``<leg>.<joint>`` names, the order of every 8-vector (:data:`cosim.fmi.contract.JOINT_NAMES`)
JOINTS = JOINT_NAMES
STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")
#: the log categories an instance keeps in :attr:`ControllerFmu.messages` without ``logging``
WARNINGS_AND_ERRORS = ("logStatusWarning", "logStatusError", "logStatusFatal")


# The FMI logger is variadic (a printf format and its arguments), which ctypes
# cannot receive: fmpy's native proxy (addLoggerProxy) formats the message
# first, but it keeps ONE Python logger for the whole process. So there is one
# set of callbacks per process, and messages are routed by instance name.
_log_sinks: dict[str, Callable[[int, str, str], None]] = {}


def _dispatch(_env, instance_name, status, category, message) -> None:
    name = (instance_name or b"").decode("utf-8", "replace")
    sink = _log_sinks.get(name)
    text = (message or b"").decode("utf-8", "replace")
    cat = (category or b"").decode("utf-8", "replace")
    if sink is not None:
        sink(int(status), cat, text)
    else:
        label = STATUS[status] if 0 <= status < len(STATUS) else str(status)
        print(f"[{label}] {name} {cat}: {text}", file=sys.stderr)


LOG_CALLBACKS = fmi2CallbackFunctions()
LOG_CALLBACKS.logger = fmi2CallbackLoggerTYPE(_dispatch)
LOG_CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(_fmi2.calloc)
LOG_CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(_fmi2.free)
addLoggerProxy(byref(LOG_CALLBACKS))


def route_log(instance_name: str, sink: Optional[Callable[[int, str, str], None]]) -> None:
    """Sends the log messages of FMU instance ``instance_name`` to ``sink(status, category, message)``
    (None: print them to stderr). Use :data:`LOG_CALLBACKS` when instantiating."""
    if sink is None:
        _log_sinks.pop(instance_name, None)
    else:
        _log_sinks[instance_name] = sink


_instance_count = itertools.count(1)


class VariableBlock:
    """A fixed list of Real or Boolean variables exchanged in one fmi2Get/fmi2Set call
    through ctypes buffers made once (fmpy's getReal/setReal build them from lists at
    every call); :attr:`values` is a numpy view of the buffer."""

    def __init__(self, slave: FMU2Slave, refs: list[int], boolean: bool = False):
        n = len(refs)
        self._slave = slave
        self._n = n
        self._refs = (fmi2ValueReference * n)(*refs)
        self._buffer = (fmi2Boolean * n)() if boolean else (fmi2Real * n)()
        self._get = slave.fmi2GetBoolean if boolean else slave.fmi2GetReal
        self._set = slave.fmi2SetBoolean if boolean else slave.fmi2SetReal
        self.values = np.ctypeslib.as_array(self._buffer)

    def get(self) -> np.ndarray:
        """The variables' current values (a copy)."""
        self._get(self._slave.component, self._refs, self._n, self._buffer)
        return self.values.copy()

    def set(self) -> None:
        """Sends :attr:`values` to the FMU."""
        self._set(self._slave.component, self._refs, self._n, self._buffer)


class RealInput:
    """One Real input set at every step (e.g. ``steer``): its range checked as
    :meth:`ControllerFmu.set` checks it, without a look-up by name."""

    def __init__(self, fmu: "ControllerFmu", name: str):
        var = fmu.variables[name]
        if var.type != "Real" or var.causality != "input":
            raise FmuError(f"{name} is not a Real input")
        self.name = name
        self._fmu = fmu
        self._low = -math.inf if var.min is None else var.min
        self._high = math.inf if var.max is None else var.max
        self._block = VariableBlock(fmu.slave, [var.value_reference])

    def set(self, value: float) -> None:
        if not (self._low <= value <= self._high):  # also refuses NaN
            check_values(self._fmu.variables, {self.name: value})  # raises with the message
        self._block.values[0] = value
        try:
            self._block.set()
        except FMICallException as e:
            raise FmuError(self._fmu._explain(e)) from None


class ControllerFmu:
    """One instance of the QuadrupedCpg FMU, initialized and ready to step.

    Args:
        fmu_path: the .fmu file.
        parameters: start values of parameters and inputs by contract name,
            e.g. ``{"mu": 0.04, "gait": 2}`` (checked against the model description).
        instance_name: FMI instance name.
        logging: pass ``loggingOn`` to the FMU (all categories); errors are collected in any case.
    """

    def __init__(
        self,
        fmu_path: Path | str = DEFAULT_FMU,
        parameters: Optional[Mapping[str, object]] = None,
        instance_name: str = "controller",
        logging: bool = False,
    ):
        self.path = Path(fmu_path)
        md = read_model(self.path)
        self.variables = variables_of(md)
        parameters = dict(parameters or {})
        check_values(self.variables, parameters)
        self._unzip = extract(str(self.path))
        self.messages: list[tuple[str, str, str]] = []  # (status, category, message)
        # A unique instance name routes this instance's log messages here.
        self.instance_name = f"{instance_name}#{next(_instance_count)}"
        route_log(self.instance_name, lambda st, cat, msg: self.messages.append(
            (STATUS[st] if 0 <= st < len(STATUS) else str(st), cat, msg)))
        self.slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=self._unzip,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=self.instance_name,
        )
        self.time = 0.0
        self._vr_measured = self._refs(
            ["pitch", "roll"] + joint_vars("angle") + joint_vars("velocity") + leg_vars("footForce")
        )
        force = self.variables[leg_vars("footForce")[0]]
        #: N, the range of the footForce inputs (a measured force is clipped into it)
        self.foot_force_range = (force.min, force.max)
        self._vr_commands = self._refs(joint_vars("command") + joint_vars("commandRate") + joint_vars("torque"))
        self.diagnostic_names = joint_vars("medium") + [
            name for signal in ("x", "z", "amplitude", "legLength") for name in leg_vars(signal)
        ]
        self._vr_diagnostics = self._refs(self.diagnostic_names)
        self._vr_stance = self._refs(leg_vars("stance"))
        self._vr_held = self._refs(leg_vars("held"))
        self._measured = VariableBlock(self.slave, self._vr_measured)
        self._commands = VariableBlock(self.slave, self._vr_commands)
        self._diagnostics = VariableBlock(self.slave, self._vr_diagnostics)
        self._stance = VariableBlock(self.slave, self._vr_stance, boolean=True)
        self._held = VariableBlock(self.slave, self._vr_held, boolean=True)
        self._instantiated = False
        try:
            self.slave.instantiate(callbacks=LOG_CALLBACKS, loggingOn=logging)
            self._instantiated = True
            if not logging:  # the FMU's warnings too (a gait the robot does not hold, a clamped amplitude)
                self.slave.setDebugLogging(True, list(WARNINGS_AND_ERRORS))
            self.slave.setupExperiment(startTime=0.0)
            self._set_values(parameters)
            self.slave.enterInitializationMode()
            self.slave.exitInitializationMode()
        except Exception as e:  # FMICallException; fmpy raises a plain Exception when fmi2Instantiate returns NULL
            message = self._explain(e)  # before close(), whose own calls log messages too
            self.close(initialized=False)
            raise FmuConfigurationError(message) from None

    # ---------------------------------------------------------------- plumbing
    def _refs(self, names: Iterable[str]) -> list[int]:
        return [self.variables[n].value_reference for n in names]

    def _explain(self, error: Exception) -> str:
        errors = [m for s, _, m in self.messages if s in ("Error", "Fatal")]
        detail = errors[-1] if errors else (self.messages[-1][2] if self.messages else "no message")
        return f"{error}: {detail}"

    def _set_values(self, values: Mapping[str, object]) -> None:
        for name, value in values.items():
            var = self.variables[name]
            if var.type == "Real":
                self.slave.setReal([var.value_reference], [float(value)])  # type: ignore[arg-type]
            elif var.type in ("Integer", "Enumeration"):
                self.slave.setInteger([var.value_reference], [int(value)])  # type: ignore[arg-type]
            elif var.type == "Boolean":
                self.slave.setBoolean([var.value_reference], [bool(value)])
            else:
                raise FmuError(f"{name}: unsupported type {var.type}")

    # ---------------------------------------------------------------- use
    def real_input(self, name: str) -> RealInput:
        """A handle that sets the Real input ``name`` at every step without a look-up."""
        return RealInput(self, name)

    def set(self, values: Mapping[str, object]) -> None:
        """Sets inputs (or tunable parameters) by name, checked first."""
        check_values(self.variables, values)
        try:
            self._set_values(values)
        except FMICallException as e:
            raise FmuError(self._explain(e)) from None

    def set_measurements(
        self, pitch: float, roll: float, q: np.ndarray, qd: np.ndarray, foot_forces: np.ndarray
    ) -> None:
        """The measured body pitch (rad, nose up positive) and roll (rad, left side up
        positive), joint angles (rad) and velocities (rad/s), and the ground's normal force
        on each foot (N; a contact model's tensile or overshooting value is clipped into the
        input's range). The roll only acts with the FMU's ``levelling`` on, the forces with
        ``contactFeedback`` or ``touchdownSearch``."""
        v = self._measured.values
        n = len(q)
        v[0] = pitch
        v[1] = roll
        v[2 : 2 + n] = q
        v[2 + n : 2 + 2 * n] = qd
        np.clip(foot_forces, *self.foot_force_range, out=v[2 + 2 * n :])
        try:
            self._measured.set()
        except FMICallException as e:
            raise FmuError(self._explain(e)) from None

    def do_step(self, h: float) -> str:
        """Advances the FMU by h seconds from its current time; returns the status name."""
        try:
            status = self.slave.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        except FMICallException as e:
            raise FmuError(self._explain(e)) from None
        self.time += h
        return STATUS[status] if isinstance(status, int) and 0 <= status < len(STATUS) else "OK"

    def commands(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint angle commands (rad), their rates (rad/s) and PD torques (N·m), 8 each."""
        v = self._commands.get()
        return v[:8], v[8:16], v[16:24]

    def diagnostics(self) -> np.ndarray:
        """The values of :attr:`diagnostic_names` (medium values, x, z, amplitude, leg length)."""
        return self._diagnostics.get()

    def stance(self) -> np.ndarray:
        """z > 0 per leg."""
        return self._stance.get().astype(bool)

    def held(self) -> np.ndarray:
        """Per leg, whether the contact feedback holds its oscillator at a switch."""
        return self._held.get().astype(bool)

    def get(self, names: Iterable[str]) -> list:
        """Values of any variables by name."""
        out = []
        for name in names:
            var = self.variables[name]
            if var.type == "Real":
                out.append(self.slave.getReal([var.value_reference])[0])
            elif var.type in ("Integer", "Enumeration"):
                out.append(self.slave.getInteger([var.value_reference])[0])
            else:
                out.append(bool(self.slave.getBoolean([var.value_reference])[0]))
        return out

    def close(self, initialized: bool = True) -> None:
        """Terminates (when ``initialized``: fmi2Terminate is not allowed before the end of the
        initialization) and frees the instance and removes the unpacked FMU."""
        if self._instantiated:
            if initialized:
                try:
                    self.slave.terminate()
                except FMICallException:
                    pass
            self.slave.freeInstance()
            self._instantiated = False
        route_log(self.instance_name, None)
        if self._unzip:
            shutil.rmtree(self._unzip, ignore_errors=True)
            self._unzip = None

    def __enter__(self) -> "ControllerFmu":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
