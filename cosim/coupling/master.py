"""The co-simulation master: the Exudyn robot and the controller FMU in closed loop.

The master owns the loop: :class:`CommunicationGrid` keeps the model's solver
on the communication points t_k = k·h (Exudyn's pre-step hook is also called
off the grid after rejected steps; the grid filters those), and at each t_k,
and only there, :class:`ClosedLoop` does:

1. the robot's state at t_k is measured (pitch nose up positive, joint angles
   and velocities in the contract's convention); a state the integration cannot
   have reached (not finite, a joint beyond the FMU's input ranges) ends the run
   as the solver's failure, as does Exudyn's own (:mod:`cosim.coupling.failure`);
2. scheduled input changes due by t_k and the heading hold's steering are set;
3. the measurements are set as FMU inputs and the FMU steps from t_k to t_k + h;
4. its outputs drive the robot over [t_k, t_k + h]: the angle commands and
   their rates into the joint servos (``mode="position"``) or its PD torques
   as joint torques (``mode="torque"``).

This is the way the paper coupled its controller to MSC.Adams: the controller
is a black box seen only through its inputs and outputs.
"""

from __future__ import annotations

import json
import math
import time as _time
from collections import deque
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Optional

from ..fmi.contract import GAITS, OMEGA_STANCE, OMEGA_SWING, gait_period
from ..fmi.description import DEFAULT_FMU, FmuError, check_values, read_variables
from ..fmi.fmu import ControllerFmu
from ..plant.foot_contact import describe_foot_contact
from ..plant.model import QuadrupedModel, SolverError, SolverStep
from ..plant.obstacle import Clearance, Wall
from ..plant.robot import RobotParams
from .controllers import DEFAULT_CONTROLLER, controller_parameters
from .failure import SolverFailure, StateLimits, solver_error_failure, state_failure
from .records import Record, Recorder

MODES = ("position", "torque")
SCENARIOS = ("walk", "traverse")


@dataclass(frozen=True)
class Event:
    """FMU inputs (or tunable parameters) to set at the first communication
    point at or after ``time`` (s) at which, if ``at_x`` is given, the trunk
    centre has also reached the world position x ≥ ``at_x`` (m).

    With ``distance`` (m), the transition is timed by the measured progress:
    when the event fires, every ``*.transitionTime`` among ``values`` becomes
    ``distance`` / the trunk's forward speed over the last ``speed_window`` s
    (the master's :class:`ForwardSpeed`), within ``time_range`` (s), so that the
    posture change covers the distance the plan gave it however fast the robot
    actually walks."""

    time: float
    values: Mapping[str, object]
    at_x: Optional[float] = None
    label: str = ""
    distance: Optional[float] = None
    time_range: tuple[float, float] = (0.5, 10.0)

    def values_at(self, speed: float) -> dict:
        """``values``, with the transition times of ``distance`` at ``speed`` (m/s)."""
        out = dict(self.values)
        if self.distance is None:
            return out
        lo, hi = self.time_range
        duration = hi if speed <= self.distance / hi else max(lo, self.distance / speed)
        for name in out:
            if name.endswith(".transitionTime"):
                out[name] = duration
        return out


class ForwardSpeed:
    """m/s, the trunk's mean forward (world x) speed over the last ``window`` s,
    from its positions at the communication points (the stride's rocking averages
    out over a window of a gait period); 0 until the first point."""

    def __init__(self, window: float, step: float):
        self.samples: deque[tuple[float, float]] = deque(maxlen=max(2, int(round(window / step)) + 1))

    def add(self, t: float, x: float) -> None:
        self.samples.append((t, x))

    @property
    def speed(self) -> float:
        if len(self.samples) < 2:
            return 0.0
        (t0, x0), (t1, x1) = self.samples[0], self.samples[-1]
        return (x1 - x0) / (t1 - t0) if t1 > t0 else 0.0


