"""The transit study (issue: Pareto path planning, item 7; seed 000's experiment): the
built-in transit mission under communication ranges 5, 10, 15, 25 cells and unlimited, with
no loss and with 50 % bursty loss (10 channel seeds), naive vs OLFO teammates, with the
pop-up news global (no station) or carried by a ground station over lossy links (the plot
shows the former).

With --out DIR writes DIR/transit_study.{json,md} and DIR/transit_study.png (committed:
tests/bench/results). Run: source ros2_ws/env.sh &&
python tests/bench/core/bench_transit.py [--seeds N] [--workers N] [--out DIR]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import asdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from uav_coop.studies.transit_study import STATION_RANGE, TransitStudyConfig, run_study, summarise, summary_markdown

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import add_out_argument, float_list, machine, positive, publish


def plot(summary: list[dict], path: Path) -> Path:
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    finite = [s["range"] for s in summary if not math.isinf(s["range"])]
    cap = 1.5 * max(finite) if finite else 50.0
    for loss in sorted({s["loss"] for s in summary}):
        for policy, style in (("naive", "--"), ("olfo", "-")):
            pts = sorted(
                (s for s in summary if s["loss"] == loss and s["teammates"] == policy and not s["station"]),
                key=lambda s: s["range"],
            )
            xs = [cap if math.isinf(s["range"]) else s["range"] for s in pts]
            label = f"{policy}, loss {100 * loss:.0f} %"
            axes[0].plot(xs, [s["team_survival_mean"] for s in pts], style, marker="o", label=label)
            axes[1].plot(xs, [s["min_separation_mean"] for s in pts], style, marker="o", label=label)
    for ax, title in zip(axes, ("team survival", "closest approach between UAVs (cells, mean)"), strict=True):
        ax.set_xlabel(f"communication range (cells; ∞ drawn at {cap:g})")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=positive, default=10, help="channel seeds per lossy configuration (default 10)")
    parser.add_argument("--workers", type=positive, default=2, help="worker processes (default 2)")
    parser.add_argument(
        "--ranges", type=float_list, help="communication ranges in cells, inf for unlimited (default 5,10,15,25,inf)"
    )
    add_out_argument(parser, "transit_study.json, transit_study.md and transit_study.png")
    args = parser.parse_args(argv)
    config = TransitStudyConfig(seeds=args.seeds)
    if args.ranges is not None:
        config = TransitStudyConfig(seeds=args.seeds, ranges=tuple(args.ranges))
    t0 = time.perf_counter()
    rows = run_study(config, args.workers)
    wall = time.perf_counter() - t0
    summary = summarise(rows)
    doc = {
        "machine": machine(),
        "config": asdict(config),
        "workers": args.workers,
        "wall_s": round(wall, 1),
        "summary": summary,
        "runs": rows,
    }
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        plot(summary, args.out / "transit_study.png")
    publish(doc, "transit_study", render, args.out)


def render(doc: dict) -> str:
    return (
        "# Transit study\n\n"
        f"Built-in `transit` scenario; {len(doc['runs'])} flights in {doc['wall_s']:.0f} s on {doc['workers']} "
        "workers. Loss: Gilbert–Elliott, bursts of 5 steps; lossy rows average over the channel seeds. Pop-up news "
        "*global*: known to all at detection, replanned at once; *station*: reported to a ground station at "
        f"the west edge's middle whose links reach {STATION_RANGE:g} cells with the same loss, which replans "
        "and radios the plan.\n\n" + summary_markdown(doc["summary"])
    )


if __name__ == "__main__":
    main()
