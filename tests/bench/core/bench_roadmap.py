"""Waypoints sampled by importance on a Voronoi partition (planning/roadmap.py) against the
grid planner's exact search (issue: Pareto path planning, item 3), side by side in one run.

Random risk maps of 50x50 and 200x200 cells (6 hostile areas, radii scaled with the grid)
and random start/goal pairs from the west to the east edge. For each map: the grid path
(eq. 1 for one UAV: an exact Dijkstra on the 8-connected grid) and the roadmap path with
100, 400 and 1600 importance samples. Both paths are measured by one rule (the risk
integral on half-cell steps, read bilinearly, plus w_len · length), so the cost ratio is
roadmap ÷ grid on the same measure; times are medians over the maps.

With --out DIR writes DIR/roadmap.{json,md} (committed: tests/bench/results).
Run: source ros2_ws/env.sh && python tests/bench/core/bench_roadmap.py [--maps N] [--out DIR]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from uav_coop.planning.pareto import ParetoConfig, TransitProblem, pareto_paths
from uav_coop.planning.risk import HostileArea, hazard_grid
from uav_coop.planning.roadmap import RoadmapConfig, build_roadmap, polyline_cost

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import add_out_argument, int_list, machine, positive, publish

SAMPLES = (100, 400, 1600)


def random_map(size: int, rng: np.random.Generator) -> tuple[np.ndarray, tuple[int, int], tuple[int, int]]:
    scale = size / 50
    areas = [
        HostileArea(
            (float(rng.uniform(0.2, 0.8) * size), float(rng.uniform(0.1, 0.9) * size)),
            float(rng.uniform(0.1, 0.4)),
            float(rng.uniform(3, 7) * scale),
        )
        for _ in range(6)
    ]
    start = (0, int(rng.integers(0, size)))
    goal = (size - 1, int(rng.integers(0, size)))
    return hazard_grid(size, size, areas), start, goal


def one_map(size: int, seed: int, sample_counts: list[int]) -> dict:
    rng = np.random.default_rng(seed)
    hazard, start, goal = random_map(size, rng)
    measure = RoadmapConfig()
    t0 = time.perf_counter()
    grid = pareto_paths(TransitProblem(hazard, (start,), (goal,)), (1.0,), ParetoConfig(separation_weight=0.0))
    grid_s = time.perf_counter() - t0
    risk, length = polyline_cost(hazard, np.array(grid.paths[0], dtype=float), measure)
    grid_cost = risk + measure.length_weight * length
    row = {"size": size, "seed": seed, "grid_s": grid_s, "grid_cost": grid_cost, "roadmap": {}}
    for samples in sample_counts:
        config = RoadmapConfig(samples=samples)
        t0 = time.perf_counter()
        roadmap = build_roadmap(hazard, [start, goal], config, np.random.default_rng(seed))
        path = roadmap.path(start, goal)
        seconds = time.perf_counter() - t0
        row["roadmap"][str(samples)] = {"s": seconds, "cost": path.cost, "ratio": path.cost / grid_cost}
    return row


def render(doc: dict) -> str:
    rows = doc["rows"]
    lines = [
        "# Importance/Voronoi waypoints vs the grid planner",
        "",
        "| grid | maps | grid planner s (median) | samples | roadmap s (median) | roadmap ÷ grid time "
        "| cost ratio roadmap ÷ grid (mean) | (min … max) |",
        "|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for size in sorted({r["size"] for r in rows}):
        here = [r for r in rows if r["size"] == size]
        grid_s = statistics.median(r["grid_s"] for r in here)
        for samples in sorted(here[0]["roadmap"], key=int):  # JSON keys: strings
            s = statistics.median(r["roadmap"][samples]["s"] for r in here)
            ratios = [r["roadmap"][samples]["ratio"] for r in here]
            lines.append(
                f"| {size}x{size} | {len(here)} | {grid_s:.4f} | {samples} | {s:.4f} | {s / grid_s:.2f} "
                f"| {statistics.fmean(ratios):.3f} | {min(ratios):.3f} … {max(ratios):.3f} |"
            )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--maps", type=positive, default=10, help="random maps per grid size (default 10)")
    parser.add_argument("--grids", type=int_list, default=[50, 200], help="grid sizes (default 50,200)")
    parser.add_argument(
        "--samples", type=int_list, default=list(SAMPLES), help="importance samples per roadmap (default 100,400,1600)"
    )
    add_out_argument(parser, "roadmap.json and roadmap.md")
    args = parser.parse_args(argv)
    rows = [one_map(size, seed, args.samples) for size in args.grids for seed in range(args.maps)]
    publish({"machine": machine(), "rows": rows}, "roadmap", render, args.out)


if __name__ == "__main__":
    main()
