"""The seed 000 experiment on the transit mission: the same crossing under various
communication ranges and loss levels, naive vs OLFO teammates, with the pop-up news either
everybody's at once (no station) or carried by a ground station over lossy links (its
links reach ``STATION_RANGE`` cells with the UAV links' loss; it sits at the west edge's
middle). Metrics per configuration: team survival, mean arrival step, closest approach
between UAVs, turn-limit violations, whether the pop-up was avoided, and with a station
the steps from its replan to the UAVs taking it.

Loss is Gilbert–Elliott (bursty); a lossy configuration is flown with ``seeds`` channel
seeds, a loss-free one once (range alone draws nothing).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from typing import Any

from uav_coop.comms.channels import CommsSpec, GilbertElliottSpec
from uav_coop.model import Scenario
from uav_coop.scenario import load_scenario


def bursty(mean_loss: float, burst_steps: float = 5.0) -> GilbertElliottSpec | None:
    """A Gilbert–Elliott channel that loses everything in its bad state, with mean loss
    ``mean_loss`` and bad bursts of ``burst_steps`` on average (``None`` for no loss)."""
    if mean_loss <= 0:
        return None
    p_bg = 1.0 / burst_steps
    return GilbertElliottSpec(p_good_to_bad=p_bg * mean_loss / (1 - mean_loss), p_bad_to_good=p_bg, loss_bad=1.0)


#: How far the ground station's links reach (cells): farther than the UAVs' radios.
STATION_RANGE = 40.0


@dataclass(frozen=True)
class TransitStudyConfig:
    ranges: tuple[float, ...] = (5.0, 10.0, 15.0, 25.0, math.inf)
    losses: tuple[float, ...] = (0.0, 0.5)
    policies: tuple[str, ...] = ("naive", "olfo")
    seeds: int = 10
    scenario: str = "transit"
    stations: tuple[bool, ...] = (False, True)  # without / with a ground station


def _fly(args: tuple[Scenario, float, float, str, int, bool]) -> dict[str, Any]:
    from uav_coop.model import GroundSpec
    from uav_coop.sim.runner import run_transit

    scenario, radius, loss, policy, seed, station = args
    comms = CommsSpec(range=radius, gilbert_elliott=bursty(loss))
    scenario = replace(scenario, seed=seed)
    if station:
        cell = (0, scenario.public.height // 2)
        link = CommsSpec(range=STATION_RANGE, gilbert_elliott=bursty(loss))
        scenario = replace(scenario, ground=GroundSpec(cell=cell, comms=link))
    result = run_transit(scenario, comms=comms, teammates=policy)
    arrivals = [s for s in result.arrival_step if s is not None]
    replanned = result.popup.get("replanned_step")
    delays = [a - replanned for a in result.popup.get("adopted_step", []) if a is not None and replanned is not None]
    return {
        "range": radius,
        "loss": loss,
        "teammates": policy,
        "station": station,
        "seed": seed,
        "adoption_delay": statistics.fmean(delays) if station and delays else None,
        "team_survival": result.team_survival,
        "all_arrived": all(result.arrived),
        "mean_arrival": statistics.fmean(arrivals) if arrivals else None,
        "min_separation": result.min_separation,
        "turn_violations": result.turn_violations,
        "popup_avoided": bool(result.popup.get("avoided", False)),
        "delivered": result.messages.get("delivered", 0),
    }


def run_study(config: TransitStudyConfig, workers: int = 2) -> list[dict[str, Any]]:
    base = load_scenario(config.scenario)
    if base.transit is None:
        raise ValueError(f"scenario {config.scenario} has no transit: section")
    jobs = [
        (base, r, loss, policy, seed, station)
        for station in config.stations
        for r in config.ranges
        for loss in config.losses
        for policy in config.policies
        for seed in (range(config.seeds) if loss > 0 else range(1))
    ]
    with ProcessPoolExecutor(max(1, workers)) as pool:
        return list(pool.map(_fly, jobs))


def summarise(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    groups: dict[tuple[bool, float, float, str], list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["station"], row["range"], row["loss"], row["teammates"]), []).append(row)
    out = []
    for (station, radius, loss, policy), items in groups.items():
        arrivals = [r["mean_arrival"] for r in items if r["mean_arrival"] is not None]
        delays = [r["adoption_delay"] for r in items if r["adoption_delay"] is not None]
        out.append(
            {
                "station": station,
                "range": radius,
                "loss": loss,
                "teammates": policy,
                "runs": len(items),
                "adoption_delay_mean": round(statistics.fmean(delays), 2) if delays else None,
                "team_survival_mean": round(statistics.fmean(r["team_survival"] for r in items), 4),
                "arrived_share": round(statistics.fmean(1.0 if r["all_arrived"] else 0.0 for r in items), 3),
                "mean_arrival": round(statistics.fmean(arrivals), 1) if arrivals else None,
                "min_separation_mean": round(statistics.fmean(r["min_separation"] for r in items), 3),
                "min_separation_worst": round(min(r["min_separation"] for r in items), 3),
                "turn_violations": sum(r["turn_violations"] for r in items),
                "popup_avoided_share": round(statistics.fmean(1.0 if r["popup_avoided"] else 0.0 for r in items), 3),
            }
        )
    return out


def _range_label(radius: float | None) -> str:
    # None: an unlimited range as the results' JSON spells it.
    return "∞" if radius is None or math.isinf(radius) else f"{radius:g}"


def summary_markdown(summary: Sequence[dict[str, Any]]) -> str:
    lines = [
        "| pop-up news | range | loss | teammates | runs | team survival | all arrived | mean arrival step "
        "| closest approach (mean / worst) | turn violations | pop-up avoided | replan → taken (steps, mean) |",
        "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in summary:
        delay = "—" if s["adoption_delay_mean"] is None else f"{s['adoption_delay_mean']:.1f}"
        lines.append(
            f"| {'station' if s['station'] else 'global'} | {_range_label(s['range'])} | {100 * s['loss']:.0f} % "
            f"| {s['teammates']} | {s['runs']} "
            f"| {s['team_survival_mean']:.3f} | {100 * s['arrived_share']:.0f} % | {s['mean_arrival']} "
            f"| {s['min_separation_mean']:.2f} / {s['min_separation_worst']:.2f} | {s['turn_violations']} "
            f"| {100 * s['popup_avoided_share']:.0f} % | {delay} |"
        )
    return "\n".join(lines) + "\n"
