"""Benchmark of the fuzzy Markov update-time predictor (issue: intermittent communication).

1. Accuracy against the oracle that knows the true channel (uav_coop.studies.predictor), on
   bursty (Gilbert–Elliott) and Bernoulli links, over the number of observed intervals.
   Target: within 2 percentage points of the oracle after 200 intervals on bursty channels.
2. Cost of one update, one prediction and one order selection (BIC), for max orders 1–3.

With --out DIR writes DIR/predictor.json, predictor.md and predictor_accuracy.png (committed:
tests/bench/results). Run: source ros2_ws/env.sh &&
python tests/bench/core/bench_predictor.py [--seeds N] [--intervals N] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from uav_coop.comms.markov import FuzzyMarkovPredictor, IntervalStates
from uav_coop.studies.predictor import BENCH_MODELS, DEFAULT_THRESHOLDS, score

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import add_out_argument, machine, positive, publish

WINDOWS = ((0, 50), (50, 100), (100, 200), (200, None))
TARGET_PP = 2.0


def accuracy_rows(seeds: int, intervals: int) -> tuple[list[dict], dict[str, np.ndarray]]:
    rows, curves = [], {}
    for model in BENCH_MODELS:
        t0 = time.perf_counter()
        scores = score(model, intervals, seeds)
        learned, oracle = scores["learned"], scores["oracle"]
        bursty = model.ge is not None
        gap_pp = 100.0 * (oracle.accuracy(200) - learned.accuracy(200))
        rows.append(
            {
                "channel": model.name,
                "bursty": bursty,
                "windows": [
                    {
                        "intervals": f"{a}-{b if b is not None else intervals}",
                        "learned": round(learned.accuracy(a, b), 4),
                        "oracle": round(oracle.accuracy(a, b), 4),
                    }
                    for a, b in WINDOWS
                ],
                "gap_after_200_pp": round(gap_pp, 2),
                "horizon_mae_after_200": {
                    "learned": round(learned.horizon_mae(200), 3),
                    "oracle": round(oracle.horizon_mae(200), 3),
                },
                # Fewer than 200 intervals: there is no "after 200" to judge.
                "meets_target": (gap_pp <= TARGET_PP) if bursty and math.isfinite(gap_pp) else None,
                "seconds": round(time.perf_counter() - t0, 2),
            }
        )
        curves[model.name] = np.vstack([learned.hits.mean(axis=0), oracle.hits.mean(axis=0)])
        print(json.dumps(rows[-1]), flush=True)
    return rows, curves


def cost_rows() -> list[dict]:
    states = IntervalStates(DEFAULT_THRESHOLDS)
    rng = np.random.default_rng(0)
    intervals = rng.integers(1, 20, size=20_000)
    rows = []
    for max_order in (1, 2, 3):
        p = FuzzyMarkovPredictor(states, max_order=max_order, order=max_order)
        t0 = time.perf_counter()
        for t in intervals:
            p.update(int(t))
        update_us = 1e6 * (time.perf_counter() - t0) / len(intervals)
        t0 = time.perf_counter()
        for _ in range(5000):
            p.predict()
        predict_us = 1e6 * (time.perf_counter() - t0) / 5000
        t0 = time.perf_counter()
        for _ in range(500):
            p.select_order()
        select_us = 1e6 * (time.perf_counter() - t0) / 500
        rows.append(
            {
                "max_order": max_order,
                "update_us": round(update_us, 2),
                "predict_us": round(predict_us, 2),
                "select_order_us": round(select_us, 1),
            }
        )
    return rows


def plot(curves: dict[str, np.ndarray], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    kernel = np.ones(25) / 25
    for i, (name, c) in enumerate(curves.items()):
        colour = f"C{i}"
        ax.plot(np.convolve(c[0], kernel, mode="valid"), color=colour, label=f"{name}: learned")
        ax.plot(np.convolve(c[1], kernel, mode="valid"), color=colour, linestyle="--", label="  oracle")
    ax.axvline(200, color="grey", linewidth=0.8)
    ax.set_xlabel("intervals observed")
    ax.set_ylabel("next-interval state predicted right (25-interval mean)")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=positive, default=40, help="independent links per channel (default 40)")
    parser.add_argument("--intervals", type=positive, default=1000, help="intervals per link (default 1000)")
    add_out_argument(parser, "predictor.json, predictor.md and predictor_accuracy.png")
    args = parser.parse_args(argv)
    rows, curves = accuracy_rows(args.seeds, args.intervals)
    costs = cost_rows()
    result = {
        "machine": machine(),
        "thresholds": list(DEFAULT_THRESHOLDS),
        "seeds": args.seeds,
        "intervals": args.intervals,
        "accuracy": rows,
        "cost": costs,
    }
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        plot(curves, args.out / "predictor_accuracy.png")
    publish(result, "predictor", render, args.out)


def _f(value: float | None, digits: int) -> str:
    # None: a window the run had no intervals for (the JSON's null for NaN).
    return "—" if value is None else f"{value:.{digits}f}"


def render(result: dict) -> str:
    rows, costs, intervals = result["accuracy"], result["cost"], result["intervals"]
    lines = [
        "# Fuzzy Markov update-time predictor",
        "",
        f"Thresholds {result['thresholds']} steps; {result['seeds']} links per channel, {intervals} intervals "
        "each, one message per step; order selected by BIC (max 2). Accuracy: the fraction of intervals whose "
        "fuzzy state was predicted right. The oracle knows the channel model, its parameters and its hidden state.",
        "",
        "| channel | "
        + " | ".join(f"intervals {a}-{b or intervals}" for a, b in WINDOWS)
        + " | gap after 200 (pp) | horizon MAE after 200, learned / oracle (steps) | target | met |",
        "|---|" + "---:|" * len(WINDOWS) + "---:|---:|---:|---|",
    ]
    for r in rows:
        cells = " | ".join(f"{_f(w['learned'], 3)} / {_f(w['oracle'], 3)}" for w in r["windows"])
        target = f"≤ {TARGET_PP:g} pp" if r["bursty"] else ""
        met = "" if r["meets_target"] is None else ("yes" if r["meets_target"] else "**no**")
        mae = r["horizon_mae_after_200"]
        lines.append(
            f"| {r['channel']} | {cells} | {_f(r['gap_after_200_pp'], 2)} "
            f"| {_f(mae['learned'], 2)} / {_f(mae['oracle'], 2)} "
            f"| {target} | {met} |"
        )
    lines += [
        "",
        "Cells: learned / oracle.",
        "",
        "| max order | update (µs) | predict (µs) | order selection (µs) |",
        "|---:|---:|---:|---:|",
    ]
    for c in costs:
        lines.append(
            f"| {c['max_order']} | {c['update_us']:.1f} | {c['predict_us']:.1f} | {c['select_order_us']:.0f} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
