"""The planning layer the paper names as future work: from the obstacle to the
schedule of medium-value targets and transition times.

Given a wall with a rectangular hole at ground level (distance, thickness,
hole width and height), the robot's geometry and its walking speed, the
planner computes the paper's five phases of the tight-space traversal
(section IV): (1) flex the front legs to approach, (2) flex the hind legs
until the body squeezes in, (3) crouched walking, (4) extend the front legs
when the body goes out, (5) extend the hind legs back to the initial posture.

- **Crouch depth** by leg inverse kinematics: the trunk top must stay a
  margin below the hole, so the hip height (= leg length, the legs' medium
  direction kept vertical by the bias compensation) is
  h = hole height − margin − (trunk top above the hip axes); the knee medium
  value is the flexion of that leg length, and the hip medium value keeps the
  foot as far behind the hip as in the initial posture.
- **The stand-up** (phases 4 and 5): by default both pairs of legs extend
  together once the trunk's rear is ``entry_margin`` past the wall's back
  face, over ``extension_time`` (6 s), so the trunk rises level and slowly;
  ``level_stand_up=False`` with ``extension_time=None`` is the paper's staged
  extension at the crouches' speed, front legs first.
- **The crouch's margins**: the trunk top at least ``top_margin`` below the
  hole, ``preferred_top_margin`` where the knee allows; eq. (8)'s crouched
  sweep narrowed (the FMU's amplitudeLimit, :func:`thigh_amplitude_limit`)
  where it would lift the knees within ``top_margin`` of the hole's top, or
  raise a stance foot at the stroke's ends by more than ``max_stance_rise``
  (:func:`stance_rise_amplitude_limit`, the paper's Fig. 3 bump).
- **Timing** from the walking speed that the amplitude adjustment keeps,
  v = 2·L·sin(A)/T_stance: the trunk's forward position is predicted as
  x(t) = x0 + v·t, the medium values by eq. (7), the trunk's pitch and height
  from the front and hind leg lengths, and each phase starts as late
  (crouches) or as early (extensions) as the predicted geometric clearance of
  the trunk box in the hole allows.

The phases trigger on the *measured* trunk position, so a robot slower or
faster than predicted still crouches where it must; the times derived from v
are reported beside them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from typing import Optional

import numpy as np

from ..analysis.excursion import Excursion
from ..analysis.metrics import expected_speed
from ..fmi.contract import AMPLITUDE_LIMIT, FRONT_LEGS, HIND_LEGS, TC, leg_length, posture_targets
from ..plant.obstacle import Wall, trunk_clearance
from ..plant.robot import RobotParams
from .excursion_model import QUANTILES, ExcursionModel, default_model

__all__ = [
    "PlanError",
    "Obstacle",
    "PlannerSettings",
    "MARGINS",
    "TraversalEnvelope",
    "ENVELOPE",
    "Phase",
    "TraversalPlan",
    "plan_traversal",
    "leg_length",
    "crouch_amplitude",
    "thigh_amplitude_limit",
    "stance_rise_amplitude_limit",
    "knee_for_length",
    "trunk_top_above_hips",
    "overall_width",
    "thigh_to_leg_angle",
    "hip_for_knee",
    "eq7_share",
    "trunk_pose",
]


class PlanError(ValueError):
    """A geometry the robot cannot pass, with the reason."""


#: how the plan chooses the crouch and the sweep: by the clearance its excursion model predicts (issue 20), or by
#: the fixed margins of the earlier planner (``top_margin``, ``preferred_top_margin``, ``max_stance_rise``)
MARGINS = ("predicted", "fixed")


@dataclass(frozen=True)
class Obstacle:
    """A wall with a rectangular hole at ground level, centred on the robot's path (m)."""

    wall_distance: float = 1.3  #: from the trunk's front to the wall's face
    wall_thickness: float = 0.2
    hole_width: float = 0.8
    hole_height: float = 0.4

    def wall(self, robot: RobotParams, x_front0: float) -> Wall:
        """The model's :class:`Wall` for a robot whose trunk front is at ``x_front0``."""
        return Wall(x_face=x_front0 + self.wall_distance, thickness=self.wall_thickness,
                    hole_width=self.hole_width, hole_height=self.hole_height)


