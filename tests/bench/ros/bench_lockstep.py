"""Benchmark of the ROS system (issue: the ROS 2 Jazzy system).

Lock-step steps per second of a search mission with 4, 8 and 16 UAV processes (plus the
world process), started by ros2_ws/run_mission.sh exactly as a user would; messages and
bytes per step; and, in the same run, the rclpy loopback round-trip time between two
processes with the same QoS, the floor of any exchange, and the protocol floor: the same
lock-step exchange against null UAVs that plan nothing (null_uav.py). Per-process CPU per
step comes from results.json (world) and the UAVs' logs. Targets: >= 200 steps/s with 4
UAVs on 2 cores, >= 50 with 16.

With --out DIR it writes DIR/lockstep.json and lockstep.md (the committed ones are in
tests/bench/results/). With --baseline CHECKOUT it instead compares the lock-step rate of
this checkout with another's, run by run. Run it as
`source ros2_ws/env.sh && python tests/bench/ros/bench_lockstep.py --out tests/bench/results`.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.serialization import serialize_message
from std_msgs.msg import Header

from uav_agent import conversions as agent_conv
from uav_coop import protocol
from uav_coop.scenario import border_team, load_scenario, parse_scenario, scenario_to_dict
from uav_coop.sim.mission import Deliveries, Mission, StepStart
from uav_coop.sim.runner import LocalTeam, Payload, fly
from uav_coop_msgs.msg import Command, Observation, RadioDelivery, TeamMessage
from uav_coop_ros.domains import claim_domain
from uav_coop_ros.node_tools import qos_profile, sim_time
from world_sim import conversions as world_conv

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchlib import REPO, add_out_argument, die_with_parent, int_list, machine, positive, publish

HERE = Path(__file__).resolve().parent
WS = REPO / "ros2_ws"
TARGETS = {4: 200.0, 16: 50.0}
STATS_EVERY = 10  # the world node's default
REPEATS = 5


def team_scenario(m: int, k_max: int):
    """The default scenario with m vehicles spread along the border, heading inwards."""
    doc = scenario_to_dict(load_scenario("default"))
    doc["vehicles"] = border_team(50, 50, m)
    doc["k_max"] = k_max
    doc["name"] = f"bench-{m}-uavs"
    return parse_scenario(doc, "<bench>")


def rtt_floor(n_pings: int = 400) -> dict:
    echo = subprocess.Popen([sys.executable, str(HERE / "pingpong.py")], preexec_fn=die_with_parent())
    rclpy.init()
    node = rclpy.create_node("bench_ping")
    qos = qos_profile(protocol.LOCKSTEP)
    pub = node.create_publisher(TeamMessage, "/bench/ping", qos)
    got: list[int] = []
    node.create_subscription(TeamMessage, "/bench/pong", lambda m: got.append(m.seq), qos)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        end = time.monotonic() + 30
        while (
            pub.get_subscription_count() == 0 or node.count_publishers("/bench/pong") == 0
        ) and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        rtts, publish_calls = [], []
        for seq in range(n_pings):
            msg = TeamMessage(seq=seq)
            t0 = time.perf_counter()
            pub.publish(msg)
            publish_calls.append(time.perf_counter() - t0)
            while seq not in got:
                if time.perf_counter() - t0 > 30:
                    raise SystemExit(f"bench_lockstep.py: ping {seq} got no answer in 30 s")
                executor.spin_once(timeout_sec=1.0)
            rtts.append(time.perf_counter() - t0)
        warm = min(50, n_pings // 4)
        rtts, publish_calls = rtts[warm:], publish_calls[warm:]
        return {
            "pings": len(rtts),
            "publish_call_us_median": round(1e6 * statistics.median(publish_calls), 1),
            "rtt_ms_median": round(1e3 * statistics.median(rtts), 3),
            "rtt_ms_mean": round(1e3 * statistics.fmean(rtts), 3),
        }
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        echo.terminate()
        echo.wait()


#: Wall seconds without a step's progress before the protocol floor sends its messages again.
RESEND_AFTER_S = 2.0


def protocol_floor(m: int, steps: int = 300) -> dict:
    """The lock-step protocol alone: this process plays the world (same topics, types, QoS
    and executor as world_sim, no simulation) against ``m`` null_uav.py processes (no
    belief, no planner). Its rate bounds what any planner can reach on this machine."""
    dies = die_with_parent()
    echoes = [subprocess.Popen([sys.executable, str(HERE / "null_uav.py"), str(i)], preexec_fn=dies) for i in range(m)]
    rclpy.init()
    node = rclpy.create_node("world_sim")  # the null UAVs wait for the world's readers (JoinWhenHeard)
    qos = qos_profile(protocol.LOCKSTEP)
    obs_pubs = [node.create_publisher(Observation, protocol.observation_topic(i), qos) for i in range(m)]
    delivery_pubs = [node.create_publisher(RadioDelivery, protocol.radio_in_topic(i), qos) for i in range(m)]
    state = {"step": -1, "radios": {}, "commands": set(), "resent": 0}

    def begin_step() -> None:
        state["step"] += 1
        state["radios"], state["commands"] = {}, set()
        stamp = sim_time(state["step"], 1.0)
        for i, pub in enumerate(obs_pubs):
            pub.publish(Observation(header=Header(stamp=stamp), step=state["step"], uav_id=i, cell_x=1, cell_y=1))

    def resend() -> None:
        """The step's messages again to the UAVs that have not answered: a reliable VOLATILE
        writer's first sample can miss a reader that has not matched it yet (seen once under
        a loaded test run as a floor that never started), and the null UAVs answer each step's
        messages however often they come."""
        state["resent"] += 1
        stamp = sim_time(state["step"], 1.0)
        for i, pub in enumerate(obs_pubs):
            if i not in state["radios"]:
                pub.publish(Observation(header=Header(stamp=stamp), step=state["step"], uav_id=i, cell_x=1, cell_y=1))
        if len(state["radios"]) == m:
            for i, pub in enumerate(delivery_pubs):
                if i not in state["commands"]:
                    others = [r for s, r in state["radios"].items() if s != i]
                    pub.publish(world_conv.radio_delivery_to_msg(state["step"], i, others, stamp))

    def on_radio(msg: TeamMessage) -> None:
        if msg.step == state["step"]:
            state["radios"][msg.sender] = msg
            if len(state["radios"]) == m:
                stamp = sim_time(state["step"], 1.0)
                for i, pub in enumerate(delivery_pubs):
                    others = [r for s, r in state["radios"].items() if s != i]
                    pub.publish(world_conv.radio_delivery_to_msg(state["step"], i, others, stamp))

    def on_command(msg: Command) -> None:
        if msg.step == state["step"]:
            state["commands"].add(msg.uav_id)
            if len(state["commands"]) == m and state["step"] < steps:
                begin_step()

    for i in range(m):
        node.create_subscription(TeamMessage, protocol.radio_out_topic(i), on_radio, qos)
        node.create_subscription(Command, protocol.command_topic(i), on_command, qos)
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        end = time.monotonic() + max(120, 5 * m)  # 64 processes take minutes to start on 2 cores
        while any(p.get_subscription_count() == 0 for p in obs_pubs + delivery_pubs) or any(
            node.count_publishers(protocol.command_topic(i)) == 0 for i in range(m)
        ):
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() > end:
                raise RuntimeError(f"the {m} null UAVs did not connect")
        t0, cpu0 = time.perf_counter(), time.process_time()
        begin_step()
        end = time.monotonic() + 300
        seen, since = state["step"], time.monotonic()
        while state["step"] < steps or len(state["commands"]) < m:
            executor.spin_once(timeout_sec=0.2)
            now = time.monotonic()
            if state["step"] != seen:
                seen, since = state["step"], now
            elif now - since > RESEND_AFTER_S:
                resend()
                since = now
            if now > end:
                raise RuntimeError(f"protocol floor with {m} null UAVs stalled at step {state['step']}")
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        return {
            "uavs": m,
            "steps": steps,
            "steps_per_s": round(steps / wall, 1),
            "world_cpu_ms_per_step": round(1e3 * cpu / steps, 3),
            "resent": state["resent"],  # steps whose messages went again (0 on a clean run)
        }
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        for echo in echoes:
            echo.terminate()
        for echo in echoes:
            try:
                echo.wait(timeout=10)
            except subprocess.TimeoutExpired:
                echo.kill()
                echo.wait()


def message_sizes(scenario, steps: int = 40) -> dict:
    """Mean serialized sizes (bytes) of each lock-step message, from the mission in process."""
    sizes: dict[str, list[int]] = {"Observation": [], "TeamMessage": [], "RadioDelivery": [], "Command": []}
    stamp = sim_time(0, 1.0)
    mission: Mission[Payload] = Mission(scenario)

    def measure(start: StepStart, got: Deliveries[Payload]) -> None:
        for obs in start.observations:
            sizes["Observation"].append(len(serialize_message(world_conv.observation_to_msg(obs, stamp))))
        for receiver, reports in got.to_uav.items():
            radios = [agent_conv.report_to_msg(r, stamp) for r in reports]
            sizes["TeamMessage"] += [len(serialize_message(m)) for m in radios]
            delivery = world_conv.radio_delivery_to_msg(got.step, receiver, radios, stamp)
            sizes["RadioDelivery"].append(len(serialize_message(delivery)))

    plans: list[list] = []
    fly(mission, LocalTeam(mission, observer=measure, record_plans=plans), max_steps=steps)
    for step, team_plans in enumerate(plans):
        for p in team_plans:
            sizes["Command"].append(len(serialize_message(agent_conv.command_to_msg(p, step, stamp))))
    return {k: statistics.fmean(v) for k, v in sizes.items()}


AGENT_CPU = re.compile(r"this UAV used ([0-9.]+) ms CPU per step")


def one_run(m: int, path: Path, out: Path, ws: Path = WS) -> dict:
    """One mission through ``ws``'s run_mission.sh (this checkout's, or a baseline's)."""
    script = ws / "run_mission.sh"
    # A process per UAV, as this benchmark has always measured (run_mission.sh's default
    # layout packs them now); a checkout older than the option has only that layout.
    layout = ["--uavs-per-process", "1"] if "--uavs-per-process" in script.read_text() else []
    t0 = time.perf_counter()
    proc = subprocess.run(
        [str(script), "--scenario", str(path), "--out", str(out), *layout],
        capture_output=True,
        text=True,
        timeout=900,
    )
    process_wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"run_mission.sh failed for {m} UAVs:\n{proc.stderr[-2000:]}")
    timing = json.loads((out / "results.json").read_text())["timing"]
    cpu = timing.get("cpu_ms_per_step", timing.get("world_cpu_ms_per_step", 0.0))  # results format 2, 1
    agent_cpu = [float(AGENT_CPU.search(log.read_text()).group(1)) for log in sorted((out / "logs").glob("uav*.log"))]
    return {
        "steps": timing["steps"],
        "wall_s": timing["wall_s"],
        "steps_per_s": timing["steps_per_s"],
        "world_cpu_ms_per_step": cpu,
        "uav_cpu_ms_per_step_mean": round(statistics.fmean(agent_cpu), 3),
        "cpu_ms_per_step_total": round(cpu + sum(agent_cpu), 2),
        "process_wall_s": round(process_wall, 2),
    }


