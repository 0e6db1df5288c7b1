"""Monte Carlo study of seed 001 §4.2 (Figure 6).

For each of ``n_configs`` random configurations: peak centres drawn uniformly on the grid
with a minimum pairwise separation, and one direction per target. At uncertainty level
``u`` each true target is placed ``u · v_i`` from its peak centre along that direction
(rounded to the nearest cell; a direction that lands off the grid, or on another target,
is redrawn). The same configuration is used at every level and by every planner (common
random numbers), so differences between planners are not sampling noise.

Every random choice comes from ``numpy.random.default_rng`` seeded by ``(seed, config)`` or
``(seed, config, level)``: the study is the same whatever the number of workers.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from uav_coop.model import PublicInfo, Scenario
from uav_coop.outputs import write_text
from uav_coop.scenario import ScenarioError
from uav_coop.search import bounds, compiled
from uav_coop.search.kinematics import Cell
from uav_coop.sim.runner import run_mission
from uav_coop.studies import stats
from uav_coop.studies.sweep import Journal, run_journaled

DEFAULT_LEVELS = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
DEFAULT_PLANNERS = ("es", "ppp", "mppp")


@dataclass(frozen=True)
class MonteCarloConfig:
    n_configs: int = 50
    levels: tuple[float, ...] = DEFAULT_LEVELS
    planners: tuple[str, ...] = DEFAULT_PLANNERS
    seed: int = 0
    min_separation: float = 16.0  # cells between peak centres (4 widths of the default v = 4)
    planner_options: dict[str, dict[str, Any]] = field(default_factory=dict)  # per planner


def _level_key(level: float) -> int:
    return round(level * 1000)


def peak_centres(public: PublicInfo, config: MonteCarloConfig, index: int) -> tuple[list[Cell], list[float]]:
    """Configuration ``index``: random peak centres (min separation) and target directions."""
    rng = np.random.default_rng([config.seed, index])
    n = len(public.peaks)
    for _ in range(10_000):
        xs = rng.integers(0, public.width, size=n)
        ys = rng.integers(0, public.height, size=n)
        pts = np.stack([xs, ys], axis=1).astype(float)
        d = np.sqrt(((pts[:, None, :] - pts[None, :, :]) ** 2).sum(-1))
        if n < 2 or d[np.triu_indices(n, 1)].min() >= config.min_separation:
            angles = rng.uniform(0.0, 2 * math.pi, size=n)
            return [(int(x), int(y)) for x, y in zip(xs, ys, strict=True)], [float(a) for a in angles]
    raise ScenarioError(
        "<montecarlo>",
        [
            f"min_separation: cannot place {n} peaks {config.min_separation} cells apart on a "
            f"{public.width}x{public.height} grid"
        ],
    )


def configuration_scenario(base: Scenario, config: MonteCarloConfig, index: int, level: float) -> Scenario:
    """The base scenario with configuration ``index``'s peaks and its targets at level ``u``."""
    pub = base.public
    centres, angles = peak_centres(pub, config, index)
    rng = np.random.default_rng([config.seed, index, _level_key(level)])
    cells: list[Cell] = []
    for i, (centre, peak) in enumerate(zip(centres, pub.peaks, strict=True)):
        angle = angles[i]
        for _ in range(10_000):
            x, y = (int(v) for v in bounds.ring_cells(centre, level * peak.width, np.array([angle]))[0])
            if 0 <= x < pub.width and 0 <= y < pub.height and (x, y) not in cells:
                break
            angle = float(rng.uniform(0.0, 2 * math.pi))
        else:
            raise ScenarioError("<montecarlo>", [f"levels: {level} puts target {i} off the grid in every direction"])
        cells.append((x, y))
    peaks = tuple(replace(p, centre=c) for p, c in zip(pub.peaks, centres, strict=True))
    public = replace(pub, name=f"{pub.name}-mc{index}-u{level:g}", peaks=peaks)
    return replace(base, public=public).with_targets(cells)


#: ``runs.csv`` (one row per mission; the ``format`` column) and ``summary.json``.
RUNS_FORMAT = "uav_coop.runs/1"
#: The ``runs.csv`` columns that are measured times, not outcomes: they differ from run to run
#: and are left out wherever two runs of a study are compared.
TIMING_COLUMNS = ("planner_ms_per_vehicle_step",)
SUMMARY_FORMAT = "uav_coop.montecarlo/2"


