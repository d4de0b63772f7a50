"""The trunk's excursion in the hole (cosim.analysis.excursion) and the planner's model of it
(cosim.experiments.excursion_model): its geometry, its fit and its table's checks, on data whose answer is
known by construction."""

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from cosim.analysis.excursion import Excursion  # noqa: E402
from cosim.experiments.excursion_model import FEATURES, ExcursionModel  # noqa: E402
from cosim.plant.obstacle import Wall, trunk_clearance  # noqa: E402
from cosim.plant.robot import RobotParams, rot_zyx  # noqa: E402

ROBOT = RobotParams()


def test_the_excursions_bound_the_clearance_a_trunk_box_loses():
    """Every pose within the excursions loses no more clearance than top_rise and side_intrusion say."""
    e = Excursion(heave_m=0.01, pitch_rad=0.05, roll_rad=0.08, sway_m=0.03, yaw_rad=0.02)
    wall = Wall(x_face=0.0, thickness=2.0, hole_width=0.9, hole_height=0.45)
    hip = 0.3  # the planned crouch: the trunk's top at hip + H/2
    planned_top = wall.hole_height - (hip + ROBOT.trunk_height / 2)
    planned_side = (wall.hole_width - ROBOT.trunk_width) / 2
    rng = np.random.default_rng(1)
    worst_top, worst_side = math.inf, math.inf
    for signs in rng.uniform(-1.0, 1.0, size=(400, 5)):
        s = np.sign(signs)  # the corners of the excursion box, where the bound is met
        pos = [1.0, s[3] * e.sway_m, hip + max(0.0, s[0]) * e.heave_m]
        rot = rot_zyx(s[4] * e.yaw_rad, -s[1] * e.pitch_rad, s[2] * e.roll_rad)
        c = trunk_clearance(wall, pos, rot, ROBOT)
        worst_top, worst_side = min(worst_top, c.top), min(worst_side, c.side)
    assert worst_top >= planned_top - e.top_rise(ROBOT) - 1e-9
    assert worst_side >= planned_side - e.side_intrusion(ROBOT) - 1e-9
    # and the bound is not loose by more than the cosines it leaves out (W/2·(1 − cos roll) ≈ 1.2 mm here)
    assert worst_top < planned_top - e.top_rise(ROBOT) + 2e-3
    assert worst_side < planned_side - e.side_intrusion(ROBOT) + 2e-3


def _synthetic(n=30, seed=0):
    rng = np.random.default_rng(seed)
    features = np.column_stack([rng.uniform(0.05, 0.3, n), rng.uniform(0.1, 0.3, n)])
    noise = rng.uniform(0.0, 0.004, n)
    excursions = [Excursion(heave_m=0.002, pitch_rad=0.01 + 0.1 * d, roll_rad=0.02 + 0.2 * d + 0.1 * a + w,
                            sway_m=0.03 + w, yaw_rad=0.01 + 0.05 * a) for (d, a), w in zip(features, noise)]
    losses = np.column_stack([0.01 + 0.2 * features[:, 0] + noise, 0.04 - 0.1 * features[:, 1] + noise])
    return features, excursions, losses, noise


