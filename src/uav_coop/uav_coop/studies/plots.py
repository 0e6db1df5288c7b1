"""Figures: a mission's trajectories over the prior map (seed 001 Figure 5) and the Monte
Carlo curves (Figure 6). Headless (Agg backend); each function returns the files written."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from uav_coop.scenario import Scenario
from uav_coop.search.maps import prior_map
from uav_coop.sim.runner import MissionResult

_STYLE = {"es": ("tab:gray", "s"), "ppp": ("tab:blue", "o"), "mppp": ("tab:red", "^")}


def trajectory_plot(scenario: Scenario, result: MissionResult, path: Path) -> Path:
    """Vehicle trajectories over the prior map ``Mp(x, 0)``, paper coordinates."""
    pub = scenario.public
    mp = prior_map(pub.peaks, pub.width, pub.height)
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    ax.imshow(mp.T, origin="lower", extent=(0.5, pub.width + 0.5, 0.5, pub.height + 0.5), cmap="Greens")
    for vid, traj in enumerate(result.trajectories):
        xs = [p[0] for p in traj]
        ys = [p[1] for p in traj]
        (line,) = ax.plot(xs, ys, "-", lw=1.2, label=f"UAV {vid}")
        ax.plot(xs[0], ys[0], "o", color=line.get_color())
        ax.plot(xs[-1], ys[-1], ">", color=line.get_color())
    for t in result.targets:
        marker = "*" if t["found_step"] is not None else "x"
        ax.plot(t["cell"][0], t["cell"][1], marker, color="tab:blue", ms=14, mec="k")
    found = "all targets found" if result.all_found else "not all targets found"
    ax.set_title(f"{result.scenario}: {result.algorithm.upper()}, {result.steps} steps, {found}")
    ax.set_xlim(0.5, pub.width + 0.5)
    ax.set_ylim(0.5, pub.height + 0.5)
    ax.set_xlabel("x (cells)")
    ax.set_ylabel("y (cells)")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _series(
    summary: Sequence[dict[str, Any]], key: str, levels: Sequence[float] | None = None
) -> dict[str, tuple[list[float], list[float]]]:
    out: dict[str, tuple[list[float], list[float]]] = {}
    for s in summary:
        if levels is not None and s["level"] not in levels:
            continue
        xs, ys = out.setdefault(s["algorithm"], ([], []))
        xs.append(s["level"])
        ys.append(s[key])
    return out


def _plot_lines(ax: Any, series: dict[str, tuple[list[float], list[float]]]) -> None:
    for algo, (xs, ys) in series.items():
        color, marker = _STYLE.get(algo, (None, "d"))
        ax.plot(xs, ys, marker=marker, color=color, label=algo.upper())


def figure6(summary: Sequence[dict[str, Any]], out: Path) -> list[Path]:
    """Credits vs low and high uncertainty, detection probability and mean steps vs
    uncertainty, with the bounds drawn. One PNG per panel plus ``figure6.png`` with all four."""
    levels = sorted({s["level"] for s in summary})
    low = [u for u in levels if u <= 1.5] or levels
    high = [u for u in levels if u > 1.5] or levels
    max_credits = max(s["max_credits"] for s in summary)
    first_algo = summary[0]["algorithm"]
    bound_rows = [s for s in summary if s["algorithm"] == first_algo]

    def credits(ax: Any, which: Sequence[float], title: str) -> None:
        _plot_lines(ax, _series(summary, "credits", which))
        ax.axhline(max_credits, ls="--", color="k", lw=0.8, label="all found")
        ax.set(title=title, xlabel="uncertainty (multiples of v)", ylabel="mission credits")

    def detection(ax: Any) -> None:
        _plot_lines(ax, _series(summary, "detection_probability"))
        ax.axhline(1.0, ls="--", color="k", lw=0.8, label="certain")
        ax.set(
            title="Detection probability vs uncertainty",
            xlabel="uncertainty (multiples of v)",
            ylabel="P(all targets found)",
            ylim=(-0.05, 1.05),
        )

    def steps(ax: Any) -> None:
        _plot_lines(ax, _series(summary, "mean_steps"))
        ax.plot(
            [s["level"] for s in bound_rows],
            [s["mean_oracle_makespan"] for s in bound_rows],
            "k--",
            lw=0.8,
            label="oracle makespan",
        )
        ax.plot(
            [s["level"] for s in bound_rows],
            [s["mean_coverage_bound"] for s in bound_rows],
            "k:",
            lw=1.0,
            label="coverage bound",
        )
        ax.set(
            title="Average search steps vs uncertainty",
            xlabel="uncertainty (multiples of v)",
            ylabel="mean steps (k_max if not all found)",
        )

    panels: list[tuple[str, Any]] = [
        ("credits_low.png", lambda ax: credits(ax, low, "Mission credits vs low uncertainty")),
        ("credits_high.png", lambda ax: credits(ax, high, "Mission credits vs high uncertainty")),
        ("detection.png", detection),
        ("steps.png", steps),
    ]
    written = []
    fig_all, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    for (name, draw), ax_all in zip(panels, axes.ravel(), strict=True):
        fig, ax = plt.subplots(figsize=(5.5, 4.2))
        for a in (ax, ax_all):
            draw(a)
            a.grid(alpha=0.3)
            a.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        written.append(out / name)
    fig_all.tight_layout()
    fig_all.savefig(out / "figure6.png", dpi=110)
    plt.close(fig_all)
    written.append(out / "figure6.png")
    return written
