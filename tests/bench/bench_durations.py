"""Where the test suite's time goes: per tier, per file, and what each slow test waits on.

Runs ``ros2_ws/test.sh`` (all of it, or ``--quick``) with :mod:`durations_plugin`, which
records every test's wall time, the CPU of the pytest process and of its children, the time
spent in ``time.sleep`` and the time a child process (a mission, a node) was alive. The run
is stored under ``--label`` (``before``, ``after``, ...) in ``test_durations.json``, beside
the runs already there, and ``test_durations.md`` is rendered from it.

    python tests/bench/bench_durations.py --quick -- -k conversions      # print only
    python tests/bench/bench_durations.py --workers 0 tests/core/test_stats.py
    python tests/bench/bench_durations.py --fresh-clone --label after --out tests/bench/results

``--fresh-clone`` measures what CI measures: a clone of the repository's ``--commit``
(default HEAD) in a temporary folder, where ``bash .ci/run`` builds its own workspace (venv,
wheels, colcon) and runs the suite; the set-up is timed apart from pytest. Arguments after
``--`` go to pytest (not with ``--fresh-clone``: CI passes none). ``--records DIR`` renders
the plugin records of an earlier run instead of running anything.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchlib import BENCH, REPO, machine, publish

NAME = "test_durations"
SLOWEST = 30


def waits_on(record: dict[str, Any], cpu_share: float = 1.0) -> str:
    """What a test's wall time mostly went on, from the plugin's measurements. ``cpu_share``:
    the most of a core one worker gets (cores ÷ workers, at most 1): four workers on two
    cores compute at half speed each, and a test computing all along shows half its wall."""
    wall = max(record["wall_s"], 1e-9)
    children = record.get("children") or {}
    if record["child_alive_s"] >= 0.5 * wall and children:
        names = ", ".join(f"{name} ×{n}" if n > 1 else name for name, n in list(children.items())[:3])
        return f"processes ({names})"
    if record["child_cpu_s"] >= 0.3 * wall:  # children not started through subprocess
        return "a pool of worker processes (multiprocessing, Dask)"
    if record["sleep_s"] >= 0.3 * wall:
        return f"sleep ({record['sleep_s']:.1f} s)"
    if record["cpu_s"] >= 0.6 * wall * cpu_share:
        return "CPU in the test process"
    return "waiting in the test process (ROS discovery, leases, timers)"


def read_records(folder: Path) -> tuple[list[dict[str, Any]], float | None]:
    """The tests' records, and when the first pytest process of the run started (monotonic
    seconds; None for records written before the plugin noted it)."""
    records, starts = [], []
    for path in sorted(folder.glob("*.jsonl")):
        for line in path.read_text(encoding="utf-8").splitlines():
            if not line.strip():
                continue
            record = json.loads(line)
            if record.get("kind") == "session":
                starts.append(record["started"])
            else:
                records.append(record)
    return records, min(starts) if starts else None


def summarise(
    records: list[dict[str, Any]], elapsed_s: float | None, setup_s: float | None, exit_code: int | None, command: str
) -> dict[str, Any]:
    """The run's document: totals per tier and per file, and the slowest tests."""
    tiers: dict[str, dict[str, float]] = defaultdict(lambda: {"tests": 0, "wall_s": 0.0, "cpu_s": 0.0})
    files: dict[str, dict[str, Any]] = defaultdict(lambda: {"tests": 0, "wall_s": 0.0, "cpu_s": 0.0, "tier": set()})
    outcomes: dict[str, int] = defaultdict(int)
    for r in records:
        cpu = r["cpu_s"] + r["child_cpu_s"]
        for key, table in ((r["tier"], tiers), ("all", tiers)):
            table[key]["tests"] += 1
            table[key]["wall_s"] += r["wall_s"]
            table[key]["cpu_s"] += cpu
        files[r["file"]]["tests"] += 1
        files[r["file"]]["wall_s"] += r["wall_s"]
        files[r["file"]]["cpu_s"] += cpu
        files[r["file"]]["tier"].add(r["tier"])
        outcomes[r["outcome"]] += 1
    slowest = sorted(records, key=lambda r: -r["wall_s"])[:SLOWEST]
    workers = sorted({r["worker"] for r in records})
    cpu_share = min(1.0, (os.cpu_count() or 1) / max(len(workers), 1))
    return {
        "machine": machine(),
        "date": time.strftime("%Y-%m-%d"),
        "command": command,
        "elapsed_s": None if elapsed_s is None else round(elapsed_s, 1),
        "setup_s": None if setup_s is None else round(setup_s, 1),
        "exit_code": exit_code,
        "workers": len(workers),
        "outcomes": dict(sorted(outcomes.items())),
        "tiers": {
            k: {"tests": int(v["tests"]), "wall_s": round(v["wall_s"], 1), "cpu_s": round(v["cpu_s"], 1)}
            for k, v in sorted(tiers.items())
        },
        "files": [
            {
                "file": f,
                "tests": v["tests"],
                "wall_s": round(v["wall_s"], 1),
                "cpu_s": round(v["cpu_s"], 1),
                "tier": "+".join(sorted(v["tier"])),
            }
            for f, v in sorted(files.items(), key=lambda kv: -kv[1]["wall_s"])
        ],
        "slowest": [
            {
                "test": r["nodeid"],
                "wall_s": round(r["wall_s"], 1),
                "cpu_s": round(r["cpu_s"] + r["child_cpu_s"], 1),
                "sleep_s": round(r["sleep_s"], 1),
                "child_alive_s": round(r["child_alive_s"], 1),
                "waits_on": waits_on(r, cpu_share),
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
        "| run | command | tests | elapsed | of it set-up | workers | Σ test wall | Σ CPU (tests + children) |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for label, run in runs.items():
        every = run["tiers"].get("all", {"tests": 0, "wall_s": 0, "cpu_s": 0})
        lines.append(
            f"| {label} | `{run['command']}` | {every['tests']} | {_minutes(run['elapsed_s'])} "
            f"| {_minutes(run.get('setup_s'))} | {run['workers']} | {every['wall_s']:.0f} s | {every['cpu_s']:.0f} s |"
        )
    lines.append("")
    lines.append(
        "Elapsed: the command's wall time; of it set-up: the time before pytest started (a fresh "
        "clone's venv, wheels and colcon build; the hash checks otherwise). Σ test wall adds every "
        "test's own wall time (above the elapsed time when workers run side by side); Σ CPU counts "
        "the pytest processes and the children they waited for."
    )
    for label, run in runs.items():
        lines += ["", f"## {label} ({run['date']}, {run['machine']['cpus']} CPUs)", ""]
        lines += ["| tier | tests | Σ wall | Σ CPU |", "|---|---:|---:|---:|"]
        for tier, t in run["tiers"].items():
            lines.append(f"| {tier} | {t['tests']} | {t['wall_s']:.0f} s | {t['cpu_s']:.0f} s |")
        outcomes = ", ".join(f"{n} {word}" for word, n in run["outcomes"].items())
        lines += ["", f"Outcomes: {outcomes}; exit code {run['exit_code']}.", ""]
        lines += ["| file | tier | tests | Σ wall | Σ CPU |", "|---|---|---:|---:|---:|"]
        for f in run["files"]:
            cpu = f"{f['cpu_s']:.1f} s" if "cpu_s" in f else "—"
            lines.append(f"| `{f['file']}` | {f['tier']} | {f['tests']} | {f['wall_s']:.1f} s | {cpu} |")
        lines += ["", f"The {len(run['slowest'])} slowest tests:", ""]
        lines += ["| test | wall | CPU | sleep | a child alive | waits on |", "|---|---:|---:|---:|---:|---|"]
        for s in run["slowest"]:
            lines.append(
                f"| `{s['test']}` | {s['wall_s']:.1f} s | {s['cpu_s']:.1f} s | {s['sleep_s']:.1f} s "
                f"| {s['child_alive_s']:.1f} s | {s['waits_on']} |"
            )
    return "\n".join(lines) + "\n"


def _timed(command: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, int, float]:
    """Run ``command``; its wall time, exit status and when it started (monotonic)."""
    start = time.monotonic()
    code = subprocess.run(command, cwd=cwd, env=env, check=False).returncode
    return time.monotonic() - start, code, start


def _plugin_env(records: Path, bench: Path) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("PYTEST_ADDOPTS", None)  # a run of its own, also when this runs inside a timed suite
    env["UAV_COOP_TEST_TIMINGS"] = str(records)
    env["PYTHONPATH"] = str(bench) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def run_suite(quick: bool, workers: int | None, pytest_args: list[str], records: Path) -> tuple[float, int, float, str]:
    """ros2_ws/test.sh in this checkout."""
    tier = (["--quick"] if quick else []) + ([] if workers is None else ["--workers", str(workers)])
    command = ["bash", str(REPO / "ros2_ws" / "test.sh"), *tier, "-p", "durations_plugin", *pytest_args]
    shown = " ".join(["ros2_ws/test.sh", *tier, *pytest_args])
    print(f"bench_durations: running {shown}", file=sys.stderr)
    elapsed, code, start = _timed(command, REPO, _plugin_env(records, BENCH))
    return elapsed, code, start, shown


def run_fresh_clone(commit: str, records: Path, work: Path) -> tuple[float, int, float, str]:
    """``bash .ci/run`` in a fresh clone of ``commit``, as CI runs it (its own venv and build)."""
    rev = subprocess.run(
        ["git", "-C", str(REPO), "rev-parse", "--verify", f"{commit}^{{commit}}"], capture_output=True, text=True
    )
    if rev.returncode != 0:
        raise SystemExit(f"bench_durations: --commit {commit!r} names no commit of this repository")
    sha = rev.stdout.strip()
    clone = work / "clone"
    subprocess.run(["git", "clone", "--quiet", "--no-checkout", str(REPO), str(clone)], check=True)
    subprocess.run(["git", "-C", str(clone), "checkout", "--quiet", sha], check=True)
    # The plugin as it is now, also into a commit from before it existed.
    shutil.copy(BENCH / "durations_plugin.py", clone / "tests" / "bench" / "durations_plugin.py")
    env = _plugin_env(records, clone / "tests" / "bench")
    env["PYTEST_ADDOPTS"] = (env.get("PYTEST_ADDOPTS", "") + " -p durations_plugin").strip()
    env["CI"] = "true"
    shown = f"bash .ci/run (fresh clone of {sha[:7]})"
    print(f"bench_durations: running {shown} in {clone}", file=sys.stderr)
    elapsed, code, start = _timed(["bash", ".ci/run"], clone, env)
    return elapsed, code, start, shown


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--label", default="now", help="the run's name in the result file (default: now)")
    parser.add_argument("--quick", action="store_true", help="run the quick tier (ros2_ws/test.sh --quick)")
    parser.add_argument(
        "--workers", type=int, metavar="N", help="ros2_ws/test.sh --workers N (default: test.sh's own default)"
    )
    parser.add_argument(
        "--fresh-clone", action="store_true", help="run bash .ci/run in a fresh clone, set-up included, as CI does"
    )
    parser.add_argument("--commit", default="HEAD", help="with --fresh-clone: the commit to clone (default: HEAD)")
    parser.add_argument(
        "--records", type=Path, metavar="DIR", help="render the plugin records already in DIR instead of running"
    )
    parser.add_argument(
        "--elapsed",
        type=float,
        metavar="S",
        help="with --records: the wall time that run's command took, as measured then",
    )
    parser.add_argument(
        "--command",
        metavar="TEXT",
        help="with --records: what that run ran, as the table names it (e.g. 'bash .ci/run (fresh clone of f01245d)')",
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
    if args.fresh_clone and (args.quick or args.pytest_args or args.records or args.workers is not None):
        parser.error(
            "--fresh-clone runs the whole suite as CI does: no --quick, --workers, --records or pytest arguments"
        )
    if args.workers is not None and args.workers < 0:
        parser.error(f"--workers must be 0 or more, got {args.workers}")
    if (args.elapsed is not None or args.command is not None) and args.records is None:
        parser.error("--elapsed and --command go with --records")
    setup = None
    if args.records is not None:
        if not args.records.is_dir():
            parser.error(f"--records {args.records}: no such folder")
        records, _ = read_records(args.records)
        elapsed, code, shown = args.elapsed, None, args.command or "(records of an earlier run)"
    else:
        with tempfile.TemporaryDirectory(prefix="uav_coop_durations_") as tmp:
            work = Path(tmp)
            if args.fresh_clone:
                elapsed, code, start, shown = run_fresh_clone(args.commit, work / "records", work)
            else:
                elapsed, code, start, shown = run_suite(args.quick, args.workers, args.pytest_args, work / "records")
            records, pytest_start = read_records(work / "records") if (work / "records").is_dir() else ([], None)
            setup = None if pytest_start is None else pytest_start - start
    if not records:
        print("bench_durations: no test recorded anything", file=sys.stderr)
        return 1
    run = summarise(records, elapsed, setup, code, shown)
    previous: dict[str, Any] = {}
    if args.out is not None and (args.out / f"{NAME}.json").is_file():
        previous = json.loads((args.out / f"{NAME}.json").read_text())
    doc = {"machine": run["machine"], "runs": {**previous.get("runs", {}), args.label: run}}
    publish(doc, NAME, render, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