def mission(m: int, k_max: int, repeats: int) -> dict:
    """``repeats`` runs of the same mission; the median run's figures, and every run's rate
    (a mission of this size lasts well under a second: one run is noisy)."""
    scenario = team_scenario(m, k_max)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "s.yaml"
        path.write_text(yaml.safe_dump(scenario_to_dict(scenario)))
        runs = [one_run(m, path, Path(tmp) / f"out{r}") for r in range(repeats)]
    runs.sort(key=lambda r: r["steps_per_s"])
    median = runs[len(runs) // 2]
    sizes = message_sizes(scenario)
    per_step = {  # messages the protocol publishes per step
        "Observation": m,
        "TeamMessage (radio_out)": m,
        "RadioDelivery (radio_in)": m,
        "Command": m,
        "MissionStatus + Clock": 2,
        "LinkStats + markers (every 10 steps)": (m * (m - 1) + 1) / STATS_EVERY,
    }
    lockstep_bytes = m * (sizes["Observation"] + sizes["TeamMessage"] + sizes["RadioDelivery"] + sizes["Command"])
    return {
        "uavs": m,
        **median,
        "steps_per_s_runs": [r["steps_per_s"] for r in runs],
        "step_period_ms": round(1e3 * median["wall_s"] / median["steps"], 3),
        "messages_per_step": round(sum(per_step.values()), 1),
        "lockstep_bytes_per_step": round(lockstep_bytes),
        "message_bytes": {k: round(v, 1) for k, v in sizes.items()},
    }


def against_baseline(baseline: Path, teams: list[int], k_max: int, repeats: int) -> list[dict]:
    """The same missions through this checkout's and ``baseline``'s run_mission.sh, run by
    run in turn (the order alternating), on one machine in one run: the ratio of the median
    rates says whether a change made the lock-step slower."""
    rows = []
    for m in teams:
        scenario = team_scenario(m, k_max)
        this, base = [], []
        this_cpu, base_cpu, this_uav, base_uav = [], [], [], []
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "s.yaml"
            doc = scenario_to_dict(scenario)
            doc.pop("planner")  # MPPP, every version's default: a file an older checkout reads too
            path.write_text(yaml.safe_dump(doc))
            for r in range(repeats):
                order = [(this, this_cpu, this_uav, WS), (base, base_cpu, base_uav, baseline)]
                for runs, cpus, uavs, ws in order if r % 2 == 0 else order[::-1]:
                    run = one_run(m, path, Path(tmp) / f"out{r}-{len(runs)}-{ws == WS}", ws)
                    runs.append(run["steps_per_s"])
                    cpus.append(run["world_cpu_ms_per_step"])
                    uavs.append(run["uav_cpu_ms_per_step_mean"])
                print(f"{m} UAVs, round {r + 1}: this {this[-1]:.1f}, baseline {base[-1]:.1f} steps/s", flush=True)
        row = {
            "uavs": m,
            "steps_per_s_runs": this,
            "baseline_steps_per_s_runs": base,
            "steps_per_s_median": statistics.median(this),
            "baseline_steps_per_s_median": statistics.median(base),
            "world_cpu_ms_per_step_median": statistics.median(this_cpu),
            "baseline_world_cpu_ms_per_step_median": statistics.median(base_cpu),
            "uav_cpu_ms_per_step_median": statistics.median(this_uav),
            "baseline_uav_cpu_ms_per_step_median": statistics.median(base_uav),
        }
        row["ratio"] = round(row["steps_per_s_median"] / row["baseline_steps_per_s_median"], 3)
        rows.append(row)
    return rows


def write_baseline(
    out: Path | None, baseline: Path, rows: list[dict], repeats: int, name: str = "lockstep_vs_baseline"
) -> None:
    head = subprocess.run(["git", "-C", str(WS), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    base = subprocess.run(["git", "-C", str(baseline), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    doc = {
        "machine": machine(),
        "this_commit": head.stdout.strip(),
        "baseline_commit": base.stdout.strip(),
        "repeats": repeats,
        "missions": rows,
    }
    publish(doc, name, render_baseline, out)


def render_baseline(doc: dict) -> str:
    lines = [
        "# Lock-step rate against a baseline commit",
        "",
        f"{doc['machine']['cpus']} CPUs. The same mission through run_mission.sh of this checkout "
        f"(`{doc['this_commit']}`, with its uncommitted changes if any) and of the baseline "
        f"(`{doc['baseline_commit']}`), {doc['repeats']} runs each, in turn with the order alternating.",
        "",
        "| UAV processes | steps/s, median | runs | baseline steps/s, median | baseline runs | ratio "
        "| world CPU ms/step | baseline | UAV CPU ms/step | baseline |",
        "|---:|---:|---|---:|---|---:|---:|---:|---:|---:|",
    ]
    for r in doc["missions"]:
        runs = ", ".join(f"{x:.0f}" for x in r["steps_per_s_runs"])
        base_runs = ", ".join(f"{x:.0f}" for x in r["baseline_steps_per_s_runs"])
        lines.append(
            f"| {r['uavs']} | {r['steps_per_s_median']:.1f} | {runs} | {r['baseline_steps_per_s_median']:.1f} "
            f"| {base_runs} | {r['ratio']:.3f} | {r['world_cpu_ms_per_step_median']:.2f} "
            f"| {r['baseline_world_cpu_ms_per_step_median']:.2f} | {r['uav_cpu_ms_per_step_median']:.2f} "
            f"| {r['baseline_uav_cpu_ms_per_step_median']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Prints its figures; writes lockstep.json and lockstep.md only with --out.",
    )
    parser.add_argument(
        "--uavs", type=int_list, default=[4, 8, 16], help="team sizes, comma-separated (default: 4,8,16)"
    )
    parser.add_argument("--repeats", type=positive, default=REPEATS, help=f"runs per team size (default: {REPEATS})")
    parser.add_argument("--k-max", type=positive, default=150, help="mission length limit in steps (default: 150)")
    parser.add_argument(
        "--floor-steps", type=positive, default=300, help="steps of the protocol-floor exchange (default: 300)"
    )
    parser.add_argument("--pings", type=positive, default=400, help="round trips timed for the RTT (default: 400)")
    add_out_argument(parser, "lockstep.json and lockstep.md (with --baseline: lockstep_vs_baseline.*)")
    parser.add_argument(
        "--baseline",
        type=Path,
        metavar="CHECKOUT",
        help="another checkout (set up with its ros2_ws/setup.sh): compare its lock-step rate with this one's, "
        "run by run, instead of the full benchmark; writes lockstep_vs_baseline.{json,md} with --out",
    )
    parser.add_argument(
        "--name",
        help="with --baseline: the result's file name, NAME.json and NAME.md (default: lockstep_vs_baseline; "
        "the committed raw_relay_vs_baseline compares the raw relay with the commit before it)",
    )
    args = parser.parse_args(argv)
    if args.name is None:
        args.name = "lockstep_vs_baseline"
    elif args.baseline is None:
        parser.error("--name: only with --baseline (it names the comparison's result files)")
    if not re.fullmatch(r"[\w.-]+", args.name):
        parser.error(f"--name: {args.name!r} must be a file name (letters, digits, '_', '.', '-')")
    teams = args.uavs
    baseline = None
    if args.baseline is not None:
        baseline = args.baseline / "ros2_ws" if (args.baseline / "ros2_ws").is_dir() else args.baseline
        if not (baseline / "run_mission.sh").exists():
            parser.error(f"--baseline: {args.baseline} is not a uav_coop checkout (no ros2_ws/run_mission.sh)")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain, _lock = claim_domain()  # held until this process ends
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    if baseline is not None:
        rows = against_baseline(baseline, teams, args.k_max, args.repeats)
        write_baseline(args.out, baseline, rows, args.repeats, args.name)
        return 0
    floor = rtt_floor(args.pings)
    print(json.dumps(floor), flush=True)
    rows = []
    for m in teams:
        row = mission(m, k_max=args.k_max, repeats=args.repeats)
        floor_run = protocol_floor(m, args.floor_steps)
        row["protocol_floor_steps_per_s"] = floor_run["steps_per_s"]
        row["protocol_floor_world_cpu_ms_per_step"] = floor_run["world_cpu_ms_per_step"]
        row["share_of_floor"] = round(row["steps_per_s"] / floor_run["steps_per_s"], 3)
        row["period_over_rtt"] = round(row["step_period_ms"] / floor["rtt_ms_median"], 2)
        target = TARGETS.get(m)
        row["target_steps_per_s"] = target
        row["meets_target"] = None if target is None else row["steps_per_s"] >= target
        rows.append(row)
        print(json.dumps(row), flush=True)
    result = {"machine": machine(), "repeats": args.repeats, "rtt_floor": floor, "missions": rows}
    publish(result, "lockstep", render, args.out)
    return 0


def render(result: dict) -> str:
    return "\n".join(lockstep_table(result, result["repeats"])) + "\n"


def lockstep_table(result: dict, repeats: int) -> list[str]:
    floor, rows = result["rtt_floor"], result["missions"]
    lines = [
        "# Lock-step ROS system benchmark",
        "",
        f"{result['machine']['cpus']} CPUs. rclpy loopback round trip between two processes (same QoS as "
        f"the lock-step topics): median {floor['rtt_ms_median']:.3f} ms over {floor['pings']} pings.",
        "",
        f"One `publish()` call of a small message to one subscriber: median {floor['publish_call_us_median']:.0f} µs. "
        f"Each mission ran {repeats} times; the median run is shown, with every run's rate. "
        "CPU is per step: the world's, and the sum over all processes.",
        "",
        "*Protocol floor*: this process plays the world against m `null_uav.py` processes that answer "
        "each message like a UAV but keep no belief and plan nothing (same topics, types, QoS and "
        "executor). No planner can make a mission faster than that on this machine.",
        "",
        "| UAV processes | steps | steps/s (median) | runs (steps/s) | protocol floor (steps/s) | share of floor "
        "| step period (ms) | period ÷ RTT "
        "| CPU ms/step, all | world CPU ms/step | UAV CPU ms/step (mean) | messages/step "
        "| lock-step bytes/step | target | met |",
        "|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        target = "" if r["target_steps_per_s"] is None else f"≥ {r['target_steps_per_s']:g}"
        met = "" if r["meets_target"] is None else ("yes" if r["meets_target"] else "**no**")
        runs = ", ".join(f"{x:.0f}" for x in r["steps_per_s_runs"])
        lines.append(
            f"| {r['uavs']} | {r['steps']} | {r['steps_per_s']:.1f} | {runs} | {r['protocol_floor_steps_per_s']:.0f} "
            f"| {r['share_of_floor']:.0%} | {r['step_period_ms']:.2f} "
            f"| {r['period_over_rtt']:.1f} | {r['cpu_ms_per_step_total']:.1f} | {r['world_cpu_ms_per_step']:.1f} "
            f"| {r['uav_cpu_ms_per_step_mean']:.2f} | {r['messages_per_step']:.0f} | {r['lockstep_bytes_per_step']} "
            f"| {target} | {met} |"
        )
    return lines


if __name__ == "__main__":
    sys.exit(main())
