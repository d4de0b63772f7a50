"""Gait quality of a run, measured from its record (SI units; issue 9).

Per leg, against the CPG's commanded stance (``<leg>.stance``, the FMU's z > 0):

* **loaded stance share**: the share of the commanded stance time with the foot
  loaded (ground normal force ``<leg>.footForce`` > ``threshold``, 5 N);
* **slip per stance**: the horizontal travel, while the foot is loaded within
  one commanded stance, of the foot sphere's *material* point at the contact:
  the velocity of the point of the sphere that touches the ground, v_centre +
  ω × (−r·ẑ), whose x is v_centre,x − r·θ̇ (θ the shank's world pitch,
  ``<leg>.shankPitch``) and whose y is v_centre,y + r·ω_x (ω_x the trunk's roll
  rate: the legs have no abduction). A sphere fixed to the shank *rolls* as
  the shank turns over it in stance: its centre and its geometric lowest point
  (centre − r·ẑ) move by r·Δθ while the touching material point stands still
  (about r·2A, 9 mm per stance at A = 0.15 rad); that rolling is not slip and
  is not counted (:func:`material_track`). ``contact_travel`` is the
  geometric contact point's travel, rolling included (the slip figure before
  this correction), ``rolling`` the rolled distance r·|Δθ| while loaded. Travel
  is the path length over consecutive loaded samples (sliding back and forth
  counts both ways); ``slip_net`` is the straight distance from the first to
  the last loaded sample;
* **swing clearance**: the lowest height of the foot sphere's bottom
  (``footCentre.z − r``) over the middle part of each commanded swing
  (``clearance_window``, default its middle half: 25–75 % of the swing time);
  negative means the sphere is in the ground (penetration) there;
* **touch-down and lift-off delays**: measured contact edges against the CPG's
  switches. Touch-down of a stance: the first loaded sample after the middle of
  the swing before it; lift-off: the end of the last loaded sample before the
  middle of the swing after it. Delay = measured − commanded (positive: late).
  A swing in which the foot never unloads has no lift-off/touch-down
  (``dragged_swings``);
* **duty factor**: commanded (share of time in commanded stance) and measured
  from contact (share of time loaded), both over the analysis window;
* ``swing_loaded_share``: the share of the commanded swing time with the foot loaded
  (a dragging or late-lifting foot).

Everything is computed over ``t ≥ settle`` (the gait's start-up is left out);
only complete commanded stances/swings inside the window are counted. The
record may be sampled at any (uniform or not) interval; time shares are
weighted by the sample spacing.

:func:`cosim.analysis.plots.plot_footfall` draws the footfall (gait) diagram: per leg, the commanded
stance beside the measured contact over time.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Optional, Sequence

import numpy as np

from ..coupling.records import LOAD_THRESHOLD, Record
from ..fmi.contract import LEGS
from ..plant.robot import RobotParams
from .support import DEFAULT_WEIGHT, static_loads, support_margins

#: m, the model's foot-sphere radius
FOOT_RADIUS = RobotParams().foot_radius

__all__ = [
    "LEGS",
    "LOAD_THRESHOLD",
    "LegGait",
    "intervals",
    "sample_weights",
    "contact_point",
    "material_track",
    "loaded_share",
    "stance_slips",
    "swing_clearances",
    "switch_delays",
    "leg_gait",
    "gait_metrics",
    "cog_setback",
]


# --------------------------------------------------------------------------- primitives
def intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    """Runs of True in a boolean array, as half-open index ranges [i0, i1)."""
    m = np.asarray(mask, dtype=bool)
    if m.size == 0:
        return []
    d = np.diff(np.concatenate([[0], m.astype(np.int8), [0]]))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1)
    return list(zip(starts.tolist(), ends.tolist()))


def sample_weights(t: np.ndarray) -> np.ndarray:
    """s, the time each sample stands for (the spacing to the next sample; the last
    sample repeats the previous spacing)."""
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        return np.ones_like(t)
    dt = np.diff(t)
    return np.concatenate([dt, dt[-1:]])


def contact_point(record: Record, leg: str, foot_radius: float = FOOT_RADIUS) -> np.ndarray:
    """m, (rows, 3) flat-ground contact point of a foot: sphere centre − r·ẑ.

    Needs the ``<leg>.footCentre.x/y/z`` columns (records written since issue 9)."""
    c = record.stack([f"{leg}.footCentre.{a}" for a in "xyz"]).copy()
    c[:, 2] -= foot_radius
    return c


def material_track(record: Record, leg: str, foot_radius: float = FOOT_RADIUS) -> np.ndarray:
    """m, (rows, 2) the horizontal track whose increments are those of a foot sphere's material point at
    its flat-ground contact: the centre's (x, y) − r·(θ, −roll), θ the shank's world pitch (positive with
    the foot swung back, so a shank turning over a standing foot rolls its centre forward by r·Δθ) and
    roll the trunk's (the legs have no abduction). Its travel while loaded is the slip, the rolling left
    out; up to a constant it is the material point's path."""
    c = record.stack([f"{leg}.footCentre.x", f"{leg}.footCentre.y"]).copy()
    c[:, 0] -= foot_radius * record[f"{leg}.shankPitch"]
    c[:, 1] += foot_radius * record["roll"]
    return c


