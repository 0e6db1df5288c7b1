"""The ``uavcoop`` command: one mission, or the seed-001 Monte Carlo study.

User mistakes (a bad scenario, option or planner name) print one clear message and exit
with status 2; nothing is written in that case.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

from uav_coop.model import Scenario
from uav_coop.scenario import BUILTIN_SCENARIOS, ScenarioError, load_scenario
from uav_coop.search.planners import PlannerOptionError, available_planners, create_planner
from uav_coop.sim.results import RESULTS_FORMAT

EXIT_USAGE = 2


class UsageError(Exception):
    """A user mistake: reported as one line, exit status 2."""


def _seed(text: str) -> int:
    """argparse type of every ``--seed``: seeds are non-negative integers, as in scenario files."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {value}")
    return value


def _parse_option(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise UsageError(f"--option: expected KEY=VALUE, got {text!r}")
    try:
        parsed = json.loads(value)
    except json.JSONDecodeError:
        parsed = value
    return key, parsed


def _load_plugins(modules: list[str]) -> None:
    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError as exc:
            raise UsageError(f"--plugin {name}: cannot import it ({exc})") from None


def _cmd_run(args: argparse.Namespace) -> int:
    from uav_coop.sim.runner import run_mission
    from uav_coop.studies.plots import trajectory_plot

    scenario = load_scenario(args.scenario)
    planner = (args.planner or scenario.planner).lower()
    if planner not in available_planners():
        raise UsageError(f"--planner: unknown planner {planner!r} (available: {', '.join(available_planners())})")
    options = dict(scenario.planner_options)
    options.update(dict(_parse_option(o) for o in args.option))
    create_planner(planner, scenario.public, **options)  # reject bad options before any work
    from dataclasses import replace

    if args.seed is not None:
        scenario = replace(scenario, seed=args.seed)
    if args.teammates is not None:
        scenario = replace(scenario, teammates=replace(scenario.teammates, policy=args.teammates))
    t0 = time.perf_counter()
    if scenario.transit is not None:  # ingress then search
        from uav_coop.sim.mission import search_scenario
        from uav_coop.sim.runner import run_ingress

        result = run_ingress(scenario, planner, options)
        search = search_scenario(scenario)
    else:
        result = run_mission(scenario, planner, options)
        search = scenario
    wall = time.perf_counter() - t0
    out = Path(args.out)
    result.write(out / "results.json")
    written = [out / "results.json"]
    if not args.no_plot:
        written.append(trajectory_plot(search, result, out / "trajectories.png"))
        if result.transit is not None:
            written.append(_transit_plot(scenario, result.transit, out / "transit.png"))
    b = result.bounds
    print(
        f"scenario {result.scenario} ({scenario.source}), planner {planner.upper()}, seed {result.seed}, "
        f"teammates {scenario.teammates.policy}"
    )
    if result.transit is not None:
        _print_transit(result.transit)
    print(
        f"  steps {result.steps} of k_max {result.k_max}; all targets found: {'yes' if result.all_found else 'no'}; "
        f"credits {result.credits}/{result.max_credits}"
    )
    for t in result.targets:
        when = f"step {t['found_step']} by UAV {t['found_by']}" if t["found_step"] is not None else "not found"
        print(f"  target {t['id']} (priority {t['priority']}) at {tuple(t['cell'])}: {when}")
    print(
        f"  lower bounds: oracle makespan {b['oracle_makespan']}, coverage bound {b['coverage_bound']} "
        f"(prior distribution)"
    )
    print(f"  planner {result.timing['planner_ms_per_vehicle_step_mean']:.3f} ms per vehicle-step; wall {wall:.2f} s")
    for path in written:
        print(f"  wrote {path}")
    return 0


def _parse_numbers(text: str, flag: str) -> tuple[float, ...]:
    try:
        values = tuple(
            math.inf if x.strip().lower() in ("inf", "unlimited") else float(x) for x in text.split(",") if x.strip()
        )
    except ValueError:
        raise UsageError(f"{flag}: expected comma-separated numbers (inf: unlimited), got {text!r}") from None
    if not values:
        raise UsageError(f"{flag}: expected at least one number")
    return values


def _cmd_comms_sweep(args: argparse.Namespace) -> int:
    from uav_coop.studies import comms_study as cs

    base = load_scenario(args.scenario)
    try:
        planners = tuple(a for a in args.planners.split(",") if a.strip() and a.strip().lower() != "es")
        from uav_coop.studies import montecarlo as mc

        planners = mc.check_planners(planners or ("ppp", "mppp"), available_planners())
        config = cs.CommsStudyConfig(
            n_configs=args.configs,
            level=args.level,
            ranges=_parse_numbers(args.ranges, "--ranges") if args.ranges else cs.DEFAULT_RANGES,
            losses=_parse_numbers(args.losses, "--losses") if args.losses else cs.DEFAULT_LOSSES,
            burst=args.burst,
            planners=planners,
            policies=tuple(p.strip() for p in args.teammates.split(",") if p.strip()),
            seed=args.seed,
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    workers = args.workers or os.cpu_count() or 1
    if workers < 1:
        raise UsageError(f"--workers: must be at least 1, got {args.workers}")
    n = config.n_configs * len(config.ranges) * len(config.losses) * len(config.planners) * len(config.policies)
    print(
        f"Communication sweep: {config.n_configs} configurations x {len(config.ranges)} ranges x "
        f"{len(config.losses)} loss levels x {len(config.planners)} planners x {len(config.policies)} policies "
        f"= {n} missions on {workers} worker(s)",
        file=sys.stderr,
    )
    t0 = time.perf_counter()
    rows = cs.run_comms_study(base, config, workers=workers, progress=not args.quiet)
    meta = {
        "scenario": base.name,
        "workers": workers,
        "wall_seconds": round(time.perf_counter() - t0, 2),
        "missions": n,
    }
    written = cs.write_outputs(Path(args.out), rows, config, meta, plots=not args.no_plots)
    print(cs.summary_markdown(cs.summarise(rows), asdict(config)))
    for path in written:
        print(f"wrote {path}")
    return 0


def _cmd_montecarlo(args: argparse.Namespace) -> int:
    if args.renamed_algorithms is not None:
        raise UsageError("--algorithms: renamed --planners (one name per concept)")
    from uav_coop.studies import montecarlo as mc

    if args.ranges or args.losses:
        return _cmd_comms_sweep(args)
    base = load_scenario(args.scenario)
    try:
        levels = mc.parse_levels(args.levels)
        planners = mc.check_planners(args.planners.split(","), available_planners())
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.configs < 1:
        raise UsageError(f"--configs: must be at least 1, got {args.configs}")
    workers = args.workers or os.cpu_count() or 1
    if workers < 1:
        raise UsageError(f"--workers: must be at least 1, got {args.workers}")
    options: dict[str, Any] = dict(_parse_option(o) for o in args.option)
    per_planner = {a: options for a in planners if a != "es"} if options else {}
    for a in planners:
        create_planner(a, base.public, **per_planner.get(a, {}))
    config = mc.MonteCarloConfig(
        n_configs=args.configs,
        levels=levels,
        planners=planners,
        seed=args.seed,
        min_separation=args.min_separation,
        planner_options=per_planner,
    )
    mc.peak_centres(base.public, config, 0)  # fails fast if the peaks cannot be placed
    missions = args.configs * len(levels) * len(planners)
    print(
        f"Monte Carlo: {args.configs} configurations x {len(levels)} levels x {len(planners)} planners "
        f"= {missions} missions on {workers} worker(s)",
        file=sys.stderr,
    )
    t0 = time.perf_counter()
    rows = mc.run_montecarlo(base, config, workers=workers, progress=not args.quiet)
    wall = time.perf_counter() - t0
    summary = mc.summarise(rows, seed=config.seed)
    meta = mc.config_meta(base, config, workers, wall, missions, rows)
    written = mc.write_outputs(Path(args.out), rows, summary, meta, plots=not args.no_plots)
    print(mc.summary_markdown(summary, meta))
    for path in written:
        print(f"wrote {path}")
    return 0


def _transit_plot(scenario: Scenario, transit: dict[str, Any], path: Path) -> Path:
    from uav_coop.sim.transit.result import TransitResult
    from uav_coop.studies.plots import transit_plot

    return transit_plot(scenario, TransitResult.from_dict(transit), path)


def _print_transit(doc: dict[str, Any]) -> None:
    """The transit (ingress) phase of a results document, in a few lines."""
    arrived = sum(doc["arrived"])
    print(
        f"  transit: {doc['steps']} steps, {arrived}/{len(doc['arrived'])} arrived, team survival "
        f"{doc['team_survival']:.3f} (per UAV {', '.join(f'{s:.3f}' for s in doc['survival'])}), closest "
        f"approach {doc['min_separation']:.2f} cells, turn-limit violations {doc['turn_violations']}"
        + (f"; {doc['timing']['steps_per_s']:.1f} steps/s" if doc.get("timing", {}).get("steps_per_s") else "")
    )
    popup = doc["popup"]
    if popup.get("scheduled"):
        seen = popup["detected_step"]
        state = "never detected" if seen is None else f"detected at step {seen} by UAV {popup['detected_by']}"
        replan = popup.get("replanned_step")
        adopted = [a for a in popup.get("adopted_step", []) if a is not None]
        took = "" if not adopted else f", taken by the UAVs at steps {popup['adopted_step']}"
        lags = [a for a in popup.get("avoidance_latency_steps", []) if a is not None]
        if lags:
            took += f"; every UAV knew of it {max(lags)} steps after its detection"
        when = "" if replan is None else f"; replanned at step {replan} in {doc['timing'].get('replan_ms', 0):.1f} ms"
        print(
            f"  pop-up threat at step {popup['appears_step']}: {state}{when}{took}; avoided: "
            f"{'yes' if popup['avoided'] else 'no'}"
        )
    print("  search (steps count from the ingress points):")


def _cmd_transit(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from uav_coop.sim.runner import run_transit
    from uav_coop.studies.plots import transit_plot

    scenario = load_scenario(args.scenario)
    if scenario.transit is None:
        raise UsageError(f"scenario {scenario.name} ({scenario.source}) has no transit: section")
    if args.seed is not None:
        scenario = replace(scenario, seed=args.seed)
    result = run_transit(scenario)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    doc = {"format": "uav_coop.transit/1", "scenario": scenario.name, "seed": scenario.seed, **result.to_dict()}
    tmp = out / "transit.json.tmp"
    tmp.write_text(json.dumps(doc, indent=1) + "\n")
    tmp.replace(out / "transit.json")
    written = [out / "transit.json"]
    if not args.no_plot:
        written.append(transit_plot(scenario, result, out / "transit.png"))
    print(f"scenario {scenario.name} ({scenario.source}), transit, seed {scenario.seed}")
    for k in range(len(result.arrived)):
        when = f"arrived at step {result.arrival_step[k]}" if result.arrived[k] else "did not arrive"
        print(f"  UAV {k}: {when}, flew {result.path_length[k]:.1f} cells, survival {result.survival[k]:.3f}")
    print(
        f"  team survival {result.team_survival:.3f}; closest approach {result.min_separation:.2f} cells; "
        f"turn-limit violations {result.turn_violations}"
    )
    popup = result.popup
    if popup["scheduled"]:
        seen = popup["detected_step"]
        state = "never detected" if seen is None else f"detected at step {seen} by UAV {popup['detected_by']}"
        print(
            f"  pop-up at step {popup['appears_step']}: {state}; avoided: {'yes' if popup['avoided'] else 'no'}; "
            f"replan {result.timing['replan_ms']:.1f} ms"
        )
    for path in written:
        print(f"  wrote {path}")
    return 0


def _cmd_check(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    pub = scenario.public
    if args.vehicles:
        print(len(pub.vehicles))
        return 0
    if args.ground:
        print("yes" if scenario.ground is not None else "no")
        return 0
    if args.ground_node:
        print("yes" if scenario.ground is not None or scenario.transit is not None else "no")
        return 0
    ground = scenario.ground
    station = (
        ""
        if ground is None
        else f", ground station at ({ground.cell[0] + 1}, {ground.cell[1] + 1}) with links {ground.comms.describe()}"
    )
    print(
        f"scenario {pub.name} ({scenario.source}): {pub.width}x{pub.height} grid, {len(pub.vehicles)} vehicles, "
        f"{pub.n_targets} targets, k_max {pub.k_max}, planner {scenario.planner}, "
        f"links {scenario.comms.describe()}{station}, teammates {scenario.teammates.policy}"
        f"{_transit_summary(scenario)}: valid"
    )
    return 0


def _transit_summary(scenario: Scenario) -> str:
    spec = scenario.transit
    if spec is None:
        return ""
    popup = "no pop-up" if spec.popup is None else f"a pop-up threat at step {spec.popup.step}"
    return (
        f", transit first (ingress then search): {len(spec.hostile)} hostile areas, {len(spec.popup_areas)} "
        f"possible pop-up areas, {popup}, Dubins speed {spec.speed:g} cells/step and turn radius "
        f"{spec.min_turn_radius:g} cells, at most {spec.max_steps} steps"
    )


def _cmd_report(args: argparse.Namespace) -> int:
    from uav_coop.sim.results import MissionResult
    from uav_coop.studies.plots import trajectory_plot

    path = Path(args.results)
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise UsageError(f"{path}: no such results file") from None
    except (OSError, json.JSONDecodeError) as exc:
        raise UsageError(f"{path}: not a results file ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") not in ("uav_coop.results/1", RESULTS_FORMAT):
        raise UsageError(f"{path}: not a uav_coop results file (no format {RESULTS_FORMAT})")
    if "planner" not in doc and "algorithm" in doc:  # format 1 named the planner "algorithm"
        doc["planner"] = doc["algorithm"]
    found = [t for t in doc["targets"] if t["found_step"] is not None]
    print(
        f"scenario {doc['scenario']}, planner {doc['planner'].upper()}, seed {doc['seed']}, "
        f"teammates {doc.get('teammates', 'naive')}"
    )
    if doc.get("transit"):
        _print_transit(doc["transit"])
    print(
        f"  steps {doc['steps']} of k_max {doc['k_max']}; targets found {len(found)}/{len(doc['targets'])}; "
        f"credits {doc['credits']}/{doc['max_credits']}"
    )
    messages = doc.get("messages") or {}
    totals = messages.get("totals")
    if totals:
        dropped = {k[len("dropped_") :]: v for k, v in totals.items() if k.startswith("dropped_")}
        print(
            f"  messages sent {totals['sent']}, delivered {totals['delivered']}, dropped "
            + ", ".join(f"{v} ({k})" for k, v in dropped.items())
        )
    if messages.get("lost_uavs"):
        print(f"  lost UAVs: {messages['lost_uavs']}")
    timing = doc.get("timing") or {}
    if "wall_s" in timing:
        print(f"  wall {timing['wall_s']:.2f} s for {timing['steps']} steps: {timing['steps_per_s']:.1f} steps/s")
    if args.scenario:
        scenario = load_scenario(args.scenario)
        result = MissionResult(
            scenario=doc["scenario"],
            seed=doc["seed"],
            planner=doc["planner"],
            steps=doc["steps"],
            k_max=doc["k_max"],
            all_found=doc["all_found"],
            credits=doc["credits"],
            max_credits=doc["max_credits"],
            targets=doc["targets"],
            trajectories=[v["trajectory"] for v in doc["vehicles"]],
        )
        out = Path(args.out) if args.out else path.parent
        search = scenario
        if scenario.transit is not None and doc.get("transit"):
            from uav_coop.sim.mission import search_scenario

            search = search_scenario(scenario)
            print(f"  wrote {_transit_plot(scenario, doc['transit'], out / 'transit.png')}")
        print(f"  wrote {trajectory_plot(search, result, out / 'trajectories.png')}")
    return 0


def _cmd_planners(args: argparse.Namespace) -> int:
    from uav_coop.search import planners as pl

    for name in available_planners():
        doc = (pl._REGISTRY[name].__doc__ or "").strip().splitlines()
        print(f"{name:8s} {doc[0] if doc else ''}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="uavcoop",
        description="Cooperative multi-UAV search (seed 001: PPP, MPPP, exhaustive search) in process. "
        "Scenarios use the paper's 1-based cell coordinates.",
    )
    parser.add_argument(
        "--plugin",
        action="append",
        default=[],
        metavar="MODULE",
        help="import MODULE first (it may register planners with uav_coop.search.planners."
        "register_planner); repeatable",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = sub.add_parser(
        "run",
        help="run one mission and plot it",
        description="Run one mission on SCENARIO, write results.json and trajectories.png "
        "to --out, print a summary with the physical lower bounds. A scenario with a transit: "
        "section (e.g. ingress) is ingress then search: the transit phase first (also written "
        "to transit.png), then the search from the ingress points.",
    )
    run.add_argument(
        "scenario", help=f"scenario file (YAML) or the name of a built-in scenario ({', '.join(BUILTIN_SCENARIOS)})"
    )
    run.add_argument("--planner", help=f"planner to use instead of the scenario's ({', '.join(available_planners())})")
    run.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="planner option, e.g. assignment=fixed (PPP/MPPP); repeatable",
    )
    run.add_argument("--seed", type=_seed, help="override the scenario's seed")
    run.add_argument(
        "--teammates",
        choices=["naive", "olfo"],
        help="how a UAV treats teammates it has no fresh news from: their last received state (naive) "
        "or OLFO prediction; overrides the scenario's 'teammates.policy' (matters only on imperfect links)",
    )
    run.add_argument("--out", default="out/run", help="output folder (default: %(default)s)")
    run.add_argument("--no-plot", action="store_true", help="skip the trajectory plot")
    run.set_defaults(func=_cmd_run)

    mcp = sub.add_parser(
        "montecarlo",
        help="the seed-001 Figure 6 Monte Carlo study",
        description="Run N random target configurations x uncertainty levels x planners in parallel worker "
        "processes (seed 001 §4.2). Each configuration draws peak centres at random (at least "
        "--min-separation apart) and one direction per target; at level u each true target is "
        "u peak widths from its centre. Writes runs.csv, summary.json, summary.md and "
        "Figure-6-style PNGs to --out.",
    )
    mcp.add_argument(
        "--scenario",
        default="default",
        help="base scenario: grid, team, peak heights/widths, k_max (default: %(default)s)",
    )
    mcp.add_argument("--configs", type=int, default=50, help="random target configurations (default: %(default)s)")
    mcp.add_argument(
        "--levels",
        default="0.5,1,1.5,2,2.5,3",
        help="uncertainty levels u, comma-separated multiples of the peak width v (default: %(default)s)",
    )
    mcp.add_argument("--planners", default="es,ppp,mppp", help="planners to compare (default: %(default)s)")
    mcp.add_argument("--algorithms", dest="renamed_algorithms", help=argparse.SUPPRESS)  # refused by name
    mcp.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="option for every non-ES planner, e.g. assignment=fixed; repeatable",
    )
    mcp.add_argument("--seed", type=_seed, default=0, help="seed of every random choice (default: %(default)s)")
    mcp.add_argument(
        "--min-separation",
        type=float,
        default=16.0,
        help="minimum distance between peak centres, cells (default: %(default)s)",
    )
    mcp.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes (default: one per core); results do not depend on it",
    )
    sweep = mcp.add_argument_group(
        "communication sweep",
        "With --ranges or --losses: the agents fly every configuration at one uncertainty level (--level) "
        "under each range and bursty loss level, with each teammate policy; writes comms_runs.csv, "
        "comms_summary.{json,md} and detection/steps-vs-range PNGs. ES is left out (it does not use the radio).",
    )
    sweep.add_argument(
        "--ranges", help="communication ranges, cells, comma-separated; inf: unlimited (e.g. 5,10,15,25,50,inf)"
    )
    sweep.add_argument("--losses", help="mean bursty loss levels in [0, 1), comma-separated (e.g. 0,0.25,0.5)")
    sweep.add_argument("--burst", type=float, default=5.0, help="mean loss burst length, steps (default: %(default)s)")
    sweep.add_argument(
        "--level", type=float, default=1.0, help="uncertainty level u of the sweep (default: %(default)s)"
    )
    sweep.add_argument("--teammates", default="naive,olfo", help="teammate policies to compare (default: %(default)s)")
    mcp.add_argument("--out", default="out/montecarlo", help="output folder (default: %(default)s)")
    mcp.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    mcp.add_argument("--quiet", action="store_true", help="no progress bar")
    mcp.set_defaults(func=_cmd_montecarlo)

    tr = sub.add_parser(
        "transit",
        help="fly a scenario's transit phase in process (seed 000 §4)",
        description="Plan Pareto reference paths over the scenario's risk map, fly them with the foraging "
        "model under the Dubins limits, detect and avoid the pop-up threat; write transit.json and "
        "transit.png to --out and print the survival, arrival and separation of every UAV.",
    )
    tr.add_argument(
        "scenario",
        help=f"scenario file (YAML) with a transit: section, or a built-in name ({', '.join(BUILTIN_SCENARIOS)})",
    )
    tr.add_argument("--seed", type=_seed, help="override the scenario's seed (sensing errors)")
    tr.add_argument("--out", default="out/transit", help="output folder (default out/transit)")
    tr.add_argument("--no-plot", action="store_true", help="skip transit.png")
    tr.set_defaults(func=_cmd_transit)

    chk = sub.add_parser("check", help="validate a scenario file (exit 2 naming the problem)")
    chk.add_argument("scenario", help=f"scenario file (YAML) or built-in name ({', '.join(BUILTIN_SCENARIOS)})")
    chk.add_argument("--vehicles", action="store_true", help="print only the number of vehicles")
    chk.add_argument("--ground", action="store_true", help="print only whether it has a ground station (yes/no)")
    chk.add_argument(
        "--ground-node",
        action="store_true",
        help="print only whether the ROS system needs the ground node (yes/no): for a ground station, or to "
        "plan a transit's reference paths",
    )
    chk.set_defaults(func=_cmd_check)

    rep = sub.add_parser(
        "report",
        help="summarise a results.json (and plot it)",
        description="Print the summary of a mission's results.json; with --scenario also write "
        "the trajectory plot over the prior map.",
    )
    rep.add_argument("results", help="a results.json written by `uavcoop run` or the world node")
    rep.add_argument("--scenario", help="the mission's scenario, for the plot")
    rep.add_argument("--out", help="folder for trajectories.png (default: beside results.json)")
    rep.set_defaults(func=_cmd_report)

    lst = sub.add_parser("planners", help="list the registered planners")
    lst.set_defaults(func=_cmd_planners)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        _load_plugins(args.plugin)
        return int(args.func(args))
    except ScenarioError as exc:
        print(f"uavcoop: {exc}", file=sys.stderr)
    except (UsageError, PlannerOptionError, KeyError) as exc:
        message = exc.args[0] if exc.args else str(exc)
        print(f"uavcoop: error: {message}", file=sys.stderr)
    except KeyboardInterrupt:
        print("uavcoop: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `uavcoop run ... | head`: the reader left; nothing to report
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
