"""Benchmarks of the compiled hot paths (issue: scale, item 3), measured side by side.

In each of --rounds interleaved rounds, every case runs once in every mode (the modes'
order turning from round to round), so the machine's drift hits all modes alike; the table
gives medians over rounds and the ratio to SciPy:

- ``scipy``: the NumPy/SciPy path everywhere (``UAV_COOP_COMPILED=0``);
- ``compiled``: the default of a single mission: the compiled EDT on grids of
  ``compiled.MIN_CELLS`` and more;
- ``compiled-study``: the default in a Monte Carlo worker (``compiled.use_for_small_grids``):
  that, and the compiled negotiation choice (``compiled.nearest_maximum``) on smaller grids;
- ``compiled-all``: that, and the compiled EDT on every grid, 50 x 50 included.

Below ``compiled.MIN_CELLS`` the ``scipy`` and ``compiled`` modes run the same code: their
ratio there is the benchmark's own noise.

Cases: the EDT alone (a trajectory's worth of visited sites, 1 % of the cells) at 50, 200 and
1000; the planner per vehicle-step (PPP and MPPP, 4 vehicles) at 50 x 50 and 1000 x 1000,
timed as bench_planner.py times it, with every EDT call inside the timed steps timed too.
Targets (issue 17): <= 0.02 ms per vehicle-step at 50 x 50 (judged on ``compiled-study``, the
mode of the many-mission runs where 50 x 50 speed matters) and <= 5 ms at 1000 x 1000 (PPP),
each reported next to its floor: the planner's time less its EDT time in the same steps,
what is left if the EDT cost nothing.

--montecarlo also times the default Monte Carlo study (900 missions) on 2 workers (target
<= 15 s), beside the floor of perfect parallelism: the missions' own time, summed, halved.

With --out DIR writes DIR/compiled.json and DIR/compiled.md; committed: tests/bench/results.
Run: source ros2_ws/env.sh && python tests/bench/core/bench_compiled.py [--out DIR]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy import ndimage

from uav_coop.scenario import load_scenario
from uav_coop.search import compiled, maps
from uav_coop.studies import montecarlo as mc

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_planner import time_planner
from benchlib import add_out_argument, int_list, machine, publish

MODES = ("scipy", "compiled", "compiled-study", "compiled-all")
TARGETS_MS = {(50, "ppp"): 0.02, (50, "mppp"): 0.02, (1000, "ppp"): 5.0}
TARGET_MODE = {50: "compiled-study", 1000: "compiled"}  # the mode each grid's target is judged in


def set_mode(mode: str, default_min_cells: int) -> None:
    compiled.ENABLED = mode != "scipy"
    compiled.MIN_CELLS = 1 if mode == "compiled-all" else default_min_cells
    compiled.SMALL_GRIDS = mode in ("compiled-study", "compiled-all")


class EdtProbe:
    """Times every call of ``maps.distance_function`` (the EDT) from :meth:`start` on: the
    part of a planner step that the compiled EDT speeds up."""

    def __init__(self) -> None:
        self.seconds, self.on = 0.0, False

    def reset(self) -> None:
        self.seconds, self.on = 0.0, False

    def start(self) -> None:
        self.on = True

    def wrap(self, function: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return function(*args)
            finally:
                if self.on:
                    self.seconds += time.perf_counter() - t0

        return timed


def time_edt(n: int, mode: str, seconds: float = 0.3) -> float:
    """Milliseconds per EDT of an n x n grid with 1 % of its cells sites (seeded)."""
    sites = np.random.default_rng(n).random((n, n)) < 0.01
    sites[0, 0] = True
    use = compiled.ENABLED and sites.size >= compiled.MIN_CELLS

    def one() -> None:
        if use:
            compiled.edt(sites)
        else:
            ndimage.distance_transform_edt(~sites)

    one()
    count, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds or count < 3:
        one()
        count += 1
    return 1e3 * (time.perf_counter() - t0) / count


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds (default 5)")
    parser.add_argument("--grids", type=int_list, default=[50, 1000], help="planner grid sizes (default 50,1000)")
    parser.add_argument("--edt-grids", type=int_list, default=[50, 200, 1000], help="EDT grid sizes")
    parser.add_argument("--montecarlo", action="store_true", help="also time the default 900-mission study")
    add_out_argument(parser, "compiled.json and compiled.md")
    args = parser.parse_args(argv)
    if args.rounds < 1:
        parser.error("--rounds: must be at least 1")
    if not compiled.AVAILABLE:
        parser.error("numba is not installed: run ros2_ws/setup.sh")

    default_min_cells = compiled.MIN_CELLS
    compiled.warm_up()
    compiled.use_for_small_grids()  # loads the negotiation's kernel; set_mode switches it
    probe = EdtProbe()
    maps.distance_function = probe.wrap(maps.distance_function)
    samples: dict[tuple[str, str, int, str], list[float]] = {}
    for r in range(args.rounds):
        # The order of the modes turns each round, so that none always runs first (cold
        # caches after the 1000 x 1000 cases) or last.
        for mode in MODES[r % len(MODES) :] + MODES[: r % len(MODES)]:
            set_mode(mode, default_min_cells)
            for n in args.edt_grids:
                samples.setdefault(("edt", "-", n, mode), []).append(time_edt(n, mode))
            for n in args.grids:
                for name in ("ppp", "mppp"):
                    probe.reset()
                    row = time_planner(name, n, 4, warm=10, min_steps=3, min_seconds=0.5, on_warm=probe.start)
                    samples.setdefault(("planner", name, n, mode), []).append(row["ms_per_vehicle_step_mean"])
                    edt_ms = 1e3 * probe.seconds / (row["steps_timed"] * 4)
                    samples.setdefault(("edt-share", name, n, mode), []).append(edt_ms)
        print(f"round {r + 1}/{args.rounds} done", file=sys.stderr, flush=True)
    set_mode("compiled", default_min_cells)

    rows = []
    for (kind, name, n, mode), values in samples.items():
        if kind == "edt-share":
            continue
        base = statistics.median(samples[(kind, name, n, "scipy")])
        median = statistics.median(values)
        target = TARGETS_MS.get((n, name)) if kind == "planner" and mode == TARGET_MODE.get(n) else None
        rows.append(
            {
                "case": kind,
                "planner": name,
                "grid": n,
                "vehicles": 4 if kind == "planner" else None,
                "mode": mode,
                "ms_median": round(median, 4),
                "ms_rounds": [round(v, 4) for v in values],
                "speedup_vs_scipy": round(base / median, 2),
                "target_ms": target,
                "meets_target": None if target is None else median <= target,
                # What is left when the EDT costs nothing: the planner's time less its EDT time,
                # measured in the same steps. No EDT speed-up can go below it.
                "edt_ms_per_vehicle_step": round(statistics.median(samples[("edt-share", name, n, mode)]), 4)
                if kind == "planner"
                else None,
                "floor_ms": round(median - statistics.median(samples[("edt-share", name, n, mode)]), 4)
                if kind == "planner"
                else None,
            }
        )
    result: dict = {"machine": machine(), "rounds": args.rounds, "min_cells": default_min_cells, "cases": rows}
    if args.montecarlo:
        base_scenario = load_scenario("default")
        config = mc.MonteCarloConfig()
        t0 = time.perf_counter()
        mc_rows = mc.run_montecarlo(base_scenario, config, workers=2, progress=True)
        wall = time.perf_counter() - t0
        t0 = time.perf_counter()
        for i in range(0, config.n_configs, 10):  # a sample of the missions, in this process
            for u in config.levels:
                mc.run_task(base_scenario, config, i, u)
        per_task = (time.perf_counter() - t0) / (len(range(0, config.n_configs, 10)) * len(config.levels))
        floor = per_task * config.n_configs * len(config.levels) / 2
        result["montecarlo"] = {
            "missions": len(mc_rows),
            "workers": 2,
            "wall_seconds": round(wall, 2),
            "floor_seconds": round(floor, 2),
            "target_seconds": 15,
            "meets_target": wall <= 15,
        }
    publish(result, "compiled", render, args.out)


def render(result: dict) -> str:
    lines = [
        "# Compiled hot paths",
        "",
        f"Machine: {result['machine']['cpus']} CPUs, Python {result['machine']['python']}; medians of "
        f"{result['rounds']} interleaved rounds. `compiled` is a single mission's default (the compiled EDT "
        f"from {result['min_cells']} cells up); `compiled-study` a Monte Carlo worker's (also the compiled "
        "negotiation choice below that); `compiled-all` also the compiled EDT on every grid. "
        "Targets are judged on `compiled-study` at 50 × 50, on `compiled` at 1000 × 1000. A planner case's EDT "
        "part is the time its EDT calls took in the timed steps, per vehicle-step; its floor is the "
        "rest, what no EDT speed-up can remove.",
        "",
        "| case | planner | grid | mode | ms (median) | × faster than scipy | EDT part (ms) | floor (ms) "
        "| target | met |",
        "|---|---|---:|---|---:|---:|---:|---:|---:|---|",
    ]
    for r in result["cases"]:
        target = "" if r["target_ms"] is None else f"≤ {r['target_ms']:g} ms"
        met = "" if r["meets_target"] is None else ("yes" if r["meets_target"] else "**no**")
        floor = "" if r["floor_ms"] is None else f"{r['floor_ms']:.3f}"
        edt_part = "" if r["edt_ms_per_vehicle_step"] is None else f"{r['edt_ms_per_vehicle_step']:.3f}"
        what = "EDT (1 % sites)" if r["case"] == "edt" else "per vehicle-step, 4 UAVs"
        planner = r["planner"].upper() if r["planner"] != "-" else ""
        lines.append(
            f"| {what} | {planner} | {r['grid']} | {r['mode']} | {r['ms_median']:.3f} | {r['speedup_vs_scipy']:.2f} "
            f"| {edt_part} | {floor} | {target} | {met} |"
        )
    if "montecarlo" in result:
        m = result["montecarlo"]
        lines += [
            "",
            f"Default Monte Carlo: {m['missions']} missions in {m['wall_seconds']:.1f} s on {m['workers']} workers "
            f"(target ≤ {m['target_seconds']} s: {'met' if m['meets_target'] else '**not met**'}); floor "
            f"{m['floor_seconds']:.1f} s (the missions' own time, summed over both workers).",
        ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main(sys.argv[1:])