@dataclass
class HeadingHold:
    """Holds the heading and the lateral line the CPG way: through the FMU's
    ``steer`` input, which shortens the hip amplitudes of one side.

    steer = clip(k_yaw·(yaw_ref − ȳaw) + k_lateral·(y_ref − ȳ) + k_lateral_integral·∫(y_ref − ȳ) dt,
    ±limit), positive turning left, where ȳaw and ȳ are the measured yaw and COG
    lateral position low-passed over ``filter_time`` (s): the hold acts on the mean
    heading, not on the rocking of every stride. Gains in 1/rad, 1/m and 1/(m s).
    The integral (off by default) removes the steady lateral offset that a gait's
    asymmetry leaves against the proportional terms; it stops integrating while
    the output is saturated (anti-windup).

    A steer yaws the trunk about a point ahead of its centre (the front feet hold,
    the hind feet slide), so it first crabs the trunk the other way, by d = 0.3 m
    (standing) to 0.39 m (crouched) per rad of yaw (docs/traversal.md): the lateral
    line is held only while k_yaw > d·k_lateral, and it is damped by the difference.
    The defaults (2, 5) suit the walks; the traversal holds its hole's centre line
    with stiffer gains (:data:`cosim.experiments.scenarios.TRAVERSAL_HOLD`).
    """

    k_yaw: float = 2.0
    k_lateral: float = 5.0
    limit: float = 0.3
    yaw_ref: float = 0.0
    y_ref: float = 0.0
    filter_time: float = 0.5
    k_lateral_integral: float = 0.0

    def __post_init__(self) -> None:
        self._filtered: Optional[tuple[float, float]] = None
        self._integral = 0.0  # m s, of the filtered lateral error

    @classmethod
    def for_gait(cls, gait: int) -> "HeadingHold":
        """The hold for a run in ``gait`` (the FMU's value): the defaults, and in a bound (4) gentler gains
        (k_yaw = k_lateral = 1): a bound stands on one pair at a time, and the defaults' steer, one side's
        amplitudes shortened, rocks its yaw and roll until it falls (docs/walking.md, "The bound")."""
        return cls(k_yaw=1.0, k_lateral=1.0) if int(gait) == GAITS["bound"] else cls()

    def reset(self) -> None:
        self._filtered = None
        self._integral = 0.0

    def steer(self, yaw: float, y: float, dt: float = 1e-3) -> float:
        """The steer input for the measured yaw (rad) and COG y (m), ``dt`` s after the last call."""
        if self._filtered is None or self.filter_time <= 0:
            self._filtered = (yaw, y)
        else:
            a = 1.0 - math.exp(-dt / self.filter_time)
            fy, fl = self._filtered
            self._filtered = (fy + a * (yaw - fy), fl + a * (y - fl))
        fyaw, fy = self._filtered
        error = self.y_ref - fy
        s = self.k_yaw * (self.yaw_ref - fyaw) + self.k_lateral * error
        integral = self._integral + error * dt
        out = s + self.k_lateral_integral * integral
        if abs(out) < self.limit:
            self._integral = integral
        return float(min(max(out, -self.limit), self.limit))