def task_scenario(base: Scenario, config: MonteCarloConfig, index: int, level: float) -> tuple[Scenario, list[Any]]:
    """Configuration ``index`` at level ``level`` and its targets' distributions (the rings
    at ``level`` peak widths from each centre: what the coverage bound assumes)."""
    scenario = configuration_scenario(base, config, index, level)
    pub = scenario.public
    distributions = [bounds.ring_distribution(p.centre, level * p.width, pub.width, pub.height) for p in pub.peaks]
    return scenario, distributions


def mission_row(
    index: int,
    level: float,
    planner: str,
    outcome: dict[str, Any],
    bound_values: dict[str, Any],
    planner_ms: float,
) -> dict[str, Any]:
    """One ``runs.csv`` row from a mission's outcome (the ``results.json`` keys ``steps``,
    ``all_found``, ``credits``, ``max_credits`` and ``targets``), whichever transport flew it."""
    return {
        "config": index,
        "level": level,
        "planner": planner,
        "steps": outcome["steps"],
        "all_found": outcome["all_found"],
        "credits": outcome["credits"],
        "max_credits": outcome["max_credits"],
        "oracle_makespan": bound_values["oracle_makespan"],
        "coverage_bound": bound_values["coverage_bound"],
        "found_steps": ";".join("" if t["found_step"] is None else str(t["found_step"]) for t in outcome["targets"]),
        "planner_ms_per_vehicle_step": planner_ms,
    }


def run_task(base: Scenario, config: MonteCarloConfig, index: int, level: float) -> list[dict[str, Any]]:
    """One configuration at one level: every planner, plus the bounds (computed once)."""
    compiled.use_for_small_grids()  # a worker flies many missions: numba's import pays off
    scenario, distributions = task_scenario(base, config, index, level)
    rows = []
    bound_values: dict[str, Any] | None = None
    for planner in config.planners:
        result = run_mission(
            scenario,
            planner,
            config.planner_options.get(planner, {}),
            with_bounds=bound_values is None,
            distributions=distributions,
            mode="auto",  # perfect links: one shared belief, the same flight with a quarter of the planning
        )
        if bound_values is None:
            bound_values = result.bounds
        outcome = {k: getattr(result, k) for k in ("steps", "all_found", "credits", "max_credits", "targets")}
        rows.append(
            mission_row(index, level, planner, outcome, bound_values, result.timing["planner_ms_per_vehicle_step_mean"])
        )
    return rows


def run_montecarlo(
    base: Scenario,
    config: MonteCarloConfig,
    workers: int | None = None,
    progress: bool = True,
    journal: Journal | None = None,
    client: Any = None,
    task: Callable[..., list[dict[str, Any]]] | None = None,
    task_args: tuple[Any, ...] = (),
) -> list[dict[str, Any]]:
    """All missions of the study, in parallel worker processes (or on the Dask ``client``'s
    cluster). Rows sorted by (config, level, planner order), the same wherever they ran.

    ``journal``: tasks it already holds are not flown again, and every finished task is
    appended to it (see :mod:`uav_coop.studies.sweep`). ``task(base, config, *task_args,
    index, level)`` flies one configuration at one level (default :func:`run_task`, in
    process; :func:`uav_coop.studies.ros_transport.run_task_ros` on the ROS system).
    """
    # Longest first (high uncertainty runs to k_max), so that no worker idles at the end.
    keys = [(i, u) for u in sorted(config.levels, reverse=True) for i in range(config.n_configs)]
    rows = run_journaled(
        task or run_task,
        keys,
        len(config.planners),
        shared=(base, config, *task_args),
        journal=journal,
        progress=progress,
        workers=workers or os.cpu_count() or 1,
        client=client,
    )
    order = {a: k for k, a in enumerate(config.planners)}
    rows.sort(key=lambda r: (r["config"], r["level"], order[r["planner"]]))
    return rows


