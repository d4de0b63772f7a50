"""A study's specification: its factors, its design and its cases.

A spec is a TOML or JSON file, or command-line flags, or both (flags win)::

    [study]
    design = "lhs"          # "grid" (every combination) or "lhs" (seeded Latin hypercube)
    samples = 40            # lhs: number of cases
    seed = 1                # lhs
    time_limit_s = 900      # per case (default: by scenario, see default_time_limit)
    map = ["hole_height_m", "hole_width_m"]   # the success map's axes

    [factors]
    scenario = "traverse"                         # a scalar: fixed
    hole_height_m = [0.4, 0.5, 0.6]               # a list: levels
    hole_width_m = {min = 0.76, max = 1.2}        # a range: lhs draws in it; a grid needs steps = N
    mode = ["position", "torque"]
    "param.levellingGain" = 0.8                   # any FMU parameter by its FMI name
    robot = {kp = 2500.0}                         # RobotParams fields (or "robot.kp" = 2500.0)
    planner = {extension_time = 6.0}              # PlannerSettings fields, traverse only

Every value is checked here, before any simulation: a bad key or value ends
with :class:`SpecError` naming it and its valid range. See :data:`FACTORS`
(``python -m cosim sweep --list-factors``).
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Optional

import numpy as np

from ..coupling.controllers import CONTROLLERS, DEFAULT_CONTROLLER
from ..experiments.presets import CONTACTS, DEFAULT_CONTACT
from ..fmi.contract import GAITS
from .case import Case


class SpecError(ValueError):
    """A study spec that cannot be run: the message names the bad key or value."""


@dataclass(frozen=True)
class Factor:
    """One input a study may vary."""

    name: str
    group: str  #: scenario, obstacle, robot, controller
    doc: str
    default: Any = None  #: None: from the scenario or the FMU (see :func:`normalise`)
    lo: Optional[float] = None  #: exclusive lower bound of a number
    hi: Optional[float] = None  #: inclusive upper bound of a number
    choices: tuple = ()  #: the values of a choice
    kind: str = "real"  #: real, choice, bool
    scenarios: tuple = ("walk", "traverse")  #: the scenarios it applies to


_BOTH = ("walk", "traverse")
#: The named factors. FMU parameters (``param.<FMI name>``) and robot fields (``robot.<RobotParams field>``)
#: come on top.
FACTORS: dict[str, Factor] = {
    f.name: f
    for f in (
        Factor("scenario", "scenario", "what each case runs: a walk on flat ground or the traversal of the hole",
               "traverse", choices=("walk", "traverse"), kind="choice"),
        Factor("duration_s", "scenario", "simulated time of a walk, s", 8.0, 0.0, 600.0, scenarios=("walk",)),
        Factor("hole_height_m", "obstacle", "height of the hole, m", 0.4, 0.0, 5.0, scenarios=("traverse",)),
        Factor("hole_width_m", "obstacle", "width of the hole, m", 0.8, 0.0, 10.0, scenarios=("traverse",)),
        Factor("wall_distance_m", "obstacle", "from the trunk's front to the wall's face, m", 1.3, 0.05, 50.0,
               scenarios=("traverse",)),
        Factor("wall_thickness_m", "obstacle", "thickness of the wall, m", 0.2, 0.0, 5.0, scenarios=("traverse",)),
        Factor("trunk_mass_kg", "robot", "trunk mass, kg (the model's 36 kg by default)", 36.0, 0.0, 1000.0),
        Factor("friction", "robot", "foot friction coefficient", 0.8, 0.0, 5.0),
        Factor("contact", "robot", "foot contact model (cosim.experiments.presets.CONTACTS): rubber, the floor "
               "that cannot pull, or the adhesive linear and hunt-crossley of earlier results", DEFAULT_CONTACT,
               choices=tuple(CONTACTS), kind="choice"),
        Factor("amplitude_rad", "controller", "hip amplitude sqrt(mu), rad (default: 0.1 traverse, the FMU's walk)",
               None, 0.0, 1.0),
        Factor("period_s", "controller", "gait period, s, at the FMU's duty factor (default the FMU's 1 s)",
               None, 0.13, 60.0),
        Factor("duty_factor", "controller", "stance share of the gait period (default the FMU's 0.75); sets "
               "omegaStance and omegaSwing with period_s", None, 0.05, 0.95),
        Factor("gait", "controller", "the gait", "walk", choices=tuple(GAITS), kind="choice"),
        Factor("heading_hold", "controller", "the master's heading and lateral hold (the FMU's steer input) on "
               "(a traversal always holds the hole's centre)", True, kind="bool", scenarios=("walk",)),
        Factor("mode", "controller", "actuation: servo angle commands or the FMU's PD torques", "position",
               choices=("position", "torque"), kind="choice"),
        Factor("controller", "controller", "the controller (cosim.coupling.controllers.CONTROLLERS): walking, "
               "or paper for the paper's CPG", DEFAULT_CONTROLLER, choices=tuple(CONTROLLERS), kind="choice"),
        Factor("heading_gains", "controller", "the traversal's heading and lateral hold "
               "(cosim.experiments.scenarios.HOLDS): its own stiffer gains, or a walk's", "traversal",
               choices=("traversal", "walk"), kind="choice", scenarios=("traverse",)),
        Factor("transition_timing", "scenario", "how the traversal's posture changes are timed "
               "(cosim.experiments.scenarios.TRANSITION_TIMINGS)", "clock", choices=("clock", "progress"),
               kind="choice", scenarios=("traverse",)),
    )
}

DESIGNS = ("grid", "lhs")
#: most cases a spec may produce
MAX_CASES = 100_000


def default_time_limit(case: Case) -> float:
    """s, a case's time limit when the spec gives none: a walk 60 s + 10 s per simulated s;
    a traversal (100-250 s of computing measured here) 1800 s."""
    if case.scenario == "walk":
        return 60.0 + 10.0 * float(case["duration_s"])
    return 1800.0


@dataclass
class StudySpec:
    """A parsed spec: the factors (name -> fixed value, list of levels, or (lo, hi[, steps]) range) and the design."""

    factors: dict[str, Any] = field(default_factory=dict)
    design: str = "grid"
    samples: Optional[int] = None
    seed: int = 0
    time_limit_s: Optional[float] = None
    map_axes: Optional[tuple[str, str]] = None

    def to_json(self) -> dict:
        factors = {k: ({"min": v.lo, "max": v.hi, **({"steps": v.steps} if v.steps else {})}
                       if isinstance(v, Range) else v) for k, v in self.factors.items()}
        return {"study": {"design": self.design, "samples": self.samples, "seed": self.seed,
                          "time_limit_s": self.time_limit_s,
                          "map": list(self.map_axes) if self.map_axes else None},
                "factors": factors}

    def varied(self) -> list[str]:
        """The factors with more than one value, in the spec's order."""
        return [k for k, v in self.factors.items() if isinstance(v, Range) or (isinstance(v, list) and len(v) > 1)]

    def axes(self) -> tuple[Optional[str], Optional[str]]:
        """The success map's axes: the spec's, else the first two varied factors."""
        if self.map_axes:
            return self.map_axes
        v = [k for k in self.varied() if k != "scenario"]
        return (v[0] if v else None, v[1] if len(v) > 1 else None)

    def cases(self, fmu_path=None) -> list[Case]:
        """The study's cases, normalised, duplicates dropped (a walk ignores the obstacle)."""
        raw = _grid(self.factors) if self.design == "grid" else _lhs(self.factors, self.samples or 0, self.seed)
        out, seen = [], set()
        for inputs in raw:
            case = normalise(inputs, fmu_path)
            if case.key not in seen:
                seen.add(case.key)
                out.append(case)
        return out