@dataclass
class CosimConfig:
    """Everything a closed-loop run needs. Times in s."""

    duration: float = 20.0
    step: float = 1e-3  #: communication step h
    mode: str = "position"
    fmu_path: Path = DEFAULT_FMU
    #: the controller (cosim.coupling.controllers.CONTROLLERS): "walking", or "paper" for the paper's CPG
    controller: str = DEFAULT_CONTROLLER
    #: what the run is ("walk" or "traverse"), for what the controller adds in it (CONTROLLERS' additions)
    scenario: str = "walk"
    #: FMU parameters/input start values by name, on top of the controller's
    parameters: dict = field(default_factory=dict)
    events: list = field(default_factory=list)  #: list[Event]
    robot: RobotParams = field(default_factory=RobotParams)
    wall: Optional[Wall] = None
    heading: Optional[HeadingHold] = None
    record_every: int = 5  #: record one communication point in this many
    #: if set, the run ends this many s after the last event fired (``duration`` is then a limit)
    end_after_last_event: Optional[float] = None
    stop_on_fall: bool = True
    progress: bool = True
    #: s, the window of the forward speed that times the events with a ``distance`` (a gait period)
    speed_window: float = 1.0

    def validate(self) -> None:
        """Refuses impossible settings before anything is built (ValueError/FmuError)."""
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration = {self.duration} s must be > 0")
        if not (1e-5 <= self.step <= 0.05):
            raise ValueError(f"communication step = {self.step} s is out of its valid range [1e-05, 0.05] s")
        if self.mode not in MODES:
            raise ValueError(f"mode {self.mode!r} is not one of {', '.join(MODES)}")
        controller_parameters(self.controller)
        if self.scenario not in SCENARIOS:
            raise ValueError(f"scenario {self.scenario!r} is not one of {', '.join(SCENARIOS)}")
        if self.record_every < 1:
            raise ValueError("record_every must be >= 1")
        if not self.speed_window > 0:
            raise ValueError(f"speed_window must be > 0 s, got {self.speed_window}")
        for e in self.events:
            if e.distance is not None and not (e.distance > 0 and 0 < e.time_range[0] <= e.time_range[1]):
                raise ValueError(f"event {e.label!r}: distance must be > 0 m and time_range (lo, hi) with "
                                 f"0 < lo <= hi s, got {e.distance}, {e.time_range}")
        if not Path(self.fmu_path).is_file():
            raise FmuError(f"FMU not found: {self.fmu_path} (build it with `make fmu`)")
        variables = read_variables(self.fmu_path)
        check_values(variables, self.fmu_parameters)
        for e in self.events:
            check_values(variables, e.values)

    @property
    def fmu_parameters(self) -> dict:
        """The FMU's start values: the controller's switches in the run's first gait and period, then
        ``parameters``."""
        period = gait_period(self.parameters.get("omegaStance", OMEGA_STANCE),
                             self.parameters.get("omegaSwing", OMEGA_SWING))
        return {**controller_parameters(self.controller, self.parameters.get("gait", 1), self.scenario, period),
                **self.parameters}


@dataclass
class CosimResult:
    """A finished run: the record, how it ended and what it cost."""

    record: Record
    completed: bool  #: reached the end time (else stopped by a fall or the solver's failure)
    fell_at: Optional[float]
    wall_time: float  #: s of computing
    fmu_time: float  #: s of it spent in FMU and fmpy calls
    config: CosimConfig
    messages: list  #: the FMU's log messages (status, category, text)
    min_clearance: Optional[dict] = None  #: m, minimum top/left/right trunk clearance (with a wall)
    #: the robot's wall contacts (QuadrupedModel.wall_contact_summary; with a wall)
    wall_contact: Optional[dict] = None
    fired: list = field(default_factory=list)  #: (time, label) of each event when it fired
    #: the plant's integration could not go on (Exudyn's solver failed, or an impossible state), or None
    solver_failure: Optional[SolverFailure] = None

    @property
    def solver_failure_message(self) -> Optional[str]:
        """The solver's failure in words (``SolverFailure.message``), or None."""
        return self.solver_failure.message if self.solver_failure is not None else None

    @property
    def simulated_time(self) -> float:
        return float(self.record.time[-1]) if len(self.record.time) else 0.0

    @property
    def seconds_per_simulated_second(self) -> float:
        return self.wall_time / max(self.simulated_time, 1e-12)

    def settings_json(self) -> dict:
        c = self.config
        return {
            "duration_s": c.duration,
            "communication_step_s": c.step,
            "mode": c.mode,
            "fmu": str(c.fmu_path),
            "controller": c.controller,
            "scenario": c.scenario,
            "foot_contact": describe_foot_contact(c.robot),
            "fmu_parameters": c.fmu_parameters,
            "events": [
                {"time_s": e.time, "at_x_m": e.at_x, "label": e.label, "values": dict(e.values),
                 "distance_m": e.distance,
                 "time_range_s": list(e.time_range) if e.distance is not None else None} for e in c.events
            ],
            "events_fired": [{"time_s": t, "label": label} for t, label in self.fired],
            "robot": asdict(c.robot),
            "wall": asdict(c.wall) if c.wall is not None else None,
            "heading_hold": asdict(c.heading) if c.heading is not None else None,
            "record_every": c.record_every,
            "completed": self.completed,
            "fell_at_s": self.fell_at,
            "solver_failure": self.solver_failure.to_json() if self.solver_failure else None,
            "wall_time_s": self.wall_time,
            "fmu_time_s": self.fmu_time,
            "min_clearance_m": self.min_clearance,
            "wall_contact": self.wall_contact,
        }


