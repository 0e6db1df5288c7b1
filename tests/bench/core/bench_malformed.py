"""Refusing bad scenario files is bounded in time and memory (issue: trust and robustness,
item 4: "in under a second and under 200 MB").

Each file of the malformed corpus (tests/data/malformed), plus worst cases made at the safe
loader's limits (uav_coop/safe_yaml.py: a file of just under and just over 1 MB, 200,000
nodes, an alias fan-out, nesting at the depth limit, a 4000x4000 grid with a target off it),
is checked by `uavcoop check FILE` in a fresh process, as a user would. Each run's wall time
and peak resident memory (the child's ru_maxrss) are measured, the median of --repeats runs
is shown, next to the floor measured in the same run: `uavcoop check default` (a valid
built-in scenario: the interpreter, the imports and one load). The loader alone, in this
process, is timed beside it, with the peak memory it allocates (tracemalloc).

With --out DIR writes DIR/malformed.{json,md} (committed: tests/bench/results).
Run: source ros2_ws/env.sh && python tests/bench/core/bench_malformed.py [--repeats N] [--out DIR]
"""

from __future__ import annotations

import argparse
import contextlib
import fnmatch
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import REPO, add_out_argument, machine, positive, publish

CORPUS = REPO / "tests" / "data" / "malformed"
TIME_TARGET_S = 1.0
MEMORY_TARGET_MB = 200.0

VALID_HEAD = """name: worst
grid: {width: 50, height: 50}
k_max: 100
seed: 0
vehicles:
  - {start: [1, 1], heading: 90}
prior_peaks:
  - {cell: [10, 10], spread: 3, priority: 1}
targets:
  - {peak: 0, cell: [10, 10]}
"""


def worst_cases(folder: Path) -> dict[str, Path]:
    """Files at (or just past) each of the safe loader's limits."""
    cases: dict[str, str] = {
        # A comment pads the file to just under the 1 MB limit: loaded in full, then refused
        # for its field.
        "just under 1 MB": VALID_HEAD + "colour: red\n" + "#" * (1_000_000 - len(VALID_HEAD) - 40) + "\n",
        "just over 1 MB": VALID_HEAD + "#" * 1_000_100 + "\n",
        "200,000 nodes": VALID_HEAD + "extra: [" + ",".join(["1"] * 200_000) + "]\n",
        "alias fan-out": VALID_HEAD + "a: &a [" + ",".join(["x"] * 90) + "]\n" + "b: [" + ",".join(["*a"] * 99) + "]\n",
        "nesting at the depth limit": VALID_HEAD + "deep: " + "[" * 31 + "]" * 31 + "\n",
        "nesting past the depth limit": VALID_HEAD + "deep: " + "[" * 5000 + "]" * 5000 + "\n",
        "4000x4000 grid, target off it": VALID_HEAD.replace("width: 50, height: 50", "width: 4000, height: 4000")
        .replace("cell: [10, 10]}\n", "cell: [4001, 10]}\n", 1)
        .replace("{peak: 0, cell: [10, 10]}", "{peak: 0, cell: [4001, 10]}"),
    }
    paths = {}
    for name, text in cases.items():
        path = folder / (name.replace(" ", "_").replace(",", "") + ".yaml")
        path.write_text(text)
        paths[name] = path
    return paths


