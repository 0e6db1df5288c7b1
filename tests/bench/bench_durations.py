"""Where the test suite's time goes: per tier, per file, and what each slow test waits on.

Runs ``ros2_ws/test.sh`` (all of it, or ``--quick``) with :mod:`durations_plugin`, which
records every test's wall time, the CPU of the pytest process and of its children, the time
spent in ``time.sleep`` and the time a child process (a mission, a node) was alive. The run
is stored under ``--label`` (``before``, ``after``, ...) in ``test_durations.json``, beside
the runs already there, and ``test_durations.md`` is rendered from it.

    python tests/bench/bench_durations.py --label after --out tests/bench/results
    python tests/bench/bench_durations.py --quick -- -k conversions   # print only

Arguments after ``--`` go to pytest. ``--records DIR`` renders a run whose records are
already written (the plugin's JSON lines) instead of running the suite.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchlib import REPO, machine, publish

NAME = "test_durations"
SLOWEST = 30


def waits_on(record: dict[str, Any]) -> str:
    """What a test's wall time mostly went on, from the plugin's measurements."""
    wall = max(record["wall_s"], 1e-9)
    children = record.get("children") or {}
    if record["child_alive_s"] >= 0.5 * wall and children:
        names = ", ".join(f"{name} ×{n}" if n > 1 else name for name, n in list(children.items())[:3])
        return f"processes ({names})"
    if record["sleep_s"] >= 0.3 * wall:
        return f"sleep ({record['sleep_s']:.1f} s)"
    if record["cpu_s"] >= 0.6 * wall:
        return "CPU in the test process"
    return "waiting in the test process (ROS discovery, leases, timers)"


def read_records(folder: Path) -> list[dict[str, Any]]:
    records = []
    for path in sorted(folder.glob("*.jsonl")):
        for line in path.read_text(encoding="utf-8").splitlines():
            if line.strip():
                records.append(json.loads(line))
    return records


def summarise(
    records: list[dict[str, Any]], elapsed_s: float | None, exit_code: int | None, command: str
) -> dict[str, Any]:
    """The run's document: totals per tier and per file, and the slowest tests."""
    tiers: dict[str, dict[str, float]] = defaultdict(lambda: {"tests": 0, "wall_s": 0.0, "cpu_s": 0.0})
    files: dict[str, dict[str, Any]] = defaultdict(lambda: {"tests": 0, "wall_s": 0.0, "tier": set()})
    outcomes: dict[str, int] = defaultdict(int)
    for r in records:
        cpu = r["cpu_s"] + r["child_cpu_s"]
        for key, table in ((r["tier"], tiers), ("all", tiers)):
            table[key]["tests"] += 1
            table[key]["wall_s"] += r["wall_s"]
            table[key]["cpu_s"] += cpu
        files[r["file"]]["tests"] += 1
        files[r["file"]]["wall_s"] += r["wall_s"]
        files[r["file"]]["tier"].add(r["tier"])
        outcomes[r["outcome"]] += 1
    slowest = sorted(records, key=lambda r: -r["wall_s"])[:SLOWEST]
    workers = sorted({r["worker"] for r in records})
    return {
        "machine": machine(),
        "date": time.strftime("%Y-%m-%d"),
        "command": command,
        "elapsed_s": None if elapsed_s is None else round(elapsed_s, 1),
        "exit_code": exit_code,
        "workers": len(workers),
        "outcomes": dict(sorted(outcomes.items())),
        "tiers": {
            k: {"tests": int(v["tests"]), "wall_s": round(v["wall_s"], 1), "cpu_s": round(v["cpu_s"], 1)}
            for k, v in sorted(tiers.items())
        },
        "files": [
            {"file": f, "tests": v["tests"], "wall_s": round(v["wall_s"], 1), "tier": "+".join(sorted(v["tier"]))}
            for f, v in sorted(files.items(), key=lambda kv: -kv[1]["wall_s"])
        ],
        "slowest": [
            {
                "test": r["nodeid"],
                "wall_s": round(r["wall_s"], 1),
                "cpu_s": round(r["cpu_s"] + r["child_cpu_s"], 1),
                "sleep_s": round(r["sleep_s"], 1),
                "child_alive_s": round(r["child_alive_s"], 1),
                "waits_on": waits_on(r),
            }
            for r in slowest
        ],
    }


def _minutes(seconds: float | None) -> str:
    if seconds is None:
        return "—"
    return f"{seconds:.0f} s ({seconds / 60:.1f} min)"