#: m, trunk centre height below which the robot has fallen: its bottom 7.5 cm above the ground,
#: 5 cm below the deepest crouch the planner plans (hip height 0.197 m at knee 2.6 rad). (It was
#: 0.25 m, which a planned crouch for a 0.36 m hole passes: such traversals "fell" standing.)
FALL_HEIGHT = 0.15
#: rad, |roll| or |pitch| beyond which the robot has fallen
FALL_TILT = 0.6


def has_fallen(m) -> bool:
    """A fall: trunk centre below FALL_HEIGHT, or rolled or pitched beyond FALL_TILT."""
    return m.trunk_position[2] < FALL_HEIGHT or abs(m.roll) > FALL_TILT or abs(m.pitch) > FALL_TILT


class CommunicationGrid:
    """Steps a :class:`QuadrupedModel` on the communication grid t_k = k·h, calling
    ``on_point(model, t_k)`` at every grid point with the state of t_k.

    The model runs one ``SolveDynamic`` (the cheapest way to step Exudyn from
    outside) and calls :meth:`before_step` before every solver step. The adaptive
    step control would leave the grid after a rejected step (halving, then doubling
    after 10 good steps, ends off the grid), so a step that would jump over the
    next grid point is shortened to end on it, and the step size it had is
    restored for the step after. Solver steps that start off the grid (after a
    rejected step) are not communication points. Grid points are matched with a
    tolerance of 1e-6·h. ``on_point`` may measure and set the actuation, which
    holds until the next grid point; returning False stops the run after the
    current solver step (the model time then ends one solver step later).
    """

    def __init__(self, h: float = 1e-3, on_point: Optional[Callable[[QuadrupedModel, float], Optional[bool]]] = None):
        self.h = h
        self.tolerance = 1e-6 * h
        self.on_point = on_point
        self.model: Optional[QuadrupedModel] = None
        # the loop's state, reset by run()
        self.next_index = 0  #: k of the next grid point
        self.restore_size: Optional[float] = None  #: s, step size to restore after a shortened step
        self.last_start = -1.0  #: s, start of the previous solver step
        self.stopped = False  #: on_point returned False
        # counters over the grid's life
        self.solver_steps = 0  #: before_step calls
        self.shortened_steps = 0  #: steps resized to end on a grid point (or restored)
        self.points = 0  #: on_point calls
        self.late_points = 0  #: grid points a solver step passed over (a guard: expected 0)
        self.max_lateness = 0.0  #: s

    def run(self, model: QuadrupedModel, t_end: float) -> bool:
        """Simulates ``model`` from its current time to ``t_end`` (s); True if it got
        there, False if ``on_point`` stopped it. The grid continues across runs."""
        self.model = model
        self.next_index = int(math.ceil(model.time / self.h - 1e-6))
        self.restore_size = None
        self.last_start = -1.0
        self.stopped = False
        return model.solve(t_end, self.before_step)

    def before_step(self, step: SolverStep) -> bool:
        """The model's pre-step hook: keeps the step on the grid, then communicates
        if the step starts on a grid point."""
        self.solver_steps += 1
        h_comm, tol = self.h, self.tolerance
        t0 = step.start
        h = step.end - t0
        if self.restore_size is not None and t0 > self.last_start + tol:
            h = max(h, self.restore_size)
        self.restore_size = None
        g = (math.floor((t0 + tol) / h_comm) + 1) * h_comm  # the next grid point after t0
        h_new = h
        if t0 + h > g - tol:
            h_new = g - t0
            if t0 + h > g + tol:
                self.restore_size = h
        if h_new != step.end - t0:
            step.resize(h_new)
            self.shortened_steps += 1
        self.last_start = t0
        tk = self.next_index * h_comm
        if t0 < tk - tol:
            return True  # off the grid: after a rejected step
        if t0 > tk + tol:  # cannot happen with the shortening above; kept as a guard
            self.late_points += 1
            self.max_lateness = max(self.max_lateness, t0 - tk)
        else:
            self.model.time = tk  # the grid time, not t0 within the tolerance of it
        self.next_index = int(math.floor((t0 + tol) / h_comm)) + 1
        if self.on_point is None:
            return True
        self.points += 1
        if self.on_point(self.model, tk) is False:
            self.stopped = True
            return False
        return True


