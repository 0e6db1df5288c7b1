"""Benchmark of OLFO teammate estimation (issue: intermittent communication).

1. Planning time per vehicle-step of an OLFO agent (its Kalman filters, Markov predictors
   and the plan on the predicted team) at 50x50 with 4 and 16 vehicles on bursty,
   range-limited links. Target: <= 5 ms.
2. Search steps with 50 % bursty loss (Gilbert–Elliott, bursts of 5 steps) and a 15-cell
   range: naive and OLFO, without and with a resend window (each report repeats the
   sender's last W readings), and with a ground station repeating what it hears (its links
   reach the whole grid, as bursty), against perfect links, over the Monte Carlo
   configurations (random targets at 1v). Target: OLFO mean steps within 1.25x of perfect
   links.

With --out DIR writes DIR/olfo.json and DIR/olfo.md (committed: tests/bench/results).
Run: source ros2_ws/env.sh && python tests/bench/core/bench_olfo.py [--configs N] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

from uav_coop.comms.channels import CommsSpec, GilbertElliottSpec
from uav_coop.estimation.teammates import TeammateModel
from uav_coop.model import GroundSpec, Scenario
from uav_coop.scenario import border_team, load_scenario, parse_scenario, scenario_to_dict
from uav_coop.sim.mission import Deliveries, Mission, StepStart
from uav_coop.sim.runner import LocalTeam, Payload, fly
from uav_coop.studies import montecarlo as mc

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import add_out_argument, int_list, machine, positive, publish

BURSTY = GilbertElliottSpec(p_good_to_bad=0.2, p_bad_to_good=0.2, loss_good=0.0, loss_bad=1.0)
LOSSY = CommsSpec(range=15.0, gilbert_elliott=BURSTY)
TARGET_MS = 5.0
TARGET_RATIO = 1.25


def team(m: int) -> Scenario:
    doc = scenario_to_dict(load_scenario("default"))
    doc["vehicles"] = border_team(50, 50, m)
    doc["name"] = f"bench-olfo-{m}"
    return replace(parse_scenario(doc, "<bench>"), comms=LOSSY)


def planning_time(m: int, policy: str, steps: int = 60) -> dict:
    """The mission in process; only each agent's ``decide`` (with its view of the team) is
    timed (:attr:`uav_coop.sim.runner.LocalTeam.decide_seconds`)."""
    mission: Mission[Payload] = Mission(team(m))
    stale_counts: list[int] = []

    def count_stale(start: StepStart, got: Deliveries[Payload]) -> None:
        stale_counts.append(sum(1 for a in crew.agents for s in a.reception.values() if s.last_step < got.step))

    crew = LocalTeam(mission, teammates=TeammateModel(policy), observer=count_stale)
    fly(mission, crew, max_steps=steps)
    seconds, stale = crew.decide_seconds, sum(stale_counts)
    return {
        "vehicles": m,
        "policy": policy,
        "agent_steps": len(seconds),
        "ms_per_vehicle_step_mean": round(1e3 * statistics.fmean(seconds), 3),
        "ms_per_vehicle_step_median": round(1e3 * statistics.median(seconds), 3),
        "stale_teammates_per_agent_step": round(stale / max(len(seconds), 1), 2),
    }


#: A ground station at the grid's centre repeating what it hears; its links reach the whole
#: grid (36 cells) with the same bursty loss as the UAVs' (the built-in ``relay`` scenario).
STATION = GroundSpec((24, 24), CommsSpec(range=36.0, gilbert_elliott=BURSTY), repeat="freshest")
STATION_ONCE = replace(STATION, repeat="once")
#: The same station with links as short as the UAVs' (15 cells): the stricter reading.
STATION_SHORT = replace(STATION, comms=LOSSY)

#: (label, teammate policy, resend window, ground station): perfect links first, the yardstick.
VARIANTS: tuple[tuple[str, str, int, GroundSpec | None], ...] = (
    ("perfect links", "naive", 0, None),
    ("naive", "naive", 0, None),
    ("OLFO", "olfo", 0, None),
    ("naive, resend window 12", "naive", 12, None),
    ("OLFO, resend window 12", "olfo", 12, None),
    ("OLFO, resend window 50", "olfo", 50, None),
    ("OLFO, ground station repeating once, resend window 12", "olfo", 12, STATION_ONCE),
    ("naive, ground station, resend window 12", "naive", 12, STATION),
    ("OLFO, ground station, resend window 12", "olfo", 12, STATION),
    ("OLFO, ground station, resend window 50", "olfo", 50, STATION),
    ("OLFO, ground station with 15-cell links, resend window 12", "olfo", 12, STATION_SHORT),
    ("OLFO, ground station with 15-cell links, resend window 50", "olfo", 50, STATION_SHORT),
)


def _mission(args: tuple[str, int, int, int]) -> int:
    from uav_coop.sim.runner import run_mission

    planner, variant, index, seed = args
    _, policy, window, station = VARIANTS[variant]
    base = load_scenario("default")
    s = mc.configuration_scenario(base, mc.MonteCarloConfig(seed=seed), index, 1.0)
    s = replace(s, comms=CommsSpec() if variant == 0 else LOSSY, resend_window=window, ground=station)
    r = run_mission(s, planner, with_bounds=False, mode="agents", teammates=TeammateModel(policy))
    return r.steps if r.all_found else s.public.k_max


def search_steps(configs: int, seed: int, planners: list[str]) -> list[dict]:
    rows = []
    with ProcessPoolExecutor(2) as pool:
        for planner in planners:
            perfect = None
            for v, (label, policy, window, station) in enumerate(VARIANTS):
                t0 = time.perf_counter()
                steps = list(pool.map(_mission, [(planner, v, i, seed) for i in range(configs)]))
                mean = statistics.fmean(steps)
                perfect = mean if perfect is None else perfect
                olfo = policy == "olfo"
                rows.append(
                    {
                        "planner": planner,
                        "variant": label,
                        "teammates": policy,
                        "resend_window": window,
                        "ground_station": None if station is None else station.to_dict(),
                        "configs": configs,
                        "mean_steps": round(mean, 2),
                        "over_perfect": round(mean / perfect, 3),
                        "meets_target": (mean / perfect <= TARGET_RATIO) if olfo else None,
                    }
                )
                print(f"{planner} {label}: mean steps {mean:.1f} ({time.perf_counter() - t0:.1f} s)", flush=True)
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--configs", type=positive, default=50, help="target configurations (default 50)")
    parser.add_argument("--seed", type=int, default=0, help="the configurations' seed (default 0)")
    parser.add_argument("--teams", type=int_list, default=[4, 16], help="team sizes timed (default 4,16)")
    parser.add_argument("--timing-steps", type=positive, default=60, help="steps timed per team (default 60)")
    parser.add_argument(
        "--planners",
        type=lambda text: [p.strip() for p in text.split(",")],
        default=["ppp", "mppp"],
        help="planners of the search-steps table (default ppp,mppp)",
    )
    add_out_argument(parser, "olfo.json and olfo.md")
    args = parser.parse_args(argv)
    timing = []
    for m in args.teams:
        for policy in ("naive", "olfo"):
            row = planning_time(m, policy, args.timing_steps)
            row["target_ms"] = TARGET_MS if policy == "olfo" else None
            row["meets_target"] = row["ms_per_vehicle_step_mean"] <= TARGET_MS if policy == "olfo" else None
            timing.append(row)
            print(json.dumps(row), flush=True)
    steps = search_steps(args.configs, args.seed, args.planners)
    result = {
        "machine": machine(),
        "seed": args.seed,
        "configs": args.configs,
        "links": "range 15 cells, Gilbert-Elliott p_gb 0.2 p_bg 0.2 loss 0/1 (50 % loss, bursts of 5 steps)",
        "ground_station": "cell (25, 25); its links: range 36 cells, the same Gilbert-Elliott loss; "
        "repeats the freshest report of every UAV (unless it says once)",
        "planning": timing,
        "search": steps,
    }
    publish(result, "olfo", render, args.out)


def render(result: dict) -> str:
    timing, steps = result["planning"], result["search"]
    lines = [
        "# OLFO teammate estimation",
        "",
        f"Links: {result['links']}. Ground station (rows that name it): {result['ground_station']}. "
        "Planner MPPP for the timing.",
        "",
        "| vehicles | policy | ms per vehicle-step (mean) | median | stale teammates per agent-step | target | met |",
        "|---:|---|---:|---:|---:|---:|---|",
    ]
    for r in timing:
        target = "" if r["target_ms"] is None else f"≤ {r['target_ms']:g} ms"
        met = "" if r["meets_target"] is None else ("yes" if r["meets_target"] else "**no**")
        lines.append(
            f"| {r['vehicles']} | {r['policy']} | {r['ms_per_vehicle_step_mean']:.3f} "
            f"| {r['ms_per_vehicle_step_median']:.3f} | {r['stale_teammates_per_agent_step']} | {target} | {met} |"
        )
    lines += [
        "",
        f"Search steps over {result['configs']} random target configurations (1v, seed {result['seed']}); a mission "
        "that misses a target counts k_max.",
        "",
        "| planner | links and policy | mean steps | ÷ perfect links | target | met |",
        "|---|---|---:|---:|---:|---|",
    ]
    for r in steps:
        target = f"≤ {TARGET_RATIO:g}" if r["meets_target"] is not None else ""
        met = "" if r["meets_target"] is None else ("yes" if r["meets_target"] else "**no**")
        lines.append(
            f"| {r['planner'].upper()} | {r['variant']} | {r['mean_steps']:.1f} | {r['over_perfect']:.3f} "
            f"| {target} | {met} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