def loaded_share(t: np.ndarray, phase: np.ndarray, loaded: np.ndarray) -> float:
    """The share of the time in ``phase`` (boolean) with ``loaded`` true; nan if the phase is empty."""
    w = sample_weights(t)
    phase = np.asarray(phase, dtype=bool)
    total = float(np.sum(w[phase]))
    if total <= 0:
        return float("nan")
    return float(np.sum(w[phase & np.asarray(loaded, dtype=bool)]) / total)


def _complete(runs: list[tuple[int, int]], n: int) -> list[tuple[int, int]]:
    """The runs that neither start at index 0 nor end at n (cut by the window)."""
    return [(a, b) for a, b in runs if a > 0 and b < n]


def stance_slips(stance: np.ndarray, loaded: np.ndarray, xy: np.ndarray) -> list[dict]:
    """Per complete commanded stance: the contact point's horizontal travel while loaded.

    Args:
        stance, loaded: boolean (rows).
        xy: m, (rows, 2) horizontal contact-point position.
    Returns:
        one dict per stance: ``start``/``end`` indices, ``travel`` (m, path length over
        consecutive loaded samples), ``net`` (m, first to last loaded sample; 0 if fewer
        than two), ``loaded_samples``.
    """
    stance = np.asarray(stance, dtype=bool)
    loaded = np.asarray(loaded, dtype=bool)
    xy = np.asarray(xy, dtype=float)
    out = []
    for a, b in _complete(intervals(stance), len(stance)):
        ld = loaded[a:b]
        p = xy[a:b]
        both = ld[1:] & ld[:-1]
        step = np.linalg.norm(np.diff(p, axis=0), axis=1)
        travel = float(np.sum(step[both])) if len(step) else 0.0
        idx = np.flatnonzero(ld)
        net = float(np.linalg.norm(p[idx[-1]] - p[idx[0]])) if len(idx) >= 2 else 0.0
        out.append({"start": a, "end": b, "travel": travel, "net": net, "loaded_samples": int(ld.sum())})
    return out


def swing_clearances(t: np.ndarray, stance: np.ndarray, height: np.ndarray,
                     window: tuple[float, float] = (0.25, 0.75)) -> list[float]:
    """m, per complete commanded swing: the lowest foot height over the part
    ``window`` (fractions of the swing's duration) of the swing."""
    t = np.asarray(t, dtype=float)
    height = np.asarray(height, dtype=float)
    swing = ~np.asarray(stance, dtype=bool)
    out = []
    for a, b in _complete(intervals(swing), len(swing)):
        t0, t1 = t[a], t[b]  # the swing ends where the next stance starts
        lo, hi = t0 + window[0] * (t1 - t0), t0 + window[1] * (t1 - t0)
        sel = (t[a:b] >= lo - 1e-12) & (t[a:b] <= hi + 1e-12)
        if sel.any():
            out.append(float(np.min(height[a:b][sel])))
    return out