def check_once(uavcoop: str, target: str) -> dict[str, float | int]:
    """One `uavcoop check TARGET` in a fresh process: exit code, wall s, peak RSS MB, error lines."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([uavcoop, "check", target], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    assert proc.stderr is not None
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    return {
        "exit": proc.returncode,
        "wall_s": wall,
        "rss_mb": usage.ru_maxrss / 1024,  # KiB on Linux
        "lines": len(err.decode(errors="replace").strip().splitlines()),
        "traceback": int(b"Traceback" in err),
    }


def load_in_process(target: str) -> tuple[float, float]:
    """The loader alone, in this process (imports warm): seconds (untraced) and the peak MB
    it allocates (a second, traced load: tracemalloc slows allocation several times)."""
    import tracemalloc

    from uav_coop.scenario import ScenarioError, load_scenario

    t0 = time.perf_counter()
    with contextlib.suppress(ScenarioError, ValueError):
        load_scenario(target)
    seconds = time.perf_counter() - t0
    tracemalloc.start()
    with contextlib.suppress(ScenarioError, ValueError):
        load_scenario(target)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return seconds, peak / 2**20


def measure(uavcoop: str, name: str, target: str, repeats: int) -> dict:
    runs = [check_once(uavcoop, target) for _ in range(repeats)]
    loads = [load_in_process(target) for _ in range(repeats)]
    return {
        "loader_s": statistics.median(s for s, _ in loads),
        "loader_peak_mb": max(mb for _, mb in loads),
        "name": name,
        "exit": runs[0]["exit"],
        "lines": runs[0]["lines"],
        "traceback": max(r["traceback"] for r in runs),
        "wall_s": statistics.median(r["wall_s"] for r in runs),
        "wall_s_max": max(r["wall_s"] for r in runs),
        "rss_mb": statistics.median(r["rss_mb"] for r in runs),
        "rss_mb_max": max(r["rss_mb"] for r in runs),
    }


def render(doc: dict) -> str:
    floor = doc["floor"]
    rows = doc["rows"]
    worst_wall = max(r["wall_s_max"] for r in rows)
    worst_rss = max(r["rss_mb_max"] for r in rows)
    lines = [
        "# Refusing malformed scenario files: time and memory",
        "",
        f"{doc['machine']['cpus']} CPUs. `uavcoop check FILE` in a fresh process, {doc['repeats']} runs each "
        "(median; max in brackets). Floor, measured in the same run: `uavcoop check default` (a valid "
        f"built-in scenario) takes {floor['wall_s']:.3f} s and {floor['rss_mb']:.0f} MB.",
        "",
        f"Slowest refusal {worst_wall:.3f} s (target < {doc['time_target_s']:g} s), largest "
        f"{worst_rss:.0f} MB (target < {doc['memory_target_mb']:g} MB): "
        + ("**met**." if worst_wall < doc["time_target_s"] and worst_rss < doc["memory_target_mb"] else "**not met**."),
        "",
        "The loader alone (`load_scenario` in process, imports warm) is shown beside: its time and "
        "the peak it allocates (tracemalloc).",
        "",
        "| file | exit | message lines | traceback | wall s | ÷ floor | peak RSS MB | loader s "
        "| loader peak MB | met |",
        "|---|---:|---:|---|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        met = r["wall_s_max"] < doc["time_target_s"] and r["rss_mb_max"] < doc["memory_target_mb"] and r["exit"] == 2
        lines.append(
            f"| {r['name']} | {r['exit']} | {r['lines']} | {'yes' if r['traceback'] else 'no'} "
            f"| {r['wall_s']:.3f} ({r['wall_s_max']:.3f}) | {r['wall_s'] / floor['wall_s']:.2f} "
            f"| {r['rss_mb']:.0f} ({r['rss_mb_max']:.0f}) | {r['loader_s']:.4f} | {r['loader_peak_mb']:.1f} "
            f"| {'yes' if met else '**no**'} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=positive, default=3, help="runs per file (default 3)")
    parser.add_argument(
        "--corpus-only", action="store_true", help="only the committed corpus, not the files made at the limits"
    )
    parser.add_argument(
        "--only",
        metavar="GLOB",
        help="only the files whose names match GLOB (e.g. 'bad_*'; the floor is always run)",
    )
    add_out_argument(parser, "malformed.json and malformed.md")
    args = parser.parse_args(argv)
    uavcoop = shutil.which("uavcoop")
    if uavcoop is None:
        parser.error("uavcoop is not on PATH: source ros2_ws/env.sh first")
    with tempfile.TemporaryDirectory() as tmp:
        targets = {p.stem: str(p) for p in sorted(CORPUS.glob("*.yaml"))}
        if not args.corpus_only:
            targets.update({name: str(path) for name, path in worst_cases(Path(tmp)).items()})
        if args.only is not None:
            targets = {name: t for name, t in targets.items() if fnmatch.fnmatchcase(name, args.only)}
            if not targets:
                parser.error(f"--only {args.only!r} matches no file (names are the corpus's file stems)")
        floor = measure(uavcoop, "default", "default", args.repeats)
        rows = []
        for k, (name, target) in enumerate(targets.items(), 1):
            print(f"[{k}/{len(targets)}] {name}", file=sys.stderr, flush=True)
            rows.append(measure(uavcoop, name, target, args.repeats))
    doc = {
        "machine": machine(),
        "repeats": args.repeats,
        "time_target_s": TIME_TARGET_S,
        "memory_target_mb": MEMORY_TARGET_MB,
        "floor": floor,
        "rows": rows,
    }
    publish(doc, "malformed", render, args.out)


if __name__ == "__main__":
    main()
