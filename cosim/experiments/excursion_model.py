"""The crouched walk's trunk excursion the planner predicts (issue 20, item 2): a linear model of each
:class:`~cosim.analysis.excursion.Excursion` component, and of the clearance the trunk loses at the lintel and at
the nearer side, in the crouch's depth and step, fitted to what a traversal study measured in the hole, plus a
quantile of the fit's residuals, so that the prediction at quantile q bounds that share of the cases it was fitted
to (q = 1: every one). A feature whose coefficient the fit cannot tell from zero (|t| < 2) is left out of that
component, so that the planner does not choose by noise. ``studies/fit_excursion.py`` fits it; the
planner loads the table this package ships (:data:`DEFAULT_TABLE`), and another draw of the envelope checks it
(docs/traversal.md)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ..analysis.excursion import Excursion

__all__ = ["FEATURES", "QUANTILES", "LOSSES", "ComponentFit", "ExcursionModel", "DEFAULT_TABLE", "default_model"]

#: the model's inputs: m the hips stand lower than in the initial posture, and the crouched step, m, L·sin(A) of
#: the crouched leg L and hip amplitude A (eq. 8 keeps it the standing one; a narrowed sweep shortens it). The step,
#: not the amplitude: the study's wider crouched sweeps were its faster walks, and the speed is what matters
FEATURES = ("crouch_depth_m", "crouch_step_m")
#: the residuals' quantiles a table keeps: the bounds a prediction may be asked for
QUANTILES = (0.5, 0.75, 0.9, 0.95, 1.0)
#: m, the clearance lost against the planned pose: at the lintel (planned top clearance less the least measured)
#: and at the nearer side (the centred trunk's side margin less the least measured); what the plan's clearances
#: are predicted from (the excursions' bound, Excursion.top_rise and side_intrusion, is 15-20 % above them)
LOSSES = ("top_loss_m", "side_loss_m")
#: |t| below which a feature's coefficient is taken for zero
T_MIN = 2.0
#: the shipped table
DEFAULT_TABLE = Path(__file__).with_name("crouched_excursion.json")


@dataclass(frozen=True)
class ComponentFit:
    """One component: intercept and one coefficient per feature, and the residuals' quantiles (one per
    :data:`QUANTILES`, in their order)."""

    coefficients: tuple[float, ...]
    residual_quantiles: tuple[float, ...]

    def predict(self, features: Sequence[float], quantile: float) -> float:
        """The fit at ``features`` plus the residuals' ``quantile`` (one of :data:`QUANTILES`), at least 0."""
        value = self.coefficients[0] + sum(c * f for c, f in zip(self.coefficients[1:], features))
        return max(0.0, value + self.residual_quantiles[QUANTILES.index(quantile)])


