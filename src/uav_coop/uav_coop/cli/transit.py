"""``uavcoop transit``: a scenario's transit phase alone (seed 000 §4)."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from typing import Any

from uav_coop.cli.common import UsageError, seed
from uav_coop.outputs import out_lock, prepare_out, write_text
from uav_coop.scenario import BUILTIN_SCENARIOS, load_scenario

TRANSIT_FORMAT = "uav_coop.transit/1"


def transit_lines(doc: dict[str, Any], source: str) -> list[str]:
    """The summary of a ``transit.json`` document."""
    lines = [f"scenario {doc['scenario']} ({source}), transit, seed {doc['seed']}"]
    for k, arrived in enumerate(doc["arrived"]):
        when = f"arrived at step {doc['arrival_step'][k]}" if arrived else "did not arrive"
        lines.append(f"  UAV {k}: {when}, flew {doc['path_length'][k]:.1f} cells, survival {doc['survival'][k]:.3f}")
    lines.append(
        f"  team survival {doc['team_survival']:.3f}; closest approach {doc['min_separation']:.2f} cells; "
        f"turn-limit violations {doc['turn_violations']}"
    )
    popup = doc["popup"]
    if popup["scheduled"]:
        seen = popup["detected_step"]
        state = "never detected" if seen is None else f"detected at step {seen} by UAV {popup['detected_by']}"
        lines.append(
            f"  pop-up at step {popup['appears_step']}: {state}; avoided: {'yes' if popup['avoided'] else 'no'}; "
            f"replan {doc['timing']['replan_ms']:.1f} ms"
        )
    return lines


def command(args: argparse.Namespace) -> int:
    from uav_coop.sim.runner import run_transit
    from uav_coop.studies.plots import transit_plot

    scenario = load_scenario(args.scenario)
    if scenario.transit is None:
        raise UsageError(f"scenario {scenario.name} ({scenario.source}) has no transit: section")
    if args.seed is not None:
        scenario = replace(scenario, seed=args.seed)
    out = prepare_out(args.out)
    with out_lock(out):
        result = run_transit(scenario)
        doc = {"format": TRANSIT_FORMAT, "scenario": scenario.name, "seed": scenario.seed, **result.to_dict()}
        write_text(out / "transit.json", json.dumps(doc, indent=1) + "\n")
        written = [out / "transit.json"]
        if not args.no_plot:
            written.append(transit_plot(scenario, result, out / "transit.png"))
    for line in transit_lines(json.loads(json.dumps(doc)), str(scenario.source)):
        print(line)
    for path in written:
        print(f"  wrote {path}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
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
    tr.add_argument("--seed", type=seed, help="override the scenario's seed (sensing errors)")
    tr.add_argument("--out", default="out/transit", help="output folder (default out/transit)")
    tr.add_argument("--no-plot", action="store_true", help="skip transit.png")
    tr.set_defaults(func=command)