@dataclass(frozen=True)
class Range:
    """A continuous range of a real factor: lhs draws uniformly in [lo, hi]; a grid takes ``steps`` values."""

    lo: float
    hi: float
    steps: Optional[int] = None


# --------------------------------------------------------------------------- parsing
def load_spec_file(path: Path | str) -> dict:
    """The raw spec of a ``.toml`` or ``.json`` file."""
    path = Path(path)
    if not path.is_file():
        raise SpecError(f"spec file not found: {path}")
    try:
        if path.suffix == ".toml":
            return tomllib.loads(path.read_text())
        if path.suffix == ".json":
            return json.loads(path.read_text())
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as e:
        raise SpecError(f"{path}: {e}") from None
    raise SpecError(f"spec file {path}: the name must end in .toml or .json")


def parse_spec(raw: dict, fmu_path=None) -> StudySpec:
    """A :class:`StudySpec` from the raw (TOML/JSON) structure; SpecError on any bad key or value."""
    if not isinstance(raw, dict):
        raise SpecError("a spec is a table with [study] and [factors]")
    unknown = set(raw) - {"study", "factors"}
    if unknown:
        raise SpecError(f"unknown spec section(s) {', '.join(sorted(unknown))}: the sections are study, factors")
    study = {k: v for k, v in (raw.get("study", {}) or {}).items() if v is not None}
    known = {"design", "samples", "seed", "time_limit_s", "map"}
    bad = set(study) - known
    if bad:
        raise SpecError(f"unknown [study] key(s) {', '.join(sorted(bad))}: valid ones are {', '.join(sorted(known))}")
    spec = StudySpec()
    spec.design = study.get("design", "grid")
    if spec.design not in DESIGNS:
        raise SpecError(f"study.design = {spec.design!r}: one of {', '.join(DESIGNS)}")
    if "samples" in study:
        s = study["samples"]
        if isinstance(s, bool) or not isinstance(s, int) or not 1 <= s <= MAX_CASES:
            raise SpecError(f"study.samples = {s!r}: an integer in [1, {MAX_CASES}]")
        spec.samples = s
    if spec.design == "lhs" and spec.samples is None:
        raise SpecError("study.samples is required with design = \"lhs\" (the number of cases)")
    if "seed" in study:
        if isinstance(study["seed"], bool) or not isinstance(study["seed"], int) or study["seed"] < 0:
            raise SpecError(f"study.seed = {study['seed']!r}: an integer >= 0")
        spec.seed = study["seed"]
    if study.get("time_limit_s") is not None:
        t = study["time_limit_s"]
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not (math.isfinite(t) and t > 0):
            raise SpecError(f"study.time_limit_s = {t!r}: a number of seconds > 0")
        spec.time_limit_s = float(t)
    factors = raw.get("factors", {}) or {}
    if not isinstance(factors, dict):
        raise SpecError("[factors] must be a table of factor = value(s)")
    spec.factors = _flatten_factors(factors)
    variables = _fmu_variables(fmu_path) if any(k.startswith("param.") for k in spec.factors) else None
    for name, value in spec.factors.items():
        spec.factors[name] = _check_factor(name, value, spec.design, variables)
    _check_conflicts(spec.factors)
    _check_scenarios(spec.factors)
    if study.get("map") is not None:
        m = study["map"]
        if not (isinstance(m, list) and len(m) == 2 and all(isinstance(a, str) for a in m)):
            raise SpecError(f"study.map = {m!r}: two factor names, e.g. [\"hole_height_m\", \"hole_width_m\"]")
        for a in m:
            if a not in spec.factors and a not in FACTORS:
                raise SpecError(f"study.map axis {a!r} is not a factor: one of {', '.join(FACTORS)} or of this "
                                f"study's {', '.join(spec.factors)}")
        spec.map_axes = (m[0], m[1])
    n = _count(spec)
    if n > MAX_CASES:
        raise SpecError(f"the grid has {n} cases, more than {MAX_CASES}: use design = \"lhs\" with samples")
    return spec


