"""Benchmark of the ROS system (issue: the ROS 2 Jazzy system).

Lock-step steps per second of a search mission with 4, 8 and 16 UAV processes (plus the
world process), started by ros2_ws/run_mission.sh exactly as a user would; messages and
bytes per step; and, in the same run, the rclpy loopback round-trip time between two
processes with the same QoS, the floor of any exchange. Targets: >= 200 steps/s with 4 UAVs
on 2 cores, >= 50 with 16.

Writes tests/bench/results/lockstep.json and lockstep.md.
Run: ros2_ws/test.sh is not needed; `source ros2_ws/env.sh && python tests/bench/bench_lockstep.py`.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import serialize_message

from uav_agent import conversions as agent_conv
from uav_coop import protocol
from uav_coop.scenario import border_team, load_scenario, parse_scenario, scenario_to_dict
from uav_coop.sim.agent import Agent
from uav_coop.sim.relay import Relay
from uav_coop.sim.world import World
from uav_coop_msgs.msg import TeamMessage
from world_sim import conversions as world_conv

HERE = Path(__file__).resolve().parent
WS = HERE.parents[1] / "ros2_ws"
TARGETS = {4: 200.0, 16: 50.0}
STATS_EVERY = 10  # the world node's default


def team_scenario(m: int, k_max: int):
    """The default scenario with m vehicles spread along the border, heading inwards."""
    doc = scenario_to_dict(load_scenario("default"))
    doc["vehicles"] = border_team(50, 50, m)
    doc["k_max"] = k_max
    doc["name"] = f"bench-{m}-uavs"
    return parse_scenario(doc, "<bench>")


def rtt_floor(n_pings: int = 400) -> dict:
    echo = subprocess.Popen([sys.executable, str(HERE / "pingpong.py")])
    rclpy.init()
    node = rclpy.create_node("bench_ping")
    qos = agent_conv.qos_profile(protocol.LOCKSTEP)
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
        rtts = []
        for seq in range(n_pings):
            msg = TeamMessage(seq=seq)
            t0 = time.perf_counter()
            pub.publish(msg)
            while seq not in got:
                executor.spin_once(timeout_sec=1.0)
            rtts.append(time.perf_counter() - t0)
        rtts = rtts[50:]  # warm-up
        return {
            "pings": len(rtts),
            "rtt_ms_median": round(1e3 * statistics.median(rtts), 3),
            "rtt_ms_mean": round(1e3 * statistics.fmean(rtts), 3),
        }
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        echo.terminate()
        echo.wait()


def message_sizes(scenario, steps: int = 40) -> dict:
    """Mean serialized sizes (bytes) of each lock-step message, from the core's agents."""
    pub = scenario.public
    agents = [Agent(pub, i, "mppp") for i in range(len(pub.vehicles))]
    world = World(pub, scenario.truth)
    relay = Relay(scenario.comms, scenario.seed, len(agents))
    sizes: dict[str, list[int]] = {"Observation": [], "TeamMessage": [], "RelayComplete": [], "Command": []}
    stamp = world_conv.sim_time(0, 1.0)
    for _ in range(steps):
        for r in world.sense():
            obs = world_conv.observation_to_msg(world.states[r.vehicle_id], r, world.step, False, stamp)
            sizes["Observation"].append(len(serialize_message(obs)))
            report = agents[r.vehicle_id].observe(world.step, r.cell, world.states[r.vehicle_id].heading, r.found_peak)
            sizes["TeamMessage"].append(len(serialize_message(agent_conv.report_to_msg(report, stamp))))
            for receiver in relay.offer(
                r.vehicle_id, world.step, {v: s.cell for v, s in world.states.items()}, range(len(agents))
            ):
                agents[receiver].receive(report)
        senders = list(range(len(agents) - 1))
        sizes["RelayComplete"].append(len(serialize_message(world_conv.relay_complete_to_msg(0, senders, stamp))))
        plans = [a.decide() for a in agents]
        for p in plans:
            sizes["Command"].append(len(serialize_message(agent_conv.command_to_msg(p, world.step, stamp))))
        world.advance({p.vehicle_id: p.wanted_heading for p in plans})
    return {k: statistics.fmean(v) for k, v in sizes.items()}


