"""``uavcoop check``: validate a scenario file and describe it (the scripts ask it questions)."""

from __future__ import annotations

import argparse

from uav_coop.cli.common import UsageError
from uav_coop.model import Scenario
from uav_coop.scenario import BUILTIN_SCENARIOS, load_scenario
from uav_coop.search.planners import available_planners


def describe(scenario: Scenario) -> str:
    """One line: the grid, team, targets, horizon, planner, links, station and transit."""
    pub = scenario.public
    ground = scenario.ground
    station = (
        ""
        if ground is None
        else f", ground station at ({ground.cell[0] + 1}, {ground.cell[1] + 1}) with links {ground.comms.describe()}"
    )
    return (
        f"scenario {pub.name} ({scenario.source}): {pub.width}x{pub.height} grid, {len(pub.vehicles)} vehicles, "
        f"{pub.n_targets} targets, k_max {pub.k_max}, planner {scenario.planner}, "
        f"links {scenario.comms.describe()}{station}, teammates {scenario.teammates.policy}"
        f"{_transit_summary(scenario)}: valid"
    )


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


def answer(scenario: Scenario, args: argparse.Namespace) -> str:
    """The description, or the answers asked for, one a line in the order vehicles, ground,
    ground node: a script asks every question of one scenario in one call."""
    lines = []
    if args.vehicles:
        lines.append(str(len(scenario.public.vehicles)))
    if args.ground:
        lines.append("yes" if scenario.ground is not None else "no")
    if args.ground_node:
        lines.append("yes" if scenario.ground is not None or scenario.transit is not None else "no")
    return "\n".join(lines) if lines else describe(scenario)


def command(args: argparse.Namespace) -> int:
    if args.planner is not None and args.planner not in available_planners():
        raise UsageError(f"--planner: unknown planner {args.planner!r} (available: {', '.join(available_planners())})")
    print(answer(load_scenario(args.scenario), args))
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    chk = sub.add_parser("check", help="validate a scenario file (exit 2 naming the problem)")
    chk.add_argument("scenario", help=f"scenario file (YAML) or built-in name ({', '.join(BUILTIN_SCENARIOS)})")
    chk.add_argument(
        "--vehicles",
        action="store_true",
        help="print only the number of vehicles (with --ground and --ground-node: one answer a line, in that order)",
    )
    chk.add_argument("--ground", action="store_true", help="print only whether it has a ground station (yes/no)")
    chk.add_argument(
        "--ground-node",
        action="store_true",
        help="print only whether the ROS system needs the ground node (yes/no): for a ground station, or to "
        "plan a transit's reference paths",
    )
    chk.add_argument(
        "--planner",
        metavar="NAME",
        help="also check that NAME is a registered planner (exit 2 naming the available ones)",
    )
    chk.set_defaults(func=command)