def _flatten_factors(factors: dict) -> dict:
    out = {}
    for name, value in factors.items():
        if name in ("param", "robot", "planner") and isinstance(value, dict):
            for sub, v in value.items():
                out[f"{name}.{sub}"] = v
        else:
            out[name] = value
    return out


def _fmu_variables(fmu_path):
    from ..fmi.description import DEFAULT_FMU, FmuError, read_variables

    try:
        return read_variables(fmu_path or DEFAULT_FMU)
    except FmuError as e:
        raise SpecError(str(e)) from None


#: the value of a ``planner.<field>`` factor that sets an Optional field to None (a case's inputs are JSON scalars,
#: and a None input is a default left out)
NONE = "none"


def _robot_fields() -> dict:
    from ..plant.robot import RobotParams

    return {f.name: f.type for f in fields(RobotParams)}


def _planner_fields() -> dict:
    from ..experiments.planner import PlannerSettings

    return {f.name: f.type for f in fields(PlannerSettings)}


def _check_factor(name: str, value: Any, design: str, variables) -> Any:
    """The checked value (a scalar, a list of levels or a Range)."""
    if isinstance(value, dict):
        return _check_range(name, value, design, variables)
    if isinstance(value, list):
        if not value:
            raise SpecError(f"factor {name}: an empty list of levels")
        levels = [_check_value(name, v, variables) for v in value]
        if len(set(map(json.dumps, levels))) != len(levels):
            raise SpecError(f"factor {name}: repeated levels in {value!r}")
        return levels
    return _check_value(name, value, variables)


