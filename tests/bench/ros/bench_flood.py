"""Benchmark of a flood (issue: trust, second round, item 4): how many forged messages per
topic and step an attacker without the key can send before the mission changes.

Each rate flies one keyed mission of the world and its UAVs (the nodes the scripts start, in
process on a private context and one executor, as the in-process node tests fly them) with a
flooder beside them: a node without the key that, at every step the world announces
(``mission_status``), publishes RATE forged messages on every lock-step topic of every UAV
(``observation``, ``radio_in``, ``radio_out``, ``command``), each one copied from the honest
message's shape. The honest rate is one message per topic and step. A mission is unchanged
when its results.json, compared whole but for the timing keys and the refusal counts the
flood adds (``late_radio``, ``late_commands``), equals the core's run of the same scenario.

With --out DIR writes DIR/flood.json and DIR/flood.md; committed: tests/bench/results.
Run: source ros2_ws/env.sh && python tests/bench/ros/bench_flood.py [--out DIR]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchlib import add_out_argument, machine, positive, publish

from uav_agent import conversions as agent_conv
from uav_agent.agent_node import AgentNode
from uav_coop import protocol
from uav_coop.scenario import load_scenario, scenario_to_dict
from uav_coop.sim.radio import TeamReport
from uav_coop.sim.results import comparable
from uav_coop.sim.runner import run_mission
from uav_coop_msgs.msg import Command, MissionStatus, Observation, RadioDelivery
from uav_coop_ros.auth import new_key_file
from uav_coop_ros.domains import claim_domain
from uav_coop_ros.node_tools import latched_reader, qos_profile, sim_time
from world_sim.world_node import WorldNode

REFUSAL_KEYS = ("late_radio", "late_commands")


def rate_list(text: str) -> list[int]:
    """An argparse type: comma-separated whole numbers of at least 0, e.g. ``0,8,32``."""
    try:
        rates = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a list of whole numbers: {text!r}") from None
    if not rates or min(rates) < 0:
        raise argparse.ArgumentTypeError(f"rates must be whole numbers of at least 0, got {text!r}")
    return rates


class Flooder:
    """A node without the key: ``rate`` forgeries on each lock-step topic of each UAV, per step."""

    def __init__(self, ctx: Any, n: int, rate: int) -> None:
        self.node = rclpy.create_node("flooder", context=ctx)
        self.n, self.rate, self.sent, self.last = n, rate, 0, -1
        lock, p = qos_profile(protocol.LOCKSTEP), self.node.create_publisher
        report = agent_conv.report_to_msg(TeamReport(0, 0, 0, (1, 1), 0, (((1, 1), 1),)), sim_time(0, 1.0))
        self.pubs = []
        for i in range(n):
            self.pubs += [
                (p(Command, protocol.command_topic(i), lock), lambda k, i=i: Command(step=k, uav_id=i)),
                (p(type(report), protocol.radio_out_topic(i), lock), lambda k, r=report: r),
                (p(Observation, protocol.observation_topic(i), lock), lambda k, i=i: Observation(step=k, uav_id=i)),
                (p(RadioDelivery, protocol.radio_in_topic(i), lock), lambda k, i=i: RadioDelivery(step=k, receiver=i)),
            ]
        self.node.create_subscription(MissionStatus, protocol.MISSION_STATUS_TOPIC, self._on_status, latched_reader())

    def _on_status(self, msg: MissionStatus) -> None:
        k = int(msg.step)
        if k == self.last or self.rate == 0:
            return
        self.last = k
        for pub, make in self.pubs:
            for _ in range(self.rate):
                pub.publish(make(k))
        self.sent += self.rate * len(self.pubs)


def fly(scenario_file: str, n: int, rate: int, key_file: str, deadline_s: float) -> dict[str, Any]:
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    keyed = [Parameter("scenario", value=scenario_file), Parameter("key_file", value=key_file)]
    nodes: list[Any] = []
    try:
        world = WorldNode(context=ctx, parameter_overrides=[*keyed, Parameter("step_deadline_s", value=deadline_s)])
        agents = [
            AgentNode(node_name=f"uav{i}", context=ctx, parameter_overrides=[*keyed, Parameter("uav_id", value=i)])
            for i in range(n)
        ]
        flooder = Flooder(ctx, n, rate)
        nodes = [world, *agents, flooder.node]
        executor = SingleThreadedExecutor(context=ctx)
        for node in nodes:
            executor.add_node(node)
        t0 = time.perf_counter()
        end = time.monotonic() + 600
        while not world.done and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        wall = time.perf_counter() - t0
        if world.result is None:
            raise SystemExit(f"bench_flood: the mission at rate {rate} did not end within 600 s")
        return {"result": world.result.to_dict(), "wall_s": wall, "sent": flooder.sent}
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def measure(args: argparse.Namespace) -> dict[str, Any]:
    base = load_scenario(args.scenario)
    doc = scenario_to_dict(base)
    doc["k_max"] = args.k_max
    rows = []
    with tempfile.TemporaryDirectory(prefix="uavcoop-flood-") as tmp:
        scenario_file = Path(tmp) / "flood.yaml"
        scenario_file.write_text(yaml.safe_dump(doc))
        key_file = str(new_key_file(Path(tmp) / "mission.key"))
        scenario = load_scenario(str(scenario_file))
        honest = comparable(run_mission(scenario).to_dict())
        for key in REFUSAL_KEYS:
            honest["messages"].pop(key)
        n = len(scenario.public.vehicles)
        for rate in args.rates:
            print(f"bench_flood: rate {rate} forgeries per topic and step ...", file=sys.stderr, flush=True)
            run = fly(str(scenario_file), n, rate, key_file, args.deadline)
            got = comparable(run["result"])
            refused = {key: got["messages"].pop(key) for key in REFUSAL_KEYS}
            steps = int(run["result"]["steps"])
            rows.append(
                {
                    "rate": rate,
                    "unchanged": got == honest,
                    "forged_sent": run["sent"],
                    "refused_by_world": sum(refused.values()),
                    "lost_uavs": run["result"]["messages"]["lost_uavs"],
                    "steps": steps,
                    "wall_s": run["wall_s"],
                    "ms_per_step": 1e3 * run["wall_s"] / max(steps, 1),
                }
            )
    held = [r["rate"] for r in rows if r["unchanged"]]
    first_broken = next((r["rate"] for r in rows if not r["unchanged"]), None)
    return {
        "machine": machine(),
        "scenario": args.scenario,
        "k_max": args.k_max,
        "uavs": n,
        "step_deadline_s": args.deadline,
        "lockstep_depth": protocol.LOCKSTEP.depth,
        "honest_rate": 1,
        "topics_per_uav": 4,
        "largest_unchanged_rate": max(held) if held else None,
        "first_changed_rate": first_broken,
        "rows": rows,
    }


def render(doc: dict[str, Any]) -> str:
    lines = [
        "# Flood: forged messages per topic and step against an unchanged mission",
        "",
        f"Scenario `{doc['scenario']}` cut to k_max {doc['k_max']}, {doc['uavs']} UAVs, a mission key; the flooder "
        f"sends RATE unsigned messages on each of the {doc['topics_per_uav']} lock-step topics of every UAV at every "
        f"step (the honest rate is {doc['honest_rate']}); lock-step readers keep {doc['lockstep_depth']} messages "
        f"(depth), step deadline {doc['step_deadline_s']:g} s. Unchanged: results.json whole (but for timing and "
        "the refusal counts) equals the core's mission.",
        "",
        "| forged per topic and step | unchanged | forged sent | refused by the world | lost UAVs | ms per step |",
        "|---:|:---:|---:|---:|---|---:|",
    ]
    for r in doc["rows"]:
        lines.append(
            f"| {r['rate']} | {'yes' if r['unchanged'] else '**no**'} | {r['forged_sent']} | {r['refused_by_world']} "
            f"| {r['lost_uavs'] or 'none'} | {r['ms_per_step']:.1f} |"
        )
    largest, broken = doc["largest_unchanged_rate"], doc["first_changed_rate"]
    lines += [
        "",
        f"Largest rate measured that left the mission unchanged: {largest} forged messages per topic and step "
        f"({largest}× the honest rate); first that changed it: {broken if broken is not None else 'none measured'}.",
        "",
        f"Machine: {doc['machine']['cpus']} CPUs, Python {doc['machine']['python']}.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=__doc__.split("\n\n", 1)[1])
    parser.add_argument("--scenario", default="default", help="built-in scenario or file (default: %(default)s)")
    parser.add_argument("--k-max", type=positive, default=30, help="steps of the mission (default: %(default)s)")
    parser.add_argument(
        "--rates",
        type=rate_list,
        default=[0, 8, 32, 128, 512],
        help="forged messages per topic and step, comma-separated (default: 0,8,32,128,512)",
    )
    parser.add_argument(
        "--deadline", type=float, default=2.0, help="the world's step deadline, s (default: %(default)s)"
    )
    add_out_argument(parser, "flood.json and flood.md")
    args = parser.parse_args(argv)
    if not 0.01 <= args.deadline <= 3600:  # the world's step_deadline_s parameter range
        parser.error(f"--deadline: must be from 0.01 to 3600 seconds, got {args.deadline}")
    domain, claim = claim_domain()
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    try:
        doc = measure(args)
    finally:
        claim.close()
    publish(doc, "flood", render, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
