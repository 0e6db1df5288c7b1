"""Benchmark of the offline Pareto planner (issue: Pareto path planning, seed 000 eq. 1).

1. Offline planning time of a whole team's reference paths: 4 and 16 UAVs crossing 50x50
   and 200x200 risk maps (seeded random hostile areas; starts on the west edge, goals on
   the east edge in reverse order, so paths must cross). Median of --repeats runs, one
   process. Targets: <= 1 s on 50x50 and <= 10 s on 200x200.
2. Graph cut vs exact search: one minimal-risk path across the same maps (west border to
   east border) as a minimum cut (SciPy max-flow) and by Dijkstra on the same corner
   lattice: time and cost gap (the formulation is exact: the gap must be 0).
3. Replan time after the pop-up is detected, on the built-in 50x50 transit scenario (4
   UAVs): all remaining reference paths replanned from where the UAVs are. Target <= 100 ms.
4. The Pareto front of a λ sweep: two UAVs that both want one safe corridor through a risky
   band (results/pareto_front.png): who gets it depends on λ.

With --out DIR writes DIR/pareto.json, pareto.md and pareto_front.png (committed:
tests/bench/results). Run: source ros2_ws/env.sh && python tests/bench/core/bench_pareto.py [--repeats N] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from uav_coop.planning.graphcut import CornerLattice, cut_path, exact_path
from uav_coop.planning.pareto import ParetoConfig, TransitProblem, lambda_sweep, pareto_front, pareto_paths
from uav_coop.planning.risk import HostileArea, hazard_grid
from uav_coop.scenario import load_scenario
from uav_coop.sim.runner import run_transit

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import add_out_argument, int_list, machine, positive, publish

TARGET_S = {50: 1.0, 200: 10.0}


def crossing_problem(size: int, m: int, seed: int) -> TransitProblem:
    rng = np.random.default_rng([seed, size, m])
    # Intensities scaled with the grid, so that crossing one area costs about the same
    # survival on either grid (exposure ~ intensity x radius).
    areas = [
        HostileArea(
            (rng.uniform(0, size), rng.uniform(0, size)),
            rng.uniform(0.02, 0.1) * 50 / size,
            rng.uniform(size / 25, size / 8),
        )
        for _ in range(12)
    ]
    rows = np.linspace(0, size - 1, m).astype(int)
    starts = tuple((0, int(y)) for y in rows)
    goals = tuple((size - 1, int(y)) for y in rows[::-1])
    return TransitProblem(hazard_grid(size, size, areas), starts, goals)


def measure(size: int, m: int, repeats: int, seed: int) -> dict:
    problem = crossing_problem(size, m, seed)
    lambdas = tuple([1.0 / m] * m)
    seconds, solution = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        solution = pareto_paths(problem, lambdas, ParetoConfig())
        seconds.append(time.perf_counter() - t0)
    assert solution is not None
    median = statistics.median(seconds)
    return {
        "grid": f"{size}x{size}",
        "uavs": m,
        "seconds_median": round(median, 3),
        "seconds_runs": [round(s, 3) for s in seconds],
        "rounds": len(solution.potentials) - 1,
        "potential": round(solution.potential, 4),
        "uav_survival_mean": round(float(np.mean(solution.survival)), 4),
        "team_survival": round(float(np.prod(solution.survival)), 6),
        "target_s": TARGET_S.get(size),
        "meets_target": None if size not in TARGET_S else median <= TARGET_S[size],
    }


def cut_vs_exact(size: int, repeats: int, seed: int) -> dict:
    problem = crossing_problem(size, 4, seed)
    lattice = CornerLattice.from_hazard(problem.hazard, length_weight=ParetoConfig().length_weight)
    a, b = (0, size // 3), (size, 2 * size // 3)
    times: dict[str, list[float]] = {"graph cut": [], "dijkstra": []}
    paths = {}
    for _ in range(repeats):
        for name, solve in (("graph cut", cut_path), ("dijkstra", exact_path)):
            t0 = time.perf_counter()
            paths[name] = solve(lattice, a, b)
            times[name].append(time.perf_counter() - t0)
    cut, exact = paths["graph cut"], paths["dijkstra"]
    return {
        "grid": f"{size}x{size}",
        "from": list(a),
        "to": list(b),
        "cut_seconds_median": round(statistics.median(times["graph cut"]), 4),
        "exact_seconds_median": round(statistics.median(times["dijkstra"]), 4),
        "cut_cost": cut.cost,
        "exact_cost": exact.cost,
        "cost_gap_units": cut.cost_units - exact.cost_units,
    }


REPLAN_TARGET_MS = 100.0


def corridor_front(out: Path | None, count: int = 19) -> dict:
    """Two UAVs, one safe corridor through a risky band; the λ sweep and its front."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hazard = np.zeros((30, 20))
    hazard[10:20, :] = 0.3
    hazard[10:20, 9:11] = 0.0
    problem = TransitProblem(hazard, ((0, 4), (0, 15)), ((29, 4), (29, 15)))
    config = ParetoConfig(length_weight=0.05, separation_weight=0.05, separation_range=2.0)
    front, every = pareto_front(problem, lambda_sweep(2, count), config)
    ordered = sorted(front, key=lambda s: s.objectives[0])
    summary = {
        "lambdas": count,
        "front_size": len(front),
        "front": [{"lambdas": list(s.lambdas), "objectives": [round(j, 4) for j in s.objectives]} for s in ordered],
    }
    if out is None:
        return summary
    fig, ax = plt.subplots(figsize=(5.2, 4.4))
    ax.plot([s.objectives[0] for s in every], [s.objectives[1] for s in every], "o", color="0.7", label="every λ")
    ax.plot(
        [s.objectives[0] for s in ordered], [s.objectives[1] for s in ordered], "-o", color="tab:red", label="front"
    )
    for s in ordered:
        ax.annotate(f"λ₁={s.lambdas[0]:.2f}", s.objectives, fontsize=7, xytext=(4, 4), textcoords="offset points")
    ax.set_xlabel("J₁ (UAV 1)")
    ax.set_ylabel("J₂ (UAV 2)")
    ax.set_title("Pareto front: two UAVs, one safe corridor")
    ax.legend(fontsize=8)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "pareto_front.png", dpi=110)
    plt.close(fig)
    return summary


