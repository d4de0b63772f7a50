"""Non-sticky (tensile-free) foot contact: controller-side candidates that make the walk hold on it.

Plant: Hunt-Crossley (impactModel 1), e 0.5, contact_damping 0, min impact velocity 0.05 m/s,
friction_zone 1e-3 m/s, k 1e5 N/m ("NS"); sensitivity "NS3": e 0.3, k 3e5 N/m. Raw pitch
(pitchFilterTime 0) in every run. Usage (repo root):

    .venv/bin/python -m study.nonsticky --<variant> [--<variant> ...] [case ...]

Metrics JSON per run: study/results/ns_<variant>_<case>.json.
"""
import json
import sys
from dataclasses import replace

from cosim.model import RobotParams
from study.common import HEADER, gait_params, row, run_case
from study import nshooks as H
from study.hooks import compose, linear_stance

R0 = RobotParams()
NS = replace(R0, contact_damping=0.0, contact_impact_model=1, contact_restitution=0.5,
             contact_min_impact_velocity=0.05, friction_zone=1e-3)
NS3 = replace(NS, contact_restitution=0.3, contact_stiffness=3e5)

CASES = {
    "default": dict(p=gait_params("walk", 1.0, 0.75, 0.15)),
    "A010": dict(p=gait_params("walk", 1.0, 0.75, 0.10)),
    "A020": dict(p=gait_params("walk", 1.0, 0.75, 0.20)),
    "T08": dict(p=gait_params("walk", 0.8, 0.75, 0.15)),
    "T14": dict(p=gait_params("walk", 1.4, 0.75, 0.15)),
    "trot_T08": dict(p=gait_params("trot", 0.8, 0.5, 0.15)),
    "torque": dict(p=gait_params("walk", 1.0, 0.75, 0.15), mode="torque"),
    "duty08": dict(p=gait_params("walk", 1.0, 0.8, 0.15)),
}