@dataclass(frozen=True)
class PlannerSettings:
    """Margins and limits of the plan."""

    top_margin: float = 0.05  #: m, trunk top below the hole's top, at least (a lower hole is refused)
    #: m, the trunk top's margin below the hole's top the crouch takes where the legs allow it (knee at most
    #: max_knee, eq. 8's amplitude within its limit), else top_margin: the crouched walk rolls up to ±0.09 rad and
    #: pitches up to 0.05 rad, which take 4–5 cm at the trunk's corners and grazed the lowest holes' tops in the
    #: study (docs/traversal.md); None: top_margin
    preferred_top_margin: Optional[float] = 0.08
    min_side_margin: float = 0.0  #: m, each side, below which a hole is refused
    crouch_time: float = 3.0  #: s, transition time T of eq. (6) for a crouch, at most
    #: s, transition time T of eq. (6) for an extension (phases 4 and 5), at least the crouches' T; None: the
    #: crouches' T. Behind the wall there is room for a slow extension, which the crouches before it do not
    #: have; 3 s extensions made the trunk bounce and step back into the wall in the study
    #: (docs/traversal.md, "The planner's changes").
    extension_time: Optional[float] = 6.0
    min_crouch_time: float = 0.8  #: s, the shortest T the plan may use when the wall is close
    max_knee: float = 2.6  #: rad, deepest knee flexion the plan may ask for
    min_foot_amplitude_margin: float = 0.1  #: rad, eq. (8)'s amplitude must stay this far below amplitudeLimit
    amplitude_limit: float = AMPLITUDE_LIMIT  #: rad, the FMU's amplitudeLimit (its default)
    resolution: float = 0.01  #: m, step of the search over trigger positions
    entry_margin: float = 0.05  #: m, phase 2 ends this far before the trunk's front meets the wall
    stage_overlap: float = 0.5  #: share of a transition by which phases 1–2 (and a staged 4–5) overlap; 0: staged
    #: True: phases 4 and 5 start together once the trunk's rear is ``entry_margin`` past the back face, so the
    #: trunk rises level (the pitch of a staged stand-up moves the hips apart and the stance feet with them,
    #: which stepped the trunk back into the wall in the study); False: the paper's staged extension.
    level_stand_up: bool = True
    #: m, the most a crouched stance foot may stand higher at the stroke's ends than at mid-stance,
    #: L·(1 − cos A) with the knee held (the paper's Fig. 3): eq. (8) keeps the step length L·sin A as the leg
    #: shortens, so the rise grows as L·sin A·tan(A/2) (19 mm at the paper's wall at A 0.15 rad against 7 mm
    #: standing) and with it the crouched walk's rocking, which swept the trunk's corners into the hole's side
    #: (docs/traversal.md). The default, 12.6 mm, is a standing leg's at A 0.20 rad, the widest sweep of the
    #: walking envelope: the crouched walk bumps no more than a walk the envelope covers. None: eq. (8)'s sweep.
    max_stance_rise: Optional[float] = 0.0126
    #: "predicted": the crouch and the sweep that leave the most clearance by the excursion model, which bounds the
    #: trunk's heave, pitch, roll, sway and yaw in the hole (:mod:`cosim.experiments.excursion_model`); a hole where
    #: it predicts none is refused. "fixed": the margins above choose them (the earlier planner, docs/traversal.md)
    margins: str = "predicted"
    required_top_clearance: float = 0.02  #: m, predicted trunk-to-lintel clearance the plan aims at (issue 20's goal)
    required_side_clearance: float = 0.01  #: m, each side, likewise
    #: the excursion model's table (studies/fit_excursion.py writes one); None: the one the package ships
    excursion_table: Optional[str] = None
    #: the plan's predicted excursion bounds this share of the model's fitted cases, component by component (one of
    #: cosim.experiments.excursion_model.QUANTILES): the crouch and sweep are chosen by it, and it is reported
    excursion_quantile: float = 0.9
    #: a hole is refused when the excursion this share of the fitted cases stayed within leaves no clearance
    refusal_quantile: float = 0.5
    crouch_step: float = 0.005  #: m, step of the "predicted" search over crouch depths
    #: m, the "predicted" search's hip heights lie within this of the fixed margins' crouch, where the model's study
    #: had its cases: there the depth is the hole height's (the study's depth effects are confounded with it), and
    #: 3 cm deeper crouches rolled more and stalled a 0.358 m hole's walk (docs/traversal.md); 0: the fixed crouch,
    #: the prediction choosing the sweep and refusing
    crouch_search: float = 0.0
    sweep_step: float = 0.01  #: rad, step of the "predicted" search over the crouched hip amplitude

    def __post_init__(self) -> None:
        """PlanError naming the first field out of its valid range."""
        ranges = {  # field: (low, high, low included), m, s or rad; None allowed where the field is Optional
            "top_margin": (0.0, 1.0, False),
            "preferred_top_margin": (0.0, 1.0, False),
            "min_side_margin": (0.0, 1.0, True),
            "crouch_time": (0.0, 60.0, False),
            "extension_time": (0.0, 60.0, False),
            "min_crouch_time": (0.0, 60.0, False),
            "max_knee": (0.0, math.pi, False),
            "min_foot_amplitude_margin": (0.0, math.pi / 2, True),
            "amplitude_limit": (0.0, math.pi / 2, False),
            "resolution": (0.0, 0.1, False),
            "entry_margin": (0.0, 1.0, True),
            "stage_overlap": (0.0, 1.0, True),
            "max_stance_rise": (0.0, 1.0, False),
            "required_top_clearance": (0.0, 1.0, True),
            "required_side_clearance": (0.0, 1.0, True),
            "crouch_step": (0.0, 0.1, False),
            "crouch_search": (0.0, 1.0, True),
            "sweep_step": (0.0, 0.5, False),
        }
        optional = {f.name for f in fields(self) if f.type.startswith("Optional[")}
        for name, (lo, hi, lo_in) in ranges.items():
            v = getattr(self, name)
            if v is None and name in optional:
                continue
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            if not (ok and (lo <= v if lo_in else lo < v) and v <= hi):
                bracket = "[" if lo_in else "("
                raise PlanError(f"planner setting {name} = {v!r} is out of its valid range {bracket}{lo:g}, {hi:g}]")
        if not isinstance(self.level_stand_up, bool):
            raise PlanError(f"planner setting level_stand_up = {self.level_stand_up!r}: true or false")
        if self.margins not in MARGINS:
            raise PlanError(f"planner setting margins = {self.margins!r}: one of {', '.join(MARGINS)}")
        for name in ("excursion_quantile", "refusal_quantile"):
            if getattr(self, name) not in QUANTILES:
                raise PlanError(f"planner setting {name} = {getattr(self, name)!r}: one of "
                                f"{', '.join(map(str, QUANTILES))}")
        if self.excursion_table is not None and not isinstance(self.excursion_table, str):
            raise PlanError(f"planner setting excursion_table = {self.excursion_table!r}: a file's path or None")

    def excursion_model(self) -> Optional[ExcursionModel]:
        """The excursion model of ``excursion_table`` (PlanError when it cannot be read); None: none shipped."""
        try:
            return default_model() if self.excursion_table is None else ExcursionModel.load(self.excursion_table)
        except (OSError, ValueError, KeyError) as e:
            raise PlanError(f"planner setting excursion_table: {e}") from e


