"""Benchmark of the search planners' outcomes (issue: a planner that beats PPP, MPPP and ES).

Runs the Monte Carlo study (seed 001 §4.2) over --configs random configurations (default 200)
at the six uncertainty levels with ES, PPP, MPPP and the candidate planner (default
``horizon``), then checks the candidate against its targets, level by level:

1. it finds every target within k_max in every configuration (detection 100 %);
2. its mean steps are below MPPP's and ES's, the paired difference significant (two-sided
   Wilcoxon signed-rank on the shared configurations, p < 0.01);
3. its mean steps are at most 1.6x the oracle's mean at 0.5v and 3x at 1v.

Planning time per vehicle-step is bench_planner.py's. With --out DIR writes DIR/search.json,
DIR/search.md and the study itself in DIR/montecarlo/ (runs.csv, summary.json, summary.md,
Figure-6 PNGs and the Kaplan-Meier plot); committed: tests/bench/results. With --study DIR
the targets are checked on a study already run (its summary.json) instead.
Run: source ros2_ws/env.sh && python tests/bench/core/bench_search.py [--configs N] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from uav_coop.scenario import load_scenario
from uav_coop.search.planners import available_planners
from uav_coop.studies import montecarlo as mc

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import add_out_argument, machine, positive, publish

#: Mean steps ÷ mean oracle makespan, at most, per level.
ORACLE_RATIO_TARGETS = {0.5: 1.6, 1.0: 3.0}
SIGNIFICANCE = 0.01


def check_targets(doc: dict[str, Any], candidate: str, baselines: tuple[str, ...]) -> list[dict[str, Any]]:
    """One row per target and level, from a study's ``summary.json`` document."""
    summary = {(r["planner"], r["level"]): r for r in doc["summary"]}
    paired = {(c["a"], c["b"], c["level"]): c for c in doc["meta"]["paired"]}
    planners = doc["meta"]["planners"]
    if candidate not in planners:
        raise SystemExit(f"the study has no planner {candidate!r} (it has {', '.join(planners)})")
    rows = []
    for level in doc["meta"]["levels"]:
        mine = summary[(candidate, level)]
        rows.append(
            {
                "target": "detection",
                "level": level,
                "value": mine["detection_probability"],
                "interval": mine["detection_ci95"],
                "threshold": 1.0,
                "met": mine["detection_probability"] == 1.0,
            }
        )
        for other in baselines:
            if other not in planners:
                continue
            # paired() compares in the study's planner order: a − b, negative: a is faster.
            if (other, candidate, level) in paired:
                c = paired[(other, candidate, level)]
                difference = -c["mean_step_difference"]
            else:
                c = paired[(candidate, other, level)]
                difference = c["mean_step_difference"]
            p = c["wilcoxon_p"]
            rows.append(
                {
                    "target": f"faster than {other.upper()}",
                    "level": level,
                    "value": round(difference, 2),  # candidate − other, mean steps
                    "p": p,
                    "threshold": SIGNIFICANCE,
                    "met": difference < 0 and p is not None and p < SIGNIFICANCE,
                }
            )
        if level in ORACLE_RATIO_TARGETS:
            ratio = mine["steps_over_oracle"]
            rows.append(
                {
                    "target": "steps ÷ oracle",
                    "level": level,
                    "value": round(ratio, 3),
                    "interval": [round(b / mine["mean_oracle_makespan"], 3) for b in mine["mean_steps_ci95"]],
                    "threshold": ORACLE_RATIO_TARGETS[level],
                    "met": ratio <= ORACLE_RATIO_TARGETS[level],
                }
            )
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--configs", type=positive, default=200, help="random configurations (default 200)")
    parser.add_argument(
        "--levels", type=mc.parse_levels, default=mc.DEFAULT_LEVELS, help="uncertainty levels (default 0.5,...,3)"
    )
    parser.add_argument("--planner", default="horizon", help="the candidate planner (default horizon)")
    parser.add_argument("--workers", type=positive, default=2, help="worker processes (default 2)")
    parser.add_argument("--study", type=Path, metavar="DIR", help="check a study already run (DIR/summary.json)")
    add_out_argument(parser, "search.json, search.md and montecarlo/")
    args = parser.parse_args(argv)
    if args.planner not in available_planners():
        parser.error(f"--planner: unknown {args.planner!r} (available: {', '.join(available_planners())})")
    baselines = tuple(p for p in ("es", "ppp", "mppp") if p != args.planner)
    if args.study is not None:
        try:
            doc = json.loads((args.study / "summary.json").read_text())
        except (OSError, ValueError) as exc:
            parser.error(f"--study {args.study}: cannot read summary.json ({exc})")
    else:
        base = load_scenario("default")
        config = mc.MonteCarloConfig(n_configs=args.configs, levels=args.levels, planners=(*baselines, args.planner))
        t0 = time.perf_counter()
        rows = mc.run_montecarlo(base, config, workers=args.workers, progress=True)
        wall = time.perf_counter() - t0
        summary = mc.summarise(rows, seed=config.seed)
        meta = mc.config_meta(base, config, args.workers, wall, len(rows), rows)
        if args.out is not None:
            mc.write_outputs(args.out / "montecarlo", rows, summary, meta)
        doc = {"format": mc.SUMMARY_FORMAT, "meta": meta, "summary": summary}
    meta = doc["meta"]
    result = {
        "machine": machine(),
        "planner": args.planner,
        "study": {
            k: meta[k] for k in ("n_configs", "seed", "levels", "planners", "missions", "workers", "wall_seconds")
        },
        "targets": check_targets(doc, args.planner, ("mppp", "es")),
    }
    publish(result, "search", render, args.out)


def _p(p: float | None) -> str:
    return "—" if p is None else ("< 0.001" if p < 0.001 else f"{p:.3f}")


def render(result: dict[str, Any]) -> str:
    study = result["study"]
    name = result["planner"].upper()
    lines = [
        f"# Search outcomes: {name} against its targets",
        "",
        f"Monte Carlo study: {study['n_configs']} configurations (seed {study['seed']}) × "
        f"{len(study['levels'])} levels × {', '.join(p.upper() for p in study['planners'])}: "
        f"{study['missions']} missions in {study['wall_seconds']:.0f} s on {study['workers']} workers.",
        "",
        "| target | u | measured | 95 % interval | p | threshold | met |",
        "|---|---:|---:|---:|---:|---:|---|",
    ]
    for r in result["targets"]:
        interval = "" if "interval" not in r else f"{r['interval'][0]:g}–{r['interval'][1]:g}"
        if r["target"] == "detection":
            measured, threshold, p = f"{100 * r['value']:.1f} %", "100 %", ""
            interval = "" if "interval" not in r else f"{100 * r['interval'][0]:.1f}–{100 * r['interval'][1]:.1f} %"
        elif r["target"].startswith("faster"):
            measured, threshold, p = f"{r['value']:+.1f} steps", f"< 0, p < {r['threshold']:g}", _p(r["p"])
        else:
            measured, threshold, p = f"{r['value']:.2f}", f"≤ {r['threshold']:g}", ""
        met = "yes" if r["met"] else "**no**"
        lines.append(f"| {r['target']} | {r['level']:g} | {measured} | {interval} | {p} | {threshold} | {met} |")
    missed = [r for r in result["targets"] if not r["met"]]
    lines += [
        "",
        "Every target met."
        if not missed
        else "Missed: " + "; ".join(f"{r['target']} at {r['level']:g}v" for r in missed) + ".",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
