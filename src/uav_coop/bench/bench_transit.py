"""The transit study (issue: Pareto path planning, item 7; seed 000's experiment): the
built-in transit mission under communication ranges 5, 10, 15, 25 cells and unlimited, with
no loss and with 50 % bursty loss (10 channel seeds), naive vs OLFO teammates, with the
pop-up news global (no station) or carried by a ground station over lossy links (the plot
shows the former).

Writes results/transit_study.{json,md} and results/transit_study.png.
Run: ros2_ws/.venv/bin/python src/uav_coop/bench/bench_transit.py [--seeds N] [--workers N]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
from dataclasses import asdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from uav_coop.studies.comms_study import strict_json
from uav_coop.studies.transit_study import STATION_RANGE, TransitStudyConfig, run_study, summarise, summary_markdown

HERE = Path(__file__).resolve().parent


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=10, help="channel seeds per lossy configuration (default 10)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default=str(HERE / "results"))
    args = parser.parse_args()
    if args.seeds < 1 or args.workers < 1:
        parser.error("--seeds and --workers must be at least 1")
    config = TransitStudyConfig(seeds=args.seeds)
    t0 = time.perf_counter()
    rows = run_study(config, args.workers)
    wall = time.perf_counter() - t0
    summary = summarise(rows)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    doc = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "config": asdict(config),
        "wall_s": round(wall, 1),
        "summary": summary,
        "runs": rows,
    }
    (out / "transit_study.json").write_text(json.dumps(strict_json(doc), indent=1, allow_nan=False) + "\n")
    text = (
        "# Transit study\n\n"
        f"Built-in `transit` scenario; {len(rows)} flights in {wall:.0f} s on {args.workers} workers. Loss: "
        "Gilbert–Elliott, bursts of 5 steps; lossy rows average over the channel seeds. Pop-up news "
        "*global*: known to all at detection, replanned at once; *station*: reported to a ground station at "
        f"the west edge's middle whose links reach {STATION_RANGE:g} cells with the same loss, which replans "
        "and radios the plan.\n\n" + summary_markdown(summary)
    )
    (out / "transit_study.md").write_text(text)
    plot(summary, out / "transit_study.png")
    print(text)


if __name__ == "__main__":
    main()