@dataclass(frozen=True)
class TraversalEnvelope:
    """The obstacles the traversal is made for and measured on (docs/traversal.md): a plan
    for a geometry outside it is refused with the reason, before any simulation. Ranges
    are closed intervals in m; the lowest hole is the planner's lowest passable height
    (the deepest crouch with the trunk and the top margin) plus ``min_height_margin``."""

    min_height_margin: float = 0.02  #: m above the lowest passable hole
    max_hole_height: float = 0.6  #: m
    hole_width: tuple[float, float] = (0.76, 1.2)  #: m
    wall_distance: tuple[float, float] = (0.6, 3.0)  #: m, from the trunk's front to the wall's face
    wall_thickness: tuple[float, float] = (0.1, 0.6)  #: m

    def check(self, obstacle: "Obstacle", lowest_hole: float) -> None:
        """PlanError naming the first quantity of ``obstacle`` outside the envelope and its range."""
        ranges = (
            ("hole height", obstacle.hole_height, (lowest_hole + self.min_height_margin, self.max_hole_height)),
            ("hole width", obstacle.hole_width, self.hole_width),
            ("wall distance", obstacle.wall_distance, self.wall_distance),
            ("wall thickness", obstacle.wall_thickness, self.wall_thickness),
        )
        for name, value, (lo, hi) in ranges:
            if not lo - 1e-9 <= value <= hi + 1e-9:
                raise PlanError(
                    f"{name} = {value:.3f} m is outside the traversal's envelope [{lo:.3f}, {hi:.3f}] m "
                    f"(the obstacles it is made for and measured on); plan with envelope=None "
                    f"(cosim traverse --outside-envelope) to try it anyway"
                )


#: the envelope of issue 10
ENVELOPE = TraversalEnvelope()


@dataclass
class Phase:
    """One target change: set ``targets`` (FMU input names → rad) with transition
    time ``transition_time`` (s) when the trunk centre passes ``trigger_x`` (m, world)."""

    number: int
    name: str
    trigger_x: float
    transition_time: float
    targets: dict
    predicted_time: float = 0.0  #: s, when x(t) = x0 + v·t reaches trigger_x

    def values(self) -> dict:
        """The FMU inputs to set: targets and their transition times."""
        out = dict(self.targets)
        for name in self.targets:
            out[name.replace(".target", ".transitionTime")] = self.transition_time
        return out