def switch_delays(t: np.ndarray, stance: np.ndarray, loaded: np.ndarray) -> dict:
    """Measured touch-down and lift-off against the commanded stance switches (s).

    Touch-down of a commanded stance starting at t_c: the first loaded sample after the
    middle of the preceding swing (if the foot is loaded all through that swing's
    second half, the swing was dragged and there is no touch-down). Lift-off of a
    stance ending at t_c: the end of the last loaded sample before the middle of the
    following swing. Delay = measured − commanded (positive: late).

    Returns: ``touchdown`` and ``liftoff`` lists of delays (s), ``dragged_swings`` (count
    of complete swings in which the foot never unloaded).
    """
    t = np.asarray(t, dtype=float)
    stance = np.asarray(stance, dtype=bool)
    loaded = np.asarray(loaded, dtype=bool)
    w = sample_weights(t)
    n = len(t)
    swings = _complete(intervals(~stance), n)
    td, lo, dragged = [], [], 0
    for a, b in swings:  # swing [a, b): stance ends at t[a], next stance starts at t[b]
        mid = (a + b) // 2
        if loaded[a:b].all():
            dragged += 1
            continue
        # lift-off of the stance before this swing: end of the last loaded sample before mid
        before = np.flatnonzero(loaded[:mid])
        prev_stance_start = a
        while prev_stance_start > 0 and stance[prev_stance_start - 1]:
            prev_stance_start -= 1
        if len(before) and before[-1] >= prev_stance_start and prev_stance_start > 0:
            k = before[-1]
            lo.append(float(t[k] + w[k] - t[a]))
        # touch-down of the stance after this swing: first loaded sample from mid on
        after = np.flatnonzero(loaded[mid:])
        if len(after):
            k = mid + after[0]
            next_stance_end = b
            while next_stance_end < n and stance[next_stance_end]:
                next_stance_end += 1
            if k < next_stance_end and next_stance_end < n:
                td.append(float(t[k] - t[b]))
    return {"touchdown": td, "liftoff": lo, "dragged_swings": dragged}


def _mean(v: Sequence[float]) -> float:
    return float(np.mean(v)) if len(v) else float("nan")


# --------------------------------------------------------------------------- per leg
@dataclass
class LegGait:
    """Gait figures of one leg (SI: m, s; shares 0..1)."""

    leg: str
    stances: int  #: complete commanded stances in the window
    loaded_stance_share: float  #: share of commanded stance time with the foot loaded
    swing_loaded_share: float  #: share of commanded swing time with the foot loaded
    slip_mean: float  #: m, mean travel of the material contact point while loaded, per stance (no rolling)
    slip_max: float  #: m
    slip_net_mean: float  #: m, mean first-to-last loaded displacement of the material point per stance
    clearance_min: float  #: m, lowest foot-bottom height over the swings' middle part
    clearance_mean: float  #: m, mean over swings of that swing's lowest height
    touchdown_delay: float  #: s, mean (measured − commanded); positive = late
    liftoff_delay: float  #: s, mean (measured − commanded); positive = late
    dragged_swings: int  #: complete swings in which the foot never unloaded
    duty_commanded: float  #: share of the window in commanded stance
    duty_measured: float  #: share of the window loaded
    slips: list = field(default_factory=list, repr=False)  #: m, travel per stance
    #: share of commanded stance time with a quasi-static load above the threshold (:mod:`cosim.analysis.support`)
    static_loaded_share: float = math.nan
    #: m, mean travel of the geometric contact point (centre − r·ẑ) while loaded, per stance: the slip and
    #: the rolling together (what the slip figure was before the material point); nan without a track
    contact_travel_mean: float = math.nan
    rolling_mean: float = math.nan  #: m, mean rolled distance r·|Δ(θ, roll)| while loaded, per stance

    def as_dict(self) -> dict:
        return asdict(self)