def _check_range(name: str, value: dict, design: str, variables) -> Range:
    bad = set(value) - {"min", "max", "steps"}
    if bad or "min" not in value or "max" not in value:
        raise SpecError(f"factor {name}: a range is {{min = A, max = B}} (and steps = N in a grid), got {value!r}")
    lo, hi = (_check_value(name, value[k], variables) for k in ("min", "max"))
    if isinstance(lo, (bool, str)) or isinstance(hi, (bool, str)):
        raise SpecError(f"factor {name}: a range needs numbers, got {value!r}")
    if not lo < hi:
        raise SpecError(f"factor {name}: range min {lo} must be below max {hi}")
    steps = value.get("steps")
    if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int) or steps < 2):
        raise SpecError(f"factor {name}: steps = {steps!r} must be an integer >= 2")
    if design == "grid" and steps is None:
        raise SpecError(f"factor {name}: a range in a grid needs steps, e.g. {{min = {lo}, max = {hi}, steps = 3}}")
    return Range(float(lo), float(hi), steps)


def _check_value(name: str, value: Any, variables) -> Any:
    if name.startswith("param."):
        from ..fmi.description import FmuError, check_values

        pname = name[len("param."):]
        if isinstance(value, str) and pname == "gait":
            raise SpecError("use the factor gait = \"trot\" for the gait")
        try:
            check_values(variables, {pname: value})
        except FmuError as e:
            raise SpecError(f"factor {name}: {e}") from None
        return value
    if name.startswith("robot."):
        fname = name[len("robot."):]
        if fname in ("trunk_mass", "friction"):
            raise SpecError(f"factor {name}: use the factor {'trunk_mass_kg' if fname == 'trunk_mass' else 'friction'}")
        return _field_value(name, fname, value, _robot_fields(), "RobotParams")
    if name.startswith("planner."):
        from ..experiments.planner import PlanError, PlannerSettings

        fname = name[len("planner."):]
        value = _field_value(name, fname, value, _planner_fields(), "PlannerSettings")
        try:
            PlannerSettings(**{fname: None if value == NONE else value})
        except PlanError as e:
            raise SpecError(f"factor {name}: {e}") from None
        return value
    f = FACTORS.get(name)
    if f is None:
        raise SpecError(f"unknown factor {name!r}: one of {', '.join(FACTORS)}, param.<FMU parameter>, "
                        f"robot.<RobotParams field> or planner.<PlannerSettings field> "
                        f"(python -m cosim sweep --list-factors)")
    if f.kind == "choice":
        if value not in f.choices:
            raise SpecError(f"factor {name} = {value!r}: one of {', '.join(map(str, f.choices))}")
        return value
    if f.kind == "bool":
        if not isinstance(value, bool):
            raise SpecError(f"factor {name} = {value!r}: true or false")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SpecError(f"factor {name} = {value!r}: a number in ({f.lo}, {f.hi}]")
    if not (math.isfinite(value) and f.lo < value <= f.hi):
        raise SpecError(f"factor {name} = {value!r} is out of its valid range ({f.lo}, {f.hi}]")
    return float(value)


def _field_choices() -> dict:
    """(owner, field) -> the values a string field takes, where they are few."""
    from ..experiments.planner import MARGINS
    from ..plant.foot_contact import FOOT_CONTACT_SOLVERS

    return {("RobotParams", "foot_contact_solver"): FOOT_CONTACT_SOLVERS, ("PlannerSettings", "margins"): MARGINS}


