"""Gait transitions while walking (issue 22): a run through a sequence of gait stages.

The run starts in the first stage; each later stage begins with an :class:`Event` that sets the FMU's
``gait`` and the stage's frequencies (``omegaStance``, ``omegaSwing`` from its period and duty factor),
so that the FMU blends the phase lags over its ``gaitTransitionTime``. The controller's additions for
a gait (``GAIT_ADDITIONS``: the trot's levelling on the pitch and stance-height compensation, the
bound's hip medium values, low swing and levelling; below T 0.5 s the bound's crouch,
``SHORT_PERIOD_ADDITIONS``) follow the stages where the FMU lets them change (tunable parameters and inputs);
a fixed one (``levellingPitchGain``, ``kneeSwing``, ``kneeSwingExponent``) keeps the first stage's value.
The heading hold takes each stage's gains (:meth:`HeadingHold.for_gait`: the bound's gentler ones in a
bound stage). The summary gives, per change, how long the commanded touch-downs take to reach the new
gait's lags (:mod:`cosim.analysis.phase_lags`), and over the run the largest step back of the COG and the
attitude; per stage the speed against the kinematic speed.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Mapping, Optional, Sequence

import numpy as np

from ..analysis.gait import cog_setback
from ..analysis.metrics import expected_speed, fit_speed
from ..analysis.phase_lags import LAG_TOLERANCE, largest_lag_error, settling_time, touchdown_lags
from ..coupling.controllers import CONTROLLERS, DEFAULT_CONTROLLER, controller_parameters, gait_additions
from ..coupling.master import CosimConfig, Event, HeadingHold, run_cosim, save_result
from ..fmi.contract import GAIT_LAGS, GAITS, gait_frequencies
from ..fmi.description import DEFAULT_FMU, FmuError, Variable, read_variables, start_value
from ..fmi.fmu import ControllerFmu
from ..plant.robot import RobotParams
from .gait_stages import DEFAULT_STAGES, GaitStage

#: s left out of each stage's start for its speed (the gait change and the speed's own settling)
SPEED_SETTLE_S = 2.0


@dataclass
class StagedHeadingHold(HeadingHold):
    """The heading hold with the gains of the stage it is in (:meth:`HeadingHold.for_gait`); ``stages``
    are (start s, gait value) in time order. Its time is the sum of the steps it was called with."""

    stages: tuple = ()

    def __post_init__(self) -> None:
        super().__post_init__()
        #: (start s, k_yaw, k_lateral) per stage, latest first
        self._gains = [(start, h.k_yaw, h.k_lateral) for start, h in
                       reversed([(start, HeadingHold.for_gait(gait)) for start, gait in self.stages])]
        self._time = 0.0

    def reset(self) -> None:
        super().reset()
        self._time = 0.0

    def steer(self, yaw: float, y: float, dt: float = 1e-3) -> float:
        self._time += dt
        self.k_yaw, self.k_lateral = next((k_yaw, k_lateral) for start, k_yaw, k_lateral in self._gains
                                          if start <= self._time + 1e-9)
        return super().steer(yaw, y, dt)


def _tunable_additions(controller: str, before: GaitStage, after: GaitStage, variables: Mapping[str, Variable]) -> dict:
    """The controller's gait additions that change from stage ``before`` to ``after`` (by gait and period:
    :func:`gait_additions`) and that the FMU lets change while running (tunable parameters and inputs: the
    bound's hip and knee medium values), with their values in ``after`` (else the controller's or the FMU's
    start value)."""
    old = gait_additions(controller, GAITS[before.gait], before.period_s)
    new = gait_additions(controller, GAITS[after.gait], after.period_s)
    base = CONTROLLERS[controller]
    out = {}
    for name in {**old, **new}:
        if variables[name].variability != "tunable" and variables[name].causality != "input":
            continue
        out[name] = new[name] if name in new else base[name] if name in base else start_value(variables, name)
    return out


def staged_hold(stages: Sequence[GaitStage]) -> StagedHeadingHold:
    """The heading hold of a run through ``stages``: each stage's gains from its start on."""
    starts = np.cumsum([0.0] + [s.duration_s for s in stages[:-1]])
    return StagedHeadingHold(stages=tuple((float(t), GAITS[s.gait]) for t, s in zip(starts, stages)))


def transition_plan(stages: Sequence[GaitStage], controller: str = DEFAULT_CONTROLLER,
                    variables: Optional[Mapping[str, Variable]] = None,
                    parameters: Optional[Mapping[str, object]] = None) -> tuple[dict, list[Event]]:
    """The FMU start values (the first stage's inputs over ``parameters``) and an Event per later stage."""
    variables = variables if variables is not None else read_variables(DEFAULT_FMU)
    for s in stages:
        s.validate()
    start = {**(parameters or {}), **stages[0].inputs()}
    events, t = [], 0.0
    for before, after in zip(stages, stages[1:]):
        t += before.duration_s
        values = {**after.inputs(), **_tunable_additions(controller, before, after, variables)}
        events.append(Event(time=t, values=values, label=f"{before.gait} to {after.gait}"))
    return start, events


