"""PNG figures of co-simulation records (matplotlib, no display needed)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..coupling.records import LOAD_THRESHOLD, Record  # noqa: E402
from ..fmi.contract import JOINTS, LEGS, joint_var, leg_var  # noqa: E402
from .gait import intervals, sample_weights  # noqa: E402
from .side_support import sides_loaded  # noqa: E402

#: the legs whose hip commands the paper's Fig. 4 shows
FIG4_LEGS = ("LF", "RH")


def _save(fig, path: Path, title: Optional[str] = None) -> Path:
    """Titles, lays out, writes and closes ``fig``."""
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_walk(
    record: Record, path: Path | str, expected_speed: Optional[float] = None, title: str = "closed-loop walk"
) -> Path:
    """COG, attitude, joint tracking and foot forces of a run, in one PNG."""
    t = record.time
    fig, ax = plt.subplots(4, 1, figsize=(9, 11), sharex=True)
    ax[0].plot(t, record["cog.x"], label="COG x")
    if expected_speed is not None:
        ax[0].plot(
            t,
            record["cog.x"][0] + expected_speed * (t - t[0]),
            "--",
            label=f"2·L·sin(A)/T_stance = {expected_speed:.3f} m/s",
        )
    ax[0].set_ylabel("forward position (m)")
    ax[0].legend(loc="upper left")
    ax[1].plot(t, record["cog.y"], label="COG y (lateral)")
    ax[1].plot(t, record["cog.z"], label="COG z (height)")
    ax[1].set_ylabel("m")
    ax[1].legend(loc="best")
    ax[2].plot(t, record["pitch"], label="pitch (nose up +)")
    ax[2].plot(t, record["roll"], label="roll")
    ax[2].plot(t, record["yaw"], label="yaw")
    ax[2].set_ylabel("rad")
    ax[2].legend(loc="best")
    leg = LEGS[0]
    for joint in JOINTS:
        name = f"{leg}.{joint}"
        (line,) = ax[3].plot(t, record[joint_var(leg, joint, "commandIn")], "-", label=f"{name} command")
        ax[3].plot(t, record[joint_var(leg, joint, "angle")], ":", color=line.get_color(), label=f"{name} angle")
    ax[3].set_ylabel("rad")
    ax[3].set_xlabel("time (s)")
    ax[3].legend(loc="best", ncol=2)
    fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_foot_forces(record: Record, path: Path | str, window: tuple[float, float] | None = None) -> Path:
    """Ground normal force per foot, and the CPG's stance signal."""
    t = record.time
    sel = np.ones_like(t, dtype=bool) if window is None else (t >= window[0]) & (t <= window[1])
    fig, ax = plt.subplots(len(LEGS), 1, figsize=(9, 7), sharex=True)
    for i, leg in enumerate(LEGS):
        ax[i].plot(t[sel], record[leg_var(leg, "footForce")][sel], label=f"{leg} foot force (N)")
        ax2 = ax[i].twinx()
        ax2.fill_between(t[sel], 0, record[leg_var(leg, "stance")][sel], alpha=0.15, color="gray", step="mid")
        ax2.set_yticks([])
        ax[i].legend(loc="upper right")
    ax[-1].set_xlabel("time (s)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_cog_study(records: dict, out_dir: Path | str) -> list[Path]:
    """Fig. 4 (hip commands of FIG4_LEGS, basic vs complete, and the pitch) and
    Fig. 5 (COG forward position and height against the preset reference)."""
    out = Path(out_dir)
    paths = []
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for name, style in (("basic", "-"), ("complete", "-")):
        if name not in records:
            continue
        rec, _ = records[name]
        mark = "" if name == "basic" else "'"
        for a, leg in zip(ax, FIG4_LEGS):
            a.plot(rec.time, rec[joint_var(leg, "hip", "commandIn")], style, label=f"{leg}H{mark} ({name})", alpha=0.85)
        ax[2].plot(rec.time, rec["pitch"], style, label=f"pitch ({name})")
    for a, label in zip(ax, [f"{leg} hip command (rad)" for leg in FIG4_LEGS] + ["body pitch (rad)"]):
        a.set_ylabel(label)
        a.legend(loc="best", fontsize=8)
    ax[-1].set_xlabel("time (s)")
    paths.append(
        _save(
            fig,
            out / "fig4_hip_signals.png",
            "Fig. 4: hip control signals without and with bias compensation + amplitude adjustment",
        )
    )

    fig, ax = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    first = True
    for name, (rec, m) in records.items():
        if first:
            ax[0].plot(rec.time, m["_x_ref"], "k--", label="reference")
            ax[1].plot(rec.time, m["_z_ref"], "k--", label="reference")
            first = False
        ax[0].plot(rec.time, rec["cog.x"], label=name)
        ax[1].plot(rec.time, rec["cog.z"], label=name)
    ax[0].set_ylabel("COG forward x (m)")
    ax[1].set_ylabel("COG height z (m)")
    ax[1].set_xlabel("time (s)")
    for a in ax:
        a.legend(loc="best", fontsize=8)
    paths.append(_save(fig, out / "fig5_cog.png", "Fig. 5: COG trajectories of the control structures"))
    return paths


def plot_traversal(record: Record, out_dir: Path | str, plan, wall, robot) -> list[Path]:
    """Fig. 8 (hip and knee commands), Fig. 9 (COG in the lateral and side planes)
    and the trunk's clearance to the hole."""
    out = Path(out_dir)
    half_width, top = robot.trunk_width / 2, robot.trunk_height / 2
    t = record.time
    paths = []
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for leg in LEGS:
        ax[0].plot(t, record[joint_var(leg, "hip", "commandIn")], label=leg)
        ax[1].plot(t, record[joint_var(leg, "knee", "commandIn")], label=leg)
    for p in plan.phases:
        for a in ax:
            a.axvline(p.predicted_time, color="0.8", lw=0.8)
    ax[0].set_ylabel("hip command (rad)")
    ax[1].set_ylabel("knee command (rad)")
    ax[1].set_xlabel("time (s)")
    ax[0].legend(ncol=4, fontsize=8)
    paths.append(
        _save(fig, out / "fig8_joint_signals.png", "Fig. 8: output signals of the hip (top) and knee (bottom) joints")
    )

    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    ax[0].plot(record["cog.x"], record["cog.y"])
    ax[0].axvspan(wall.x_face, wall.x_back, color="0.85")
    ax[0].axhline(wall.hole_y[0] + half_width, color="r", lw=0.6, ls=":")
    ax[0].axhline(wall.hole_y[1] - half_width, color="r", lw=0.6, ls=":", label="lateral limit of the trunk centre")
    ax[0].set_ylabel("COG lateral y (m)")
    ax[0].legend(fontsize=8)
    ax[1].plot(record["cog.x"], record["cog.z"], label="COG height")
    ax[1].plot(record["trunk.x"], record["trunk.z"] + top, label="trunk top at its centre")
    ax[1].axvspan(wall.x_face, wall.x_back, color="0.85", label="wall")
    ax[1].axhline(wall.hole_height, color="r", lw=0.8, label="hole top")
    ax[1].set_ylabel("height (m)")
    ax[1].set_xlabel("forward position x (m)")
    ax[1].legend(fontsize=8)
    paths.append(_save(fig, out / "fig9_cog.png", "Fig. 9: COG trajectory"))

    if "clearance.top" in record:
        fig, ax = plt.subplots(figsize=(9, 3.5))
        for side in ("top", "left", "right"):
            c = record[f"clearance.{side}"]
            ax.plot(t, np.where(np.isfinite(c), c, np.nan), label=side)
        ax.axhline(0.0, color="r", lw=0.8)
        ax.set_ylabel("trunk clearance to the hole (m)")
        ax.set_xlabel("time (s)")
        ax.legend()
        paths.append(_save(fig, out / "clearance.png"))
    return paths


def plot_footfall(record: Record, path: Path | str, t_range: Optional[tuple[float, float]] = None,
                  threshold: float = LOAD_THRESHOLD, title: str = "") -> Path:
    """Footfall (gait) diagram: per leg, a bar of the commanded stance (CPG z > 0) and
    beneath it a bar of the measured contact (normal force > threshold), over time.
    Writes a PNG and returns its path."""
    t = record.time
    sel = np.ones_like(t, dtype=bool)
    if t_range is not None:
        sel = (t >= t_range[0]) & (t <= t_range[1])
        if not sel.any():
            # A run that stopped (a fall) before the window: its whole record.
            sel = np.ones_like(t, dtype=bool)
    ts = t[sel]
    w = sample_weights(ts)
    fig, ax = plt.subplots(figsize=(10, 3.2))
    yticks, ylabels = [], []
    for i, leg in enumerate(LEGS):
        y0 = (len(LEGS) - 1 - i) * 3.0
        for j, (mask, color, label) in enumerate((
                (record[f"{leg}.stance"][sel] > 0.5, "#9ecae1", "commanded stance"),
                (record[f"{leg}.footForce"][sel] > threshold, "#08306b", f"contact (> {threshold:g} N)"))):
            bars = [(ts[a], ts[b - 1] + w[b - 1] - ts[a]) for a, b in intervals(mask)]
            yy = y0 + 1.0 - j * 1.0
            ax.broken_barh(bars, (yy, 0.85), facecolors=color, label=label if i == 0 else None)
        yticks += [y0 + 1.4, y0 + 0.4]
        ylabels += [f"{leg} cmd", f"{leg} contact"]
    ax.set_yticks(yticks)
    ax.set_yticklabels(ylabels)
    ax.set_xlabel("time (s)")
    ax.set_xlim(ts[0], ts[-1] + w[-1])
    ax.legend(loc="upper right", fontsize=8, ncol=2, bbox_to_anchor=(1.0, 1.18))
    ax.set_title(title or "footfall diagram: commanded stance vs measured contact", loc="left", fontsize=10)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    return _save(fig, out)


def plot_side_support(record: Record, path: Path | str, t_range: tuple[float, float], title: str = "") -> Path:
    """A gait on lateral pairs (the pace): the roll over time above bars of which side's feet carry load
    (cosim.analysis.side_support). Writes a PNG and returns its path."""
    t = record.time
    sel = (t >= t_range[0]) & (t <= t_range[1])
    if not sel.any():
        sel = np.ones_like(t, dtype=bool)
    ts = t[sel]
    w = sample_weights(ts)
    left, right = (m[sel] for m in sides_loaded(record))
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(10, 4.2), sharex=True, gridspec_kw={"height_ratios": [2.2, 1]})
    ax.plot(ts, record["roll"][sel], color="#08306b", lw=1.2)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_ylabel("roll (rad), + right side down")
    bands = (("left feet alone", left & ~right, "#6baed6"), ("right feet alone", right & ~left, "#fd8d3c"),
             ("both sides", left & right, "#31a354"), ("no foot", ~left & ~right, "0.85"))
    for i, (label, mask, color) in enumerate(bands):
        bars = [(ts[a], ts[b - 1] + w[b - 1] - ts[a]) for a, b in intervals(mask)]
        bx.broken_barh(bars, (len(bands) - 1 - i, 0.85), facecolors=color)
    bx.set_yticks([len(bands) - 1 - i + 0.42 for i in range(len(bands))])
    bx.set_yticklabels([b[0] for b in bands], fontsize=8)
    bx.set_xlabel("time (s)")
    bx.set_xlim(ts[0], ts[-1] + w[-1])
    ax.set_title(title or f"roll and the loaded side (> {LOAD_THRESHOLD:g} N)", loc="left", fontsize=10)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    return _save(fig, out)


