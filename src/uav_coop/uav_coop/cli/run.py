"""``uavcoop run``: one mission in process (the search, or ingress then search)."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
from typing import Any

from uav_coop.cli.common import UsageError, check_planner, parse_option, seed
from uav_coop.cli.report import mission_summary_lines, transit_plot
from uav_coop.model import Scenario
from uav_coop.outputs import out_lock, prepare_out
from uav_coop.scenario import BUILTIN_SCENARIOS, load_scenario
from uav_coop.search.planners import available_planners, create_planner
from uav_coop.sim.results import MissionResult


def prepare(args: argparse.Namespace) -> tuple[Scenario, str, dict[str, Any]]:
    """The scenario with the command line's overrides, the planner and its options; every
    mistake is refused here, before any work."""
    scenario = load_scenario(args.scenario)
    planner = check_planner(args.planner or scenario.planner)
    options = dict(scenario.planner_options)
    options.update(dict(parse_option(o) for o in args.option))
    create_planner(planner, scenario.public, **options)
    if args.seed is not None:
        scenario = replace(scenario, seed=args.seed)
    if args.teammates is not None:
        scenario = replace(scenario, teammates=replace(scenario.teammates, policy=args.teammates))
    return scenario, planner, options


def fly(
    scenario: Scenario, planner: str, options: dict[str, Any], record: Path | None = None
) -> tuple[MissionResult, Scenario]:
    """The mission and the search scenario it ended in (for an ingress: from the ingress
    points); with ``record``, also its recording, the bag the ROS system records."""
    from uav_coop.sim.mission import search_scenario
    from uav_coop.sim.runner import run_ingress, run_mission

    search = search_scenario(scenario) if scenario.transit is not None else scenario
    if record is not None:
        from uav_coop.bag.record import record_mission

        return record_mission(scenario, record, planner, options), search
    if scenario.transit is not None:
        return run_ingress(scenario, planner, options), search
    return run_mission(scenario, planner, options), search


def command(args: argparse.Namespace) -> int:
    from uav_coop.bag.rosbag2 import BagError, check_bag_target
    from uav_coop.studies.plots import trajectory_plot

    scenario, planner, options = prepare(args)
    out = prepare_out(args.out)  # before the mission: a bad --out fails now, not after it
    record = None
    if args.record is not None:
        try:
            record = check_bag_target(args.record)
        except BagError as exc:
            raise UsageError(str(exc)) from None
    with out_lock(out):
        try:
            result, search = fly(scenario, planner, options, record)
        except BagError as exc:  # a full disk while recording: the bag is not whole
            raise UsageError(str(exc)) from None
        result.write(out / "results.json")
        written = [out / "results.json"]
        if not args.no_plot:
            written.append(trajectory_plot(search, result, out / "trajectories.png"))
            if result.transit is not None:
                written.append(transit_plot(scenario, result.transit, out / "transit.png"))
        if result.transit is None:
            (out / "transit.png").unlink(missing_ok=True)  # an earlier ingress's, not this mission's
    for line in mission_summary_lines(result.to_dict(), source=str(scenario.source), targets=True):
        print(line)
    for path in written:
        print(f"  wrote {path}")
    if record is not None:
        print(f"  recorded {record} (uavcoop bag info {record})")
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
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
    run.add_argument("--seed", type=seed, help="override the scenario's seed")
    run.add_argument(
        "--teammates",
        choices=["naive", "olfo"],
        help="how a UAV treats teammates it has no fresh news from: their last received state (naive) "
        "or OLFO prediction; overrides the scenario's 'teammates.policy' (matters only on imperfect links)",
    )
    run.add_argument("--out", default="out/run", help="output folder (default: %(default)s)")
    run.add_argument("--no-plot", action="store_true", help="skip the trajectory plot")
    run.add_argument(
        "--record",
        metavar="BAG",
        help="also write the mission's recording, the rosbag2 (MCAP) folder BAG (it must not exist): every "
        "message the ROS system's nodes would publish, as run_mission.sh --record writes it",
    )
    run.set_defaults(func=command)
