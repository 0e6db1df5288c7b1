"""Benchmark of OLFO teammate estimation (issue: intermittent communication).

1. Planning time per vehicle-step of an OLFO agent (its Kalman filters, Markov predictors
   and the plan on the predicted team) at 50x50 with 4 and 16 vehicles on bursty,
   range-limited links. Target: <= 5 ms.
2. Search steps with 50 % bursty loss (Gilbert–Elliott, bursts of 5 steps) and a 15-cell
   range: naive and OLFO against perfect links, over the Monte Carlo configurations (random
   targets at 1v). Target: OLFO mean steps within 1.25x of perfect links.

Writes results/olfo.json and results/olfo.md.
Run: ros2_ws/.venv/bin/python src/uav_coop/bench/bench_olfo.py [--configs N]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

from uav_coop.comms.channels import CommsSpec, GilbertElliottSpec
from uav_coop.estimation.teammates import TeammateModel
from uav_coop.scenario import Scenario, border_team, load_scenario, parse_scenario, scenario_to_dict
from uav_coop.sim.agent import Agent
from uav_coop.sim.relay import Relay
from uav_coop.sim.world import World
from uav_coop.studies import montecarlo as mc

HERE = Path(__file__).resolve().parent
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
    """Agents by hand so that only ``decide`` (with its view of the team) is timed."""
    scenario = team(m)
    pub = scenario.public
    agents = [Agent(pub, i, "mppp", {}, TeammateModel(policy)) for i in range(m)]
    relay: Relay[object] = Relay(scenario.comms, scenario.seed, m)
    world = World(pub, scenario.truth)
    seconds, stale = [], 0
    for _ in range(steps):
        readings = world.sense()
        if world.all_found:
            break
        positions = {v: s.cell for v, s in world.states.items()}
        for r in readings:
            rep = agents[r.vehicle_id].observe(world.step, r.cell, world.states[r.vehicle_id].heading, r.found_peak)
            relay.offer(r.vehicle_id, world.step, positions, range(m), rep)
        for receiver, got in relay.collect(world.step).items():
            for rep in got:
                agents[receiver].receive(rep)  # type: ignore[arg-type]
        commands = {}
        for a in agents:
            stale += sum(1 for s in a.reception.values() if s.last_step < world.step)
            t0 = time.perf_counter()
            commands[a.vehicle_id] = a.decide().wanted_heading
            seconds.append(time.perf_counter() - t0)
        world.advance(commands)
    return {
        "vehicles": m,
        "policy": policy,
        "agent_steps": len(seconds),
        "ms_per_vehicle_step_mean": round(1e3 * statistics.fmean(seconds), 3),
        "ms_per_vehicle_step_median": round(1e3 * statistics.median(seconds), 3),
        "stale_teammates_per_agent_step": round(stale / max(len(seconds), 1), 2),
    }


def _mission(args: tuple[str, str, int, int]) -> int:
    from uav_coop.sim.runner import run_mission

    algorithm, variant, index, seed = args
    base = load_scenario("default")
    s = mc.configuration_scenario(base, mc.MonteCarloConfig(seed=seed), index, 1.0)
    comms = CommsSpec() if variant == "perfect" else LOSSY
    policy = "olfo" if variant == "olfo" else "naive"
    r = run_mission(
        replace(s, comms=comms), algorithm, with_bounds=False, mode="agents", teammates=TeammateModel(policy)
    )
    return r.steps if r.all_found else s.public.k_max


def search_steps(configs: int, seed: int) -> list[dict]:
    rows = []
    with ProcessPoolExecutor(2) as pool:
        for algorithm in ("ppp", "mppp"):
            means = {}
            for variant in ("perfect", "naive", "olfo"):
                t0 = time.perf_counter()
                steps = list(pool.map(_mission, [(algorithm, variant, i, seed) for i in range(configs)]))
                means[variant] = statistics.fmean(steps)
                print(f"{algorithm} {variant}: mean steps {means[variant]:.1f} ({time.perf_counter() - t0:.1f} s)")
            rows.append(
                {
                    "algorithm": algorithm,
                    "configs": configs,
                    "mean_steps": {k: round(v, 2) for k, v in means.items()},
                    "naive_over_perfect": round(means["naive"] / means["perfect"], 3),
                    "olfo_over_perfect": round(means["olfo"] / means["perfect"], 3),
                    "meets_target": means["olfo"] / means["perfect"] <= TARGET_RATIO,
                }
            )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--configs", type=int, default=50, help="target configurations (default 50)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=str(HERE / "results"))
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    timing = []
    for m in (4, 16):
        for policy in ("naive", "olfo"):
            row = planning_time(m, policy)
            row["target_ms"] = TARGET_MS if policy == "olfo" else None
            row["meets_target"] = row["ms_per_vehicle_step_mean"] <= TARGET_MS if policy == "olfo" else None
            timing.append(row)
            print(json.dumps(row), flush=True)
    steps = search_steps(args.configs, args.seed)
    result = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "links": "range 15 cells, Gilbert-Elliott p_gb 0.2 p_bg 0.2 loss 0/1 (50 % loss, bursts of 5 steps)",
        "planning": timing,
        "search": steps,
    }
    (out / "olfo.json").write_text(json.dumps(result, indent=1) + "\n")
    lines = [
        "# OLFO teammate estimation",
        "",
        f"Links: {result['links']}. Planner MPPP for the timing.",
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
        f"Search steps over {args.configs} random target configurations (1v, seed {args.seed}); a mission "
        "that misses a target counts k_max.",
        "",
        "| planner | perfect links | naive | OLFO | naive ÷ perfect | OLFO ÷ perfect | target | met |",
        "|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in steps:
        s = r["mean_steps"]
        lines.append(
            f"| {r['algorithm'].upper()} | {s['perfect']:.1f} | {s['naive']:.1f} | {s['olfo']:.1f} "
            f"| {r['naive_over_perfect']:.2f} | {r['olfo_over_perfect']:.2f} | ≤ {TARGET_RATIO:g} "
            f"| {'yes' if r['meets_target'] else '**no**'} |"
        )
    (out / "olfo.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
