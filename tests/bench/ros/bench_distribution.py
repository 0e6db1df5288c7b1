"""Benchmark of the cost of being distributed (issue: scale).

The same mission (the lock-step bench's team scenario: the default scenario with m UAVs
along the border, seed 0) flown side by side in one run:

- **in process**: the engine in agents mode (one Agent per UAV, the exchange of the ROS
  system), CPU per step of this process: as ``uavcoop run`` flies it (agents whose views
  agree share one negotiation) and with each agent planning alone (the work of the nodes);
- **ROS**: ``ros2_ws/run_mission.sh`` in each asked layout, CPU per step summed over every
  process (the world's from results.json, each UAV process's from its log, once per process);
- **protocol floor**: the lock-step exchange against null UAVs that plan nothing
  (``bench_lockstep.protocol_floor``), whose rate bounds any planner's on this machine;
- **start-up**: wall seconds from starting run_mission.sh to the world's first step, and
  from its last step to the script's exit (each node's log stamps the moments), for the
  team missions and for the built-in scenarios of ``--startup-scenarios`` (the main job's
  ``default`` among them: a transit with a ground station first).

Both transports fly the same mission (their outcomes are compared: a row whose outcomes
differ is flagged). With ``--profile`` the ROS missions of the largest team run once more
under cProfile (``UAV_COOP_PROFILE``), and the top of the world's and one UAV process's
profile are kept with the result.

With --out DIR it writes DIR/distribution.json and distribution.md (the committed ones are
in tests/bench/results/). Run it as
`source ros2_ws/env.sh && python tests/bench/ros/bench_distribution.py --out tests/bench/results`.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import os
import pstats
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

from uav_coop.scenario import ScenarioError, load_scenario, scenario_to_dict
from uav_coop.sim.mission import Mission
from uav_coop.sim.runner import LocalTeam, fly

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_lockstep import protocol_floor, team_scenario
from benchlib import add_out_argument, int_list, machine, positive, publish, run_mission_sh

AGENT_CPU = re.compile(r"this UAV used ([0-9.]+) ms CPU per step")
STAMP = re.compile(r"^\[\w+\] \[([0-9.]+)\] \[[\w/]+\]: (.*)$")
FIRST_STEP = "connected; starting"
LAST_STEP = "mission over at step"
#: What results.json says that depends on the transport's timing alone.
OUTCOME_KEYS = ("steps", "all_found", "credits")


def layout_name(per_process: str, m: int) -> str:
    names = {"1": "process per UAV", str(m): "one process", "auto": "auto"}
    return names.get(per_process, f"{per_process} per process")


def say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def in_process(scenario: Any, repeats: int, share: bool) -> dict[str, Any]:
    """The mission in this process, ``repeats`` times (``share``: agents whose views agree
    share a negotiation, as ``uavcoop run``); the median run's CPU per step."""
    runs = []
    for _ in range(repeats):
        mission: Mission[Any] = Mission(scenario)
        fly(mission, LocalTeam(mission, share_negotiation=share))
        doc = mission.result().to_dict()
        runs.append({"cpu_ms_per_step": doc["timing"]["cpu_ms_per_step"], "steps_per_s": doc["timing"]["steps_per_s"]})
    runs.sort(key=lambda r: r["cpu_ms_per_step"])
    return {**runs[len(runs) // 2], "outcome": {k: doc[k] for k in OUTCOME_KEYS}}


def _stamps(log: Path, text: str) -> list[float]:
    out = []
    for line in log.read_text(errors="replace").splitlines():
        if (m := STAMP.match(line)) and text in m.group(2):
            out.append(float(m.group(1)))
    return out


def ros_run(path: Path | str, out: Path, per_process: str, timeout: float, env: dict[str, str] | None = None) -> dict:
    """One mission through run_mission.sh (benchlib.run_mission_sh): its CPU per step, rate,
    start-up and shut-down, and outcome."""
    started = time.time()
    run_mission_sh(["--scenario", str(path), "--out", str(out), "--uavs-per-process", per_process], timeout, env)
    ended = time.time()
    doc = json.loads((out / "results.json").read_text())
    logs = out / "logs"
    # Each node reports its process's CPU: a packed process's nodes report the same process,
    # so each log (one process) counts once, by its largest report.
    uav_cpu = [max(float(v) for v in f) for log in logs.glob("uav*.log") if (f := AGENT_CPU.findall(log.read_text()))]
    ground_cpu = AGENT_CPU.findall((logs / "ground.log").read_text()) if (logs / "ground.log").exists() else []
    world_log = logs / "world.log"
    first, last = _stamps(world_log, FIRST_STEP), _stamps(world_log, LAST_STEP)
    world_cpu = doc["timing"]["cpu_ms_per_step"]
    return {
        "steps": doc["timing"]["steps"],
        "steps_per_s": doc["timing"]["steps_per_s"],
        "world_cpu_ms_per_step": world_cpu,
        "uav_cpu_ms_per_step": round(sum(uav_cpu), 3),
        "uav_processes": len(uav_cpu),
        "cpu_ms_per_step": round(world_cpu + sum(uav_cpu) + sum(float(v) for v in ground_cpu[-1:]), 3),
        "startup_s": round(first[0] - started, 3) if first else math.nan,
        "shutdown_s": round(ended - last[-1], 3) if last else math.nan,
        "all_uavs_flew": "lost UAVs none" in world_log.read_text(),
        "outcome": {k: doc[k] for k in OUTCOME_KEYS},
    }


def median_run(runs: list[dict]) -> dict:
    runs = sorted(runs, key=lambda r: r["cpu_ms_per_step"])
    out = dict(runs[len(runs) // 2])
    for key in ("startup_s", "shutdown_s", "steps_per_s"):
        out[key] = statistics.median(r[key] for r in runs)
    out["steps_per_s_runs"] = [r["steps_per_s"] for r in runs]
    out["startup_s_runs"] = [r["startup_s"] for r in runs]
    return out


def profile_top(paths: list[Path], lines: int) -> str:
    stats = pstats.Stats(str(paths[0]), stream=(buf := io.StringIO()))
    for p in paths[1:]:
        stats.add(str(p))
    stats.sort_stats("tottime").print_stats(lines)
    text = buf.getvalue()
    # Keep the table: the header line and the rows, without this machine's paths.
    rows = text[text.index("ncalls") :] if "ncalls" in text else text
    return re.sub(r"(/[^\s:()]+/)(?=[^/\s:()]+\.py)", "", rows).rstrip()


def profiles(path: Path, m: int, per_process: str, timeout: float, lines: int) -> dict[str, str]:
    """The ROS mission once more under cProfile: the top of the world's and a UAV process's."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "prof"
        folder.mkdir()
        ros_run(path, Path(tmp) / "out", per_process, timeout, env={**os.environ, "UAV_COOP_PROFILE": str(folder)})
        world = sorted(folder.glob("world_sim-*.prof"))
        uav = sorted(folder.glob("uav_agent-*.prof"))[:1]
        return {"world": profile_top(world, lines) if world else "", "uav": profile_top(uav, lines) if uav else ""}


def measure(args: argparse.Namespace) -> dict:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for m in args.teams:
            scenario = team_scenario(m, args.k_max)
            path = Path(tmp) / f"team{m}.yaml"
            path.write_text(yaml.safe_dump(scenario_to_dict(scenario)))
            repeats = args.repeats if m <= 16 else 1
            say(f"{m} UAVs: in process")
            local = in_process(scenario, repeats, share=True)
            alone = in_process(scenario, repeats, share=False)
            row: dict[str, Any] = {"uavs": m, "k_max": args.k_max, "in_process": local, "alone": alone, "ros": {}}
            for layout in args.layouts:
                per_process = str(m) if layout == "one" else layout
                runs = []
                for r in range(repeats):
                    say(f"{m} UAVs: ROS, {layout_name(per_process, m)}, run {r + 1}/{repeats}")
                    try:
                        runs.append(ros_run(path, Path(tmp) / f"out{m}-{layout}-{r}", per_process, args.timeout))
                    except RuntimeError as exc:
                        say(f"  {exc}")
                if not runs:
                    row["ros"][layout] = {"failed": True}
                    continue
                got = median_run(runs)
                got["cpu_ratio"] = round(got["cpu_ms_per_step"] / local["cpu_ms_per_step"], 2)
                got["cpu_ratio_alone"] = round(got["cpu_ms_per_step"] / alone["cpu_ms_per_step"], 2)
                got["same_outcome"] = all(r["outcome"] == local["outcome"] == alone["outcome"] for r in runs)
                row["ros"][layout] = got
            if m <= args.floor_up_to:
                say(f"{m} UAVs: protocol floor")
                try:
                    row["floor"] = protocol_floor(m, args.floor_steps)
                except RuntimeError as exc:
                    row["floor"] = {"failed": str(exc)}
            rows.append(row)
        result: dict[str, Any] = {"machine": machine(), "rows": rows, "layouts": args.layouts, "startup": []}
        for name in args.startup_scenarios:
            runs = []
            for r in range(args.repeats):
                say(f"start-up: {name}, run {r + 1}/{args.repeats}")
                runs.append(ros_run(name, Path(tmp) / f"start-{name}-{r}", "auto", args.timeout))
            result["startup"].append({"scenario": name, **median_run(runs)})
        if args.profile:
            m = max(args.teams) if args.profile_uavs is None else args.profile_uavs
            path = Path(tmp) / f"profile{m}.yaml"
            path.write_text(yaml.safe_dump(scenario_to_dict(team_scenario(m, args.k_max))))
            say(f"{m} UAVs: profiles (a process per UAV)")
            result["profile"] = {"uavs": m, **profiles(path, m, "1", args.timeout, args.profile_lines)}
    for key in ("in_process", "alone"):
        growth = [r[key]["cpu_ms_per_step"] for r in rows if r["uavs"] in (4, 16)]
        if len(growth) == 2:
            result[f"{key}_exponent_4_16"] = round(math.log(growth[1] / growth[0]) / math.log(4), 2)
    return result


def _fmt(v: Any, spec: str = ".1f") -> str:
    return "—" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def render(result: dict) -> str:
    lines = [
        "# The cost of being distributed",
        "",
        f"{result['machine']['cpus']} CPUs. The lock-step bench's team mission (default scenario, m UAVs along "
        "the border, seed 0), in process (agents mode) and through run_mission.sh, side by side in one run. "
        "CPU per step: the in-process engine's, as `uavcoop run` flies it (agents whose views agree share one "
        "negotiation) and with each agent planning alone (what each UAV node does); the ROS system's summed "
        "over every process. Medians of the runs (one run above 16 UAVs). Start-up: run_mission.sh started to "
        "the first step; shut-down: the last step to the script's exit (it writes the figures).",
        "",
        "| UAVs | layout | steps | in-process CPU ms/step | each alone | ROS CPU ms/step | ratio (target ≤ 2) "
        "| ratio to alone | world | UAVs | ROS steps/s | protocol floor steps/s | share of floor | start-up s "
        "| shut-down s | same outcome |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for row in result["rows"]:
        local, alone = row["in_process"], row["alone"]
        floor = row.get("floor", {}).get("steps_per_s")
        for layout, got in row["ros"].items():
            head = f"| {row['uavs']} | {layout} |"
            cpu = f"{local['cpu_ms_per_step']:.2f} | {alone['cpu_ms_per_step']:.2f}"
            if got.get("failed"):
                lines.append(f"{head} — | {cpu} | failed |" + " |" * 10)
                continue
            share = f"{100 * got['steps_per_s'] / floor:.0f}%" if floor else "—"
            flew = "" if got["all_uavs_flew"] else " (not every UAV flew)"
            lines.append(
                f"{head} {got['steps']} | {cpu} | {got['cpu_ms_per_step']:.2f} | {got['cpu_ratio']:.2f} "
                f"| {got['cpu_ratio_alone']:.2f} | {got['world_cpu_ms_per_step']:.2f} | "
                f"{got['uav_cpu_ms_per_step']:.2f} | {got['steps_per_s']:.1f} | {_fmt(floor)} | {share} | "
                f"{_fmt(got['startup_s'], '.2f')} | {_fmt(got['shutdown_s'], '.2f')} | "
                f"{'yes' if got['same_outcome'] else 'NO'}{flew} |"
            )
    growth = [
        f"m^{result[k + '_exponent_4_16']} {what}"
        for k, what in (("in_process", "as `uavcoop run` flies it"), ("alone", "with each agent planning alone"))
        if k + "_exponent_4_16" in result
    ]
    if growth:
        lines += ["", f"In-process CPU per step from 4 to 16 UAVs grows as {' and '.join(growth)} (target ≤ m^1.3)."]
    if result.get("startup"):
        lines += [
            "",
            "## Start-up of the built-in scenarios (run_mission.sh, the default layout)",
            "",
            "| scenario | start-up s (median) | runs | shut-down s | steps |",
            "|---|---:|---|---:|---:|",
        ]
        for s in result["startup"]:
            runs = ", ".join(f"{v:.2f}" for v in s["startup_s_runs"])
            lines.append(f"| {s['scenario']} | {s['startup_s']:.2f} | {runs} | {s['shutdown_s']:.2f} | {s['steps']} |")
    prof = result.get("profile")
    if prof:
        for who in ("world", "uav"):
            lines += [
                "",
                f"## Profile of the {'world' if who == 'world' else 'first UAV process'} at {prof['uavs']} UAVs "
                "(a process per UAV, CPU time, top by own time)",
                "",
                "```",
                prof[who],
                "```",
            ]
    return "\n".join(lines) + "\n"


def names(text: str) -> list[str]:
    return [x.strip() for x in text.split(",") if x.strip()]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--teams", type=int_list, default=[4, 16, 64], help="team sizes (default 4,16,64)")
    parser.add_argument(
        "--layouts",
        type=names,
        default=["auto"],
        help="run_mission.sh --uavs-per-process values, comma-separated; 'one' = all in one process (default: auto)",
    )
    parser.add_argument("--repeats", type=positive, default=3, help="runs per team of up to 16 UAVs (default 3)")
    parser.add_argument("--k-max", type=positive, default=100, help="mission length limit in steps (default 100)")
    parser.add_argument("--floor-steps", type=positive, default=200, help="steps of the protocol floor (default 200)")
    parser.add_argument("--floor-up-to", type=positive, default=16, help="protocol floor up to this team (default 16)")
    parser.add_argument("--timeout", type=positive, default=900, help="wall seconds per ROS mission (default 900)")
    parser.add_argument(
        "--startup-scenarios",
        type=names,
        default=["default", "ingress"],
        help="built-in scenarios whose start-up is timed too, comma-separated (default: default,ingress; "
        "ingress is what run_mission.sh flies without --scenario)",
    )
    parser.add_argument("--profile", action="store_true", help="profile the world and a UAV (a process each)")
    parser.add_argument("--profile-uavs", type=positive, default=None, help="team to profile (default: the largest)")
    parser.add_argument("--profile-lines", type=positive, default=15, help="rows of each profile kept (default 15)")
    add_out_argument(parser, "distribution.json and distribution.md")
    args = parser.parse_args(argv)
    for layout in args.layouts:
        if layout not in ("auto", "one") and not layout.isdigit():
            parser.error(f"--layouts: {layout!r} is not auto, one or a number of UAVs per process")
    for name in args.startup_scenarios:
        try:
            load_scenario(name)
        except ScenarioError as exc:
            parser.error(f"--startup-scenarios: {exc}")
    result = measure(args)
    print(publish(result, "distribution", render, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