def refuse_impossible_stages(config: CosimConfig) -> None:
    """Initializes the FMU alone with each stage's values, so that a stage the FMU would refuse mid-run
    (a value out of its range, a network too stiff for the internal step) is refused before the run, by
    name (ValueError)."""
    values = dict(config.fmu_parameters)
    for label, extra in [("the first stage", {})] + [(f"the change {e.label} at {e.time:g} s", e.values)
                                                      for e in config.events]:
        values.update(extra)
        try:
            ControllerFmu(config.fmu_path, parameters=values).close()
        except FmuError as error:
            raise ValueError(f"{label}: {error}") from None


@dataclass(frozen=True)
class StageFigures:
    gait: str
    start_s: float
    end_s: float
    speed_ratio: float  #: steady speed over the stage after SPEED_SETTLE_S, over its kinematic speed
    max_abs_pitch_rad: float
    max_abs_roll_rad: float
    #: s from the change into the stage until the touch-downs keep within LAG_TOLERANCE of its lags
    #: (None: they never do; for the first stage, from the start)
    lags_settled_after_s: Optional[float]
    #: the largest lag error (share of the period) of the touch-downs from the FMU's gaitTransitionTime
    #: after the change to the stage's end (for the first stage, from SPEED_SETTLE_S)
    lag_error_after_blend: float


def stage_figures(record, stages: Sequence[GaitStage], mu: float, transition_time: float) -> list[StageFigures]:
    """Per stage, its speed, attitude and lags (of a record of a run through ``stages`` with the FMU's
    ``gaitTransitionTime`` ``transition_time`` s)."""
    t, x = record.time, record["cog.x"]
    touchdowns = touchdown_lags(record)
    out, start = [], 0.0
    for stage in stages:
        end = min(start + stage.duration_s, float(t[-1]))
        sel = (t >= start) & (t <= end)
        steady = (t >= start + SPEED_SETTLE_S) & (t <= end)
        omega_stance = gait_frequencies(stage.period_s, stage.duty)["omegaStance"]
        speed = fit_speed(t[steady], x[steady]) if steady.sum() > 2 else float("nan")
        target = GAIT_LAGS[stage.gait]
        out.append(StageFigures(
            gait=stage.gait, start_s=start, end_s=end,
            speed_ratio=speed / expected_speed(mu, omega_stance),
            max_abs_pitch_rad=float(np.max(np.abs(record["pitch"][sel]))) if sel.any() else float("nan"),
            max_abs_roll_rad=float(np.max(np.abs(record["roll"][sel]))) if sel.any() else float("nan"),
            lags_settled_after_s=settling_time(touchdowns, target, start, end, LAG_TOLERANCE),
            lag_error_after_blend=largest_lag_error(
                touchdowns, target, start + (transition_time if start > 0 else SPEED_SETTLE_S), end),
        ))
        start += stage.duration_s
    return out


def run_gait_transitions(
    out_dir: Path | str,
    stages: Sequence[GaitStage] = DEFAULT_STAGES,
    fmu_path: Path | str = DEFAULT_FMU,
    mode: str = "position",
    controller: str = DEFAULT_CONTROLLER,
    parameters: Optional[Mapping[str, object]] = None,
    robot: Optional[RobotParams] = None,
    progress: bool = True,
    step: float = 1e-3,
) -> dict:
    """A walk through ``stages`` with the heading hold: writes record.csv, settings.json, summary.json,
    lags.png and footfall.png (around the first change) into ``out_dir`` and returns the summary."""
    from ..analysis.plots import plot_footfall, plot_lags

    variables = read_variables(fmu_path)
    start, events = transition_plan(stages, controller, variables, parameters)
    config = CosimConfig(duration=sum(s.duration_s for s in stages), step=step, mode=mode, fmu_path=Path(fmu_path),
                         controller=controller, parameters=start, events=events, robot=robot or RobotParams(),
                         heading=staged_hold(stages), progress=progress)
    refuse_impossible_stages(config)  # before validate(): its refusals name the change
    config.validate()
    result = run_cosim(config)
    out = Path(out_dir)
    save_result(result, out)
    record = result.record
    mu = start_value(variables, "mu", start)
    transition_time = start_value(variables, "gaitTransitionTime", start)
    figures = stage_figures(record, stages, mu, transition_time)
    summary = {
        "controller": controller,
        "controller_parameters": controller_parameters(controller, GAITS[stages[0].gait],
                                                       period_s=stages[0].period_s),
        "mode": mode,
        "completed": result.completed,
        "fell_at_s": result.fell_at,
        "solver_failure": result.solver_failure_message,
        "gait_transition_time_s": transition_time,
        "largest_step_back_m": cog_setback(record.time, record["cog.x"]),
        "changes": [{"label": e.label, "at_s": e.time} for e in events],
        "stages": [asdict(f) for f in figures],
    }
    with open(out / "summary.json", "w") as f:
        json.dump(summary, f, indent=2, default=float)
    plot_lags(record, out / "lags.png", changes=[(e.time, e.label) for e in events],
              targets=[(f.start_s, f.end_s, GAIT_LAGS[f.gait]) for f in figures])
    first = events[0].time
    plot_footfall(record, out / "footfall.png", t_range=(max(0.0, first - 2.0), first + 3.0),
                  title=f"footfall diagram around the {events[0].label} change at {first:g} s")
    return summary