def _field_value(name: str, fname: str, value: Any, types: dict, owner: str) -> Any:
    """The checked ``value`` of the factor ``name``, which sets the field ``fname`` of the dataclass ``owner``
    (``types``: field → type name)."""
    if fname not in types:
        numeric = sorted(k for k, t in types.items() if t in ("float", "int", "bool"))
        raise SpecError(f"factor {name}: {owner} has no field {fname!r}; fields: {', '.join(numeric)}")
    t = types[fname]
    if t.startswith("Optional["):  # "none" (any case) for None, as on the command line; kept as "none" in the case
        if isinstance(value, str) and value.strip().lower() == "none":
            return NONE
        t = t.removeprefix("Optional[").removesuffix("]")
    if t == "bool":
        if not isinstance(value, bool):
            raise SpecError(f"factor {name}: true or false, got {value!r}")
        return value
    if t == "str":
        if not isinstance(value, str):
            raise SpecError(f"factor {name}: a string, got {value!r}")
        choices = _field_choices().get((owner, fname))
        if choices is not None and value not in choices:
            raise SpecError(f"factor {name}: one of {', '.join(choices)}, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        none = " or \"none\"" if types[fname].startswith("Optional[") else ""
        raise SpecError(f"factor {name}: a finite number{none}, got {value!r}")
    return int(value) if t == "int" else float(value)


def _check_conflicts(factors: dict) -> None:
    if "amplitude_rad" in factors and "param.mu" in factors:
        raise SpecError("amplitude_rad and param.mu both set the FMU's mu (mu = amplitude_rad**2): give one")
    if ({"period_s", "duty_factor"} & set(factors)) and ({"param.omegaStance", "param.omegaSwing"} & set(factors)):
        raise SpecError("period_s/duty_factor and param.omegaStance/omegaSwing both set the gait's frequencies: "
                        "give one")


def _check_scenarios(factors: dict) -> None:
    """A factor of one scenario only (the obstacle, a walk's duration) in a study without that scenario."""
    value = factors.get("scenario", FACTORS["scenario"].default)
    scenarios = set(value) if isinstance(value, list) else {value}
    for name in factors:
        f = FACTORS.get(name)
        if name.startswith("planner.") and "traverse" not in scenarios:
            raise SpecError(f"factor {name} sets the traversal's planner, but this study's scenario is "
                            f"{'/'.join(sorted(scenarios))}")
        if f is not None and not scenarios & set(f.scenarios):
            raise SpecError(f"factor {name} applies to the {'/'.join(f.scenarios)} scenario only, but this study's "
                            f"scenario is {'/'.join(sorted(scenarios))}")


def _count(spec: StudySpec) -> int:
    if spec.design == "lhs":
        return spec.samples or 0
    n = 1
    for v in spec.factors.values():
        n *= len(v) if isinstance(v, list) else v.steps if isinstance(v, Range) else 1
    return n


# --------------------------------------------------------------------------- flags
def parse_factor_flag(text: str) -> tuple[str, Any]:
    """``NAME=V`` (fixed), ``NAME=V1,V2,...`` (levels), ``NAME=LO:HI`` (range) or ``NAME=LO:HI:STEPS``."""
    if "=" not in text:
        raise SpecError(f"--factor wants NAME=VALUES, got {text!r}")
    name, values = (s.strip() for s in text.split("=", 1))
    if not name or not values:
        raise SpecError(f"--factor wants NAME=VALUES, got {text!r}")
    if ":" in values and "," not in values:
        parts = values.split(":")
        if len(parts) not in (2, 3):
            raise SpecError(f"--factor {name}: a range is LO:HI or LO:HI:STEPS, got {values!r}")
        lo, hi = (_flag_scalar(name, p) for p in parts[:2])
        out = {"min": lo, "max": hi}
        if len(parts) == 3:
            steps = _flag_scalar(name, parts[2])
            if not isinstance(steps, int) or isinstance(steps, bool):
                raise SpecError(f"--factor {name}: STEPS must be an integer, got {parts[2]!r}")
            out["steps"] = steps
        return name, out
    items = [_flag_scalar(name, v) for v in values.split(",")]
    return name, items if len(items) > 1 else items[0]


def _flag_scalar(name: str, text: str) -> Any:
    t = text.strip()
    if t.lower() in ("true", "false"):
        return t.lower() == "true"
    try:
        return int(t)
    except ValueError:
        pass
    try:
        return float(t)
    except ValueError:
        return t


def merge(raw: dict, factors: list[tuple[str, Any]], study: dict) -> dict:
    """The raw spec with the flags' factors and study settings on top."""
    out = {"study": dict(raw.get("study", {}) or {}), "factors": _flatten_factors(dict(raw.get("factors", {}) or {}))}
    out["study"].update({k: v for k, v in study.items() if v is not None})
    for name, value in factors:
        out["factors"][name] = value
    return out


# --------------------------------------------------------------------------- designs
def _levels(value) -> list:
    if isinstance(value, Range):
        return [float(x) for x in np.linspace(value.lo, value.hi, value.steps)]
    return value if isinstance(value, list) else [value]


def _grid(factors: dict) -> list[dict]:
    names = list(factors)
    return [dict(zip(names, combo)) for combo in itertools.product(*(_levels(factors[n]) for n in names))]


def _lhs(factors: dict, n: int, seed: int) -> list[dict]:
    """A Latin hypercube of n samples: each range cut into n strata, one draw in each (rounded to 1e-6), strata
    permuted independently per factor; a list of levels spread evenly (each level n/k times, permuted)."""
    rng = np.random.default_rng(seed)
    columns = {}
    for name, value in factors.items():
        if isinstance(value, Range):
            u = (rng.permutation(n) + rng.random(n)) / n
            columns[name] = [round(float(value.lo + (value.hi - value.lo) * x), 6) for x in u]
        elif isinstance(value, list):
            k = len(value)
            idx = (rng.permutation(n) * k) // n
            columns[name] = [value[int(i)] for i in idx]
        else:
            columns[name] = [value] * n
    return [{name: col[i] for name, col in columns.items()} for i in range(n)]


# --------------------------------------------------------------------------- normalisation
def normalise(inputs: dict, fmu_path=None) -> Case:
    """The :class:`Case` of one combination: the factors of its scenario, defaults filled in;
    ``amplitude_rad`` and ``period_s`` default to the scenario's values (the traversal's mu, the FMU's start
    values), so a default spelled out is the same case as one left implicit."""
    scenario = inputs.get("scenario", FACTORS["scenario"].default)
    out: dict[str, Any] = {}
    for f in FACTORS.values():
        if scenario in f.scenarios:
            out[f.name] = inputs.get(f.name, f.default)
    for name, value in inputs.items():
        if name.startswith(("param.", "robot.", "planner.")):
            out[name] = value
    path = str(fmu_path) if fmu_path else None
    if out.get("amplitude_rad") is None and "param.mu" not in out:
        out["amplitude_rad"] = round(math.sqrt(_default_mu(scenario, path)), 12)
    if out.get("period_s") is None and not ({"param.omegaStance", "param.omegaSwing"} & set(out)):
        st, sw = _fmu_start(path, "omegaStance"), _fmu_start(path, "omegaSwing")
        out["period_s"] = round(math.pi / st + math.pi / sw, 12)
    out = {k: v for k, v in out.items() if v is not None}
    return Case.of(out)


@functools.lru_cache(maxsize=64)
def _fmu_start(fmu_path, name: str) -> float:
    from ..fmi.contract import VARIABLES
    from ..fmi.description import read_variables, start_value

    variables = read_variables(fmu_path) if fmu_path else VARIABLES
    return start_value(variables, name)


def _default_mu(scenario: str, fmu_path) -> float:
    from ..experiments.scenarios import TRAVERSAL_PARAMETERS

    if scenario == "traverse" and "mu" in TRAVERSAL_PARAMETERS:
        return float(TRAVERSAL_PARAMETERS["mu"])
    return _fmu_start(fmu_path, "mu")


def list_factors() -> str:
    """A text table of the factors (``--list-factors``)."""
    lines = []
    for f in FACTORS.values():
        rng = (f"one of {', '.join(map(str, f.choices))}" if f.kind == "choice" else "true/false" if f.kind == "bool"
               else f"({f.lo}, {f.hi}]")
        scen = "" if f.scenarios == _BOTH else f" [{'/'.join(f.scenarios)} only]"
        lines.append(f"  {f.name:<17} {f.group:<10} {rng:<34} default {f.default!s:<9} {f.doc}{scen}")
    lines.append("  param.<NAME>      controller any FMU parameter or input start value by its FMI name, "
                 "in its modelDescription range")
    lines.append("  robot.<FIELD>     robot      any cosim.plant.robot.RobotParams field (kp, kd, torque_limit, "
                 "contact_stiffness, ...)")
    lines.append("  planner.<FIELD>   planner    any cosim.experiments.planner.PlannerSettings field (top_margin, "
                 "extension_time, ...; \"none\" for an optional one's None) [traverse only]")
    return "\n".join(lines)
