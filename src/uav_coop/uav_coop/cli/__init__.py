"""The ``uavcoop`` command: one mission, a transit, the Monte Carlo studies, scenario checks
and result reports, in process (no ROS). One module per subcommand; each keeps what it
computes apart from the lines it prints.

User mistakes (a bad scenario, option or planner name) print one clear message and exit
with status 2; nothing is written in that case.
"""

from __future__ import annotations

import argparse
import os
import sys

from uav_coop import __version__
from uav_coop.cli import animate, bag, check, montecarlo, planners, report, run, transit
from uav_coop.cli.common import EXIT_USAGE, UsageError, load_plugins
from uav_coop.outputs import OutputError
from uav_coop.scenario import ScenarioError
from uav_coop.search.planners import PlannerOptionError
from uav_coop.studies.sweep import SweepError

__all__ = ["EXIT_USAGE", "UsageError", "build_parser", "main"]

SUBCOMMANDS = (run, montecarlo, transit, check, report, planners, bag, animate)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="uavcoop",
        description="Cooperative multi-UAV search (seed 001: PPP, MPPP, exhaustive search) and path planning "
        "under intermittent communication (seed 000), in process. Scenarios use the paper's 1-based cell "
        "coordinates. `uavcoop COMMAND --help` says more.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument(
        "--plugin",
        action="append",
        default=[],
        metavar="MODULE",
        help="import MODULE first (it may register planners with uav_coop.search.planners."
        "register_planner); repeatable",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in SUBCOMMANDS:
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        load_plugins(args.plugin)
        return int(args.func(args))
    except ScenarioError as exc:
        print(f"uavcoop: {exc}", file=sys.stderr)
    except (UsageError, PlannerOptionError, KeyError, OutputError, SweepError) as exc:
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
