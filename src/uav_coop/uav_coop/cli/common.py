"""What the subcommands share: the usage-error type, argument types and option parsing."""

from __future__ import annotations

import argparse
import importlib
import json
import math
from typing import Any

from uav_coop.search.planners import available_planners

EXIT_USAGE = 2


class UsageError(Exception):
    """A user mistake: reported as one line, exit status 2."""


def seed(text: str) -> int:
    """argparse type of every ``--seed``: a non-negative integer written in decimal digits,
    as in scenario files (``1x``, ``-1``, ``1.5`` and ``1e3`` are refused)."""
    stripped = text.strip()
    if not stripped.isdigit() or not stripped.isascii():
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {text!r}")
    return int(stripped)


def positive_int(text: str) -> int:
    """argparse type of a count (``--workers``, a benchmark's sizes): an integer of at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


workers = positive_int


def parse_option(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` with VALUE read as JSON when it parses (``3``, ``true``), else a string."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise UsageError(f"--option: expected KEY=VALUE, got {text!r}")
    try:
        parsed = json.loads(value)
    except json.JSONDecodeError:
        parsed = value
    return key, parsed


def parse_numbers(text: str, flag: str) -> tuple[float, ...]:
    """Comma-separated numbers; ``inf`` or ``unlimited`` is an unlimited range."""
    try:
        values = tuple(
            math.inf if x.strip().lower() in ("inf", "unlimited") else float(x) for x in text.split(",") if x.strip()
        )
    except ValueError:
        raise UsageError(f"{flag}: expected comma-separated numbers (inf: unlimited), got {text!r}") from None
    if not values:
        raise UsageError(f"{flag}: expected at least one number")
    if any(math.isnan(v) for v in values):
        raise UsageError(f"{flag}: nan is not a number here, got {text!r}")
    return values


def check_planner(name: str) -> str:
    planner = name.lower()
    if planner not in available_planners():
        raise UsageError(f"--planner: unknown planner {planner!r} (available: {', '.join(available_planners())})")
    return planner


def load_plugins(modules: list[str]) -> None:
    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError as exc:
            raise UsageError(f"--plugin {name}: cannot import it ({exc})") from None
