"""Figures: a mission's trajectories over the prior map (seed 001 Figure 5) and the Monte
Carlo curves (Figure 6). Headless (Agg backend); each function returns the files written."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.patches import Circle

from uav_coop.model import Scenario
from uav_coop.outputs import save_figure
from uav_coop.search.maps import prior_map
from uav_coop.sim.results import MissionResult
from uav_coop.sim.transit.result import TransitResult

_STYLE = {
    "es": ("tab:gray", "s"),
    "ppp": ("tab:blue", "o"),
    "mppp": ("tab:red", "^"),
    "horizon": ("tab:green", "D"),
}
#: Colours and markers of other planners (yours), in the order the plot meets them: never
#: one of the built-ins', so that no two lines of a plot look alike.
_MORE_STYLES = [
    ("tab:purple", "v"),
    ("tab:orange", "P"),
    ("tab:brown", "X"),
    ("tab:pink", "h"),
    ("tab:olive", "*"),
    ("tab:cyan", "p"),
]


def _style(name: str, names: Sequence[str]) -> tuple[str, str]:
    """``(colour, marker)`` of planner ``name`` among the ``names`` a plot draws."""
    if name in _STYLE:
        return _STYLE[name]
    others = [n for n in dict.fromkeys(names) if n not in _STYLE]
    return _MORE_STYLES[others.index(name) % len(_MORE_STYLES)] if name in others else _MORE_STYLES[0]


def _save_grid_plot(fig: Any, ax: Any, width: int, height: int, path: Path) -> Path:
    """The grid's axes in paper coordinates, the legend, and the file written."""
    ax.set_xlim(0.5, width + 0.5)
    ax.set_ylim(0.5, height + 0.5)
    ax.set_xlabel("x (cells)")
    ax.set_ylabel("y (cells)")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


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
    ax.set_title(f"{result.scenario}: {result.planner.upper()}, {result.steps} steps, {found}")
    return _save_grid_plot(fig, ax, pub.width, pub.height, path)


def transit_plot(scenario: Scenario, result: TransitResult, path: Path) -> Path:
    """Flown trajectories over the known risk map, with the offline reference paths
    (dashed), the replanned ones (dotted) and the pop-up threat (like seed 000 Figures 5–11);
    paper coordinates."""
    from uav_coop.planning.risk import hazard_grid
    from uav_coop.sim.transit.planning import known_areas

    pub, spec = scenario.public, scenario.transit
    assert spec is not None
    hostile, popups = known_areas(spec)
    risk = hazard_grid(pub.width, pub.height, hostile, popups)
    fig, ax = plt.subplots(figsize=(6.6, 6.0))
    image = ax.imshow(risk.T, origin="lower", extent=(0.5, pub.width + 0.5, 0.5, pub.height + 0.5), cmap="Reds")
    fig.colorbar(image, ax=ax, shrink=0.8, label="known hazard (1/cell)")
    for vid, traj in enumerate(result.trajectories):
        (line,) = ax.plot([p[0] for p in traj], [p[1] for p in traj], "-", lw=1.4, label=f"UAV {vid}")
        colour = line.get_color()
        ref = result.reference_paths[vid]
        ax.plot([c[0] for c in ref], [c[1] for c in ref], "--", lw=0.8, color=colour)
        ax.plot(traj[0][0], traj[0][1], "o", color=colour)
        goal = spec.goals[vid]
        ax.plot(goal[0] + 1, goal[1] + 1, "s", color=colour, mec="k")
    if result.replanned_paths is not None:
        for ref in result.replanned_paths:
            ax.plot([c[0] for c in ref], [c[1] for c in ref], ":", lw=1.0, color="k")
    if spec.popup is not None:
        e = spec.popup
        centre = (e.centre[0] + 1, e.centre[1] + 1)
        ax.add_patch(Circle(centre, e.radius, fill=False, ls="-", lw=1.5, color="purple"))
        ax.add_patch(Circle(centre, e.detect_range, fill=False, ls=":", lw=1.0, color="purple"))
        seen = result.popup.get("detected_step")
        ax.annotate(f"pop-up (step {e.step}, seen {seen})", centre, fontsize=8, color="purple")
    ax.set_title(
        f"{pub.name}: team survival {result.team_survival:.2f}, {result.steps} steps, "
        f"turn violations {result.turn_violations}"
    )
    return _save_grid_plot(fig, ax, pub.width, pub.height, path)


def _series(
    summary: Sequence[dict[str, Any]], key: str, levels: Sequence[float] | None = None
) -> dict[str, tuple[list[float], list[float]]]:
    out: dict[str, tuple[list[float], list[float]]] = {}
    for s in summary:
        if levels is not None and s["level"] not in levels:
            continue
        xs, ys = out.setdefault(s["planner"], ([], []))
        xs.append(s["level"])
        ys.append(s[key])
    return out


