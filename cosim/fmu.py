"""The QuadrupedCpg FMU seen from Python, through fmpy and the FMI 2.0 C ABI.

:class:`ControllerFmu` wraps one fmpy ``FMU2Slave`` instance: it checks names
and values against the model description *before* anything runs (so a bad
parameter is refused with its valid range), collects the FMU's log messages,
and exchanges the closed-loop signals as numpy arrays in the contract's joint
order (:data:`cosim.contract.JOINT_NAMES`). Reading descriptions and checking
values is :mod:`cosim.description`'s; its names are re-exported here.
"""

from __future__ import annotations

import itertools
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
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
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
    # defined in cosim.description and cosim.contract, kept importable from here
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

#: ``<leg>.<joint>`` names, the order of every 8-vector (:data:`cosim.contract.JOINT_NAMES`)
JOINTS = JOINT_NAMES
STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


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
        self._instantiated = False
        try:
            self.slave.instantiate(callbacks=LOG_CALLBACKS, loggingOn=logging)
            self._instantiated = True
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
        values = np.concatenate(([pitch, roll], q, qd, np.clip(foot_forces, *self.foot_force_range)))
        try:
            self.slave.setReal(self._vr_measured, values.tolist())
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
        v = np.asarray(self.slave.getReal(self._vr_commands))
        return v[:8], v[8:16], v[16:24]

    def diagnostics(self) -> np.ndarray:
        """The values of :attr:`diagnostic_names` (medium values, x, z, amplitude, leg length)."""
        return np.asarray(self.slave.getReal(self._vr_diagnostics))

    def stance(self) -> np.ndarray:
        """z > 0 per leg."""
        return np.asarray(self.slave.getBoolean(self._vr_stance), dtype=bool)

    def held(self) -> np.ndarray:
        """Per leg, whether the contact feedback holds its oscillator at a switch."""
        return np.asarray(self.slave.getBoolean(self._vr_held), dtype=bool)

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
