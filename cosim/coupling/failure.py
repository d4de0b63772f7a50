"""A run's dynamics that cannot go on: Exudyn's solver gave up, or the state it reached is impossible.

Two ways the plant's integration ends a run, each at the step it happens and before any further call
reaches the FMU (issue 22, item 4):

- ``exudyn.SolveDynamic`` raises ``exudyn.SolverError`` (its Newton iteration diverged, the step could
  not be reduced further, the linear solve failed): :func:`solver_error_failure`;
- the state at a communication point is not finite, or a joint's angle or velocity is outside what the
  FMU's inputs accept (±2π rad, ±1000 rad/s: no servo turns a joint at 1,000 rad/s; a diverged
  integration does): :func:`impossible_state`. Fed on, the FMU would refuse the value and the run
  would end on an FMU range error that names the wrong cause.

Either is recorded as a :class:`SolverFailure` with the state's figures; the record up to it is kept.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Mapping, Optional

import numpy as np

from ..fmi.contract import JOINT_NAMES, joint_vars

#: how every SolverFailure.message begins
SOLVER_FAILED = "the solver failed"
#: SolverFailure.cause values
SOLVER_ERROR = "Exudyn's solver failed"
IMPOSSIBLE_STATE = "impossible state"


@dataclass(frozen=True)
class StateLimits:
    """The joint states the FMU accepts (its inputs' ranges): rad and rad/s, as (min, max)."""

    angle: tuple[float, float]
    velocity: tuple[float, float]

    @classmethod
    def of(cls, variables: Mapping) -> "StateLimits":
        """The limits of the FMU's ``<leg>.<joint>.angle`` and ``.velocity`` inputs (``read_variables``)."""

        def span(kind: str) -> tuple[float, float]:
            vs = [variables[n] for n in joint_vars(kind)]
            lo = max((v.min for v in vs if v.min is not None), default=-math.inf)
            hi = min((v.max for v in vs if v.max is not None), default=math.inf)
            return lo, hi

        return cls(angle=span("angle"), velocity=span("velocity"))


@dataclass(frozen=True)
class SolverFailure:
    """The plant's integration ended the run at ``time_s``: ``cause`` (SOLVER_ERROR, IMPOSSIBLE_STATE),
    ``detail`` in words, ``state`` the figures of the last state read (SI units, in the names)."""

    time_s: float
    cause: str
    detail: str
    state: dict = field(default_factory=dict)

    @property
    def message(self) -> str:
        return f"{SOLVER_FAILED} at {self.time_s:.3f} s: {self.cause} ({self.detail})"

    def to_json(self) -> dict:
        return {**asdict(self), "message": self.message}


def cause_in(text: str) -> Optional[str]:
    """The cause of a :attr:`SolverFailure.message` (SOLVER_ERROR or IMPOSSIBLE_STATE), or None if ``text`` is
    not one: "the solver failed at 4.930 s: impossible state (…)" gives "impossible state"."""
    if not text.startswith(SOLVER_FAILED):
        return None
    return text.split(": ", 1)[-1].split(" (")[0]


def state_figures(m) -> dict:
    """The figures of a Measurement that say what the state was: the trunk's height, tilt and speed, the
    fastest joint."""
    qd = np.asarray(m.qd, dtype=float)
    fastest = int(np.nanargmax(np.abs(qd))) if np.isfinite(qd).any() else 0
    return {
        "trunk_z_m": float(m.trunk_position[2]),
        "roll_rad": float(m.roll),
        "pitch_rad": float(m.pitch),
        "trunk_speed_m_s": float(np.linalg.norm(m.trunk_velocity)),
        "fastest_joint": JOINT_NAMES[fastest],
        "fastest_joint_velocity_rad_s": float(qd[fastest]),
    }


def _plausible(m, limits: StateLimits) -> bool:
    """The quick test of every communication point (a few µs, in plain floats: numpy's reductions of such
    short arrays cost more; the words are found only when it fails): NaN fails every comparison, and a sum
    is finite only if every term is."""
    (a_lo, a_hi), (v_lo, v_hi) = limits.angle, limits.velocity
    return (all(a_lo <= v <= a_hi for v in m.q.tolist()) and all(v_lo <= v <= v_hi for v in m.qd.tolist())
            and math.isfinite(m.roll + m.pitch + sum(m.trunk_position.tolist()) + sum(m.trunk_velocity.tolist())
                              + sum(m.foot_forces.tolist())))


def impossible_state(m, limits: StateLimits) -> Optional[str]:
    """Why the Measurement ``m`` cannot be fed to the controller, in words, or None if it can: a value that
    is not finite, a joint angle or velocity outside ``limits``."""
    if _plausible(m, limits):
        return None
    arrays = {"trunk position": m.trunk_position, "trunk velocity": m.trunk_velocity,
              "roll and pitch": (m.roll, m.pitch), "joint angles": m.q, "joint velocities": m.qd,
              "foot forces": m.foot_forces}
    bad = [name for name, a in arrays.items() if not np.all(np.isfinite(np.asarray(a, dtype=float)))]
    if bad:
        return f"not finite: {', '.join(bad)}"
    for values, (lo, hi), what, unit in ((m.q, limits.angle, "angle", "rad"),
                                         (m.qd, limits.velocity, "velocity", "rad/s")):
        for name, v in zip(JOINT_NAMES, values):
            if not lo <= v <= hi:
                return f"{name} {what} {v:.1f} {unit} is outside [{lo:g}, {hi:g}] {unit}"
    return None


def state_failure(time_s: float, m, limits: StateLimits) -> Optional[SolverFailure]:
    """The IMPOSSIBLE_STATE failure of the Measurement ``m`` read at ``time_s``, or None if it can be fed on."""
    why = impossible_state(m, limits)
    return None if why is None else SolverFailure(time_s, IMPOSSIBLE_STATE, why, state_figures(m))


def solver_error_failure(time_s: float, error: Exception, mbs=None, last=None) -> SolverFailure:
    """A SolverFailure for ``exudyn.SolverError`` raised at ``time_s``, with what the stored solver says
    (``mbs.sys['dynamicSolver']``'s convergence flags) and the figures of ``last`` (a Measurement)."""
    flags = []
    solver = (getattr(mbs, "sys", None) or {}).get("dynamicSolver") if mbs is not None else None
    conv = getattr(solver, "conv", None)
    if conv is not None:
        for name, words in (("newtonSolutionDiverged", "Newton diverged"),
                            ("stepReductionFailed", "no smaller step converged"),
                            ("linearSolverFailed", "the linear solve failed"),
                            ("massMatrixNotInvertible", "the mass matrix is singular")):
            if getattr(conv, name, False):
                flags.append(words)
    detail = ", ".join(flags) or str(error) or type(error).__name__  # no "; ": a study splits causes there
    return SolverFailure(time_s, SOLVER_ERROR, detail, state_figures(last) if last is not None else {})
