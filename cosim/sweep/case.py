"""One case of a study and its result row.

A :class:`Case` is the complete, normalised set of inputs of one independent
co-simulation: every factor that applies to its scenario, defaults filled in
(see :data:`cosim.sweep.spec.FACTORS`), so that a case given with a default
spelled out and one leaving it implicit are the same case. Its :attr:`Case.key`
is a hash of those inputs: a rerun of a study finds a finished case by it.

A :class:`ResultRow` is what a case produced: its inputs, how it ended
(:data:`STATUSES`), the figures of merit (SI units, in the names) and what it
cost. Rows are plain JSON objects on disk (:mod:`cosim.sweep.store`).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, fields
from typing import Any, Optional

#: How a case ended. ``success``/``failure``: simulated, the scenario's success
#: test passed or not; ``refused``: the planner refused the geometry or the FMU its parameters (no
#: simulation); ``error``: the case raised; ``timeout``: it ran past its time
#: limit (its worker was restarted); ``worker-died``: its worker process died.
STATUSES = ("success", "failure", "refused", "error", "timeout", "worker-died")
#: statuses of a case that did not give an answer about the robot (``--retry-failed`` reruns them)
UNFINISHED_STATUSES = ("error", "timeout", "worker-died")


@dataclass(frozen=True)
class Case:
    """The inputs of one co-simulation: factor name -> value (JSON scalars).

    ``fault`` is a test hook of the runner, never set by a spec: ``"hang"``
    sleeps past any time limit, ``"exit"`` kills the worker process, ``"raise"``
    raises. It is part of the key.
    """

    inputs: tuple[tuple[str, Any], ...]  #: sorted (name, value) pairs
    fault: Optional[str] = None

    @classmethod
    def of(cls, inputs: dict, fault: Optional[str] = None) -> "Case":
        return cls(tuple(sorted(inputs.items())), fault)

    def as_dict(self) -> dict:
        return dict(self.inputs)

    def __getitem__(self, name: str) -> Any:
        return self.as_dict()[name]

    def get(self, name: str, default: Any = None) -> Any:
        return self.as_dict().get(name, default)

    @property
    def scenario(self) -> str:
        return self["scenario"]

    @property
    def key(self) -> str:
        """16 hex digits of the SHA-256 of the canonical JSON of the inputs."""
        payload = {"inputs": self.as_dict()}
        if self.fault:
            payload["fault"] = self.fault
        text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def label(self) -> str:
        return ", ".join(f"{k}={v}" for k, v in self.inputs)


@dataclass
class ResultRow:
    """One case's outcome (one line of ``results.jsonl``, one row of ``results.csv``)."""

    key: str
    inputs: dict
    status: str  #: one of STATUSES
    success: bool = False
    reason: str = ""  #: why it failed, was refused, raised, timed out (empty on success)
    completed: Optional[bool] = None  #: ran to its end time (else stopped by a fall)
    fell: Optional[bool] = None
    fell_at_s: Optional[float] = None
    came_out: Optional[bool] = None  #: traverse: the trunk's rear passed the wall's back face
    min_top_clearance_m: Optional[float] = None  #: traverse: trunk to the hole's top (< 0: into the lintel)
    min_left_clearance_m: Optional[float] = None
    min_right_clearance_m: Optional[float] = None
    #: traverse: the clearances the plan's excursion model predicts (each side: the same for both)
    predicted_top_clearance_m: Optional[float] = None
    predicted_side_clearance_m: Optional[float] = None
    crouch_hip_height_m: Optional[float] = None  #: traverse: the plan's crouch
    crouch_amplitude_rad: Optional[float] = None  #: traverse: the plan's crouched hip amplitude
    #: traverse: the trunk's largest excursions while in the wall (cosim.analysis.excursion)
    excursion_heave_m: Optional[float] = None
    excursion_pitch_rad: Optional[float] = None
    excursion_roll_rad: Optional[float] = None
    excursion_sway_m: Optional[float] = None
    excursion_yaw_rad: Optional[float] = None
    final_hip_height_m: Optional[float] = None  #: mean over the last 1 s
    steady_speed_m_s: Optional[float] = None  #: fitted after the start-up
    expected_speed_m_s: Optional[float] = None
    lateral_drift_m: Optional[float] = None
    max_abs_pitch_rad: Optional[float] = None
    max_abs_roll_rad: Optional[float] = None
    stance_loaded_share: Optional[float] = None  #: gait quality (cosim.analysis.gait.gait_metrics), means over the legs
    slip_per_stance_mean_m: Optional[float] = None
    duty_measured: Optional[float] = None
    dragged_swings: Optional[int] = None
    simulated_s: Optional[float] = None
    computing_s: Optional[float] = None  #: s of computing of the last attempt, on its worker
    attempts: int = 1
    first_error: str = ""  #: the reason of the first attempt when it was retried
    worker: str = ""
    finished_utc: str = ""
    extra: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, d: dict) -> "ResultRow":
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})

    def flat(self) -> dict:
        """One flat row for the CSV: the inputs first, then the outcome (``extra`` left out)."""
        out = {k: v for k, v in self.inputs.items()}
        for k, v in asdict(self).items():
            if k not in ("inputs", "extra"):
                out[k] = v
        return out