def summarise(rows: Sequence[dict[str, Any]], seed: int = 0) -> list[dict[str, Any]]:
    """Per planner and level: detection probability (with its Wilson 95 % interval), steps
    (mean with a seeded bootstrap 95 % interval, p90), credits and the bounds."""
    groups: dict[tuple[str, float], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["planner"], r["level"]), []).append(r)
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    out = []
    for (planner, level), group in sorted(groups.items(), key=lambda kv: (planners.index(kv[0][0]), kv[0][1])):
        steps = np.array([r["steps"] for r in group], dtype=float)
        oracle = np.array([r["oracle_makespan"] for r in group], dtype=float)
        coverage = np.array([r["coverage_bound"] for r in group], dtype=float)
        found = np.array([r["all_found"] for r in group], dtype=bool)
        mean_steps = float(steps.mean())
        detection_ci = stats.wilson_interval(int(found.sum()), len(group))
        steps_ci = stats.bootstrap_mean_interval(steps, seed=_bootstrap_seed(seed, planner, level))
        out.append(
            {
                "planner": planner,
                "level": level,
                "runs": len(group),
                "detection_probability": float(found.mean()),
                "detection_ci95": [round(detection_ci[0], 4), round(detection_ci[1], 4)],
                "mean_steps": mean_steps,
                "mean_steps_ci95": [round(steps_ci[0], 2), round(steps_ci[1], 2)],
                "p90_steps": float(np.percentile(steps, 90)),
                "credits": int(sum(r["credits"] for r in group)),
                "max_credits": int(sum(r["max_credits"] for r in group)),
                "mean_oracle_makespan": float(oracle.mean()),
                "mean_coverage_bound": float(coverage.mean()),
                "steps_over_oracle": mean_steps / float(oracle.mean()) if oracle.mean() > 0 else math.inf,
                "steps_over_coverage": mean_steps / float(coverage.mean()) if coverage.mean() > 0 else math.inf,
                "found_runs_below_oracle": int(((steps < oracle) & found).sum()),
            }
        )
    return out


def _bootstrap_seed(seed: int, planner: str, level: float) -> int:
    """A seed per (study seed, planner, level), the same in every run of the study."""
    return int.from_bytes(hashlib.sha256(f"{seed}/{planner}/{level!r}".encode()).digest()[:8], "little")


def paired(rows: Sequence[dict[str, Any]]) -> list[stats.PairedComparison]:
    """Every pair of planners at every level, on the configurations both flew (common random
    numbers: the same targets for both)."""
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    by: dict[tuple[str, float], dict[int, dict[str, Any]]] = {}
    for r in rows:
        by.setdefault((r["planner"], r["level"]), {})[r["config"]] = r
    out = []
    for level in sorted({r["level"] for r in rows}):
        for i, a in enumerate(planners):
            for b in planners[i + 1 :]:
                ra, rb = by.get((a, level), {}), by.get((b, level), {})
                shared = sorted(set(ra) & set(rb))
                if not shared:
                    continue
                out.append(
                    stats.paired_comparison(
                        a,
                        b,
                        level,
                        [ra[c]["steps"] for c in shared],
                        [rb[c]["steps"] for c in shared],
                        [bool(ra[c]["all_found"]) for c in shared],
                        [bool(rb[c]["all_found"]) for c in shared],
                    )
                )
    return out


def _p(value: float) -> str:
    return "< 0.001" if value < 0.001 else f"{value:.3f}"