def _plot_lines(
    ax: Any,
    series: dict[str, tuple[list[float], list[float]]],
    intervals: dict[str, list[tuple[float, float]]] | None = None,
) -> None:
    """One line per planner; with ``intervals`` (per planner, one (low, high) per point) the
    points carry 95 % error bars."""
    for name, (xs, ys) in series.items():
        color, marker = _style(name, list(series))
        if intervals and name in intervals:
            lo = [y - a for y, (a, _) in zip(ys, intervals[name], strict=True)]
            hi = [b - y for y, (_, b) in zip(ys, intervals[name], strict=True)]
            ax.errorbar(xs, ys, yerr=[lo, hi], marker=marker, color=color, capsize=3, label=f"{name.upper()} (95 %)")
        else:
            ax.plot(xs, ys, marker=marker, color=color, label=name.upper())


def _intervals(summary: Sequence[dict[str, Any]], key: str) -> dict[str, list[tuple[float, float]]]:
    out: dict[str, list[tuple[float, float]]] = {}
    for s in summary:
        if key in s:
            out.setdefault(s["planner"], []).append((float(s[key][0]), float(s[key][1])))
    return out


def kaplan_meier_plot(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """Per uncertainty level, each planner's Kaplan-Meier estimate of P(all targets found by
    step t) (missions that did not find them all are censored where they stopped), against
    the share of configurations whose coverage lower bound is at most t: no planner's curve
    can rise above that one."""
    from uav_coop.studies.stats import kaplan_meier

    levels = sorted({r["level"] for r in rows})
    cols = min(3, len(levels))
    nrows = math.ceil(len(levels) / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4.6 * cols, 3.6 * nrows), squeeze=False)
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    for ax, level in zip(axes.ravel(), levels, strict=False):
        here = [r for r in rows if r["level"] == level]
        horizon = max(r["steps"] for r in here)
        for name in planners:
            mine = [r for r in here if r["planner"] == name]
            xs, ys = kaplan_meier([r["steps"] for r in mine], [bool(r["all_found"]) for r in mine])
            color, _ = _style(name, planners)
            ax.step([0, *xs, horizon], [0, *ys, ys[-1] if ys else 0], where="post", color=color, label=name.upper())
        b = sorted(v for _, v in sorted({(r["config"], r["coverage_bound"]) for r in here}))  # one per configuration
        share = [(k + 1) / len(b) for k in range(len(b))]
        ax.step([0, *b, horizon], [0, *share, 1.0], where="post", color="k", ls=":", label="coverage lower bound")
        ax.set(title=f"u = {level:g}v", xlabel="step t", ylabel="P(all targets found by t)", ylim=(-0.02, 1.02))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    for ax in axes.ravel()[len(levels) :]:
        ax.set_visible(False)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


#: Figure 6 splits its credit panels at this uncertainty level (multiples of v).
LOW_HIGH_SPLIT = 1.5


def split_levels(levels: Iterable[float]) -> tuple[list[float], list[float]]:
    """The levels of Figure 6's low- and high-uncertainty credit panels; either may be
    empty (a study with no level in that range), and then its panel says so."""
    ordered = sorted(levels)
    return [u for u in ordered if u <= LOW_HIGH_SPLIT], [u for u in ordered if u > LOW_HIGH_SPLIT]


def figure6(summary: Sequence[dict[str, Any]], out: Path) -> list[Path]:
    """Credits vs low and high uncertainty, detection probability and mean steps vs
    uncertainty, with the bounds drawn. One PNG per panel plus ``figure6.png`` with all four."""
    low, high = split_levels({s["level"] for s in summary})
    max_credits = max(s["max_credits"] for s in summary)
    first_planner = summary[0]["planner"]
    bound_rows = [s for s in summary if s["planner"] == first_planner]

    def credits(ax: Any, which: Sequence[float], title: str) -> None:
        if not which:
            ax.text(0.5, 0.5, "no uncertainty level in this range", ha="center", va="center", transform=ax.transAxes)
            ax.set(title=title, xlabel="uncertainty (multiples of v)", ylabel="mission credits")
            return
        _plot_lines(ax, _series(summary, "credits", which))
        ax.axhline(max_credits, ls="--", color="k", lw=0.8, label="all found")
        ax.set(title=title, xlabel="uncertainty (multiples of v)", ylabel="mission credits")

    def detection(ax: Any) -> None:
        _plot_lines(ax, _series(summary, "detection_probability"), _intervals(summary, "detection_ci95"))
        ax.axhline(1.0, ls="--", color="k", lw=0.8, label="certain")
        ax.set(
            title="Detection probability vs uncertainty",
            xlabel="uncertainty (multiples of v)",
            ylabel="P(all targets found)",
            ylim=(-0.05, 1.05),
        )

    def steps(ax: Any) -> None:
        _plot_lines(ax, _series(summary, "mean_steps"), _intervals(summary, "mean_steps_ci95"))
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
            if a.get_legend_handles_labels()[0]:
                a.legend(fontsize=8)
        fig.tight_layout()
        save_figure(fig, out / name, dpi=110)
        plt.close(fig)
        written.append(out / name)
    fig_all.tight_layout()
    save_figure(fig_all, out / "figure6.png", dpi=110)
    plt.close(fig_all)
    written.append(out / "figure6.png")
    return written
