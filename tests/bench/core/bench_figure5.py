"""The paper's Figure 5 (seed 001): the default scenario flown by each planner, in process,
beside the paper's step counts and the physical lower bounds.

Rows: MPPP, PPP and ES with the default vehicle-to-merit assignment (nearest), and MPPP and
PPP with the paper's notation read literally (``assignment=fixed``: vehicle i takes merit
function i). Deterministic: the same figures on every machine.

With --out DIR writes DIR/figure5.{json,md} (committed: tests/bench/results).
Run: source ros2_ws/env.sh && python tests/bench/core/bench_figure5.py [--out DIR]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from uav_coop.scenario import load_scenario
from uav_coop.sim.runner import run_mission

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import add_out_argument, machine, publish

#: (planner, planner options, the paper's steps to find all three targets; None: not given).
ROWS: tuple[tuple[str, dict[str, Any], int | None], ...] = (
    ("mppp", {}, 79),
    ("ppp", {}, 139),
    ("es", {}, None),
    ("mppp", {"assignment": "fixed"}, None),
    ("ppp", {"assignment": "fixed"}, None),
)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="default", help="scenario name or file (default: default)")
    add_out_argument(parser, "figure5.json and figure5.md")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    rows = []
    for planner, options, paper in ROWS:
        result = run_mission(scenario, planner, options, mode="shared")
        rows.append(
            {
                "planner": planner,
                "options": options,
                "paper_steps": paper,
                "steps": result.steps,
                "all_found": result.all_found,
                "credits": result.credits,
                "max_credits": result.max_credits,
                "bounds": result.bounds,
            }
        )
    publish(
        {"machine": machine(), "scenario": scenario.name, "k_max": scenario.public.k_max, "rows": rows},
        "figure5",
        render,
        args.out,
    )


def render(doc: dict[str, Any]) -> str:
    lines = [
        "# Figure 5: the default scenario",
        "",
        f"Scenario `{doc['scenario']}`, k_max {doc['k_max']}; steps until every target is found "
        "(k_max if one never is).",
        "",
        "| planner | assignment | paper | uav_coop | all found | credits |",
        "|---|---|---:|---:|---|---:|",
    ]
    for r in doc["rows"]:
        paper = "—" if r["paper_steps"] is None else str(r["paper_steps"])
        assignment = "—" if r["planner"] == "es" else r["options"].get("assignment", "nearest")  # ES assigns blocks
        lines.append(
            f"| {r['planner'].upper()} | {assignment} | {paper} | {r['steps']} "
            f"| {'yes' if r['all_found'] else 'no'} | {r['credits']}/{r['max_credits']} |"
        )
    bounds = doc["rows"][0]["bounds"]
    lines += [
        "",
        f"Lower bounds: oracle makespan {bounds['oracle_makespan']} steps (no planner can beat it), "
        f"coverage bound {bounds['coverage_bound']:.3f} ({bounds['coverage_distribution']}).",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