def leg_gait(t: np.ndarray, stance: np.ndarray, force: np.ndarray, contact: np.ndarray, leg: str = "",
             threshold: float = LOAD_THRESHOLD, clearance_window: tuple[float, float] = (0.25, 0.75),
             track: Optional[np.ndarray] = None) -> LegGait:
    """The figures of one leg from its arrays (all over the analysis window).

    Args:
        t: s; stance: commanded stance (bool or 0/1); force: N, ground normal force;
        contact: m, (rows, 3) geometric contact point (x, y, z), z the foot's lowest point.
        track: m, (rows, 2) the material contact point's track (:func:`material_track`), whose travel is
            the slip (its difference from the contact point's, the rolling); None: the contact point's
            (a foot that does not roll).
    """
    t = np.asarray(t, dtype=float)
    stance = np.asarray(stance) > 0.5
    loaded = np.asarray(force, dtype=float) > threshold
    contact = np.asarray(contact, dtype=float)
    geometric = stance_slips(stance, loaded, contact[:, :2])
    slips = geometric if track is None else stance_slips(stance, loaded, np.asarray(track, dtype=float))
    rolled = [] if track is None else stance_slips(stance, loaded, contact[:, :2] - track)  # r·(θ, −roll)
    clear = swing_clearances(t, stance, contact[:, 2], clearance_window)
    d = switch_delays(t, stance, loaded)
    w = sample_weights(t)
    travel = [s["travel"] for s in slips]
    return LegGait(
        leg=leg,
        stances=len(slips),
        loaded_stance_share=loaded_share(t, stance, loaded),
        swing_loaded_share=loaded_share(t, ~stance, loaded),
        slip_mean=_mean(travel),
        slip_max=float(np.max(travel)) if travel else float("nan"),
        slip_net_mean=_mean([s["net"] for s in slips]),
        clearance_min=float(np.min(clear)) if clear else float("nan"),
        clearance_mean=_mean(clear),
        touchdown_delay=_mean(d["touchdown"]),
        liftoff_delay=_mean(d["liftoff"]),
        dragged_swings=d["dragged_swings"],
        duty_commanded=float(np.sum(w[stance]) / np.sum(w)),
        duty_measured=float(np.sum(w[loaded]) / np.sum(w)),
        slips=travel,
        contact_travel_mean=_mean([g["travel"] for g in geometric]) if track is not None else float("nan"),
        rolling_mean=_mean([r["travel"] for r in rolled]) if track is not None else float("nan"),
    )


