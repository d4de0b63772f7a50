"""The QuadrupedCpg FMU seen from Python, through fmpy and the FMI 2.0 C ABI.

:class:`ControllerFmu` wraps one fmpy ``FMU2Slave`` instance: it checks names
and values against the model description *before* anything runs (so a bad
parameter is refused with its valid range), collects the FMU's log messages,
and exchanges the closed-loop signals as numpy arrays in the contract's joint
order (``LF.hip, LF.knee, RF.hip, ..., RH.knee``).
"""

from __future__ import annotations

import itertools
import math
import shutil
import sys
from ctypes import byref
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Mapping, Optional

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
import fmpy.fmi2 as _fmi2
from fmpy.logging import addLoggerProxy

#: Repository root and the FMU that ``make fmu`` builds.
REPO_ROOT = Path(__file__).resolve().parent.parent
DEFAULT_FMU = REPO_ROOT / "target" / "fmu" / "QuadrupedCpg.fmu"

LEGS = ("LF", "RF", "LH", "RH")
JOINTS = tuple(f"{leg}.{joint}" for leg in LEGS for joint in ("hip", "knee"))
GAITS = {"walk": 1, "trot": 2, "pace": 3, "bound": 4}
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


class FmuError(RuntimeError):
    """An FMU that is missing, or a call or value it refused (with its log)."""


@dataclass(frozen=True)
class Variable:
    """What the model description says of one variable."""

    name: str
    value_reference: int
    type: str  # Real, Integer, Boolean, Enumeration
    causality: str
    variability: str
    unit: Optional[str]
    min: Optional[float]
    max: Optional[float]
    description: str
    start: Optional[str] = None  #: as written in the model description


def read_variables(fmu_path: Path | str = DEFAULT_FMU) -> dict[str, Variable]:
    """The FMU's variables by name, from its modelDescription.xml."""
    return variables_of(_model_description(fmu_path))


def _model_description(fmu_path: Path | str):
    path = Path(fmu_path)
    if not path.is_file():
        raise FmuError(f"FMU not found: {path} (build it with `make fmu`)")
    return read_model_description(str(path))


def variables_of(md) -> dict[str, Variable]:
    """The variables of an fmpy ModelDescription by name, with units and ranges
    from their declared types where they have none of their own."""
    out = {}
    for v in md.modelVariables:
        unit = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
        vmin = v.min if v.min is not None else (v.declaredType.min if v.declaredType is not None else None)
        vmax = v.max if v.max is not None else (v.declaredType.max if v.declaredType is not None else None)
        out[v.name] = Variable(
            name=v.name,
            value_reference=v.valueReference,
            type=v.type,
            causality=v.causality,
            variability=v.variability,
            unit=unit,
            min=float(vmin) if vmin is not None else None,
            max=float(vmax) if vmax is not None else None,
            description=v.description or "",
            start=v.start,
        )
    return out


def start_value(variables: Mapping[str, Variable], name: str, overrides: Optional[Mapping[str, object]] = None) -> float:
    """The value ``name`` starts with: from ``overrides`` or the model description, as a float."""
    if overrides and name in overrides:
        return float(overrides[name])  # type: ignore[arg-type]
    start = variables[name].start
    if start is None:
        raise FmuError(f"{name} has no start value")
    return 1.0 if start == "true" else 0.0 if start == "false" else float(start)


def check_values(variables: Mapping[str, Variable], values: Mapping[str, object], settable: Iterable[str] = ("parameter", "input")) -> None:
    """Raises FmuError naming the first unknown, non-settable or out-of-range value."""
    allowed = tuple(settable)
    for name, value in values.items():
        var = variables.get(name)
        if var is None:
            known = sorted(n for n, v in variables.items() if v.causality in allowed)
            raise FmuError(f"unknown FMU variable {name!r}; settable ones are: {', '.join(known)}")
        if var.causality not in allowed:
            raise FmuError(f"FMU variable {name!r} is an {var.causality}, it cannot be set")
        if var.type == "Boolean":
            if not isinstance(value, (bool, np.bool_)) and value not in (0, 1):
                raise FmuError(f"{name} must be true or false, got {value!r}")
            continue
        try:
            x = float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise FmuError(f"{name} must be a number, got {value!r}") from None
        lo = -math.inf if var.min is None else var.min
        hi = math.inf if var.max is None else var.max
        if not (math.isfinite(x) and lo <= x <= hi):
            unit = f" {var.unit}" if var.unit else ""
            raise FmuError(f"{name} = {value!r} is out of its valid range [{var.min}, {var.max}]{unit}")
        if var.type in ("Integer", "Enumeration") and x != int(x):
            raise FmuError(f"{name} must be an integer, got {value!r}")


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
        md = _model_description(self.path)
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
        vr = lambda names: [self.variables[n].value_reference for n in names]  # noqa: E731
        self._vr_pitch = vr(["pitch"])
        self._vr_measured = vr(["pitch"] + [f"{j}.angle" for j in JOINTS] + [f"{j}.velocity" for j in JOINTS])
        self._vr_commands = vr(
            [f"{j}.command" for j in JOINTS] + [f"{j}.commandRate" for j in JOINTS] + [f"{j}.torque" for j in JOINTS]
        )
        self.diagnostic_names = (
            [f"{j}.medium" for j in JOINTS]
            + [f"{leg}.{s}" for s in ("x", "z", "amplitude", "legLength") for leg in LEGS]
        )
        self._vr_diagnostics = vr(self.diagnostic_names)
        self._vr_stance = vr([f"{leg}.stance" for leg in LEGS])
        self._vr_clamped = vr([f"{leg}.amplitudeClamped" for leg in LEGS])
        self._instantiated = False
        try:
            self.slave.instantiate(callbacks=LOG_CALLBACKS, loggingOn=logging)
            self._instantiated = True
            self.slave.setupExperiment(startTime=0.0)
            self._set_values(parameters)
            self.slave.enterInitializationMode()
            self.slave.exitInitializationMode()
        except FMICallException as e:
            self.close()
            raise FmuError(self._explain(e)) from None
        except Exception as e:  # fmpy raises a plain Exception when fmi2Instantiate returns NULL
            self.close()
            raise FmuError(self._explain(e)) from None

    # ---------------------------------------------------------------- plumbing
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

    def set_measurements(self, pitch: float, q: np.ndarray, qd: np.ndarray) -> None:
        """The measured body pitch (rad, nose up positive), joint angles (rad) and velocities (rad/s)."""
        values = np.concatenate(([pitch], q, qd))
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

    def close(self) -> None:
        """Terminates and frees the instance and removes the unpacked FMU."""
        if self._instantiated:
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
