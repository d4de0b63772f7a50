"""The co-simulation master: the Exudyn robot and the controller FMU in closed loop.

At each communication point t_k = k·h, and only there (Exudyn's pre-step hook
is also called off the grid after rejected steps; :meth:`QuadrupedModel.run`
filters those):

1. the robot's state at t_k is measured (pitch nose up positive, joint angles
   and velocities in the contract's convention);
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
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Optional

import numpy as np

from .fmu import DEFAULT_FMU, ControllerFmu, FmuError
from .model import QuadrupedModel, RobotParams, Wall
from .records import Recorder, Record

MODES = ("position", "torque")


@dataclass(frozen=True)
class Event:
    """FMU inputs (or tunable parameters) to set at the first communication
    point at or after ``time`` (s) at which, if ``at_x`` is given, the trunk
    centre has also reached the world position x ≥ ``at_x`` (m)."""

    time: float
    values: Mapping[str, object]
    at_x: Optional[float] = None
    label: str = ""


@dataclass
class HeadingHold:
    """Holds the heading and the lateral line the CPG way: through the FMU's
    ``steer`` input, which shortens the hip amplitudes of one side.

    steer = clip(k_yaw·(yaw_ref − ȳaw) + k_lateral·(y_ref − ȳ), ±limit), positive
    turning left, where ȳaw and ȳ are the measured yaw and COG lateral position
    low-passed over ``filter_time`` (s): the hold acts on the mean heading, not
    on the rocking of every stride. Gains in 1/rad and 1/m.
    """

    k_yaw: float = 2.0
    k_lateral: float = 5.0
    limit: float = 0.3
    yaw_ref: float = 0.0
    y_ref: float = 0.0
    filter_time: float = 0.5

    def __post_init__(self) -> None:
        self._filtered: Optional[tuple[float, float]] = None

    def reset(self) -> None:
        self._filtered = None

    def steer(self, yaw: float, y: float, dt: float = 1e-3) -> float:
        if self._filtered is None or self.filter_time <= 0:
            self._filtered = (yaw, y)
        else:
            a = 1.0 - math.exp(-dt / self.filter_time)
            fy, fl = self._filtered
            self._filtered = (fy + a * (yaw - fy), fl + a * (y - fl))
        fyaw, fy = self._filtered
        s = self.k_yaw * (self.yaw_ref - fyaw) + self.k_lateral * (self.y_ref - fy)
        return float(np.clip(s, -self.limit, self.limit))


@dataclass
class CosimConfig:
    """Everything a closed-loop run needs. Times in s."""

    duration: float = 20.0
    step: float = 1e-3  #: communication step h
    mode: str = "position"
    fmu_path: Path = DEFAULT_FMU
    parameters: dict = field(default_factory=dict)  #: FMU parameters/input start values by name
    events: list = field(default_factory=list)  #: list[Event]
    robot: RobotParams = field(default_factory=RobotParams)
    wall: Optional[Wall] = None
    heading: Optional[HeadingHold] = None
    record_every: int = 5  #: record one communication point in this many
    #: if set, the run ends this many s after the last event fired (``duration`` is then a limit)
    end_after_last_event: Optional[float] = None
    stop_on_fall: bool = True
    progress: bool = True

    def validate(self) -> None:
        """Refuses impossible settings before anything is built (ValueError/FmuError)."""
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration = {self.duration} s must be > 0")
        if not (1e-5 <= self.step <= 0.05):
            raise ValueError(f"communication step = {self.step} s is out of its valid range [1e-05, 0.05] s")
        if self.mode not in MODES:
            raise ValueError(f"mode {self.mode!r} is not one of {', '.join(MODES)}")
        if self.record_every < 1:
            raise ValueError("record_every must be >= 1")
        if not Path(self.fmu_path).is_file():
            raise FmuError(f"FMU not found: {self.fmu_path} (build it with `make fmu`)")
        from .fmu import check_values, read_variables

        variables = read_variables(self.fmu_path)
        check_values(variables, self.parameters)
        for e in self.events:
            check_values(variables, e.values)


@dataclass
class CosimResult:
    """A finished run: the record, how it ended and what it cost."""

    record: Record
    completed: bool  #: reached the end time (else stopped by a fall)
    fell_at: Optional[float]
    wall_time: float  #: s of computing
    fmu_time: float  #: s of it spent in FMU and fmpy calls
    config: CosimConfig
    messages: list  #: the FMU's log messages (status, category, text)
    min_clearance: Optional[dict] = None  #: m, minimum top/left/right trunk clearance (with a wall)
    fired: list = field(default_factory=list)  #: (time, label) of each event when it fired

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
            "fmu_parameters": c.parameters,
            "events": [{"time_s": e.time, "at_x_m": e.at_x, "label": e.label, "values": dict(e.values)} for e in c.events],
            "events_fired": [{"time_s": t, "label": label} for t, label in self.fired],
            "robot": asdict(c.robot),
            "wall": asdict(c.wall) if c.wall is not None else None,
            "heading_hold": asdict(c.heading) if c.heading is not None else None,
            "record_every": c.record_every,
            "completed": self.completed,
            "fell_at_s": self.fell_at,
            "wall_time_s": self.wall_time,
            "fmu_time_s": self.fmu_time,
            "min_clearance_m": self.min_clearance,
        }


def has_fallen(m) -> bool:
    """A fall: trunk below 0.25 m, or rolled or pitched beyond 0.6 rad."""
    return m.trunk_position[2] < 0.25 or abs(m.roll) > 0.6 or abs(m.pitch) > 0.6


def run_cosim(config: CosimConfig, on_record: Optional[Callable] = None,
              on_step: Optional[Callable] = None) -> CosimResult:
    """Runs the closed loop of ``config`` and returns its record.

    ``on_record(model, fmu, t)``, if given, is called at every recorded point
    (e.g. to take snapshots); ``on_step(t, command, rate, torque)`` at every
    communication point with what the FMU put out.
    """
    config.validate()
    if config.heading is not None:
        config.heading.reset()
    model = QuadrupedModel(config.robot, obstacles=config.wall)
    params = dict(config.parameters)
    # In torque mode the FMU's PD (kp, kd, torqueLimit) is the robot's servo. Its
    # defaults suit a PD held over 1 ms; the robot's own servo gains (position
    # mode) are higher because Exudyn evaluates them implicitly.
    fmu = ControllerFmu(config.fmu_path, parameters=params)
    h = config.step
    n_steps = int(round(config.duration / h))
    recorder = Recorder(capacity=n_steps // config.record_every + 2, fmu=fmu, walls=model.walls)
    # Events fire in order: a position-triggered one holds back the ones after it.
    events = list(config.events)
    fired: list[tuple[float, str]] = []
    state = {"k": 0, "event": 0, "fmu_time": 0.0, "fell_at": None, "last_status": "OK"}
    # Minimum trunk clearance to the hole, over every communication point (m).
    clearance = {"top": np.inf, "left": np.inf, "right": np.inf, "points_in_wall": 0}
    bar = None
    if config.progress and config.duration > 3.0:
        from tqdm import tqdm

        bar = tqdm(total=n_steps, unit="step", unit_scale=h, desc="co-simulation", leave=False, bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]")

    def on_point(model: QuadrupedModel, t: float):
        k = state["k"]
        if k >= n_steps:
            return False
        if config.end_after_last_event is not None and events and state["event"] == len(events) \
                and t >= fired[-1][0] + config.end_after_last_event:
            state["ended_early"] = True
            return False
        m = model.measure()
        if config.stop_on_fall and has_fallen(m):
            state["fell_at"] = t
            return False
        t0 = _time.perf_counter()
        while state["event"] < len(events):
            e = events[state["event"]]
            if e.time > t + 1e-9 or (e.at_x is not None and m.trunk_position[0] < e.at_x):
                break
            fmu.set(e.values)
            fired.append((t, e.label))
            state["event"] += 1
        if config.heading is not None:
            fmu.set({"steer": config.heading.steer(m.yaw, float(m.cog[1]), h)})
        fmu.set_measurements(m.pitch, m.q, m.qd)
        state["last_status"] = fmu.do_step(h)
        cmd, rate, tau = fmu.commands()
        state["fmu_time"] += _time.perf_counter() - t0
        if on_step is not None:
            on_step(t, cmd, rate, tau)
        if config.mode == "position":
            model.set_position_targets(cmd, rate)
        else:
            model.set_joint_torques(tau)
        c = None
        if model.walls:
            c = model.clearance()
            if c.in_wall:
                clearance["points_in_wall"] += 1
                for side in ("top", "left", "right"):
                    clearance[side] = min(clearance[side], getattr(c, side))
        if k % config.record_every == 0:
            recorder.add(m, cmd, tau if config.mode == "torque" else m.tau, fmu, clearance=c)
            if on_record is not None:
                on_record(model, fmu, t)
        state["k"] = k + 1
        if bar is not None and k % 100 == 0:
            bar.update(100)
        return True

    wall0 = _time.perf_counter()
    try:
        model.run(n_steps * h + 0.5 * h, on_point, h_comm=h)
    finally:
        if bar is not None:
            bar.close()
        messages = list(fmu.messages)
        fmu.close()
    wall = _time.perf_counter() - wall0
    record = recorder.finish()
    return CosimResult(
        record=record,
        completed=state["fell_at"] is None and (state["k"] >= n_steps or state.get("ended_early", False)),
        fell_at=state["fell_at"],
        wall_time=wall,
        fmu_time=state["fmu_time"],
        config=config,
        messages=messages,
        min_clearance=clearance if model.walls else None,
        fired=fired,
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