def run_on_grid(
    model: QuadrupedModel,
    t_end: float,
    on_point: Optional[Callable[[QuadrupedModel, float], Optional[bool]]] = None,
    h: float = 1e-3,
) -> bool:
    """Simulates ``model`` to ``t_end`` (s) with ``on_point(model, t_k)`` at every
    t_k = k·h (see :class:`CommunicationGrid`); True if it reached t_end."""
    return CommunicationGrid(h, on_point).run(model, t_end)


@dataclass
class MinClearance:
    """m, the minimum trunk clearance to the hole over every communication point
    with the trunk in the wall."""

    top: float = math.inf
    left: float = math.inf
    right: float = math.inf
    points_in_wall: int = 0

    def add(self, c: Clearance) -> None:
        if c.in_wall:
            self.points_in_wall += 1
            self.top = min(self.top, c.top)
            self.left = min(self.left, c.left)
            self.right = min(self.right, c.right)


class ClosedLoop:
    """What the master does at each communication point (module docstring, 1-4),
    and the loop's state in named fields."""

    def __init__(
        self,
        config: CosimConfig,
        fmu: ControllerFmu,
        recorder: Recorder,
        n_steps: int,
        on_record: Optional[Callable] = None,
        on_step: Optional[Callable] = None,
        progress=None,
    ):
        self.config = config
        self.fmu = fmu
        self.recorder = recorder
        self.n_steps = n_steps
        self.on_record = on_record
        self.on_step = on_step
        self.progress = progress  #: a tqdm bar, or None
        # Events fire in order: a position-triggered one holds back the ones after it.
        self.events = list(config.events)
        self.next_event = 0  #: index of the next event to fire
        self.fired: list[tuple[float, str]] = []  #: (time, label) of each fired event
        self.points = 0  #: communication points done
        self.fmu_time = 0.0  #: s spent in FMU and fmpy calls
        self.fell_at: Optional[float] = None  #: s, time of the fall
        self.failure: Optional[SolverFailure] = None  #: the plant's integration ended the run
        self.limits = StateLimits.of(fmu.variables)  #: the joint states the FMU accepts
        self.last_measurement = None  #: the state at the last communication point
        self.ended_after_last_event = False  #: stopped by config.end_after_last_event
        self.min_clearance = MinClearance()
        self.steer = fmu.real_input("steer") if config.heading is not None else None
        #: the trunk's forward speed, kept only for events timed by the progress (Event.distance)
        self.forward_speed = (ForwardSpeed(config.speed_window, config.step)
                              if any(e.distance is not None for e in self.events) else None)

    @property
    def completed(self) -> bool:
        ended = self.points >= self.n_steps or self.ended_after_last_event
        return self.fell_at is None and self.failure is None and ended

    def at_point(self, model: QuadrupedModel, t: float) -> bool:
        """One communication point at time t; False ends the run."""
        config, fmu, h = self.config, self.fmu, self.config.step
        k = self.points
        if k >= self.n_steps:
            return False
        if (
            config.end_after_last_event is not None
            and self.events
            and self.next_event == len(self.events)
            and t >= self.fired[-1][0] + config.end_after_last_event
        ):
            self.ended_after_last_event = True
            return False
        m = model.measure()
        self.last_measurement = m
        self.failure = state_failure(t, m, self.limits)
        if self.failure is not None:  # a diverged integration: the FMU would refuse it and name the wrong cause
            return False
        if config.stop_on_fall and has_fallen(m):
            self.fell_at = t
            return False
        if self.forward_speed is not None:
            self.forward_speed.add(t, float(m.trunk_position[0]))
        t0 = _time.perf_counter()
        while self.next_event < len(self.events):
            e = self.events[self.next_event]
            if e.time > t + 1e-9 or (e.at_x is not None and m.trunk_position[0] < e.at_x):
                break
            fmu.set(e.values if e.distance is None else e.values_at(self.forward_speed.speed))
            self.fired.append((t, e.label))
            self.next_event += 1
        if config.heading is not None:
            self.steer.set(config.heading.steer(m.yaw, float(m.cog[1]), h))
        fmu.set_measurements(m.pitch, m.roll, m.q, m.qd, m.foot_forces)
        fmu.do_step(h)
        cmd, rate, tau = fmu.commands()
        self.fmu_time += _time.perf_counter() - t0
        if self.on_step is not None:
            self.on_step(t, cmd, rate, tau)
        if config.mode == "position":
            model.set_position_targets(cmd, rate)
        else:
            model.set_joint_torques(tau)
        c = None
        if model.walls:
            c = model.clearance()
            self.min_clearance.add(c)
        if k % config.record_every == 0:
            self.recorder.add(m, cmd, tau if config.mode == "torque" else m.tau, fmu, clearance=c)
            if self.on_record is not None:
                self.on_record(model, fmu, t)
        self.points = k + 1
        if self.progress is not None and k % 100 == 0:
            self.progress.update(100)
        return True