@dataclass(frozen=True)
class ExcursionModel:
    """Predicted excursion by crouch depth and step; features outside the fitted ``ranges`` are clamped to them
    (the model is not extrapolated)."""

    components: dict  #: Excursion field name or one of LOSSES → ComponentFit
    ranges: dict  #: feature → (low, high) of the fit's cases
    source: dict  #: the study it was fitted to (folder, seed, cases, commit)

    def predict(self, crouch_depth: float, crouch_step: float, quantile: float = 0.9) -> Excursion:
        """The excursion that the share ``quantile`` (one of :data:`QUANTILES`) of the fit's cases stayed within,
        component by component."""
        x = self._features(crouch_depth, crouch_step, quantile)
        return Excursion(**{f.name: self.components[f.name].predict(x, quantile) for f in fields(Excursion)})

    def predict_losses(self, crouch_depth: float, crouch_step: float,
                       quantile: float = 0.9) -> tuple[float, float]:
        """m, the clearance lost at the lintel and at the nearer side (:data:`LOSSES`), as :meth:`predict`."""
        x = self._features(crouch_depth, crouch_step, quantile)
        top, side = (self.components[name].predict(x, quantile) for name in LOSSES)
        return top, side

    def _features(self, crouch_depth: float, crouch_step: float, quantile: float) -> list[float]:
        if quantile not in QUANTILES:
            raise ValueError(f"quantile = {quantile!r}: one of {', '.join(map(str, QUANTILES))}")
        return [min(max(v, self.ranges[f][0]), self.ranges[f][1])
                for f, v in zip(FEATURES, (crouch_depth, crouch_step))]

    @classmethod
    def fit(cls, features: np.ndarray, excursions: Sequence[Excursion], losses: np.ndarray,
            source: dict) -> "ExcursionModel":
        """Least squares of each component on ``features`` (n × len(FEATURES)), the features it cannot tell from
        zero left out, with its residuals' quantiles; ``losses``: n × len(LOSSES), m."""
        features = np.asarray(features, dtype=float)
        losses = np.asarray(losses, dtype=float)
        n = len(features)
        if features.ndim != 2 or features.shape[1] != len(FEATURES) or n != len(excursions) or losses.shape != (
                n, len(LOSSES)):
            raise ValueError(f"features must be n x {len(FEATURES)} and losses n x {len(LOSSES)} for n excursions")
        if n <= len(FEATURES) + 1:
            raise ValueError(f"{n} cases are too few to fit {len(FEATURES) + 1} coefficients")
        targets = {f.name: np.array([getattr(e, f.name) for e in excursions]) for f in fields(Excursion)}
        targets.update({name: losses[:, i] for i, name in enumerate(LOSSES)})
        components = {name: _fit_component(features, y) for name, y in targets.items()}
        ranges = {name: (float(features[:, i].min()), float(features[:, i].max())) for i, name in enumerate(FEATURES)}
        return cls(components, ranges, {**source, "cases": len(features)})

    def to_json(self) -> dict:
        return {
            "features": list(FEATURES),
            "quantiles": list(QUANTILES),
            "ranges": {k: list(v) for k, v in self.ranges.items()},
            "components": {k: {"coefficients": list(c.coefficients), "residual_quantiles": list(c.residual_quantiles)}
                           for k, c in self.components.items()},
            "source": self.source,
        }

    @classmethod
    def from_json(cls, d: dict) -> "ExcursionModel":
        if tuple(d.get("features", ())) != FEATURES:
            raise ValueError(f"an excursion table's features must be {list(FEATURES)}, not {d.get('features')}")
        if tuple(d.get("quantiles", ())) != QUANTILES:
            raise ValueError(f"an excursion table's quantiles must be {list(QUANTILES)}, not {d.get('quantiles')}")
        names = {f.name for f in fields(Excursion)} | set(LOSSES)
        if set(d["components"]) != names:
            raise ValueError(f"an excursion table needs the components {sorted(names)}")
        components = {k: ComponentFit(tuple(c["coefficients"]), tuple(c["residual_quantiles"]))
                      for k, c in d["components"].items()}
        for k, c in components.items():
            if (len(c.coefficients) != len(FEATURES) + 1 or len(c.residual_quantiles) != len(QUANTILES)
                    or not all(map(math.isfinite, c.coefficients + c.residual_quantiles))):
                raise ValueError(f"excursion table component {k}: {len(FEATURES) + 1} finite coefficients and "
                                 f"{len(QUANTILES)} finite residual quantiles needed")
        return cls(components, {k: tuple(v) for k, v in d["ranges"].items()}, dict(d.get("source", {})))

    @classmethod
    def load(cls, path: Path | str) -> "ExcursionModel":
        with open(path) as f:
            return cls.from_json(json.load(f))


def _fit_component(features: np.ndarray, y: np.ndarray) -> ComponentFit:
    """Least squares of ``y`` on ``features``, dropping the least significant feature while its |t| < T_MIN."""
    kept = list(range(features.shape[1]))
    while True:
        a = np.column_stack([np.ones(len(y)), features[:, kept]])
        coef, *_ = np.linalg.lstsq(a, y, rcond=None)
        residuals = y - a @ coef
        if not kept:
            break
        dof = max(1, len(y) - a.shape[1])
        covariance = np.linalg.pinv(a.T @ a) * float(residuals @ residuals) / dof
        t = np.abs(coef[1:]) / np.sqrt(np.maximum(np.diag(covariance)[1:], 1e-300))
        weakest = int(np.argmin(t))
        if t[weakest] >= T_MIN:
            break
        del kept[weakest]
    full = [float(coef[0])] + [0.0] * features.shape[1]
    for i, k in enumerate(kept):
        full[1 + k] = float(coef[1 + i])
    return ComponentFit(tuple(full), tuple(float(np.quantile(residuals, q)) for q in QUANTILES))


def default_model() -> Optional[ExcursionModel]:
    """The shipped table's model; None when the package has none yet."""
    return ExcursionModel.load(DEFAULT_TABLE) if DEFAULT_TABLE.is_file() else None
