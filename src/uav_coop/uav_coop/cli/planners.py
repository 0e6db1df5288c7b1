"""``uavcoop planners``: the registered planners, one line each."""

from __future__ import annotations

import argparse

from uav_coop.search.planners import available_planners, planner_description


def planner_lines() -> list[str]:
    return [f"{name:8s} {planner_description(name)}".rstrip() for name in available_planners()]


def command(args: argparse.Namespace) -> int:
    for line in planner_lines():
        print(line)
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    lst = sub.add_parser("planners", help="list the registered planners (with --plugin: yours too)")
    lst.set_defaults(func=command)
