"""How much a bad link costs, and how much prediction buys back: the Monte Carlo sweep over
communication range and bursty loss (issue: intermittent communication, item 7).

Every mission runs the distributed agents (each UAV its own belief, radio through the
channel models) on the Figure-6 configurations at one uncertainty level. Per (planner,
teammate policy, range, loss): detection probability, mean steps, credits, messages sent
and delivered per step, and the mean knowledge gap between the UAVs' maps.

Loss is Gilbert–Elliott with the given mean loss and mean bursts of ``burst`` steps (loss
1 in the bad state, 0 in the good: ``p_bad_to_good = 1 / burst``,
``p_good_to_bad = loss · p_bad_to_good / (1 − loss)``). Common random numbers: the same
configurations, the same per-link seeds, for every cell of the sweep.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from uav_coop.comms.channels import CommsSpec, GilbertElliottSpec
from uav_coop.estimation.teammates import POLICIES, TeammateModel
from uav_coop.model import Scenario
from uav_coop.outputs import save_figure, strict_json, write_text
from uav_coop.search import compiled
from uav_coop.sim.runner import run_mission
from uav_coop.studies.montecarlo import MonteCarloConfig, configuration_scenario
from uav_coop.studies.sweep import Journal, run_journaled

DEFAULT_RANGES = (5.0, 10.0, 15.0, 25.0, 50.0, math.inf)
DEFAULT_LOSSES = (0.0, 0.25, 0.5)


@dataclass(frozen=True)
class CommsStudyConfig:
    n_configs: int = 20
    level: float = 1.0
    ranges: tuple[float, ...] = DEFAULT_RANGES
    losses: tuple[float, ...] = DEFAULT_LOSSES
    burst: float = 5.0
    planners: tuple[str, ...] = ("ppp", "mppp")
    policies: tuple[str, ...] = ("naive", "olfo")
    seed: int = 0

    def __post_init__(self) -> None:
        if self.n_configs < 1:
            raise ValueError(f"--configs: must be at least 1, got {self.n_configs}")
        if not (math.isfinite(self.level) and self.level >= 0):
            raise ValueError(f"--level: must be a non-negative number of peak widths, got {self.level}")
        if not self.ranges or not self.losses:
            raise ValueError("--ranges and --losses: each needs at least one value")
        if any(not 0.0 <= loss < 1.0 for loss in self.losses):
            raise ValueError(f"--losses: each must be in [0, 1), got {list(self.losses)}")
        if any(r <= 0 for r in self.ranges):
            raise ValueError(f"--ranges: each must be positive (inf: unlimited), got {list(self.ranges)}")
        if self.burst < 1.0:
            raise ValueError(f"--burst: mean burst length must be at least 1 step, got {self.burst}")
        bad = [p for p in self.policies if p not in POLICIES]
        if bad or not self.policies:
            raise ValueError(f"--teammates: unknown {', '.join(bad) or '(none)'} (available: {', '.join(POLICIES)})")


def link_spec(radius: float, loss: float, burst: float) -> CommsSpec:
    if loss == 0.0:
        return CommsSpec(range=radius)
    p_bg = 1.0 / burst
    ge = GilbertElliottSpec(p_good_to_bad=loss * p_bg / (1.0 - loss), p_bad_to_good=p_bg, loss_good=0.0, loss_bad=1.0)
    return CommsSpec(range=radius, gilbert_elliott=ge)


def run_cell(base: Scenario, config: CommsStudyConfig, index: int, radius: float, loss: float) -> list[dict[str, Any]]:
    """One configuration under one link: every planner and teammate policy."""
    compiled.use_for_small_grids()  # a worker flies many missions: numba's import pays off
    mc = MonteCarloConfig(n_configs=config.n_configs, seed=config.seed)
    scenario = replace(
        configuration_scenario(base, mc, index, config.level), comms=link_spec(radius, loss, config.burst)
    )
    rows = []
    for planner in config.planners:
        for policy in config.policies:
            r = run_mission(scenario, planner, with_bounds=False, mode="agents", teammates=TeammateModel(policy))
            totals = (r.messages or {}).get("totals", {})
            steps = max(r.steps, 1)
            rows.append(
                {
                    "config": index,
                    "planner": planner,
                    "teammates": policy,
                    "range": radius,
                    "loss": loss,
                    "steps": r.steps,
                    "all_found": r.all_found,
                    "credits": r.credits,
                    "max_credits": r.max_credits,
                    "sent_per_step": round(totals.get("sent", 0) / steps, 3),
                    "delivered_per_step": round(totals.get("delivered", 0) / steps, 3),
                    "knowledge_gap_mean": (r.beliefs or {}).get("knowledge_gap_mean", 0.0),
                }
            )
    return rows


def run_comms_study(
    base: Scenario,
    config: CommsStudyConfig,
    workers: int | None = None,
    progress: bool = True,
    journal: Journal | None = None,
    client: Any = None,
) -> list[dict[str, Any]]:
    """Every (configuration, range, loss) cell, locally or on the Dask ``client``'s cluster;
    ``journal`` as in :func:`uav_coop.studies.montecarlo.run_montecarlo`."""
    keys = [(i, r, loss) for loss in config.losses for r in config.ranges for i in range(config.n_configs)]
    rows = run_journaled(
        run_cell,
        keys,
        len(config.planners) * len(config.policies),
        shared=(base, config),
        journal=journal,
        progress=progress,
        workers=workers or os.cpu_count() or 1,
        client=client,
    )
    rows.sort(key=lambda r: (r["planner"], r["teammates"], r["loss"], r["range"], r["config"]))
    return rows


def summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    groups: dict[tuple[str, str, float, float], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["planner"], r["teammates"], r["loss"], r["range"]), []).append(r)
    out = []
    for (planner, policy, loss, radius), g in sorted(groups.items()):
        out.append(
            {
                "planner": planner,
                "teammates": policy,
                "loss": loss,
                "range": radius,
                "runs": len(g),
                "detection_probability": float(np.mean([r["all_found"] for r in g])),
                "mean_steps": float(np.mean([r["steps"] for r in g])),
                "credits": int(sum(r["credits"] for r in g)),
                "max_credits": int(sum(r["max_credits"] for r in g)),
                "sent_per_step": float(np.mean([r["sent_per_step"] for r in g])),
                "delivered_per_step": float(np.mean([r["delivered_per_step"] for r in g])),
                "knowledge_gap_mean": float(np.mean([r["knowledge_gap_mean"] for r in g])),
            }
        )
    return out


def _range_label(radius: float | None) -> str:
    # None: an unlimited range as the summary's JSON spells it.
    return "∞" if radius is None or math.isinf(radius) else f"{radius:g}"


def summary_markdown(summary: list[dict[str, Any]], meta: Mapping[str, Any]) -> str:
    """The sweep's table; ``meta`` holds the study's ``n_configs``, ``level``, ``seed`` and
    ``burst`` (a :class:`CommsStudyConfig` as a dict, or ``comms_summary.json``'s meta)."""
    lines = [
        f"# Communication sweep ({meta['n_configs']} configurations at u = {meta['level']:g}, seed {meta['seed']})",
        "",
        f"Bursty loss: Gilbert–Elliott, mean bursts of {meta['burst']:g} steps. Range in cells (∞: unlimited).",
        "",
        "| planner | teammates | loss | range | detection | mean steps | credits | sent/step | delivered/step "
        "| knowledge gap |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in summary:
        lines.append(
            f"| {s['planner'].upper()} | {s['teammates']} | {100 * s['loss']:.0f} % | {_range_label(s['range'])} "
            f"| {100 * s['detection_probability']:.0f} % | {s['mean_steps']:.1f} | {s['credits']}/{s['max_credits']} "
            f"| {s['sent_per_step']:.1f} | {s['delivered_per_step']:.1f} | {s['knowledge_gap_mean']:.3f} |"
        )
    return "\n".join(lines) + "\n"


def pivot_markdown(summary: list[dict[str, Any]], planner: str) -> str:
    """One planner's mean steps (detection) by range (rows) and loss × teammate policy
    (columns): the sweep's summary as the docs show it."""
    rows = [s for s in summary if s["planner"] == planner]
    losses = sorted({s["loss"] for s in rows})
    policies = sorted({s["teammates"] for s in rows})
    ranges = sorted({s["range"] for s in rows}, key=lambda r: math.inf if r is None else r)
    cell = {(s["range"], s["loss"], s["teammates"]): s for s in rows}
    names = {"olfo": "OLFO"}
    head = " / ".join(names.get(p, p) for p in policies)
    lines = [
        "| range | " + " | ".join(f"loss {100 * loss:.0f} %: {head}" for loss in losses) + " |",
        "|---:|" + "---:|" * len(losses),
    ]
    for radius in ranges:
        cells = []
        for loss in losses:
            parts = []
            for policy in policies:
                s = cell.get((radius, loss, policy))
                parts.append("—" if s is None else f"{s['mean_steps']:.0f} ({100 * s['detection_probability']:.0f} %)")
            cells.append(" / ".join(parts))
        lines.append(f"| {_range_label(radius)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


#: Line style per teammate policy and marker per planner in the sweep's plots; the colour
#: tells the loss level apart.
POLICY_LINES = {"olfo": "-", "naive": "--"}
PLANNER_MARKERS = {"es": "s", "ppp": "o", "mppp": "^"}


def plot_styles(keys: list[tuple[str, str, float]]) -> dict[tuple[str, str, float], dict[str, Any]]:
    """A distinct (colour, line style, marker) for every (planner, policy, loss) line: the line
    style says the policy, the marker the planner and the colour the loss level."""
    losses = sorted({loss for _, _, loss in keys})
    palette = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive"]
    extra = sorted({p for p, _, _ in keys} - set(PLANNER_MARKERS))
    markers = {**PLANNER_MARKERS, **dict(zip(extra, "DvP*Xh<>", strict=False))}
    return {
        (planner, policy, loss): {
            "color": palette[losses.index(loss) % len(palette)],
            "linestyle": POLICY_LINES.get(policy, ":"),
            "marker": markers.get(planner, "d"),
        }
        for planner, policy, loss in keys
    }


def range_axis(ranges: list[float]) -> tuple[float, list[float], list[str]]:
    """Where the unlimited range is drawn (past the largest finite one) and the x ticks with
    their labels, the unlimited one as ``∞``."""
    finite = sorted({r for r in ranges if not math.isinf(r)})
    unlimited = (finite[-1] * 1.25 if finite else 1.0) if any(math.isinf(r) for r in ranges) else math.nan
    ticks = finite + ([] if math.isnan(unlimited) else [unlimited])
    return unlimited, ticks, [f"{r:g}" for r in finite] + ([] if math.isnan(unlimited) else ["∞"])


def plot(summary: list[dict[str, Any]], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = sorted({(s["planner"], s["teammates"], s["loss"]) for s in summary})
    styles = plot_styles(keys)
    unlimited, ticks, tick_labels = range_axis([s["range"] for s in summary])
    written = []
    for metric, label in (("detection_probability", "detection probability"), ("mean_steps", "mean steps")):
        fig, ax = plt.subplots(figsize=(7.5, 4.2))
        for key in keys:
            pts = sorted((s["range"], s[metric]) for s in summary if (s["planner"], s["teammates"], s["loss"]) == key)
            xs = [unlimited if math.isinf(r) else r for r, _ in pts]
            planner, policy, loss = key
            ax.plot(
                xs, [v for _, v in pts], **styles[key], label=f"{planner.upper()} {policy}, loss {100 * loss:.0f} %"
            )
        ax.set_xticks(ticks, tick_labels)
        ax.set_xlabel("communication range (cells; ∞: unlimited)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(
            fontsize=6,
            ncol=2,
            title="line: teammate policy (solid OLFO, dashed naive); marker: planner; colour: loss",
            title_fontsize=6,
        )
        fig.tight_layout()
        path = out / f"comms_{metric}.png"
        save_figure(fig, path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def write_outputs(
    out: Path, rows: list[dict[str, Any]], config: CommsStudyConfig, meta: dict[str, Any], plots: bool = True
) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    summary = summarise(rows)
    runs = out / "comms_runs.csv"
    table = io.StringIO(newline="")
    writer = csv.DictWriter(table, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    write_text(runs, table.getvalue())
    doc = strict_json({"meta": {**meta, **asdict(config)}, "summary": summary})
    write_text(out / "comms_summary.json", json.dumps(doc, indent=1, default=str, allow_nan=False) + "\n")
    write_text(out / "comms_summary.md", summary_markdown(summary, asdict(config)))
    written = [runs, out / "comms_summary.json", out / "comms_summary.md"]
    if plots:
        written += plot(summary, out)
    return written