def summary_markdown(summary: Sequence[dict[str, Any]], meta: dict[str, Any]) -> str:
    lines = [
        f"# Monte Carlo study ({meta['n_configs']} configurations, seed {meta['seed']})",
        "",
        f"Scenario `{meta['scenario']}`; uncertainty level u = true target's distance from its peak "
        "centre in peak widths v. Credits are summed over the configurations.",
        "",
        "Intervals are 95 %: Wilson for detection, a seeded percentile bootstrap for mean steps.",
        "",
        "| planner | u | detection | detection 95 % | mean steps | mean steps 95 % | p90 steps | credits "
        "| oracle (mean) | coverage bound | steps ÷ oracle | steps ÷ coverage |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in summary:
        d_lo, d_hi = s.get("detection_ci95", (math.nan, math.nan))
        m_lo, m_hi = s.get("mean_steps_ci95", (math.nan, math.nan))
        lines.append(
            f"| {s['planner'].upper()} | {s['level']:g} | {100 * s['detection_probability']:.0f} % "
            f"| {100 * d_lo:.0f}–{100 * d_hi:.0f} % | {s['mean_steps']:.1f} | {m_lo:.1f}–{m_hi:.1f} "
            f"| {s['p90_steps']:.0f} | {s['credits']}/{s['max_credits']} "
            f"| {s['mean_oracle_makespan']:.1f} | {s['mean_coverage_bound']:.1f} "
            f"| {s['steps_over_oracle']:.2f} | {s['steps_over_coverage']:.2f} |"
        )
    comparisons = meta.get("paired", [])
    if comparisons:
        lines += [
            "",
            "Paired comparisons on the same configurations: the mean step difference (first minus "
            "second; negative: the first is faster) with the two-sided Wilcoxon signed-rank p-value, "
            "and the configurations where only one of the two found every target with the exact "
            "McNemar p-value. A p-value above 0.05 means this study cannot tell the two apart.",
            "",
            "| u | planners | configurations | mean step difference | Wilcoxon p | only first found all "
            "| only second found all | McNemar p |",
            "|---:|---|---:|---:|---:|---:|---:|---:|",
        ]
        for c in comparisons:
            lines.append(
                f"| {c['level']:g} | {c['a'].upper()} − {c['b'].upper()} | {c['n']} | {c['mean_step_difference']:+.1f} "
                f"| {_p(c['wilcoxon_p'])} | {c['a_only']} | {c['b_only']} | {_p(c['mcnemar_p'])} |"
            )
    lines += [
        "",
        f"Wall time {meta['wall_seconds']:.1f} s with {meta['workers']} worker processes "
        f"for {meta['missions']} missions.",
    ]
    return "\n".join(lines) + "\n"


def write_outputs(
    out: Path,
    rows: Sequence[dict[str, Any]],
    summary: Sequence[dict[str, Any]],
    meta: dict[str, Any],
    plots: bool = True,
) -> list[Path]:
    """``runs.csv``, ``summary.json``, ``summary.md`` and the Figure-6 PNGs in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    runs = out / "runs.csv"
    table = io.StringIO(newline="")
    writer = csv.DictWriter(table, fieldnames=["format", *rows[0]])
    writer.writeheader()
    writer.writerows({"format": RUNS_FORMAT, **r} for r in rows)
    write_text(runs, table.getvalue())
    written.append(runs)
    summary_json = out / "summary.json"
    doc = {"format": SUMMARY_FORMAT, "meta": meta, "summary": list(summary)}
    write_text(summary_json, json.dumps(doc, indent=1) + "\n")
    written.append(summary_json)
    summary_md = out / "summary.md"
    write_text(summary_md, summary_markdown(summary, meta))
    written.append(summary_md)
    if plots:
        from uav_coop.studies.plots import figure6, kaplan_meier_plot

        written.extend(figure6(summary, out))
        written.append(kaplan_meier_plot(rows, out / "kaplan_meier.png"))
    return written


def config_meta(
    base: Scenario,
    config: MonteCarloConfig,
    workers: int,
    wall: float,
    missions: int,
    rows: Sequence[dict[str, Any]] = (),
) -> dict[str, Any]:
    """The study's description for ``summary.json``; with its ``rows``, also the paired
    comparisons between its planners (:func:`paired`)."""
    meta = asdict(config)
    meta["paired"] = [asdict(c) for c in paired(rows)]
    meta.update(scenario=base.name, workers=workers, wall_seconds=round(wall, 2), missions=missions)
    meta["levels"] = list(config.levels)
    meta["planners"] = list(config.planners)
    return meta


def parse_levels(text: str) -> tuple[float, ...]:
    try:
        levels = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise ValueError(f"--levels: expected comma-separated numbers, got {text!r}") from None
    if not levels or any(not math.isfinite(u) or u < 0 for u in levels):
        raise ValueError(f"--levels: expected non-negative numbers, got {text!r}")
    return levels


def check_planners(names: Iterable[str], known: Sequence[str]) -> tuple[str, ...]:
    algos = tuple(n.strip().lower() for n in names if n.strip())
    bad = [a for a in algos if a not in known]
    if bad or not algos:
        raise ValueError(f"--planners: unknown {', '.join(bad) or '(none given)'} (available: {', '.join(known)})")
    return algos