def test_the_model_recovers_a_linear_excursion_and_bounds_every_case_of_its_fit():
    features, excursions, losses, noise = _synthetic()
    model = ExcursionModel.fit(features, excursions, losses, {"study": "synthetic"})
    assert model.components["pitch_rad"].coefficients == pytest.approx((0.01, 0.1, 0.0), abs=1e-9)
    assert model.components["pitch_rad"].residual_quantiles == pytest.approx((0.0,) * 5, abs=1e-9)
    roll = model.components["roll_rad"]
    assert roll.coefficients[1:] == pytest.approx((0.2, 0.1), abs=0.02)
    # a feature the fit cannot tell from zero is left out: the sway's noise does not depend on the crouch
    assert model.components["sway_m"].coefficients[1:] == (0.0, 0.0)
    assert model.components["side_loss_m"].coefficients[1] == 0.0
    assert model.components["side_loss_m"].coefficients[2] == pytest.approx(-0.1, abs=0.02)
    top, side = model.predict_losses(0.1, 0.2, quantile=1.0)
    assert top >= 0.01 + 0.2 * 0.1 and side >= 0.04 - 0.1 * 0.2
    for (d, a), e in zip(features, excursions):
        p = model.predict(d, a, quantile=1.0)
        assert p.roll_rad >= e.roll_rad - 1e-12 and p.pitch_rad >= e.pitch_rad - 1e-12
    # no extrapolation: beyond the fitted depths the prediction is the edge's
    deepest = model.ranges["crouch_depth_m"][1]
    assert model.predict(deepest + 0.2, 0.2) == model.predict(deepest, 0.2)
    assert model.source == {"study": "synthetic", "cases": 30}
    # a lower quantile bounds that share of the cases
    for q in (0.5, 0.9):
        covered = np.mean([model.predict(d, a, q).roll_rad >= e.roll_rad - 1e-12
                           for (d, a), e in zip(features, excursions)])
        assert q - 0.05 <= covered <= q + 0.1
    with pytest.raises(ValueError, match="quantile = 0.8: one of 0.5, 0.75, 0.9, 0.95, 1.0"):
        model.predict(0.1, 0.2, 0.8)


def test_a_table_round_trips_and_a_bad_one_is_refused(tmp_path):
    features, excursions, losses, _ = _synthetic()
    model = ExcursionModel.fit(features, excursions, losses, {"study": "synthetic"})
    path = tmp_path / "table.json"
    path.write_text(json.dumps(model.to_json()))
    assert ExcursionModel.load(path) == model
    bad = model.to_json()
    bad["features"] = list(reversed(FEATURES))
    with pytest.raises(ValueError, match="features must be"):
        ExcursionModel.from_json(bad)
    bad = model.to_json()
    del bad["components"]["yaw_rad"]
    with pytest.raises(ValueError, match="needs the components"):
        ExcursionModel.from_json(bad)
    with pytest.raises(ValueError, match="too few"):
        ExcursionModel.fit(features[:3], excursions[:3], losses[:3], {})


def _table(tmp_path, name, **components):
    """A table whose components are constants (m, rad) unless given as (intercept, per m of depth, per rad)."""
    comps = {}
    for f in ("heave_m", "pitch_rad", "roll_rad", "sway_m", "yaw_rad", "top_loss_m", "side_loss_m"):
        c = components.get(f, 0.0)
        coefficients = list(c) if isinstance(c, tuple) else [c, 0.0, 0.0]
        comps[f] = {"coefficients": coefficients, "residual_quantiles": [0.0] * 5}
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps({"features": list(FEATURES), "quantiles": [0.5, 0.75, 0.9, 0.95, 1.0],
                                "components": comps, "source": {"study": name},
                                "ranges": {"crouch_depth_m": [0.0, 0.5], "crouch_step_m": [0.0, 0.2]}}))
    return str(path)