def replan_time(repeats: int) -> dict:
    scenario = load_scenario("transit")
    runs = [run_transit(scenario) for _ in range(repeats)]
    ms = [r.timing["replan_ms"] for r in runs]
    median = statistics.median(ms)
    return {
        "scenario": "transit (50x50, 4 UAVs)",
        "detected_step": runs[0].popup["detected_step"],
        "replan_ms_median": round(median, 2),
        "replan_ms_runs": ms,
        "target_ms": REPLAN_TARGET_MS,
        "meets_target": median <= REPLAN_TARGET_MS,
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=positive, default=3, help="runs per size (default 3; the median is shown)")
    parser.add_argument("--seed", type=int, default=0, help="the random maps' seed (default 0)")
    parser.add_argument("--grids", type=int_list, default=[50, 200], help="grid sizes (default 50,200)")
    parser.add_argument("--teams", type=int_list, default=[4, 16], help="team sizes (default 4,16)")
    add_out_argument(parser, "pareto.json, pareto.md and pareto_front.png")
    args = parser.parse_args(argv)
    rows = []
    for size in args.grids:
        for m in args.teams:
            row = measure(size, m, args.repeats, args.seed)
            rows.append(row)
            print(json.dumps(row), flush=True)
    front = corridor_front(args.out)
    replan = replan_time(args.repeats)
    print(json.dumps(replan), flush=True)
    cuts = []
    for size in args.grids:
        row = cut_vs_exact(size, args.repeats, args.seed)
        cuts.append(row)
        print(json.dumps(row), flush=True)
    result = {
        "machine": machine(),
        "config": vars(ParetoConfig()),
        "seed": args.seed,
        "repeats": args.repeats,
        "rows": rows,
        "graph_cut_vs_exact": cuts,
        "replan": replan,
        "corridor_front": front,
    }
    publish(result, "pareto", render, args.out)


def render(result: dict) -> str:
    rows, cuts, replan, front = result["rows"], result["graph_cut_vs_exact"], result["replan"], result["corridor_front"]
    lines = [
        "# Offline Pareto planner",
        "",
        "Whole-team reference paths (eq. 1, best responses by Dijkstra until none changes), "
        f"equal λ, default weights {result['config']}; 12 random hostile areas; starts on the "
        f"west edge, goals on the east edge in reverse order. Median of {result['repeats']} runs.",
        "",
        "| grid | UAVs | seconds (median) | runs | rounds | survival per UAV (mean) | target | met |",
        "|---|---:|---:|---|---:|---:|---:|---|",
    ]
    for r in rows:
        runs = ", ".join(f"{s:.3f}" for s in r["seconds_runs"])
        met = "" if r["meets_target"] is None else ("yes" if r["meets_target"] else "**no**")
        target = "" if r["target_s"] is None else f"≤ {r['target_s']:g} s"
        lines.append(
            f"| {r['grid']} | {r['uavs']} | {r['seconds_median']:.3f} | {runs} "
            f"| {r['rounds']} | {r['uav_survival_mean']:.3f} | {target} | {met} |"
        )
    lines += [
        "",
        "One minimal-risk path from the west border to the east border of the same maps, on the "
        "corner lattice: minimum cut (SciPy max-flow, Dinic) against Dijkstra on the same integer "
        "costs (`uav_coop/planning/graphcut.py`).",
        "",
        "| grid | graph cut s | Dijkstra s | cut ÷ Dijkstra time | cost (cut) | cost (Dijkstra) | gap |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for c in cuts:
        ratio = c["cut_seconds_median"] / c["exact_seconds_median"]
        lines.append(
            f"| {c['grid']} | {c['cut_seconds_median']:.4f} | {c['exact_seconds_median']:.4f} | {ratio:.1f} "
            f"| {c['cut_cost']:.4f} | {c['exact_cost']:.4f} | {c['cost_gap_units']} |"
        )
    met = "yes" if replan["meets_target"] else "**no**"
    lines += [
        "",
        f"Replan after the pop-up is detected ({replan['scenario']}, detected at step {replan['detected_step']}): "
        f"{replan['replan_ms_median']:.1f} ms median of {len(replan['replan_ms_runs'])} runs, "
        f"target ≤ {replan['target_ms']:g} ms: {met}.",
    ]
    lines += [
        "",
        f"λ sweep of two UAVs sharing one safe corridor ({front['lambdas']} values of λ₁): "
        f"{front['front_size']} non-dominated objective vectors (`pareto_front.png`).",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
