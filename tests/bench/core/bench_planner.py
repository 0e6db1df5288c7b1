"""Benchmarks of the core (issue: core search library).

1. Planner time per vehicle-step for PPP, MPPP and horizon on grids 50, 200, 1000 with teams
   of 4, 16, 64 vehicles (targets: <= 2 ms at 50x50 and <= 50 ms at 1000x1000 with 4; the
   horizon planner runs on grids up to 200 and at 1000 with 4 vehicles only: its posterior
   per target and vehicle makes 16 and 64 vehicles at 1000x1000 cost seconds per step).
   Each case warms a mission up for a few steps (so that visited sites and plans are
   realistic), then times the team plan over further steps and divides by the team size.
2. Wall time of the default Monte Carlo study (900 missions, target <= 60 s on 2 cores).

With --out DIR writes DIR/planner.json and DIR/planner.md; committed: tests/bench/results
(the committed Monte Carlo study, DIR/montecarlo/, is bench_search.py's).
Run: source ros2_ws/env.sh && python tests/bench/core/bench_planner.py [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

from uav_coop.scenario import border_team, load_scenario, parse_scenario
from uav_coop.search.planners import Plan, Planner, TeamView
from uav_coop.sim.mission import Mission
from uav_coop.sim.runner import LocalTeam, Payload, fly
from uav_coop.studies import montecarlo as mc

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import add_out_argument, int_list, machine, publish

TARGETS_MS = {(50, 4): 2.0, (1000, 4): 50.0}
#: horizon's planning per vehicle-step at most this many times MPPP's, measured side by side
#: in one run, on these grids with 4 vehicles (issue: the search planner's guarantee).
HORIZON_RATIO_TARGET = 3.0
RATIO_GRIDS = (50, 200)


def team_scenario(n: int, m: int):
    """An n x n grid, m vehicles spread evenly along the border heading inwards, the
    default's three peaks scaled to the grid."""
    vehicles = border_team(n, n, m)
    scale = n / 50
    peaks = [((40, 40), 3), ((6, 46), 2), ((50, 6), 1)]
    doc = {
        "name": f"bench-{n}x{n}-{m}",
        "grid": {"width": n, "height": n},
        "k_max": 10 * n,
        "vehicles": vehicles,
        "prior": {
            "peaks": [
                {"centre": [max(1, round(cx * scale)), max(1, round(cy * scale))], "height": h, "width": 4 * scale}
                for (cx, cy), h in peaks
            ]
        },
        "targets": [
            {"cell": [max(1, round(cx * scale)), max(1, round(cy * scale - 4 * scale))], "priority": h}
            for (cx, cy), h in peaks
        ],
    }
    return parse_scenario(doc, "<bench>")


class WithPaths:
    """A planner whose planned paths are built inside its timed call (the ROS node publishes
    them, so they are part of the work)."""

    def __init__(self, planner: Planner) -> None:
        self.planner = planner

    def plan(self, view: TeamView) -> list[Plan]:
        plans = self.planner.plan(view)
        for p in plans:
            p.trajectory  # noqa: B018
        return plans