def gait_metrics(record: Record, foot_radius: float = FOOT_RADIUS, threshold: float = LOAD_THRESHOLD,
                 settle: float = 2.0, t_end: Optional[float] = None,
                 clearance_window: tuple[float, float] = (0.25, 0.75), weight: float = DEFAULT_WEIGHT) -> dict:
    """Per-leg gait figures of a record over ``settle ≤ t ≤ t_end``, and their means.

    Returns ``{"legs": {leg: LegGait.as_dict()}, "loaded_stance_share", "slip_mean_m",
    "slip_max_m", "clearance_min_m", "touchdown_delay_s", "liftoff_delay_s",
    "duty_commanded", "duty_measured", "dragged_swings", "swing_loaded_share"}`` (means over the legs,
    min/max where named so), and the quasi-static support of :mod:`cosim.analysis.support` for a robot of
    ``weight`` (N): ``static_loaded_share`` (and per leg), ``support_margin_min_m``, ``support_margin_mean_m``.
    """
    t = record.time
    sel = t >= min(settle, t[-1] * 0.5)
    if t_end is not None:
        sel &= t <= t_end
    legs, contacts = {}, {}
    for leg in LEGS:
        contacts[leg] = contact_point(record, leg, foot_radius)
        g = leg_gait(t[sel], record[f"{leg}.stance"][sel], record[f"{leg}.footForce"][sel],
                     contacts[leg][sel], leg, threshold, clearance_window,
                     track=material_track(record, leg, foot_radius)[sel])
        legs[leg] = g
    vals = list(legs.values())
    support = _static_support(record, contacts, sel, weight, threshold)
    for leg, share in zip(LEGS, support.pop("per_leg")):
        legs[leg].static_loaded_share = share

    def finite(attr):
        return [getattr(g, attr) for g in vals if not math.isnan(getattr(g, attr))]

    def mean(attr):
        v = finite(attr)
        return float(np.mean(v)) if v else float("nan")

    def extreme(attr, f):  # NaN when no leg has the figure (a run shorter than a stride)
        v = finite(attr)
        return float(f(v)) if v else float("nan")

    return {
        "legs": {k: v.as_dict() for k, v in legs.items()},
        "loaded_stance_share": mean("loaded_stance_share"),
        "swing_loaded_share": mean("swing_loaded_share"),
        "slip_mean_m": mean("slip_mean"),
        "slip_max_m": extreme("slip_max", max),
        "slip_net_mean_m": mean("slip_net_mean"),
        "contact_travel_mean_m": mean("contact_travel_mean"),
        "rolling_mean_m": mean("rolling_mean"),
        "clearance_min_m": extreme("clearance_min", min),
        "clearance_mean_m": mean("clearance_mean"),
        "touchdown_delay_s": mean("touchdown_delay"),
        "liftoff_delay_s": mean("liftoff_delay"),
        "duty_commanded": mean("duty_commanded"),
        "duty_measured": mean("duty_measured"),
        "dragged_swings": int(sum(g.dragged_swings for g in vals)),
        **support,
    }


def _static_support(record: Record, contacts: dict[str, np.ndarray], sel: np.ndarray, weight: float,
                    threshold: float) -> dict:
    """The quasi-static support (:mod:`cosim.analysis.support`) over the samples ``sel``: per leg (LEGS
    order) and over all the legs' commanded stance time, the share with a static load above
    ``threshold``; the support margin's minimum and time-weighted mean (m)."""
    ts = record.time[sel]
    stance = np.column_stack([record[f"{leg}.stance"][sel] > 0.5 for leg in LEGS])
    feet = np.stack([contacts[leg][sel, :2] for leg in LEGS], axis=1)
    cog = np.column_stack([record["cog.x"][sel], record["cog.y"][sel]])
    loaded = static_loads(stance, feet, cog, weight) > threshold
    w = sample_weights(ts)
    stance_time = w @ stance
    margins = support_margins(stance, feet, cog)
    ok = np.isfinite(margins)
    return {
        "per_leg": [loaded_share(ts, stance[:, i], loaded[:, i]) for i in range(len(LEGS))],
        "static_loaded_share": float((w @ (stance & loaded)).sum() / stance_time.sum())
        if stance_time.sum() > 0 else math.nan,
        "support_margin_min_m": float(np.min(margins[ok])) if ok.any() else math.nan,
        "support_margin_mean_m": float(np.sum(margins[ok] * w[ok]) / np.sum(w[ok])) if ok.any() else math.nan,
    }


# --------------------------------------------------------------------------- whole walk
def cog_setback(t: np.ndarray, x: np.ndarray, t0: float = -math.inf, t1: float = math.inf) -> float:
    """m, the largest distance the COG's x falls below its running maximum within [t0, t1]
    (the running maximum starts at t0). 0 for a walk that never moves back."""
    t = np.asarray(t)
    sel = (t >= t0) & (t <= t1)
    xs = np.asarray(x, dtype=float)[sel]
    if xs.size == 0:
        return float("nan")
    return float(np.max(np.maximum.accumulate(xs) - xs))
