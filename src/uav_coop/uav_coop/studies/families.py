"""Named families of search missions, and seed sets kept apart for tuning and for judging.

A *family* fixes what a Monte Carlo configuration does not draw: the grid, the team and where
it starts, the number of targets, the peak width and the links. Each configuration of the
study (:mod:`uav_coop.studies.montecarlo`) then draws the peak centres and target directions
of that family, and every level places the targets ``u`` widths from their peaks. ``k_max``
is the exhaustive-search horizon of the family's grid and team (the scenario default), or a
multiple of it (``k_max_factor``).

The seed sets are named apart: ``tune`` is where a planner's options may be chosen, ``test``
is where they are judged, and no configuration is in both (different seeds of
``numpy.random.default_rng``). The committed study (``tests/bench/core/bench_families.py``)
is the test set; ``horizon``'s defaults were chosen on seed 0 of ``paper``, which is in
neither.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from uav_coop.model import Scenario, to_paper
from uav_coop.scenario import border_team, parse_scenario
from uav_coop.search.kinematics import Cell, quantize_heading
from uav_coop.search.planners import es_horizon

#: The seed of every random choice of each set (see the module docstring).
SEED_SETS: dict[str, int] = {"tune": 1, "test": 2}
#: The uncertainty levels of a family study: near, mid and far from the peaks.
FAMILY_LEVELS: tuple[float, ...] = (0.5, 1.5, 3.0)
#: The lossy links: seed 000's bursty loss (50 % on average, bursts of 5 steps) within 15 cells,
#: teammates predicted between reports (OLFO), as in the ``lossy`` scenario.
LOSSY_COMMS: dict[str, Any] = {
    "range": 15,
    "gilbert_elliott": {"p_good_to_bad": 0.2, "p_bad_to_good": 0.2, "loss_good": 0.0, "loss_bad": 1.0},
}


@dataclass(frozen=True)
class Family:
    """One family of missions. ``starts``: ``spread`` (evenly along the border, facing the
    centre) or ``shared`` (side by side in the corner at (1, 1)); ``comms``: ``perfect`` or
    ``lossy`` (:data:`LOSSY_COMMS`, OLFO teammates; each UAV plans on its own view)."""

    name: str
    width: int
    height: int
    vehicles: int
    targets: int
    peak_width: float
    starts: str = "spread"
    comms: str = "perfect"
    description: str = ""
    #: k_max as a multiple of the exhaustive-search horizon (1: the scenario default).
    k_max_factor: float = 1.0

    @property
    def min_separation(self) -> float:
        """Peak centres at least four widths apart, less where the grid has no room for that."""
        room = math.sqrt(self.width * self.height / self.targets) / 1.5
        return min(4.0 * self.peak_width, room)


FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        Family("paper", 50, 50, 4, 3, 4.0, description="seed 001's Figure 6: 50x50, 4 UAVs at the corners, 3 targets"),
        Family("small", 30, 30, 4, 3, 4.0, description="a 30x30 grid: the same team and prior on a third of the area"),
        Family("oblong", 80, 30, 4, 3, 4.0, description="a non-square 80x30 grid"),
        Family("big", 100, 60, 8, 4, 5.0, description="100x60, 8 UAVs along the border, 4 targets of width 5"),
        Family("solo", 20, 20, 1, 1, 3.0, description="one UAV, one target on a 20x20 grid"),
        Family("pair", 40, 24, 2, 2, 3.0, description="two UAVs, two targets on a 40x24 grid"),
        Family("crowd", 40, 40, 6, 6, 3.0, description="six UAVs, six targets on a 40x40 grid"),
        Family("broad", 50, 50, 4, 3, 6.0, description="the paper's setup with peaks of width 6"),
        Family("shared", 50, 50, 4, 3, 4.0, starts="shared", description="all 4 UAVs start side by side in one corner"),
        Family("lossy", 50, 50, 4, 3, 4.0, comms="lossy", description="the paper's setup on lossy links, own views"),
        Family("roomy", 50, 50, 4, 3, 4.0, k_max_factor=1.5, description="the paper's setup with 1.5 times ES's k_max"),
    )
}


def _shared_starts(family: Family) -> list[dict[str, Any]]:
    """Side by side from the corner at (1, 1), facing the grid centre."""
    cells: list[Cell] = [(x, y) for d in range(family.width + family.height) for x in range(d + 1) for y in [d - x]]
    cells = [c for c in cells if c[0] < family.width and c[1] < family.height][: family.vehicles]
    centre = ((family.width - 1) / 2, (family.height - 1) / 2)
    return [{"start": to_paper(c), "heading": 45 * quantize_heading(centre[0] - c[0], centre[1] - c[1])} for c in cells]


def family_scenario(family: Family) -> Scenario:
    """The family's base scenario: its grid, team, links and peaks (centres and targets are
    placeholders that every Monte Carlo configuration replaces)."""
    heights = [max(family.targets - i, 1) for i in range(family.targets)]
    spots = [
        (1 + (i * family.width) // family.targets, 1 + (i * family.height) // family.targets)
        for i in range(family.targets)
    ]
    doc: dict[str, Any] = {
        "name": f"family-{family.name}",
        "description": family.description,
        "grid": {"width": family.width, "height": family.height},
        "vehicles": border_team(family.width, family.height, family.vehicles)
        if family.starts == "spread"
        else _shared_starts(family),
        "prior": {
            "peaks": [
                {"centre": list(c), "height": h, "width": family.peak_width}
                for c, h in zip(spots, heights, strict=True)
            ]
        },
        "targets": [
            {"cell": list(c), "priority": h, "peak": i} for i, (c, h) in enumerate(zip(spots, heights, strict=True))
        ],
    }
    if family.k_max_factor != 1.0:
        doc["k_max"] = round(family.k_max_factor * es_horizon(family.width, family.height, family.vehicles))
    if family.comms == "lossy":
        doc["comms"] = LOSSY_COMMS
        doc["teammates"] = {"policy": "olfo"}
    return parse_scenario(doc, f"<family {family.name}>")


def parse_families(text: str) -> tuple[Family, ...]:
    """``NAME,NAME`` or ``all``; raises ``ValueError`` naming an unknown family."""
    names = [n.strip().lower() for n in text.split(",") if n.strip()]
    if names == ["all"]:
        return tuple(FAMILIES.values())
    unknown = [n for n in names if n not in FAMILIES]
    if unknown or not names:
        raise ValueError(
            f"--family: unknown {', '.join(unknown) or '(none given)'} (families: {', '.join(FAMILIES)}, or all)"
        )
    return tuple(FAMILIES[n] for n in dict.fromkeys(names))


def family_rows(
    family: Family, summary: Sequence[dict[str, Any]], comparisons: Sequence[dict[str, Any]], against: Sequence[str]
) -> list[dict[str, Any]]:
    """One entry per planner and level: detection (Wilson 95 %), mean steps, ÷ oracle, and
    for each planner of ``against`` the paired mean difference and Wilcoxon / McNemar p."""
    out = []
    for s in summary:
        entry: dict[str, Any] = {
            "family": family.name,
            "planner": s["planner"],
            "level": s["level"],
            "runs": s["runs"],
            "detection": s["detection_probability"],
            "detection_ci95": s["detection_ci95"],
            "mean_steps": round(s["mean_steps"], 2),
            "steps_over_oracle": round(s["steps_over_oracle"], 3),
            "versus": {},
        }
        for c in comparisons:
            if c["level"] != s["level"]:
                continue
            for other in against:
                if other == s["planner"]:
                    continue
                if (c["a"], c["b"]) == (s["planner"], other):
                    sign = 1.0
                elif (c["b"], c["a"]) == (s["planner"], other):
                    sign = -1.0
                else:
                    continue
                entry["versus"][other] = {
                    "mean_step_difference": round(sign * c["mean_step_difference"], 2) + 0.0,
                    "wilcoxon_p": c["wilcoxon_p"],
                    "only_this_found_all": c["a_only"] if sign > 0 else c["b_only"],
                    "only_other_found_all": c["b_only"] if sign > 0 else c["a_only"],
                    "mcnemar_p": c["mcnemar_p"],
                }
        out.append(entry)
    return out


def _p(value: float) -> str:
    return "< 0.001" if value < 0.001 else f"{value:.3f}"


def families_markdown(rows: Sequence[dict[str, Any]], against: Sequence[str], alpha: float = 0.01) -> str:
    """The table of :func:`family_rows` entries: one line per family, level and planner."""
    head = "| family | u | planner | detection | 95 % | mean steps | ÷ oracle |"
    rule = "|---|---:|---|---:|---:|---:|---:|"
    for other in against:
        head += f" vs {other.upper()} (steps, p) |"
        rule += "---:|"
    lines = [head, rule]
    for r in rows:
        lo, hi = r["detection_ci95"]
        line = (
            f"| {r['family']} | {r['level']:g} | {r['planner'].upper()} | {100 * r['detection']:.1f} % "
            f"| {100 * lo:.0f}–{100 * hi:.0f} % | {r['mean_steps']:.1f} | {r['steps_over_oracle']:.2f} |"
        )
        for other in against:
            v = r["versus"].get(other)
            if v is None:
                line += " |"
                continue
            mark = "**" if v["wilcoxon_p"] < alpha else ""
            line += f" {mark}{v['mean_step_difference']:+.1f}{mark}, {_p(v['wilcoxon_p'])} |"
        lines.append(line)
    lines.append("")
    lines.append(
        f"Step differences are this planner's mean minus the other's on the same configurations (negative: "
        f"faster); bold where the paired Wilcoxon test tells them apart (p < {alpha:g})."
    )
    return "\n".join(lines) + "\n"