def time_planner(
    name: str, n: int, m: int, warm: int, min_steps: int, min_seconds: float, on_warm: Callable[[], None] | None = None
) -> dict:
    """``on_warm`` is called once the warm-up steps are over, when the timed steps begin."""
    scenario = team_scenario(n, m)
    # One shared belief, no radio: the planner plans the whole team once per step
    # (:class:`uav_coop.sim.runner.LocalTeam`, shared mode); planned paths are part of the
    # work: the ROS node publishes them.
    mission: Mission[Payload] = Mission(scenario, planner=name, radio=False)
    team = LocalTeam(mission)
    assert team.shared is not None
    team.shared = (team.shared[0], WithPaths(team.shared[1]))

    def enough() -> bool:
        if on_warm is not None and len(team.plan_seconds) == warm:
            on_warm()
        samples = team.plan_seconds[warm:]
        return len(samples) >= min_steps and (sum(samples) >= min_seconds or len(samples) >= 200)

    fly(mission, team, until=enough)
    samples = team.plan_seconds[warm:]
    if not samples:
        raise RuntimeError(f"{name} {n}x{n} with {m} UAVs: the mission ended within the {warm} warm-up steps")
    samples.sort()
    mean = sum(samples) / len(samples)
    return {
        "planner": name,
        "grid": n,
        "vehicles": m,
        "steps_timed": len(samples),
        "ms_per_vehicle_step_mean": round(1e3 * mean / m, 4),
        "ms_per_vehicle_step_median": round(1e3 * samples[len(samples) // 2] / m, 4),
        "ms_per_team_step_mean": round(1e3 * mean, 3),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--grids", type=int_list, default=[50, 200, 1000], help="grid sizes (default 50,200,1000)")
    parser.add_argument("--teams", type=int_list, default=[4, 16, 64], help="team sizes (default 4,16,64)")
    parser.add_argument("--skip-montecarlo", action="store_true", help="do not time the default Monte Carlo study")
    add_out_argument(parser, "planner.json and planner.md")
    args = parser.parse_args(argv)

    rows = []
    for n in args.grids:
        for m in args.teams:
            for name in ("ppp", "mppp", "horizon"):
                if name == "horizon" and n > 200 and m > 4:
                    continue
                row = time_planner(name, n, m, warm=10, min_steps=3, min_seconds=1.0)
                target = TARGETS_MS.get((n, m))
                row["target_ms"] = target
                row["meets_target"] = None if target is None else row["ms_per_vehicle_step_mean"] <= target
                rows.append(row)
                print(json.dumps(row), flush=True)

    result: dict = {"machine": machine(), "planner": rows, "ratios": ratios(rows)}
    if not args.skip_montecarlo:
        base = load_scenario("default")
        config = mc.MonteCarloConfig()
        t0 = time.perf_counter()
        mc_rows = mc.run_montecarlo(base, config, workers=2, progress=True)
        wall = time.perf_counter() - t0
        result["montecarlo"] = {
            "missions": len(mc_rows),
            "workers": 2,
            "wall_seconds": round(wall, 2),
            "target_seconds": 60,
            "meets_target": wall <= 60,
        }
        print(json.dumps(result["montecarlo"]))
    publish(result, "planner", render, args.out)


def ratios(rows: list[dict]) -> list[dict]:
    """horizon's mean time per vehicle-step over MPPP's, per grid of :data:`RATIO_GRIDS` (4 UAVs)."""
    by = {(r["planner"], r["grid"], r["vehicles"]): r["ms_per_vehicle_step_mean"] for r in rows}
    out = []
    for n in RATIO_GRIDS:
        if ("horizon", n, 4) in by and ("mppp", n, 4) in by:
            ratio = by[("horizon", n, 4)] / by[("mppp", n, 4)]
            out.append(
                {
                    "grid": n,
                    "ratio": round(ratio, 2),
                    "target": HORIZON_RATIO_TARGET,
                    "met": ratio <= HORIZON_RATIO_TARGET,
                }
            )
    return out


def render(result: dict) -> str:
    lines = [
        "# Core benchmarks",
        "",
        f"Machine: {result['machine']['cpus']} CPUs, Python "
        f"{result['machine']['python']}. Planner time includes the planned trajectories.",
        "",
        "| planner | grid | vehicles | ms per vehicle-step (mean) | median | target | met |",
        "|---|---:|---:|---:|---:|---:|---|",
    ]
    for r in result["planner"]:
        target = "" if r["target_ms"] is None else f"≤ {r['target_ms']:g} ms"
        met = "" if r["meets_target"] is None else ("yes" if r["meets_target"] else "**no**")
        lines.append(
            f"| {r['planner'].upper()} | {r['grid']} | {r['vehicles']} | {r['ms_per_vehicle_step_mean']:.3f} "
            f"| {r['ms_per_vehicle_step_median']:.3f} | {target} | {met} |"
        )
    if result.get("ratios"):
        lines += [
            "",
            "| grid | HORIZON ÷ MPPP per vehicle-step (4 UAVs, side by side) | target | met |",
            "|---:|---:|---:|---|",
        ]
        for r in result["ratios"]:
            lines.append(f"| {r['grid']} | {r['ratio']:.2f} | ≤ {r['target']:g} | {'yes' if r['met'] else '**no**'} |")
    if "montecarlo" in result:
        mcr = result["montecarlo"]
        lines += [
            "",
            f"Default Monte Carlo: {mcr['missions']} missions in {mcr['wall_seconds']:.1f} s on "
            f"{mcr['workers']} worker processes (target ≤ {mcr['target_seconds']} s: "
            f"{'met' if mcr['meets_target'] else '**not met**'}).",
        ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