@dataclass
class TraversalPlan:
    obstacle: Obstacle
    speed: float  #: m/s, predicted walking speed
    crouch_hip_height: float  #: m
    crouch_knee: float  #: rad
    crouch_hip: float  #: rad
    stand_knee: float
    stand_hip: float
    phases: list = field(default_factory=list)
    predicted_min_top_clearance: float = math.nan  #: m, trunk to the hole's top, by the plan's kinematics
    side_margin: float = math.nan  #: m, each side, robot centred
    duration: float = math.nan  #: s, predicted time until the trunk is 0.5 m past the wall
    x_front0: float = 0.0  #: m, trunk front at the start
    #: rad, the FMU's amplitudeLimit the crouch needs to keep the knees below the hole's top
    #: (:func:`thigh_amplitude_limit`) and the stance feet's rise within ``max_stance_rise``
    #: (:func:`stance_rise_amplitude_limit`), never below the standing amplitude; None: eq. (8)'s amplitude
    amplitude_limit: Optional[float] = None
    crouch_amplitude: float = math.nan  #: rad, the crouched hip amplitude: eq. (8)'s, within ``amplitude_limit``
    margins: str = "predicted"  #: how the crouch and sweep were chosen (:data:`MARGINS`)
    #: the trunk's excursion in the hole the excursion model predicts for this crouch and sweep, at the share
    #: ``excursion_quantile`` of its fitted cases (None: no model)
    predicted_excursion: Optional[Excursion] = None
    excursion_quantile: float = math.nan
    #: m, the trunk's clearance to the lintel and to each side the excursion model predicts (nan: no model)
    predicted_top_clearance: float = math.nan
    predicted_side_clearance: float = math.nan

    def to_json(self) -> dict:
        d = asdict(self)
        d["phases"] = [asdict(p) for p in self.phases]
        return d


def crouch_amplitude(stand_leg: float, crouch_leg: float, mu: float) -> float:
    """rad, the hip amplitude eq. (8) gives a leg of length ``crouch_leg`` (m) to keep the standing leg's
    (``stand_leg``) step length at the amplitude sqrt(``mu``)."""
    return math.asin(min(1.0, stand_leg * math.sin(math.sqrt(mu)) / crouch_leg))


def thigh_amplitude_limit(
    robot: RobotParams, hole_height: float, crouch_leg: float, crouch_hip: float, margin: float
) -> Optional[float]:
    """rad, the largest hip amplitude about ``crouch_hip`` that keeps the top of the knees (thigh rods of radius
    ``link_radius``) ``margin`` m below the hole's top with the hips ``crouch_leg`` m high; None: any. In a deep
    crouch the thigh is near horizontal and eq. (8) widens the sweep, so at the front of the stroke the knee rises
    above the hip (the thighs touched the lintel of the lowest holes in the study)."""
    c = (crouch_leg + robot.link_radius - hole_height + margin) / robot.thigh_length  # cos of the highest thigh
    if c <= -1.0:
        return None
    return math.acos(min(1.0, c)) - crouch_hip


def stance_rise_amplitude_limit(leg: float, rise: float) -> float:
    """rad, the largest hip amplitude A at which a stance leg of length ``leg`` (m), its knee held, stands its foot
    at most ``rise`` m higher at the stroke's ends than at mid-stance: L·(1 − cos A) ≤ rise (the paper's Fig. 3)."""
    return math.acos(max(-1.0, 1.0 - rise / leg))


def trunk_top_above_hips(robot: RobotParams) -> float:
    """m, the trunk's top above its hip axes."""
    return robot.trunk_height / 2 - robot.hip_z


def overall_width(robot: RobotParams) -> float:
    """m, the robot's width: its trunk's, or its legs' (the thigh rods outside the hips) if wider."""
    return max(robot.trunk_width, 2 * (robot.hip_y + robot.link_radius))


