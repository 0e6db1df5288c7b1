"""``uavcoop report``, and the summary lines every command prints for a mission: built from
a results document (``results.json`` as a dict) alone, so that `uavcoop run`, `uavcoop report`
and `run_mission.sh` print the same summary and the docs can render it from a committed file."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from uav_coop.cli.common import UsageError
from uav_coop.model import Scenario
from uav_coop.scenario import load_scenario
from uav_coop.sim.results import RESULTS_FORMAT


def transit_lines(doc: dict[str, Any]) -> list[str]:
    """The transit (ingress) phase of a results document, in a few lines."""
    arrived = sum(doc["arrived"])
    rate = doc.get("timing", {}).get("steps_per_s")
    lines = [
        f"  transit: {doc['steps']} steps, {arrived}/{len(doc['arrived'])} arrived, team survival "
        f"{doc['team_survival']:.3f} (per UAV {', '.join(f'{s:.3f}' for s in doc['survival'])}), closest "
        f"approach {doc['min_separation']:.2f} cells, turn-limit violations {doc['turn_violations']}"
        + (f"; {rate:.1f} steps/s" if rate else "")
    ]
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
        lines.append(
            f"  pop-up threat at step {popup['appears_step']}: {state}{when}{took}; avoided: "
            f"{'yes' if popup['avoided'] else 'no'}"
        )
    lines.append("  search (steps count from the ingress points):")
    return lines


def mission_summary_lines(doc: dict[str, Any], source: str | None = None, targets: bool = False) -> list[str]:
    """A mission's summary from its results document: the scenario, the transit if any, steps,
    targets and credits, the radio's totals, lost UAVs, the lower bounds and the timing.
    ``targets``: one line per target too. ``source``: where the scenario came from."""
    found = [t for t in doc["targets"] if t["found_step"] is not None]
    where = f" ({source})" if source else ""
    lines = [
        f"scenario {doc['scenario']}{where}, planner {doc['planner'].upper()}, seed {doc['seed']}, "
        f"teammates {doc.get('teammates', 'naive')}"
    ]
    partial = doc.get("partial")
    if partial:
        lines.append(
            f"  PARTIAL: the mission was stopped ({partial.get('reason')}) in its {partial.get('phase')} phase"
            f" at step {partial.get('step')}; what it had is below"
        )
    if doc.get("transit"):
        lines += transit_lines(doc["transit"])
    lines.append(
        f"  steps {doc['steps']} of k_max {doc['k_max']}; targets found {len(found)}/{len(doc['targets'])}; "
        f"credits {doc['credits']}/{doc['max_credits']}"
    )
    if targets:
        for t in doc["targets"]:
            when = f"step {t['found_step']} by UAV {t['found_by']}" if t["found_step"] is not None else "not found"
            lines.append(f"  target {t['id']} (priority {t['priority']}) at {tuple(t['cell'])}: {when}")
    messages = doc.get("messages") or {}
    totals = messages.get("totals")
    if totals:
        dropped = {k[len("dropped_") :]: v for k, v in totals.items() if k.startswith("dropped_")}
        lines.append(
            f"  messages sent {totals['sent']}, delivered {totals['delivered']}, dropped "
            + ", ".join(f"{v} ({k})" for k, v in dropped.items())
        )
    if messages.get("lost_uavs"):
        lines.append(f"  lost UAVs: {messages['lost_uavs']}")
    bounds = doc.get("bounds") or {}
    if bounds.get("oracle_makespan") is not None:
        lines.append(
            f"  lower bounds: oracle makespan {bounds['oracle_makespan']}, coverage bound {bounds['coverage_bound']} "
            f"({bounds.get('coverage_distribution', 'prior')} distribution)"
        )
    timing = doc.get("timing") or {}
    if "planner_ms_per_vehicle_step_mean" in timing:
        lines.append(f"  planner {timing['planner_ms_per_vehicle_step_mean']:.3f} ms per vehicle-step")
    if "wall_s" in timing:
        lines.append(pace_line(timing))
    return lines


def pace_line(timing: dict[str, Any]) -> str:
    """Wall time and rate of the steps; when the mission took noticeably longer than its steps
    (a paced run: the driver waited between steps), both the elapsed time with its rate and
    the compute-only rate."""
    steps, wall = timing["steps"], timing["wall_s"]
    elapsed = timing.get("elapsed_s", 0.0)
    if elapsed > 1.2 * wall + 0.05 and elapsed > 0:
        return (
            f"  wall {elapsed:.2f} s for {steps} steps, paced: {steps / elapsed:.1f} steps/s; "
            f"computing alone {wall:.2f} s: {timing['steps_per_s']:.1f} steps/s"
        )
    return f"  wall {wall:.2f} s for {steps} steps: {timing['steps_per_s']:.1f} steps/s"


def read_results(path: Path) -> dict[str, Any]:
    """A results file, or a :class:`UsageError` saying why it is not one."""
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise UsageError(f"{path}: no such results file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UsageError(f"{path}: not a results file ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") not in ("uav_coop.results/1", RESULTS_FORMAT):
        raise UsageError(f"{path}: not a uav_coop results file (no format {RESULTS_FORMAT})")
    if "planner" not in doc and "algorithm" in doc:  # format 1 named the planner "algorithm"
        doc["planner"] = doc["algorithm"]
    return doc


def plots(scenario: Scenario, doc: dict[str, Any], out: Path) -> list[Path]:
    """``trajectories.png`` (and ``transit.png`` for an ingress) of a results document."""
    from uav_coop.sim.results import MissionResult
    from uav_coop.studies.plots import trajectory_plot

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
    written = []
    search = scenario
    if scenario.transit is not None and doc.get("transit"):
        from uav_coop.sim.mission import search_scenario

        search = search_scenario(scenario)
        written.append(transit_plot(scenario, doc["transit"], out / "transit.png"))
    written.append(trajectory_plot(search, result, out / "trajectories.png"))
    return written


def transit_plot(scenario: Scenario, transit: dict[str, Any], path: Path) -> Path:
    from uav_coop.sim.transit.result import TransitResult
    from uav_coop.studies import plots

    return plots.transit_plot(scenario, TransitResult.from_dict(transit), path)


def command(args: argparse.Namespace) -> int:
    path = Path(args.results)
    doc = read_results(path)
    for line in mission_summary_lines(doc):
        print(line)
    if args.scenario:
        scenario = load_scenario(args.scenario)
        for written in plots(scenario, doc, Path(args.out) if args.out else path.parent):
            print(f"  wrote {written}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    rep = sub.add_parser(
        "report",
        help="summarise a results.json (and plot it)",
        description="Print the summary of a mission's results.json; with --scenario also write "
        "the trajectory plot over the prior map.",
    )
    rep.add_argument("results", help="a results.json written by `uavcoop run` or the world node")
    rep.add_argument("--scenario", help="the mission's scenario, for the plot")
    rep.add_argument("--out", help="folder for trajectories.png (default: beside results.json)")
    rep.set_defaults(func=command)