def run_cosim(
    config: CosimConfig, on_record: Optional[Callable] = None, on_step: Optional[Callable] = None
) -> CosimResult:
    """Runs the closed loop of ``config`` and returns its record.

    ``on_record(model, fmu, t)``, if given, is called at every recorded point
    (e.g. to take snapshots); ``on_step(t, command, rate, torque)`` at every
    communication point with what the FMU put out.
    """
    config.validate()
    if config.heading is not None:
        config.heading.reset()
    model = QuadrupedModel(config.robot, obstacles=config.wall)
    # In torque mode the FMU's PD (kp, kd, torqueLimit) is the robot's servo. Its
    # defaults suit a PD held over 1 ms; the robot's own servo gains (position
    # mode) are higher because Exudyn evaluates them implicitly.
    # In torque mode the FMU compensates the joints' own damping (frictionCompensation =
    # joint_damping, unless the caller sets it): its PD then acts as the position servo does.
    parameters = config.fmu_parameters
    if config.mode == "torque":
        parameters.setdefault("frictionCompensation", config.robot.joint_damping)
    fmu = ControllerFmu(config.fmu_path, parameters=parameters)
    h = config.step
    n_steps = int(round(config.duration / h))
    recorder = Recorder(capacity=n_steps // config.record_every + 2, fmu=fmu, walls=model.walls)
    bar = None
    if config.progress and config.duration > 3.0:
        from tqdm import tqdm

        bar = tqdm(
            total=n_steps,
            unit="step",
            unit_scale=h,
            desc="co-simulation",
            leave=False,
            bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]",
        )
    loop = ClosedLoop(config, fmu, recorder, n_steps, on_record=on_record, on_step=on_step, progress=bar)
    wall0 = _time.perf_counter()
    try:
        CommunicationGrid(h, loop.at_point).run(model, n_steps * h + 0.5 * h)
    except SolverError as e:  # Exudyn gave up on a step: the run ends there, the record kept
        loop.failure = solver_error_failure(model.time, e, model.mbs, loop.last_measurement)
    finally:
        if bar is not None:
            bar.close()
        messages = list(fmu.messages)
        fmu.close()
    wall = _time.perf_counter() - wall0
    return CosimResult(
        record=recorder.finish(),
        completed=loop.completed,
        fell_at=loop.fell_at,
        wall_time=wall,
        fmu_time=loop.fmu_time,
        config=config,
        messages=messages,
        min_clearance=asdict(loop.min_clearance) if model.walls else None,
        wall_contact=model.wall_contact_summary() if model.walls else None,
        fired=loop.fired,
        solver_failure=loop.failure,
    )


def save_result(result: CosimResult, out_dir: Path | str) -> dict[str, Path]:
    """Writes ``record.csv`` and ``settings.json`` into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / "record.csv", "json": out / "settings.json"}
    result.record.to_csv(paths["csv"])
    with open(paths["json"], "w") as f:
        json.dump(result.settings_json(), f, indent=2, default=float)
    return paths