def plot_lags(record: Record, path: Path | str, changes: list[tuple[float, str]],
              targets: list[tuple[float, float, tuple[float, ...]]]) -> Path:
    """Each leg's lag behind LF at its commanded touch-downs (cosim.analysis.phase_lags) over time, the
    gaits' lags as lines over their stages (start s, end s, lags), the changes as vertical lines.
    Writes a PNG and returns its path."""
    from .phase_lags import touchdown_lags

    touchdowns = touchdown_lags(record)
    colors = ("#08306b", "#e6550d", "#31a354", "#756bb1")
    fig, ax = plt.subplots(figsize=(10, 3.6))
    for i, leg in enumerate(LEGS):
        pts = [(d.time_s, d.lag) for d in touchdowns if d.leg == i]
        if pts:
            ax.plot(*zip(*pts), "o", ms=3, color=colors[i % len(colors)], label=leg)
        for start, end, lags in targets:
            ax.hlines(lags[i], start, end, colors=colors[i % len(colors)], lw=0.8, alpha=0.5)
    for t, label in changes:
        ax.axvline(t, color="0.4", lw=0.8, ls="--")
        ax.text(t, 1.02, label, fontsize=8, ha="left", va="bottom")
    ax.set_ylim(-0.05, 1.0)
    ax.set_ylabel("lag behind LF (share of the period)")
    ax.set_xlabel("time (s)")
    ax.legend(loc="upper center", fontsize=8, ncol=4, bbox_to_anchor=(0.5, -0.16))
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    return _save(fig, out)
