"""The crouched walk's trunk excursion the planner predicts (issue 20, item 2): a linear model of each
:class:`~cosim.analysis.excursion.Excursion` component in the crouch's depth and sweep, fitted to the excursions a
traversal study measured in the hole, plus a quantile of the fit's residuals, so that the prediction at quantile q
bounds that share of the cases it was fitted to (q = 1: every one). ``studies/fit_excursion.py`` fits it; the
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

__all__ = ["FEATURES", "QUANTILES", "ComponentFit", "ExcursionModel", "DEFAULT_TABLE", "default_model"]

#: the model's inputs: m the hips stand lower than in the initial posture, rad the crouched hip amplitude
FEATURES = ("crouch_depth_m", "crouch_amplitude_rad")
#: the residuals' quantiles a table keeps: the bounds a prediction may be asked for
QUANTILES = (0.5, 0.75, 0.9, 0.95, 1.0)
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
    """Predicted excursion by crouch depth and sweep; features outside the fitted ``ranges`` are clamped to them
    (the model is not extrapolated)."""

    components: dict  #: Excursion field name → ComponentFit
    ranges: dict  #: feature → (low, high) of the fit's cases
    source: dict  #: the study it was fitted to (folder, seed, cases, commit)

    def predict(self, crouch_depth: float, crouch_amplitude: float, quantile: float = 0.9) -> Excursion:
        """The excursion that the share ``quantile`` (one of :data:`QUANTILES`) of the fit's cases stayed within,
        component by component."""
        if quantile not in QUANTILES:
            raise ValueError(f"quantile = {quantile!r}: one of {', '.join(map(str, QUANTILES))}")
        x = [min(max(v, self.ranges[f][0]), self.ranges[f][1])
             for f, v in zip(FEATURES, (crouch_depth, crouch_amplitude))]
        return Excursion(**{name: fit.predict(x, quantile) for name, fit in self.components.items()})

    @classmethod
    def fit(cls, features: np.ndarray, excursions: Sequence[Excursion], source: dict) -> "ExcursionModel":
        """Least squares of each component on ``features`` (n × len(FEATURES)), with its residuals' quantiles."""
        features = np.asarray(features, dtype=float)
        if features.ndim != 2 or features.shape[1] != len(FEATURES) or len(features) != len(excursions):
            raise ValueError(f"features must be n x {len(FEATURES)} for n excursions")
        if len(features) <= len(FEATURES) + 1:
            raise ValueError(f"{len(features)} cases are too few to fit {len(FEATURES) + 1} coefficients")
        a = np.column_stack([np.ones(len(features)), features])
        components = {}
        for f in fields(Excursion):
            y = np.array([getattr(e, f.name) for e in excursions])
            coef, *_ = np.linalg.lstsq(a, y, rcond=None)
            residuals = y - a @ coef
            components[f.name] = ComponentFit(tuple(float(c) for c in coef),
                                              tuple(float(np.quantile(residuals, q)) for q in QUANTILES))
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
        names = {f.name for f in fields(Excursion)}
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


def default_model() -> Optional[ExcursionModel]:
    """The shipped table's model; None when the package has none yet."""
    return ExcursionModel.load(DEFAULT_TABLE) if DEFAULT_TABLE.is_file() else None