def test_the_plan_takes_the_crouch_and_step_that_leave_the_most_predicted_clearance(tmp_path):
    from cosim.experiments.planner import Obstacle, PlannerSettings, crouch_amplitude, leg_length, plan_traversal

    # the lintel's loss grows with the crouch's depth (2 cm + 0.2 m/m), the side's with the step (1 cm + 0.5 m/m)
    table = _table(tmp_path, "stepping", top_loss_m=(0.02, 0.2, 0.0), side_loss_m=(0.01, 0.0, 0.5))
    # searching depths too (3 cm about the fixed crouch; the default searches the sweep only), eq. (8)'s sweep
    settings = PlannerSettings(excursion_table=table, crouch_search=0.03, max_stance_rise=None)
    fixed = plan_traversal(Obstacle(hole_height=0.45, hole_width=0.8), mu=0.01,
                           settings=PlannerSettings(margins="fixed", excursion_table=table))
    plan = plan_traversal(Obstacle(hole_height=0.45, hole_width=0.8), mu=0.01, settings=settings)
    top_above = RobotParams().trunk_height / 2
    stand = leg_length(0.35, 0.38, RobotParams().knee0)  # the initial posture's hip height, 0.632 m
    depth, step = stand - plan.crouch_hip_height, plan.crouch_hip_height * math.sin(plan.crouch_amplitude)
    assert plan.predicted_top_clearance == pytest.approx(0.45 - plan.crouch_hip_height - top_above - 0.02 - 0.2 * depth)
    assert plan.predicted_side_clearance == pytest.approx(0.04 - 0.01 - 0.5 * step)
    assert abs(plan.crouch_hip_height - fixed.crouch_hip_height) <= settings.crouch_search + 1e-9

    def slack(leg, sweep):
        top = 0.45 - leg - top_above - 0.02 - 0.2 * (stand - leg)
        side = 0.04 - 0.01 - 0.5 * leg * math.sin(sweep)
        return min(top - settings.required_top_clearance, side - settings.required_side_clearance)

    best = slack(plan.crouch_hip_height, plan.crouch_amplitude)
    # no other crouch and sweep of the search leaves more (within its 2 mm ties)
    for leg in np.arange(fixed.crouch_hip_height - 0.03, fixed.crouch_hip_height + 0.03, 0.005):
        for sweep in np.arange(0.1, crouch_amplitude(0.632, leg, 0.01), 0.01):
            assert slack(leg, sweep) <= best + 2e-3
    # a step that costs side clearance is shortened below eq. (8)'s, which keeps the standing step
    assert plan.amplitude_limit is not None and plan.crouch_amplitude == pytest.approx(plan.amplitude_limit)
    assert plan.crouch_amplitude < crouch_amplitude(0.632, plan.crouch_hip_height, 0.01)
    # where a longer step keeps the trunk closer to the line, eq. (8)'s full sweep
    longer = plan_traversal(Obstacle(hole_height=0.45, hole_width=0.8), mu=0.01, settings=PlannerSettings(
        excursion_table=_table(tmp_path, "striding", side_loss_m=(0.03, 0.0, -0.5)), max_stance_rise=None))
    assert longer.amplitude_limit is None
    # by default at the fixed margins' crouch, within their stance-rise limit
    default = plan_traversal(Obstacle(hole_height=0.45, hole_width=0.8), mu=0.01, settings=PlannerSettings(
        excursion_table=_table(tmp_path, "flat", top_loss_m=0.01, side_loss_m=0.01)))
    assert default.crouch_hip_height == fixed.crouch_hip_height


def test_the_plan_refuses_a_hole_where_the_prediction_leaves_no_clearance(tmp_path):
    from cosim.experiments.planner import Obstacle, PlanError, PlannerSettings, plan_traversal

    settings = PlannerSettings(excursion_table=_table(tmp_path, "swaying", sway_m=0.05, side_loss_m=0.05))
    # 0.04 m of room each side against 0.05 m lost: refused, with the prediction
    with pytest.raises(PlanError, match=r"predicts no clearance in this hole: .* sway 50 mm, .* each side -10 mm"):
        plan_traversal(Obstacle(hole_width=0.8), mu=0.01, settings=settings)
    wide = plan_traversal(Obstacle(hole_width=1.0), mu=0.01, settings=settings)
    assert wide.predicted_side_clearance == pytest.approx(0.14 - 0.05)
    # the earlier planner's fixed margins do not refuse it, and still state the prediction
    fixed = plan_traversal(Obstacle(hole_width=0.8), mu=0.01,
                           settings=PlannerSettings(margins="fixed", excursion_table=settings.excursion_table))
    assert fixed.predicted_side_clearance == pytest.approx(-0.01)
    with pytest.raises(PlanError, match="excursion_table"):
        plan_traversal(settings=PlannerSettings(excursion_table=str(tmp_path / "missing.json")))