def knee_for_length(l1: float, l2: float, length: float) -> float:
    """rad, the knee flexion of leg length ``length``; PlanError if unreachable."""
    c = (length * length - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if not -1.0 <= c <= 1.0:
        raise PlanError(f"leg length {length:.3f} m is not reachable with thigh {l1} m and shank {l2} m")
    return math.acos(c)


def thigh_to_leg_angle(l1: float, l2: float, knee: float) -> float:
    """rad, angle from the thigh to the hip–foot line (the foot is behind the thigh's line)."""
    return math.atan2(l2 * math.sin(knee), l1 + l2 * math.cos(knee))


def hip_for_knee(robot: RobotParams, knee: float) -> float:
    """rad, the hip medium value that keeps the hip–foot line at the initial posture's
    direction (the foot 1.5 cm behind the hip) for knee flexion ``knee``."""
    l1, l2 = robot.thigh_length, robot.shank_length
    direction0 = robot.hip0 - thigh_to_leg_angle(l1, l2, robot.knee0)
    return direction0 + thigh_to_leg_angle(l1, l2, knee)


def eq7_share(t: float, transition_time: float, tc: float = TC) -> float:
    """Share of a medium-value step done after t s (eq. 7 as corrected): 0 before, → 1.
    ``tc`` defaults to the FMU's T_c."""
    if t <= 0:
        return 0.0
    lt = tc / transition_time * t
    return 1.0 - math.exp(-lt) * (1.0 + lt)


def _pitch_rotation(pitch: float) -> np.ndarray:
    """Trunk rotation for a nose-up pitch (rotation about −y)."""
    c, s = math.cos(pitch), math.sin(pitch)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def trunk_pose(robot: RobotParams, x_centre: float, front_leg: float, hind_leg: float) -> tuple[np.ndarray, np.ndarray]:
    """Trunk centre (3) and rotation (3×3) when the front and hind hip axes stand
    ``front_leg`` and ``hind_leg`` m above the ground (legs vertical, no roll)."""
    s = (front_leg - hind_leg) / (2 * robot.hip_x)
    pitch = math.asin(max(-1.0, min(1.0, s)))
    z = 0.5 * (front_leg + hind_leg) - robot.hip_z * math.cos(pitch)
    return np.array([x_centre, 0.0, z]), _pitch_rotation(pitch)


def plan_traversal(
    obstacle: Obstacle = Obstacle(),
    robot: Optional[RobotParams] = None,
    mu: float = 0.04,
    omega_stance: float = 4 * math.pi / 3,
    settings: PlannerSettings = PlannerSettings(),
    tc: float = TC,
    envelope: Optional[TraversalEnvelope] = ENVELOPE,
) -> TraversalPlan:
    """The five-phase schedule for ``obstacle``, or PlanError with the reason.

    ``mu`` and ``omega_stance`` are the FMU's (they set the walking speed), ``tc``
    its T_c (the shape of eq. 7). A geometry the robot can pass but outside
    ``envelope`` is refused too (None: no envelope).
    """
    robot = robot or RobotParams()
    _check_obstacle(obstacle)
    l1, l2 = robot.thigh_length, robot.shank_length
    stand_leg = leg_length(l1, l2, robot.knee0)
    top_above_hip = trunk_top_above_hips(robot)
    robot_width = overall_width(robot)

    side_margin = (obstacle.hole_width - robot_width) / 2
    if side_margin < settings.min_side_margin:
        raise PlanError(
            f"the hole is {obstacle.hole_width:.3f} m wide but the robot is {robot_width:.3f} m wide "
            f"(a side margin of at least {settings.min_side_margin:.3f} m is required): it cannot pass"
        )
    lowest_leg = leg_length(l1, l2, settings.max_knee)
    lowest_hole = lowest_leg + top_above_hip + settings.top_margin
    model = settings.excursion_model()
    if settings.margins == "fixed":
        crouch_leg, amplitude_limit = _fixed_crouch(robot, obstacle, settings, mu, stand_leg, top_above_hip)
    elif model is None:
        raise PlanError("margins = \"predicted\" needs an excursion model, and the package ships none: fit one with "
                        "studies/fit_excursion.py (excursion_table), or plan with margins = \"fixed\"")
    else:
        crouch_leg, amplitude_limit = _predicted_crouch(model, robot, obstacle, settings, mu, stand_leg,
                                                        top_above_hip, side_margin)
    crouch_knee = knee_for_length(l1, l2, crouch_leg)
    crouch_hip = hip_for_knee(robot, crouch_knee)
    eq8_amplitude = crouch_amplitude(stand_leg, crouch_leg, mu)
    sweep = eq8_amplitude if amplitude_limit is None else min(amplitude_limit, eq8_amplitude)
    excursion, losses = None, (math.nan, math.nan)
    if model is not None:
        step = crouch_leg * math.sin(sweep)
        excursion = model.predict(stand_leg - crouch_leg, step, settings.excursion_quantile)
        losses = model.predict_losses(stand_leg - crouch_leg, step, settings.excursion_quantile)
    v = expected_speed(mu, omega_stance, stand_leg)

    x_front0 = robot.trunk_length / 2
    x_centre0 = 0.0
    wall = obstacle.wall(robot, x_front0)
    # The two staged crouches must fit in the approach: shorten T if needed.
    approach = obstacle.wall_distance - settings.entry_margin
    stages = 2.0 - settings.stage_overlap  # transitions' worth of distance the two crouches need
    T = min(settings.crouch_time, approach / (stages * v))
    dx_transition = v * T  # m travelled during one transition
    T_up = T if settings.extension_time is None else max(T, settings.extension_time)
    dx_up = v * T_up  # m travelled during one extension
    res = settings.resolution

    def legs_at(x: float, starts: dict) -> tuple[float, float]:
        """Front and hind leg lengths at trunk-centre position x for phase starts (x positions)."""
        def medium(start_down, start_up):
            share_down = eq7_share((x - start_down) / v, T, tc) if start_down is not None else 0.0
            share_up = eq7_share((x - start_up) / v, T_up, tc) if start_up is not None else 0.0
            knee = robot.knee0 + (crouch_knee - robot.knee0) * share_down
            knee += (robot.knee0 - knee) * share_up  # share_up is 0 until the extension starts
            return leg_length(l1, l2, knee)
        return medium(starts.get(1), starts.get(4)), medium(starts.get(2), starts.get(5))

    def min_top_clearance(starts: dict, x_from: float, x_to: float) -> float:
        worst = math.inf
        for x in np.arange(x_from, x_to + 1e-9, res / 2):
            front, hind = legs_at(x, starts)
            pos, rot = trunk_pose(robot, x, front, hind)
            c = trunk_clearance(wall, pos, rot, robot)
            if c.in_wall:
                worst = min(worst, c.top)
        return worst

    # Phase 2 (hind legs) ends entry_margin before the trunk front meets the wall, at 0.997.
    x_entry = wall.x_face - robot.trunk_length / 2  # trunk centre when its front touches the face
    s2 = x_entry - settings.entry_margin - dx_transition
    # Phase 1 (front legs) before phase 2: the staged crouch of the paper. The
    # stages overlap by stage_overlap of a transition, which halves the nose-down
    # pitch of the strictly staged crouch (0.41 rad with the default hole).
    s1 = s2 - (1.0 - settings.stage_overlap) * dx_transition
    if T < settings.min_crouch_time or s1 < x_centre0 - 1e-9:
        need = stages * v * settings.min_crouch_time + settings.entry_margin
        raise PlanError(
            f"the wall is {obstacle.wall_distance:.3f} m away, but the two crouches need at least {need:.3f} m "
            f"at {v:.3f} m/s with transitions of {settings.min_crouch_time} s: it is too close to crouch "
            f"before reaching it"
        )
    x_exit = wall.x_back + robot.trunk_length / 2  # trunk centre when its rear leaves the back face
    starts = {1: s1, 2: s2}
    # Phase 4 (front legs up): the earliest start that keeps the trunk clear of the hole's top.
    # The extensions may not eat more of the top margin than the crouch leaves
    # for the walk's own bobbing and pitch: keep 80 % of it.
    target_clearance = min(0.8 * settings.top_margin, max(0.0, min_top_clearance(starts, s1, x_exit + dx_transition)))
    if settings.level_stand_up:
        starts[4] = starts[5] = x_exit + settings.entry_margin
    else:
        s4 = x_entry
        while s4 < x_exit:
            trial = {**starts, 4: s4}
            if min_top_clearance(trial, x_entry, x_exit + 3 * dx_up) >= target_clearance:
                break
            s4 += res
        starts[4] = s4
        # Phase 5 (hind legs up): the earliest start once phase 4 is far enough along.
        s5 = s4 + (1.0 - settings.stage_overlap) * dx_up
        while s5 < x_exit + 3 * dx_up:
            trial = {**starts, 5: s5}
            if min_top_clearance(trial, x_entry, x_exit + 4 * dx_up) >= target_clearance:
                break
            s5 += res
        starts[5] = s5
    s4, s5 = starts[4], starts[5]
    predicted = min_top_clearance(starts, x_centre0, x_exit + 4 * dx_up)
    if predicted < 0:
        raise PlanError(f"no schedule keeps the trunk clear of the hole's top (best {predicted:.3f} m)")
    if envelope is not None:  # passable: is it one of the obstacles the traversal is made for?
        envelope.check(obstacle, lowest_hole)

    phases = [
        Phase(1, "flex the front legs to approach", s1, T, posture_targets(FRONT_LEGS, crouch_hip, crouch_knee)),
        Phase(
            2,
            "flex the hind legs until the body squeezes in",
            s2,
            T,
            posture_targets(HIND_LEGS, crouch_hip, crouch_knee),
        ),
        Phase(3, "crouched walking in the tight space", x_entry, T, {}),
        Phase(
            4, "extend the front legs as the body goes out", s4, T_up,
            posture_targets(FRONT_LEGS, robot.hip0, robot.knee0),
        ),
        Phase(
            5,
            "extend the hind legs back to the initial posture",
            s5,
            T_up,
            posture_targets(HIND_LEGS, robot.hip0, robot.knee0),
        ),
    ]
    for p in phases:
        p.predicted_time = (p.trigger_x - x_centre0) / v
    end_x = max(s5 + 2 * dx_up, x_exit + 0.5)
    return TraversalPlan(
        obstacle=obstacle,
        speed=v,
        crouch_hip_height=crouch_leg,
        crouch_knee=crouch_knee,
        crouch_hip=crouch_hip,
        stand_knee=robot.knee0,
        stand_hip=robot.hip0,
        phases=phases,
        predicted_min_top_clearance=predicted,
        side_margin=side_margin,
        duration=(end_x - x_centre0) / v,
        x_front0=x_front0,
        amplitude_limit=amplitude_limit,
        crouch_amplitude=sweep,
        margins=settings.margins,
        predicted_excursion=excursion,
        excursion_quantile=settings.excursion_quantile,
        predicted_top_clearance=obstacle.hole_height - (crouch_leg + top_above_hip) - losses[0],
        predicted_side_clearance=side_margin - losses[1],
    )


def _fixed_crouch(robot: RobotParams, obstacle: Obstacle, settings: PlannerSettings, mu: float, stand_leg: float,
                  top_above_hip: float) -> tuple[float, Optional[float]]:
    """m, rad: the crouch's hip height and the FMU's amplitudeLimit (None: eq. 8's sweep) by the fixed margins
    (``margins = "fixed"``): the trunk ``preferred_top_margin`` below the hole where the knee allows, else
    ``top_margin``; the sweep narrowed for the knees and for ``max_stance_rise``."""
    l1, l2 = robot.thigh_length, robot.shank_length
    crouch_leg = min(stand_leg, obstacle.hole_height - settings.top_margin - top_above_hip)
    lowest_leg = leg_length(l1, l2, settings.max_knee)
    lowest_hole = lowest_leg + top_above_hip + settings.top_margin
    if crouch_leg < lowest_leg:
        raise PlanError(
            f"the hole is {obstacle.hole_height:.3f} m high but the lowest crouch (knee {settings.max_knee:.2f} rad, "
            f"hip height {lowest_leg:.3f} m) needs {lowest_hole:.3f} m with the trunk ({top_above_hip:.3f} m above "
            f"the hips) and a {settings.top_margin:.3f} m margin: it cannot pass"
        )
    amplitude_cap = settings.amplitude_limit - settings.min_foot_amplitude_margin
    eq8_amplitude = crouch_amplitude(stand_leg, crouch_leg, mu)
    if eq8_amplitude > amplitude_cap:
        raise PlanError(
            f"crouched to {crouch_leg:.3f} m the legs would need a hip amplitude of {eq8_amplitude:.3f} rad (eq. 8) "
            f"to keep the step length, above the limit {settings.amplitude_limit:.3f} rad less a margin: lower mu"
        )
    if settings.preferred_top_margin is not None and settings.preferred_top_margin > settings.top_margin:
        # Deeper, where the knee and eq. 8's amplitude allow it (the amplitude grows as the leg shortens).
        shortest = max(lowest_leg, stand_leg * math.sin(math.sqrt(mu)) / math.sin(amplitude_cap))
        preferred = obstacle.hole_height - settings.preferred_top_margin - top_above_hip
        crouch_leg = min(crouch_leg, max(preferred, shortest))
    crouch_knee = knee_for_length(l1, l2, crouch_leg)
    crouch_hip = hip_for_knee(robot, crouch_knee)
    eq8_amplitude = crouch_amplitude(stand_leg, crouch_leg, mu)  # of the final crouch
    amplitude_limit = thigh_amplitude_limit(robot, obstacle.hole_height, crouch_leg, crouch_hip, settings.top_margin)
    if amplitude_limit is not None and amplitude_limit >= eq8_amplitude:
        amplitude_limit = None  # eq. (8)'s sweep keeps the knees low enough
    if amplitude_limit is not None and amplitude_limit < math.sqrt(mu):
        raise PlanError(
            f"crouched to {crouch_leg:.3f} m the knees would rise within {settings.top_margin:.3f} m of the "
            f"{obstacle.hole_height:.3f} m hole's top even at the standing hip amplitude {math.sqrt(mu):.3f} rad "
            f"(at most {max(amplitude_limit, 0.0):.3f} rad): lower mu"
        )
    if settings.max_stance_rise is not None:
        # Never narrower than the standing sweep: the limit keeps eq. (8) from widening it, no more.
        rise_limit = max(stance_rise_amplitude_limit(crouch_leg, settings.max_stance_rise), math.sqrt(mu))
        if rise_limit < eq8_amplitude:
            amplitude_limit = rise_limit if amplitude_limit is None else min(amplitude_limit, rise_limit)
    return crouch_leg, amplitude_limit


def _predicted_crouch(model: ExcursionModel, robot: RobotParams, obstacle: Obstacle, settings: PlannerSettings,
                      mu: float, stand_leg: float, top_above_hip: float,
                      side_margin: float) -> tuple[float, Optional[float]]:
    """m, rad: the crouch's hip height and the FMU's amplitudeLimit (None: eq. 8's sweep) that leave the most
    predicted clearance (``margins = "predicted"``). The search: hip heights from the hole's top down to the
    deepest knee, within ``crouch_search`` of the fixed margins' crouch; crouched hip amplitudes from the standing
    one up to eq. (8)'s, within the FMU's limit less its margin, ``max_stance_rise``, the model's fitted steps and
    the knees' room under the lintel. The choice: the largest least slack of the predicted top and side clearances
    over their required values, by the excursion at ``excursion_quantile``; of near ties (within 2 mm), the longest
    step, then the shallowest crouch. PlanError when the choice leaves no clearance by the excursion at
    ``refusal_quantile``."""
    l1, l2 = robot.thigh_length, robot.shank_length
    lowest_leg = leg_length(l1, l2, settings.max_knee)
    highest_leg = min(stand_leg, obstacle.hole_height - top_above_hip)
    a0 = math.sqrt(mu)
    try:  # near the crouch the fixed margins take, where the model was fitted
        fixed_leg, _ = _fixed_crouch(robot, obstacle, settings, mu, stand_leg, top_above_hip)
        lowest_leg = max(lowest_leg, fixed_leg - settings.crouch_search)
        highest_leg = min(highest_leg, fixed_leg + settings.crouch_search)
    except PlanError:
        pass  # the fixed margins refuse it: the whole range
    if highest_leg < lowest_leg:
        raise PlanError(
            f"the hole is {obstacle.hole_height:.3f} m high but the lowest crouch (knee {settings.max_knee:.2f} rad, "
            f"hip height {lowest_leg:.3f} m) puts the trunk's top {lowest_leg + top_above_hip:.3f} m high: it cannot "
            f"pass"
        )
    cap = settings.amplitude_limit - settings.min_foot_amplitude_margin
    best = None  # (score, leg, sweep, top, side, excursion)
    n_legs = max(0, int(math.floor((highest_leg - lowest_leg) / settings.crouch_step + 1e-9))) + 1
    for i in range(n_legs):
        leg = highest_leg - i * settings.crouch_step
        hip = hip_for_knee(robot, knee_for_length(l1, l2, leg))
        # no longer a step than the model's fitted ones (it does not extrapolate), nor a wider sweep than
        # max_stance_rise allows (a kinematic limit the model cannot see: the step is eq. 8's either way)
        longest = math.asin(min(1.0, model.ranges["crouch_step_m"][1] / leg))
        widest = min(crouch_amplitude(stand_leg, leg, mu), cap, longest)
        if settings.max_stance_rise is not None:
            widest = min(widest, stance_rise_amplitude_limit(leg, settings.max_stance_rise))
        widest = max(a0, widest)
        n_sweeps = int(math.floor((widest - a0) / settings.sweep_step + 1e-9)) + 1 if widest >= a0 else 0
        for sweep in sorted({widest, *(a0 + j * settings.sweep_step for j in range(n_sweeps))}, reverse=True):
            step = leg * math.sin(sweep)
            top_loss, side_loss = model.predict_losses(stand_leg - leg, step, settings.excursion_quantile)
            top = obstacle.hole_height - (leg + top_above_hip) - top_loss
            # the knees' margin as the fixed margins' (the trunk's predicted loss, mostly its corners' roll and
            # pitch, narrowed the deepest crouches' sweeps until they stalled in the hole: docs/traversal.md)
            knees = thigh_amplitude_limit(robot, obstacle.hole_height, leg, hip, settings.top_margin)
            if knees is not None and sweep > knees:
                continue  # the knees would rise into the lintel's margin at the stroke's front
            side = side_margin - side_loss
            slack = min(top - settings.required_top_clearance, side - settings.required_side_clearance)
            score = (math.floor(slack / 0.002), round(step, 4), leg)
            if best is None or score > best[0]:
                best = (score, leg, sweep)
    if best is None:
        raise PlanError(
            f"no crouch between hip heights {lowest_leg:.3f} and {highest_leg:.3f} m keeps the knees under the "
            f"{obstacle.hole_height:.3f} m hole's top at the standing hip amplitude {a0:.3f} rad: it cannot pass"
        )
    _, leg, sweep = best
    e = model.predict(stand_leg - leg, leg * math.sin(sweep), settings.refusal_quantile)
    top_loss, side_loss = model.predict_losses(stand_leg - leg, leg * math.sin(sweep), settings.refusal_quantile)
    top = obstacle.hole_height - (leg + top_above_hip) - top_loss
    side = side_margin - side_loss
    if top < 0 or side < 0:
        raise PlanError(
            f"the excursion model predicts no clearance in this hole: at best (hip height {leg:.3f} m, hip amplitude "
            f"{sweep:.3f} rad), with the excursion {settings.refusal_quantile:.0%} of its cases stayed within "
            f"(heave {e.heave_m * 1e3:.0f} mm, pitch {e.pitch_rad:.3f}, roll {e.roll_rad:.3f} rad, sway "
            f"{e.sway_m * 1e3:.0f} mm, yaw {e.yaw_rad:.3f} rad), top {top * 1e3:.0f} mm, each side "
            f"{side * 1e3:.0f} mm: it cannot pass"
        )
    return leg, (None if sweep >= crouch_amplitude(stand_leg, leg, mu) - 1e-12 else sweep)


def _check_obstacle(o: Obstacle) -> None:
    for name, value, lo, hi in (
        ("wall distance", o.wall_distance, 0.05, 50.0),
        ("wall thickness", o.wall_thickness, 0.0, 5.0),
        ("hole width", o.hole_width, 0.0, 10.0),
        ("hole height", o.hole_height, 0.0, 5.0),
    ):
        if not (math.isfinite(value) and lo < value <= hi):
            raise PlanError(f"{name} = {value} m is out of its valid range ({lo}, {hi}] m")