def mission(m: int, k_max: int) -> dict:
    scenario = team_scenario(m, k_max)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "s.yaml"
        path.write_text(yaml.safe_dump(scenario_to_dict(scenario)))
        t0 = time.perf_counter()
        proc = subprocess.run(
            [str(WS / "run_mission.sh"), "--scenario", str(path), "--out", f"{tmp}/out"],
            capture_output=True,
            text=True,
            timeout=900,
        )
        process_wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise RuntimeError(f"run_mission.sh failed for {m} UAVs:\n{proc.stderr[-2000:]}")
        doc = json.loads(Path(f"{tmp}/out/results.json").read_text())
    steps, wall = doc["timing"]["steps"], doc["timing"]["wall_s"]
    totals = doc["messages"]["totals"]
    sizes = message_sizes(scenario)
    relayed_per_step = totals["delivered"] / max(steps, 1)
    per_step = {  # messages the protocol publishes per step
        "Observation": m,
        "TeamMessage (radio_out)": m,
        "TeamMessage (radio_in)": relayed_per_step,
        "RelayComplete": m,
        "Command": m,
        "MissionStatus + Clock": 2,
        "LinkStats + markers (every 10 steps)": (m * (m - 1) + 1) / STATS_EVERY,
    }
    lockstep_bytes = (
        m * sizes["Observation"]
        + (m + relayed_per_step) * sizes["TeamMessage"]
        + m * sizes["RelayComplete"]
        + m * sizes["Command"]
    )
    return {
        "uavs": m,
        "steps": steps,
        "wall_s": wall,
        "steps_per_s": doc["timing"]["steps_per_s"],
        "step_period_ms": round(1e3 * wall / steps, 3),
        "process_wall_s": round(process_wall, 2),
        "messages_per_step": round(sum(per_step.values()), 1),
        "lockstep_bytes_per_step": round(lockstep_bytes),
        "message_bytes": {k: round(v, 1) for k, v in sizes.items()},
    }


def main() -> None:
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_DOMAIN_ID", "88")
    floor = rtt_floor()
    print(json.dumps(floor), flush=True)
    rows = []
    for m in (4, 8, 16):
        row = mission(m, k_max=150)
        row["period_over_rtt"] = round(row["step_period_ms"] / floor["rtt_ms_median"], 2)
        target = TARGETS.get(m)
        row["target_steps_per_s"] = target
        row["meets_target"] = None if target is None else row["steps_per_s"] >= target
        rows.append(row)
        print(json.dumps(row), flush=True)
    result = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "rtt_floor": floor,
        "missions": rows,
    }
    out = HERE / "results"
    out.mkdir(exist_ok=True)
    (out / "lockstep.json").write_text(json.dumps(result, indent=1) + "\n")
    lines = [
        "# Lock-step ROS system benchmark",
        "",
        f"{result['machine']['cpus']} CPUs. rclpy loopback round trip between two processes (same QoS as "
        f"the lock-step topics): median {floor['rtt_ms_median']:.3f} ms over {floor['pings']} pings.",
        "",
        "| UAV processes | steps | steps/s | step period (ms) | period ÷ RTT | messages/step "
        "| lock-step bytes/step | target | met |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        target = "" if r["target_steps_per_s"] is None else f"≥ {r['target_steps_per_s']:g}"
        met = "" if r["meets_target"] is None else ("yes" if r["meets_target"] else "**no**")
        lines.append(
            f"| {r['uavs']} | {r['steps']} | {r['steps_per_s']:.1f} | {r['step_period_ms']:.2f} "
            f"| {r['period_over_rtt']:.1f} | {r['messages_per_step']:.0f} | {r['lockstep_bytes_per_step']} "
            f"| {target} | {met} |"
        )
    (out / "lockstep.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
