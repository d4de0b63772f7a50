"""A study's figures (PNG, matplotlib without a display).

- :func:`success_map`: the cases over two chosen factors; each point (or grid
  cell holding several cases) coloured by its share of successes, refused
  geometries as grey squares, cases that gave no answer (error, timeout, dead
  worker) as black crosses; ``k/n`` written where several cases share a point.
- :func:`clearance_margins`: the trunk's smallest clearance to the hole's top,
  left and right side of every simulated traversal against one factor.
- :func:`predicted_clearance`: the clearances the plans predicted against those measured.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Optional, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .case import UNFINISHED_STATUSES, ResultRow  # noqa: E402


def _axis(rows: Sequence[ResultRow], name: Optional[str]):
    """Positions of the rows on one axis, its tick labels (categorical) or None, and the axis label."""
    if name is None:
        return [float(i) for i in range(len(rows))], None, "case"
    values = [r.inputs.get(name) for r in rows]
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values if v is not None):
        return [float(v) if v is not None else float("nan") for v in values], None, name
    levels = sorted({str(v) for v in values})
    return [float(levels.index(str(v))) for v in values], levels, name


def success_map(rows: Sequence[ResultRow], x: Optional[str], y: Optional[str], path: Path | str,
                title: str = "") -> Path:
    path = Path(path)
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    if rows:
        xs, xticks, xlabel = _axis(rows, x)
        ys, yticks, ylabel = _axis(rows, y) if y else ([0.0] * len(rows), None, "")
        groups: dict[tuple, list[ResultRow]] = defaultdict(list)
        for r, a, b in zip(rows, xs, ys):
            groups[(a, b)].append(r)
        cmap = plt.get_cmap("RdYlGn")
        shown = set()
        for (a, b), rs in groups.items():
            simulated = [r for r in rs if r.status in ("success", "failure")]
            refused = [r for r in rs if r.status == "refused"]
            if simulated:
                k = sum(r.success for r in simulated)
                share = k / len(simulated)
                lab = "simulated (colour: share of successes)" if "sim" not in shown else None
                shown.add("sim")
                ax.scatter([a], [b], s=140, c=[cmap(share)], edgecolors="k", linewidths=0.6, label=lab, zorder=3)
                if len(rs) > 1:
                    ax.annotate(f"{k}/{len(simulated)}", (a, b), textcoords="offset points", xytext=(0, 9),
                                ha="center", fontsize=7)
            elif refused:
                lab = "refused by the planner" if "ref" not in shown else None
                shown.add("ref")
                ax.scatter([a], [b], s=110, marker="s", c="0.6", edgecolors="k", linewidths=0.6, label=lab,
                           zorder=2)
            if any(r.status in UNFINISHED_STATUSES for r in rs):
                lab = "error / timeout / worker died" if "err" not in shown else None
                shown.add("err")
                ax.scatter([a], [b], s=60, marker="x", c="k", label=lab, zorder=4)
        if xticks:
            ax.set_xticks(range(len(xticks)), xticks)
        if yticks:
            ax.set_yticks(range(len(yticks)), yticks)
        elif not y:
            ax.set_yticks([])
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, 1))
        fig.colorbar(sm, ax=ax, label="share of successes")
        ax.legend(loc="best", fontsize=8)
        ax.margins(0.12)
    ax.set_title(title or "success map", fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _scatter_by_success(ax, points: Sequence[tuple[float, float, bool]], size: float) -> None:
    """(x, y, success) points, successes green and the others red, each labelled once."""
    for want, colour, label in ((True, "tab:green", "success"), (False, "tab:red", "not a success")):
        sel = [(x, y) for x, y, ok in points if ok == want]
        if sel:
            ax.scatter(*zip(*sel), c=colour, s=size, label=label)


def clearance_margins(rows: Sequence[ResultRow], x: Optional[str], path: Path | str, title: str = "") -> Optional[Path]:
    """None when no row has a clearance (walks only)."""
    rows = [r for r in rows if r.min_top_clearance_m is not None or r.min_left_clearance_m is not None]
    if not rows:
        return None
    path = Path(path)
    xs, xticks, xlabel = _axis(rows, x)
    fig, axes = plt.subplots(1, 3, figsize=(12, 4), sharey=True)
    for ax, side in zip(axes, ("top", "left", "right")):
        _scatter_by_success(ax, [(a, getattr(r, f"min_{side}_clearance_m") * 1e3, r.success) for a, r in zip(xs, rows)
                                 if getattr(r, f"min_{side}_clearance_m") is not None], size=25)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_title(f"smallest {side} clearance")
        ax.set_xlabel(xlabel)
        if xticks:
            ax.set_xticks(range(len(xticks)), xticks)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("mm (< 0: the trunk in the wall)")
    axes[0].legend(fontsize=8)
    fig.suptitle(title or "clearance margins of the traversals", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def predicted_clearance(rows: Sequence[ResultRow], path: Path | str, title: str = "") -> Optional[Path]:
    """The clearance each traversal's plan predicted against the one measured, at the lintel and at the nearer
    side (issue 20); None when no row has both. A point below the diagonal: the trunk came closer than predicted."""
    pairs = {
        "top": [(r.predicted_top_clearance_m, r.min_top_clearance_m, r.success) for r in rows
                if r.predicted_top_clearance_m is not None and r.min_top_clearance_m is not None],
        "side": [(r.predicted_side_clearance_m, min(r.min_left_clearance_m, r.min_right_clearance_m), r.success)
                 for r in rows if r.predicted_side_clearance_m is not None
                 and r.min_left_clearance_m is not None and r.min_right_clearance_m is not None],
    }
    if not any(pairs.values()):
        return None
    path = Path(path)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
    for ax, (name, pts) in zip(axes, pairs.items()):
        _scatter_by_success(ax, [(p * 1e3, m * 1e3, ok) for p, m, ok in pts], size=22)
        if pts:
            values = [v * 1e3 for p, m, _ in pts for v in (p, m)]
            lo, hi = min(values + [0.0]), max(values)
            ax.plot([lo, hi], [lo, hi], "k--", lw=0.8, label="measured = predicted")
            below = sum(m < p for p, m, _ in pts)
            ax.set_title(f"{'lintel' if name == 'top' else 'nearer side'}: {below}/{len(pts)} closer than predicted",
                         fontsize=10)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("predicted clearance, mm (the plan's excursion model)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("measured smallest clearance, mm")
    axes[0].legend(fontsize=8)
    fig.suptitle(title or "predicted against measured clearance", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