def render(doc: dict[str, Any]) -> str:
    lines = ["# Test suite durations", ""]
    runs = doc["runs"]
    lines += [
        "| run | command | tests | elapsed | workers | Σ test wall | Σ CPU (tests + children) |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for label, run in runs.items():
        every = run["tiers"].get("all", {"tests": 0, "wall_s": 0, "cpu_s": 0})
        lines.append(
            f"| {label} | `{run['command']}` | {every['tests']} | {_minutes(run['elapsed_s'])} | {run['workers']} "
            f"| {every['wall_s']:.0f} s | {every['cpu_s']:.0f} s |"
        )
    lines.append("")
    lines.append(
        "Elapsed: the command's wall time, set-up check included (not the fresh clone's set-up). "
        "Σ test wall adds every test's own wall time (above the elapsed time when workers run "
        "side by side)."
    )
    for label, run in runs.items():
        lines += ["", f"## {label} ({run['date']}, {run['machine']['cpus']} CPUs)", ""]
        lines += ["| tier | tests | Σ wall | Σ CPU |", "|---|---:|---:|---:|"]
        for tier, t in run["tiers"].items():
            lines.append(f"| {tier} | {t['tests']} | {t['wall_s']:.0f} s | {t['cpu_s']:.0f} s |")
        outcomes = ", ".join(f"{n} {word}" for word, n in run["outcomes"].items())
        lines += ["", f"Outcomes: {outcomes}; exit code {run['exit_code']}.", ""]
        lines += ["| file | tier | tests | Σ wall |", "|---|---|---:|---:|"]
        for f in run["files"]:
            lines.append(f"| `{f['file']}` | {f['tier']} | {f['tests']} | {f['wall_s']:.1f} s |")
        lines += ["", f"The {len(run['slowest'])} slowest tests:", ""]
        lines += ["| test | wall | CPU | sleep | a child alive | waits on |", "|---|---:|---:|---:|---:|---|"]
        for s in run["slowest"]:
            lines.append(
                f"| `{s['test']}` | {s['wall_s']:.1f} s | {s['cpu_s']:.1f} s | {s['sleep_s']:.1f} s "
                f"| {s['child_alive_s']:.1f} s | {s['waits_on']} |"
            )
    return "\n".join(lines) + "\n"


def run_suite(quick: bool, pytest_args: list[str], records: Path) -> tuple[float, int, str]:
    command = [
        "bash",
        str(REPO / "ros2_ws" / "test.sh"),
        *(["--quick"] if quick else []),
        "-p",
        "durations_plugin",
        *pytest_args,
    ]
    env = dict(os.environ)
    env["UAV_COOP_TEST_TIMINGS"] = str(records)
    bench = str(Path(__file__).resolve().parent)
    env["PYTHONPATH"] = bench + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    shown = " ".join(["ros2_ws/test.sh", *(["--quick"] if quick else []), *pytest_args])
    print(f"bench_durations: running {shown}", file=sys.stderr)
    start = time.monotonic()
    code = subprocess.run(command, cwd=REPO, env=env, check=False).returncode
    return time.monotonic() - start, code, shown


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--label", default="now", help="the run's name in the result file (default: now)")
    parser.add_argument("--quick", action="store_true", help="run the quick tier (ros2_ws/test.sh --quick)")
    parser.add_argument(
        "--records",
        type=Path,
        metavar="DIR",
        help="render the plugin records already in DIR instead of running the suite",
    )
    parser.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help=f"add the run to DIR/{NAME}.json (keeping its other runs) and write {NAME}.md; "
        "without --out nothing is written and the table is printed",
    )
    parser.add_argument("pytest_args", nargs="*", help="arguments for pytest (after --)")
    args = parser.parse_args(argv)
    if args.records is not None:
        if not args.records.is_dir():
            parser.error(f"--records {args.records}: no such folder")
        records = read_records(args.records)
        elapsed, code, shown = None, None, "(records of an earlier run)"
    else:
        with tempfile.TemporaryDirectory(prefix="uav_coop_durations_") as tmp:
            elapsed, code, shown = run_suite(args.quick, args.pytest_args, Path(tmp))
            records = read_records(Path(tmp))
    if not records:
        print("bench_durations: no test recorded anything", file=sys.stderr)
        return 1
    run = summarise(records, elapsed, code, shown)
    previous: dict[str, Any] = {}
    if args.out is not None and (args.out / f"{NAME}.json").is_file():
        previous = json.loads((args.out / f"{NAME}.json").read_text())
    doc = {"runs": {**previous.get("runs", {}), args.label: run}}
    publish(doc, NAME, render, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