# variant: (extra FMU parameters, robot, hook factory or None)
VARIANTS = {
    "base": ({}, NS, None),
    "base3": ({}, NS3, None),
    "ik": ({}, NS, H.legs(ik=True)),
    "ik3": ({}, NS3, H.legs(ik=True)),
    "ks05ik": ({"kneeSwing": 0.5}, NS, H.legs(ik=True)),
    "kse1ik": ({"kneeSwingExponent": 1.0}, NS, H.legs(ik=True)),
    "kse15ik": ({"kneeSwingExponent": 1.5}, NS, H.legs(ik=True)),
    "search": ({}, NS, H.legs(ik=False, search=True)),
    "iksearch": ({}, NS, H.legs(ik=True, search=True)),
    "level": ({}, NS, H.legs(ik=False, level=True)),
    "iklevel": ({}, NS, H.legs(ik=True, level=True)),
    "all": ({}, NS, H.legs(ik=True, search=True, level=True)),
    "levelp": ({}, NS, H.legs(ik=False, level=True, pitch_gain=1.0)),
    "c8": (H.centre(0.08), NS, None),
    # on top of L = levelling reflex with the bias compensation off
    "Lik": ({"biasCompensation": False}, NS, H.legs(ik=True, level=True)),
    "Lsearch": ({"biasCompensation": False}, NS, H.legs(ik=False, level=True, search=True)),
    "Liksearch": ({"biasCompensation": False}, NS, H.legs(ik=True, level=True, search=True)),
    "Lks05ik": ({"biasCompensation": False, "kneeSwing": 0.5}, NS, H.legs(ik=True, level=True)),
    "Lks05": ({"biasCompensation": False, "kneeSwing": 0.5}, NS, H.legs(ik=False, level=True)),
    "Lkse15": ({"biasCompensation": False, "kneeSwingExponent": 1.5}, NS, H.legs(ik=False, level=True)),
    "Lkse3": ({"biasCompensation": False, "kneeSwingExponent": 3.0}, NS, H.legs(ik=False, level=True)),
    "Lsearchlin": ({"biasCompensation": False}, NS, compose(linear_stance(), H.legs(ik=False, level=True, search=True))),
    "Lsearch3": ({"biasCompensation": False}, NS3, H.legs(ik=False, level=True, search=True)),
    "Lsearchbc": ({}, NS, H.legs(ik=False, level=True, search=True)),
    "Lsearch1lin": ({"biasCompensation": False}, NS, compose(linear_stance(), H.legs(ik=False, level=True, search=True, search_early_only=True))),
    "Lsearchlin3": ({"biasCompensation": False}, NS3, compose(linear_stance(), H.legs(ik=False, level=True, search=True))),
    "c4Lsearchlin": ({"biasCompensation": False, **H.centre(0.04)}, NS, compose(linear_stance(), H.legs(ik=False, level=True, search=True))),
    "Lsearchd1": ({"biasCompensation": False}, NS, H.legs(ik=False, level=True, search=True, d_max=0.01)),
    "searchonlynobc": ({"biasCompensation": False}, NS, H.legs(ik=False, search=True)),
    "Lsearchlin_m120": ({"biasCompensation": False}, replace(NS, trunk_mass=1.2 * 36.0), compose(linear_stance(), H.legs(ik=False, level=True, search=True))),
    "Lsearchlin_mu05": ({"biasCompensation": False}, replace(NS, friction=0.5), compose(linear_stance(), H.legs(ik=False, level=True, search=True))),
    "Lsearch1linbc": ({}, NS, compose(linear_stance(), H.legs(ik=False, level=True, search=True, search_early_only=True))),
    "Lsearch1lin_m120": ({"biasCompensation": False}, replace(NS, trunk_mass=1.2 * 36.0), compose(linear_stance(), H.legs(ik=False, level=True, search=True, search_early_only=True))),
    "Lsearch1lin_mu05": ({"biasCompensation": False}, replace(NS, friction=0.5), compose(linear_stance(), H.legs(ik=False, level=True, search=True, search_early_only=True))),
    "Lsearch1lin3": ({"biasCompensation": False}, NS3, compose(linear_stance(), H.legs(ik=False, level=True, search=True, search_early_only=True))),
    "L3": ({"biasCompensation": False}, NS3, H.legs(ik=False, level=True)),
    "Lk2": ({"biasCompensation": False}, NS, H.legs(ik=False, level=True, k_level=2.0)),
    "nobc": ({"biasCompensation": False}, NS, None),
    "bc05": ({}, NS, H.legs(ik=False, bias_gain=0.5)),
    "bc05level": ({}, NS, H.legs(ik=False, level=True, bias_gain=0.5)),
    "levelpnobc": ({"biasCompensation": False}, NS, H.legs(ik=False, level=True, pitch_gain=1.0)),
    "levelnobc": ({"biasCompensation": False}, NS, H.legs(ik=False, level=True)),
    "levelnoaa": ({"amplitudeAdjustment": False}, NS, H.legs(ik=False, level=True)),
    "levelpf05": ({"pitchFilterTime": 0.05}, NS, H.legs(ik=False, level=True)),
    "c8level": (H.centre(0.08), NS, H.legs(ik=False, level=True)),
    "c8levelp": (H.centre(0.08), NS, H.legs(ik=False, level=True, pitch_gain=1.0)),
    "c8iklevel": (H.centre(0.08), NS, H.legs(ik=True, level=True)),
}


def variant(name):
    if name in VARIANTS:
        return VARIANTS[name]
    raise KeyError(name)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    variants = [a[2:] for a in sys.argv[1:] if a.startswith("--")] or ["base"]
    print(HEADER)
    for v in variants:
        extra, robot, hook = variant(v)
        for c in (args or [k for k in CASES if k != "duty08"]):
            case = CASES[c]
            name = f"ns_{v}_{c}"
            try:
                o = run_case(name, {**case["p"], "pitchFilterTime": 0.0, **extra}, robot=robot, hook_factory=hook,
                             mode=case.get("mode", "position"))
            except Exception as e:  # a diverged run (joint angles out of the FMU's range) counts as a fall
                from study.common import _Capture
                tdiv = getattr(_Capture.model, "time", None)
                print(f"| {name} | diverged at t = {tdiv}: {str(e)[-120:]} |", flush=True)
                with open(f"study/results/{name}.json", "w") as f:
                    json.dump({"name": name, "completed": False, "diverged": str(e)}, f)
                continue
            print(row(o), flush=True)
