"""Command line: ``python -m cosim <command> --help``.

Every command checks its arguments (and the FMU's parameters against the
model description's ranges) before any simulation starts; a bad value ends
with a message naming it and its valid range, and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Optional, Sequence

from .analysis.phase_lags import LAG_TOLERANCE
from .coupling.controllers import CONTROLLERS, DEFAULT_CONTROLLER, DESCRIPTIONS, GAIT_ADDITIONS
from .experiments.gait_stages import DEFAULT_STAGES, DEFAULT_STAGES_TEXT, parse_stages
from .experiments.presets import CONTACTS, DEFAULT_CONTACT
from .fmi.contract import GAIT_CAVEATS, GAITS
from .fmi.description import DEFAULT_FMU, FmuError
from .plant.foot_contact import FOOT_CONTACT_SOLVERS
from .plant.robot import RobotParams


def _parse_param(text: str) -> tuple[str, object]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"--param wants NAME=VALUE, got {text!r}")
    name, value = text.split("=", 1)
    v = value.strip().lower()
    if v in ("true", "false"):
        return name.strip(), v == "true"
    try:
        return name.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--param {name}: {value!r} is not a number or true/false") from None


#: the planner settings that take a word (the others take a number, true/false or none)
_WORD_SETTINGS = ("margins", "excursion_table")


def _parse_setting(text: str) -> tuple[str, object]:
    """NAME=VALUE of a planner setting: a number, true/false or none; a word for margins and excursion_table."""
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"--planner wants NAME=VALUE, got {text!r}")
    name, value = text.split("=", 1)
    if value.strip().lower() == "none":
        return name.strip(), None
    if name.strip() in _WORD_SETTINGS:
        return name.strip(), value.strip()
    try:
        return _parse_param(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"--planner {name}: {value!r} is not a number, true/false or none") from None


def _parse_stages(text: str):
    try:
        return parse_stages(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"{text} must be > 0")
    return v


def _add_walking_options(p: argparse.ArgumentParser) -> None:
    """The foot contact model and the controller (docs/model.md, docs/walking.md)."""
    p.add_argument(
        "--contact",
        choices=tuple(CONTACTS),
        default=DEFAULT_CONTACT,
        help=f"foot contact model (default {DEFAULT_CONTACT}: a rubber sphere's Hertz spring with its damping "
        "ramped as in MSC Adams' IMPACT, a floor that cannot pull; linear, the adhesive spring-damper of earlier "
        "results, pulls a lifting foot down; hunt-crossley pulls less: docs/model.md)",
    )
    p.add_argument(
        "--contact-solver",
        choices=FOOT_CONTACT_SOLVERS,
        default=None,
        help=f"how the foot contact is solved (default {RobotParams().foot_contact_solver}): exudyn, an "
        "ObjectContactSphereTriangle per foot inside Exudyn's Newton; linearized, the same law expanded at "
        "each solver step (cosim.plant.foot_contact; docs/model.md)",
    )
    p.add_argument(
        "--controller",
        choices=tuple(CONTROLLERS),
        default=DEFAULT_CONTROLLER,
        help=f"the controller (default {DEFAULT_CONTROLLER}): " + "; ".join(
            f"{name}, {DESCRIPTIONS[name]}" for name in CONTROLLERS) + " (docs/walking.md)",
    )


def _robot(args: argparse.Namespace) -> RobotParams:
    """The robot of the walking options (--contact, --contact-solver)."""
    from .experiments.presets import robot_with_contact

    robot = robot_with_contact(args.contact)
    return robot if args.contact_solver is None else replace(robot, foot_contact_solver=args.contact_solver)


def _add_common(p: argparse.ArgumentParser, out_default: str) -> None:
    p.add_argument("--out", type=Path, default=Path(out_default), help=f"output folder (default {out_default})")
    p.add_argument(
        "--fmu", type=Path, default=DEFAULT_FMU, help="the controller FMU (default: the one `make fmu` builds)"
    )
    p.add_argument("--step", type=_positive, default=1e-3, help="communication step, s (default 0.001)")
    p.add_argument(
        "--mode",
        choices=("position", "torque"),
        default="position",
        help="actuation: FMU angle commands into the joint servos, or the FMU's PD torques (default position)",
    )
    p.add_argument(
        "--param",
        type=_parse_param,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="an FMU parameter or input start value by its FMI name, e.g. mu=0.04 (repeatable)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _warn_unheld(gaits, controller: str) -> None:
    """On stderr, what this robot does in each of ``gaits`` it does not hold (the model description's
    caveats, cosim.fmi.contract.GAIT_CAVEATS), unless ``controller`` adds its own set for the gait (the
    walking controller's bound)."""
    own = GAIT_ADDITIONS.get(controller, {})
    for gait in dict.fromkeys(g for g in gaits if g in GAIT_CAVEATS and GAITS[g] not in own):
        print(f"warning: the {gait} is not held: {GAIT_CAVEATS[gait]}", file=sys.stderr)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m cosim",
        description="Exudyn co-simulation of the QuadrupedCpg FMU (Wu, Shao, Wang: quadruped CPG with COG adjustment).",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    walk = sub.add_parser(
        "walk",
        help="closed-loop walk on flat ground",
        description="Closed-loop walk: the Exudyn robot driven by the FMU through fmpy. "
        "Writes record.csv, settings.json, summary.json and walk.png.",
    )
    walk.add_argument("--duration", type=_positive, default=20.0, help="simulated time, s (default 20)")
    walk.add_argument("--gait", choices=tuple(GAITS), default="walk",
                      help="gait (default walk); not held: " + "; ".join(f"the {g}: {what}"
                                                                          for g, what in GAIT_CAVEATS.items()))
    walk.add_argument(
        "--no-heading-hold",
        action="store_true",
        help="do not hold the heading and the lateral line through the FMU's steer input "
        "(held by default: open loop, the walk drifts and may turn into walking backwards)",
    )
    _add_walking_options(walk)
    _add_common(walk, "results/walk")

    trans = sub.add_parser(
        "transitions",
        help="gait transitions while walking (walk -> trot -> walk by default)",
        description="A closed-loop walk through a sequence of gait stages: each change sets the FMU's gait and "
        "frequencies, and the FMU blends the phase lags over gaitTransitionTime. Writes record.csv, "
        "settings.json, summary.json (per change how long the lags take; the largest step back), lags.png and "
        "footfall.png (docs/walking.md, \"Gait transitions\").",
    )
    trans.add_argument("--stages", type=_parse_stages, default=DEFAULT_STAGES, metavar="GAIT:T:DUTY:SECONDS,...",
                       help=f"the stages: gait, period s, duty factor, duration s, comma separated (default "
                            f"{DEFAULT_STAGES_TEXT})")
    _add_walking_options(trans)
    _add_common(trans, "results/transitions")

    fig2 = sub.add_parser(
        "fig2",
        help="Fig. 2: the medium-value transition of the FMU alone",
        description="Steps of a target medium value with different transition times, FMU alone through fmpy.",
    )
    fig2.add_argument("--out", type=Path, default=Path("results/fig2"), help="output folder (default results/fig2)")
    fig2.add_argument("--fmu", type=Path, default=DEFAULT_FMU, help="the controller FMU")

    cog = sub.add_parser(
        "cog-study",
        help="experiment 1 (Figs. 4-5): COG adjustment with the three control structures",
        description="Walking while the front legs bend, then the hind legs, then both extend, with the "
        "basic structure, basic + bias compensation, and the complete approach.",
    )
    cog.add_argument("--duration", type=_positive, default=18.0, help="simulated time per structure, s (default 18)")
    cog.add_argument("--out", type=Path, default=Path("results/cog_study"), help="output folder")
    cog.add_argument("--fmu", type=Path, default=DEFAULT_FMU, help="the controller FMU")
    cog.add_argument("--mode", choices=("position", "torque"), default="position", help="actuation mode")
    cog.add_argument(
        "--param",
        type=_parse_param,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="an FMU parameter by its FMI name for every structure (the structure's own switches win; repeatable)",
    )
    _add_walking_options(cog)
    cog.add_argument("--no-progress", action="store_true", help="no progress bar")

    tr = sub.add_parser(
        "traverse",
        help="experiment 2 (Figs. 6-9): plan and traverse a hole in a wall",
        description="Plans the five phases from the obstacle's geometry, then traverses the hole in "
        "closed loop. Impossible geometry is refused before any simulation.",
    )
    _add_obstacle_args(tr)
    tr.add_argument("--no-gif", action="store_true", help="skip the animated GIF")
    tr.add_argument(
        "--transition-timing",
        choices=("clock", "progress"),
        default="clock",
        help="time each posture change by the plan's clock (its transition time; default) or by the measured "
        "progress (over the distance the plan gives it, at the trunk's measured speed)",
    )
    tr.add_argument(
        "--heading-gains",
        choices=("traversal", "walk"),
        default="traversal",
        help="the heading and lateral hold's gains: the traversal's stiffer ones (k_yaw = k_lateral = 8; default) "
        "or a walk's (2, 5: the lateral line lightly damped in the crouch; docs/traversal.md)",
    )
    _add_walking_options(tr)
    _add_common(tr, "results/traversal")

    bench = sub.add_parser(
        "bench",
        help="computing time of the closed loop against replayed commands without the FMU",
        description="Times the closed-loop walk (and its FMU/fmpy calls), then the same model "
        "replaying the recorded commands with no FMU: the physical floor.",
    )
    bench.add_argument("--duration", type=_positive, default=20.0, help="simulated time, s (default 20)")
    bench.add_argument("--fmu", type=Path, default=DEFAULT_FMU, help="the controller FMU")
    bench.add_argument("--out", type=Path, default=Path("results/bench.json"), help="JSON file for the figures")

    rep = sub.add_parser(
        "report",
        help="the main job: Fig. 2, the walk's gait, experiment 1 and the traversal, with report.md",
        description="Runs Fig. 2, experiment 1 (three structures) and experiment 2 with the paper's "
        "defaults, writes every figure, CSV and results/report.md.",
    )
    rep.add_argument("--out", type=Path, default=Path("results"), help="output folder (default results)")
    rep.add_argument("--fmu", type=Path, default=DEFAULT_FMU, help="the controller FMU")
    rep.add_argument(
        "--cog-duration", type=_positive, default=18.0, help="simulated time per structure of experiment 1, s"
    )
    _add_obstacle_args(rep)
    rep.add_argument("--no-progress", action="store_true", help="no progress bars")
    _add_sweep_parser(sub)
    return parser


SWEEP_EPILOG = """\
examples:
  python -m cosim sweep --factor scenario=walk --factor duration_s=8 --factor mode=position,torque \\
      --factor friction=0.5:1.0:3 --out results/sweep-walk
  python -m cosim sweep study.toml --out results/sweep          (a rerun skips the finished cases)
  python -m cosim sweep --scheduler tcp://127.0.0.1:8786 study.toml
  python -m cosim sweep --list-factors

spec file (TOML; JSON with the same structure):
  [study]
  design = "lhs"                 # or "grid"
  samples = 40                   # lhs
  seed = 1
  time_limit_s = 900             # per case
  map = ["hole_height_m", "hole_width_m"]
  [factors]
  scenario = "traverse"          # a scalar: fixed
  hole_height_m = {min = 0.36, max = 0.6}     # a range (a grid needs steps = N)
  hole_width_m = [0.8, 1.0, 1.2]              # levels
  mode = ["position", "torque"]
  "param.levellingGain" = 0.8    # any FMU parameter by name
  "robot.kp" = 2500.0            # any RobotParams field

Writes OUT/results.jsonl (one line per case, as it finishes), results.csv, success_map.png,
clearance.png (traversals), summary.md, summary.json and study.json.
"""


def _add_sweep_parser(sub) -> None:
    sw = sub.add_parser(
        "sweep",
        help="a study over obstacle, robot, controller and scenario on Dask (grid or Latin hypercube)",
        description="Runs every case of a study (a grid or a seeded Latin hypercube over the factors of a spec "
        "file and/or --factor flags) as an independent co-simulation task on Dask distributed: a LocalCluster "
        "of one single-threaded worker process per core, or an existing cluster (--scheduler). Each case's row "
        "is written as it finishes; a rerun into the same --out skips the finished cases. A case that raises, "
        "runs past its time limit or whose worker dies is recorded with its reason and retried once.",
        epilog=SWEEP_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sw.add_argument("spec", nargs="?", type=Path, help="spec file, .toml or .json (optional: flags alone will do; "
                    "without either, the spec of --out's study.json)")
    sw.add_argument("--factor", action="append", default=[], metavar="NAME=VALUES",
                    help="a factor: NAME=V (fixed), NAME=V1,V2,... (levels), NAME=LO:HI (a range, lhs) or "
                    "NAME=LO:HI:STEPS (a grid's range); repeatable, over the spec file's (see --list-factors)")
    sw.add_argument("--design", choices=("grid", "lhs"), help="every combination, or a seeded Latin hypercube "
                    "(default: the spec's, else grid)")
    sw.add_argument("--samples", type=int, help="cases of a Latin hypercube")
    sw.add_argument("--seed", type=int, help="seed of the Latin hypercube (default 0)")
    sw.add_argument("--time-limit", type=_positive, metavar="S",
                    help="s of computing per case before it is stopped (default: a walk 60 s + 10 s per simulated "
                    "s, a traversal 1800 s)")
    sw.add_argument("--map", metavar="X,Y", help="the success map's two axes (default: the first two varied factors)")
    sw.add_argument("--out", type=Path, default=Path("results/sweep"), help="the study's folder (default "
                    "results/sweep; `cosim report --out results` shows it)")
    sw.add_argument("--fmu", type=Path, default=DEFAULT_FMU, help="the controller FMU (default: the one `make fmu` "
                    "builds)")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://127.0.0.1:8786 "
                    "(default: a LocalCluster on this machine)")
    sw.add_argument("--workers", type=int, metavar="N", help="LocalCluster worker processes (default: the cores)")
    ship = sw.add_mutually_exclusive_group()
    ship.add_argument("--ship", dest="ship", action="store_true", default=None,
                      help="upload the package and the FMU to the workers (default with --scheduler; their nannies "
                      "restart the workers)")
    ship.add_argument("--no-ship", dest="ship", action="store_false",
                      help="do not upload: the workers import cosim and find the FMU themselves")
    sw.add_argument("--retry-failed", action="store_true",
                    help="rerun the finished cases that gave no answer (error, timeout, worker died)")
    sw.add_argument("--keep-case-files", action="store_true",
                    help="keep each case's record, plan and figures in OUT/cases/KEY (workers must see OUT)")
    sw.add_argument("--dry-run", action="store_true", help="list the cases and exit")
    sw.add_argument("--list-factors", action="store_true", help="list the factors and their valid ranges and exit")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")


def _add_obstacle_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--hole-height", type=_positive, default=0.4, help="m (default 0.4)")
    p.add_argument("--hole-width", type=_positive, default=0.8, help="m (default 0.8)")
    p.add_argument(
        "--wall-distance", type=_positive, default=1.3, help="m from the trunk's front to the wall (default 1.3)"
    )
    p.add_argument("--wall-thickness", type=_positive, default=0.2, help="m (default 0.2)")
    p.add_argument(
        "--outside-envelope",
        action="store_true",
        help="plan a passable hole even outside the envelope the traversal is made for and measured on "
        "(height from the lowest passable + 0.02 m to 0.6 m, width 0.76-1.2 m, wall 0.6-3 m ahead, "
        "0.1-0.6 m thick), which is refused otherwise",
    )
    p.add_argument(
        "--planner",
        type=_parse_setting,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a cosim.experiments.planner.PlannerSettings field, e.g. level_stand_up=false extension_time=3 for the "
        "paper's staged stand-up at the crouches' speed, margins=fixed for the earlier planner's fixed margins "
        "(repeatable; docs/traversal.md)",
    )


def _planner_settings(args):
    """The PlannerSettings of ``--planner NAME=VALUE``; PlanError naming an unknown field and the fields."""
    from dataclasses import fields

    from .experiments.planner import PlanError, PlannerSettings

    names = {f.name for f in fields(PlannerSettings)}
    for name, _ in args.planner:
        if name not in names:
            raise PlanError(f"--planner {name}: PlannerSettings has no such field; fields: {', '.join(sorted(names))}")
    return PlannerSettings(**dict(args.planner))


def _fail(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 2


def cmd_walk(args: argparse.Namespace) -> int:
    from .analysis.metrics import expected_speed, format_summary, walk_summary
    from .coupling.master import CosimConfig, HeadingHold, run_cosim, save_result
    from .fmi.description import read_variables, start_value
    from .plant.foot_contact import describe_foot_contact

    params = dict(args.param)
    params["gait"] = GAITS[args.gait]
    config = CosimConfig(
        duration=args.duration,
        step=args.step,
        mode=args.mode,
        fmu_path=args.fmu,
        controller=args.controller,
        parameters=params,
        robot=_robot(args),
        heading=None if args.no_heading_hold else HeadingHold.for_gait(params["gait"]),
        progress=not args.no_progress,
    )
    try:
        config.validate()
    except (FmuError, ValueError) as e:
        return _fail(str(e))
    _warn_unheld([args.gait], args.controller)
    variables = read_variables(args.fmu)
    v_expected = expected_speed(start_value(variables, "mu", params), start_value(variables, "omegaStance", params))
    try:
        result = run_cosim(config)
    except FmuError as e:
        return _fail(f"the FMU refused a call: {e}")
    from .analysis.gait import gait_metrics
    from .analysis.plots import plot_footfall, plot_walk

    paths = save_result(result, args.out)
    gait = gait_metrics(result.record)
    summary = walk_summary(result.record, expected=v_expected, gait=gait)
    extra = {
        "controller": args.controller,
        "foot_contact": f"{args.contact} ({describe_foot_contact(config.robot)})",
        "completed": result.completed,
        "fell_at_s": result.fell_at if result.fell_at is not None else "-",
        "solver_failure": result.solver_failure_message or "-",
        "computing_s_per_simulated_s": result.seconds_per_simulated_second,
        "fmu_share_of_computing": result.fmu_time / max(result.wall_time, 1e-12),
    }
    with open(args.out / "summary.json", "w") as f:
        json.dump({**summary, **extra}, f, indent=2)
    with open(args.out / "gait.json", "w") as f:
        json.dump(gait["legs"], f, indent=2)
    title = f"{args.gait}, {args.mode} mode"
    plot_walk(result.record, args.out / "walk.png", expected_speed=v_expected, title=title)
    plot_footfall(result.record, args.out / "footfall.png", title=title)
    print(f"{args.gait} ({args.mode} mode), {result.simulated_time:.2f} s simulated:")
    print(format_summary(summary, extra))
    written = [paths["csv"], paths["json"]] + [args.out / n for n in ("summary.json", "gait.json", "walk.png",
                                                                      "footfall.png")]
    print("wrote " + ", ".join(str(p) for p in written))
    return 0 if result.completed else 1


def cmd_transitions(args: argparse.Namespace) -> int:
    from .experiments.transitions import run_gait_transitions

    _warn_unheld((s.gait for s in args.stages), args.controller)
    try:
        summary = run_gait_transitions(args.out, args.stages, fmu_path=args.fmu, mode=args.mode,
                                       controller=args.controller, parameters=dict(args.param), robot=_robot(args),
                                       progress=not args.no_progress, step=args.step)
    except FmuError as e:
        return _fail(f"the FMU refused a call: {e}")
    except ValueError as e:
        return _fail(str(e))
    ended = ("completed" if summary["completed"] else
             summary["solver_failure"] or f"fell at {summary['fell_at_s']:.2f} s")
    print(f"{' -> '.join(s.gait for s in args.stages)} ({args.mode} mode): {ended}; largest step back "
          f"{summary['largest_step_back_m'] * 100:.1f} cm; gaitTransitionTime {summary['gait_transition_time_s']:g} s")
    for st in summary["stages"]:
        settled = st["lags_settled_after_s"]
        settled_text = "never" if settled is None else f"{settled:.2f} s"
        print(f"  {st['gait']:5s} {st['start_s']:5.1f}-{st['end_s']:5.1f} s: {st['speed_ratio']:+.2f} of its "
              f"speed, |pitch| {st['max_abs_pitch_rad']:.3f}, |roll| {st['max_abs_roll_rad']:.3f} rad; lags within "
              f"{LAG_TOLERANCE:g} of a period after {settled_text}, largest error after the blend "
              f"{st['lag_error_after_blend']:.3f}")
    files = ("record.csv", "settings.json", "summary.json", "lags.png", "footfall.png")
    print(f"wrote {', '.join(str(args.out / n) for n in files)}")
    return 0 if summary["completed"] else 1


def _obstacle(args):
    from .experiments.planner import Obstacle

    return Obstacle(
        wall_distance=args.wall_distance,
        wall_thickness=args.wall_thickness,
        hole_width=args.hole_width,
        hole_height=args.hole_height,
    )


def _plan_or_fail(args, params: dict):
    """The plan, or PlanError: checked before any simulation."""
    from .experiments.planner import plan_traversal
    from .experiments.scenarios import TRAVERSAL_PARAMETERS
    from .fmi.description import read_variables, start_value

    params = {**TRAVERSAL_PARAMETERS, **params}
    variables = read_variables(args.fmu)
    return plan_traversal(
        _obstacle(args),
        mu=start_value(variables, "mu", params),
        omega_stance=start_value(variables, "omegaStance", params),
        settings=_planner_settings(args),
        tc=start_value(variables, "Tc", params),
        envelope=_envelope(args),
    )


def _envelope(args):
    from .experiments.planner import ENVELOPE

    return None if args.outside_envelope else ENVELOPE


def cmd_fig2(args) -> int:
    from .experiments.scenarios import run_fig2

    try:
        r = run_fig2(args.out, args.fmu)
    except FmuError as e:
        return _fail(str(e))
    for s in r["steps"]:
        print(
            f"step at {s['time_s']:4.1f} s to {s['target_rad']:+.2f} rad, T = {s['transition_time_s']} s: "
            f"y(t+T)/step = {s['share_at_T']:.5f}"
            if s["share_at_T"] is not None
            else ""
        )
    print(f"eq. (7): {r['eq7_share_at_T']:.5f}; wrote {args.out}/fig2_transition.png and .csv")
    return 0


def cmd_cog_study(args) -> int:
    from .coupling.master import CosimConfig
    from .experiments.scenarios import run_cog_study
    from .fmi.description import check_values, read_variables

    if not args.fmu.is_file():
        return _fail(f"FMU not found: {args.fmu} (build it with `make fmu`)")
    params = dict(args.param)
    try:
        fmu_parameters = CosimConfig(controller=args.controller, parameters=params).fmu_parameters
        check_values(read_variables(args.fmu), fmu_parameters)
    except FmuError as e:
        return _fail(str(e))
    r = run_cog_study(
        args.out,
        args.fmu,
        duration=args.duration,
        mode=args.mode,
        progress=not args.no_progress,
        robot=_robot(args),
        parameters=params,
        controller=args.controller,
    )
    print(f"{DESCRIPTIONS[args.controller]}; foot contact {args.contact}")
    print(f"{'structure':<24} {'height RMS':>11} {'height max':>11} {'fwd RMS':>9} {'fwd max':>9} {'setback':>8}  (m)")
    for name, m in r.items():
        print(
            f"{name:<24} {m['height_rms_m']:11.4f} {m['height_max_m']:11.4f} "
            f"{m['forward_rms_m']:9.4f} {m['forward_max_m']:9.4f} {m['setback_max_m']:8.4f}"
        )
    print(f"wrote {args.out}")
    return 0


def cmd_traverse(args) -> int:
    from .coupling.master import CosimConfig
    from .experiments.planner import PlanError
    from .experiments.scenarios import HOLDS, run_traversal
    from .fmi.description import check_values, read_variables

    params = dict(args.param)
    try:
        config = CosimConfig(controller=args.controller, scenario="traverse", parameters=params)
        check_values(read_variables(args.fmu), config.fmu_parameters)
        _plan_or_fail(args, params)
    except (FmuError, PlanError) as e:
        return _fail(str(e))
    r = run_traversal(
        args.out,
        _obstacle(args),
        args.fmu,
        mode=args.mode,
        progress=not args.no_progress,
        animate=not args.no_gif,
        parameters=params,
        robot=_robot(args),
        settings=_planner_settings(args),
        envelope=_envelope(args),
        transition_timing=args.transition_timing,
        controller=args.controller,
        heading=HOLDS[args.heading_gains],
    )
    m = r["metrics"]
    from .analysis.metrics import format_summary
    from .experiments.report import prediction_section

    print(f"{DESCRIPTIONS[args.controller]}; foot contact {args.contact}")
    print(format_summary({k: v for k, v in m.items() if v is not None and k not in (
        "events_fired", "predicted_excursion", "measured_excursion")}))
    print("\n".join(prediction_section(m)))
    print(f"wrote {args.out}")
    return 0 if m["success"] else 1


def cmd_report(args) -> int:
    from .experiments.planner import PlanError
    from .experiments.report import write_report
    from .experiments.scenarios import PAPER_STRUCTURES, run_cog_study, run_fig2, run_gait_walk, run_traversal
    from .fmi.description import read_variables, start_value
    from .plant.foot_contact import describe_foot_contact
    from .sweep.study import sweep_sections

    try:
        if not args.fmu.is_file():
            raise FmuError(f"FMU not found: {args.fmu} (build it with `make fmu`)")
        _plan_or_fail(args, {})
    except (FmuError, PlanError) as e:
        return _fail(str(e))
    out, bar = args.out, not args.no_progress
    plant = describe_foot_contact(RobotParams())
    print(f"every run: {DESCRIPTIONS[DEFAULT_CONTROLLER]}; foot contact {DEFAULT_CONTACT} ({plant}); "
          "the paper's CPG beside it")
    print("Fig. 2: medium-value transition (FMU alone)")
    fig2 = run_fig2(out / "fig2", args.fmu)
    print("the walk's gait: the default walk, then the paper's CPG")
    gait = run_gait_walk(out / "walk", args.fmu, progress=bar)
    gait_paper = run_gait_walk(out / "walk_paper", args.fmu, progress=bar, controller="paper")
    print("experiment 1: COG study, the control structures")
    cog = run_cog_study(out / "cog_study", args.fmu, duration=args.cog_duration, progress=bar)
    print("experiment 1 with the paper's CPG: its three structures")
    cog_paper = run_cog_study(out / "cog_study_paper", args.fmu, duration=args.cog_duration, progress=bar,
                              structures=tuple(PAPER_STRUCTURES), controller="paper")
    print("experiment 2: traversal of the hole")
    settings = _planner_settings(args)
    tr = run_traversal(out / "traversal", _obstacle(args), args.fmu, progress=bar, envelope=_envelope(args),
                       settings=settings)
    print("experiment 2 again: at the FMU's default hip amplitude")
    tr_default = run_traversal(
        out / "traversal_default_amplitude", _obstacle(args), args.fmu, progress=bar,
        envelope=_envelope(args), settings=settings, animate=False,
        parameters={"mu": start_value(read_variables(args.fmu), "mu", {})},
    )
    print("experiment 2 with the paper's CPG")
    tr_paper = run_traversal(out / "traversal_paper", _obstacle(args), args.fmu, progress=bar,
                             envelope=_envelope(args), settings=settings, animate=False, controller="paper")
    path = write_report(out, fig2, cog, tr, gait, cog_paper=cog_paper, traversal_default_amplitude=tr_default,
                        sweeps=sweep_sections(out), gait_paper=gait_paper, traversal_paper=tr_paper, plant=plant)
    for label, run in (("", tr), (" (FMU's amplitude)", tr_default), (" (paper's CPG)", tr_paper)):
        m = run["metrics"]
        print(f"traversal{label}: {'success' if m['success'] else 'NOT a success'}; min clearance top "
              f"{m['min_top_clearance_m']}, left {m['min_left_clearance_m']}, right {m['min_right_clearance_m']} m")
    for label, run in (("", gait), (" (paper's CPG)", gait_paper)):
        g = run["summary"]
        print(f"walk{label}: stance loaded {g['stance_loaded_share'] * 100:.0f} %, slip "
              f"{g['slip_per_stance_mean_m'] * 1e3:.1f} mm per stance, speed {g['speed_ratio']:.2f} × expected")
    for label, study in (("", cog), (" (paper's CPG)", cog_paper)):
        for name, c in study.items():
            print(f"COG study{label} {name}: height RMS {c['height_rms_m']:.4f} m, forward RMS "
                  f"{c['forward_rms_m']:.4f} m, setback {c['setback_max_m']:.4f} m")
    print(f"wrote {path}")
    return 0


def cmd_bench(args) -> int:
    from .bench.timing import run_bench

    if not args.fmu.is_file():
        return _fail(f"FMU not found: {args.fmu} (build it with `make fmu`)")
    r = run_bench(args.duration, args.fmu, args.out)
    from .analysis.metrics import format_summary

    print(format_summary(r))
    print(f"wrote {args.out}")
    return 0


def cmd_sweep(args) -> int:
    from .sweep.spec import SpecError, list_factors, load_spec_file, merge, parse_factor_flag, parse_spec
    from .sweep.store import ResultStore

    if args.list_factors:
        print(list_factors())
        return 0
    try:
        if not args.fmu.is_file():
            raise SpecError(f"FMU not found: {args.fmu} (build it with `make fmu`)")
        if args.workers is not None and args.workers < 1:
            raise SpecError(f"--workers {args.workers}: at least 1")
        if args.spec is not None:
            raw = load_spec_file(args.spec)
        elif not args.factor:
            raw = ResultStore(args.out).read_meta().get("spec")
            if raw is None:
                raise SpecError(f"no spec: give a spec file or --factor flags ({args.out} holds no study.json)")
        else:
            raw = {}
        axes = None
        if args.map:
            axes = [a.strip() for a in args.map.split(",")]
            if len(axes) != 2:
                raise SpecError(f"--map {args.map!r}: two factor names, X,Y")
        study = {"design": args.design, "samples": args.samples, "seed": args.seed,
                 "time_limit_s": args.time_limit, "map": axes}
        spec = parse_spec(merge(raw, [parse_factor_flag(f) for f in args.factor], study), args.fmu)
        cases = spec.cases(args.fmu)
    except SpecError as e:
        return _fail(str(e))
    if args.dry_run:
        for c in cases:
            print(f"{c.key}  {c.label()}")
        print(f"{len(cases)} cases ({spec.design})")
        return 0
    from .sweep.runner import WorkerEnvironmentError
    from .sweep.study import format_summary, run_study

    try:
        outcome = run_study(spec, args.out, args.fmu, scheduler=args.scheduler, n_workers=args.workers,
                            ship=args.ship, retry_failed=args.retry_failed, progress=not args.no_progress,
                            keep_case_files=args.keep_case_files)
    except WorkerEnvironmentError as e:
        return _fail(str(e))
    print(format_summary(outcome.summary))
    print("wrote " + ", ".join(str(p) for p in outcome.files.values()))
    unanswered = sum(outcome.summary["counts"][s] for s in ("error", "timeout", "worker-died"))
    return 1 if unanswered else 0


COMMANDS = {
    "sweep": cmd_sweep,
    "bench": cmd_bench,
    "walk": cmd_walk,
    "transitions": cmd_transitions,
    "fig2": cmd_fig2,
    "cog-study": cmd_cog_study,
    "traverse": cmd_traverse,
    "report": cmd_report,
}


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    return COMMANDS[args.command](args)
