"""Benchmark of the world's raw relay (issue: scale, item 2): one step's RadioDeliveries.

Each step the world sends every live UAV one RadioDelivery holding its teammates' reports
(N - 1 TeamMessages for N UAVs, all delivered here: the worst case), sealed for its link. Timed
side by side, in one process, interleaved over rounds, with a mission key as
``run_mission.sh`` always uses one:

- ``objects``: the delivery built from the TeamMessage objects and serialized by rclpy (what
  ``publish`` of a message does: every nested report converted back from Python objects,
  once per receiver), then sealed over its bytes;
- ``spliced``: ``world_sim.conversions.delivery_out``, what the world publishes now: the same delivery
  built, serialized as a shell with the reports' received bytes spliced in, sealed over its bytes;
- ``build``: only the building both share, the floor of either;
- ``UAV decode``: one receiver's work on one delivery with rclpy objects (the tag over its
  bytes, deserialize, convert every report to the core's TeamReport), per UAV and step;
- ``UAV decode raw``: the same work as the agent node does it now (the tag over its bytes,
  ``raw_delivery.decode``, the same conversion).

No DDS traffic is sent; the DDS write itself is the same bytes either way.

With --out DIR writes DIR/relay.json and DIR/relay.md; committed: tests/bench/results.
Run: source ros2_ws/env.sh && python tests/bench/ros/bench_relay.py [--out DIR]
"""

from __future__ import annotations

import argparse
import secrets
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

from rclpy.serialization import deserialize_message, serialize_message

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchlib import add_out_argument, int_list, machine, positive, publish

from uav_agent import conversions as agent_conv
from uav_coop.scenario import load_scenario
from uav_coop.sim.radio import TeamReport
from uav_coop_msgs.msg import RadioDelivery, TeamMessage
from uav_coop_ros import raw_delivery, splice
from uav_coop_ros.auth import Keyring, uav_role
from uav_coop_ros.node_tools import sim_time
from world_sim import conversions as world_conv
from world_sim.conversions import Radioed, delivery_out

MODES = ("objects", "spliced", "build", "UAV decode", "UAV decode raw")


def team_messages(n: int, sensed: int, plan: int, keys: Keyring) -> list[TeamMessage]:
    """One signed report per UAV at step 5, ``sensed`` sensed cells and ``plan`` plan cells."""
    out = []
    for uav in range(n):
        cells = tuple((((uav + j) % 50, (3 * j) % 50), None) for j in range(sensed))
        path = tuple(((uav + j) % 50, (uav + 2 * j) % 50) for j in range(plan))
        report = TeamReport(uav, 5, 5, (uav % 50, 0), 2, cells, path[-1] if path else None, path)
        out.append(keys.sign_bytes(agent_conv.report_to_msg(report, sim_time(5, 1.0)), uav_role(uav)))
    return out


def step_cases(n: int, sensed: int, plan: int) -> dict[str, Callable[[], int]]:
    """Each mode's work for one step of an ``n``-UAV team; each returns the bytes it made."""
    keys = Keyring(secrets.token_bytes(32))
    raw = team_messages(n, sensed, plan, keys)  # as the world's raw subscriptions hear them
    payloads = [Radioed(splice.deserialize(r, TeamMessage), r) for r in raw]
    stamp = sim_time(5, 1.0)
    others = {r: [p for p in payloads if p.msg.sender != r] for r in range(n)}
    default = agent_conv.Bounds.of(load_scenario("default"))  # a 50 x 50 grid, its targets and steps
    bounds = agent_conv.Bounds(default.width, default.height, n, default.n_targets, default.max_step)
    delivered = {r: delivery_out(keys, uav_role(r), 5, r, others[r], stamp, 0, None) for r in range(n)}
    receivers = {r: Keyring(keys.secret) for r in range(n)}

    def objects() -> int:
        size = 0
        for r in range(n):
            msgs = [p.msg for p in others[r]]
            delivery = world_conv.radio_delivery_to_msg(5, r, msgs, stamp, 0, None)
            size += len(keys.seal(bytes(serialize_message(delivery)), RadioDelivery, uav_role(r)))
        return size

    def spliced() -> int:
        size = 0
        for r in range(n):
            size += len(delivery_out(keys, uav_role(r), 5, r, others[r], stamp, 0, None))
        return size

    def build() -> int:
        for r in range(n):
            msgs = [p.msg for p in others[r]]
            world_conv.radio_delivery_to_msg(5, r, msgs, stamp, 0, None)
        return 0

    def decode_one() -> int:  # one UAV's share: the mean over receivers is the step over n
        size = 0
        for r in range(n):
            assert receivers[r].verify_bytes(delivered[r], RadioDelivery, uav_role(r))
            msg = deserialize_message(delivered[r], RadioDelivery)
            [agent_conv.report_from_msg(m, bounds) for m in msg.messages]
            size += len(delivered[r])
        return size

    def decode_raw() -> int:
        size = 0
        for r in range(n):
            assert receivers[r].verify_bytes(delivered[r], RadioDelivery, uav_role(r))
            view = raw_delivery.decode(delivered[r])
            assert view is not None
            [agent_conv.report_from_msg(m, bounds) for m in view.messages]
            size += len(delivered[r])
        return size

    return {
        "objects": objects,
        "spliced": spliced,
        "build": build,
        "UAV decode": decode_one,
        "UAV decode raw": decode_raw,
    }


def time_ms(work: Callable[[], int], seconds: float) -> tuple[float, int]:
    work()  # warm: rclpy's type support
    count, size, t0 = 0, 0, time.perf_counter()
    while True:
        size = work()
        count += 1
        if time.perf_counter() - t0 >= seconds and count >= 3:
            return 1e3 * (time.perf_counter() - t0) / count, size


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--uavs", type=int_list, default=[4, 16, 64], help="team sizes (default 4,16,64)")
    parser.add_argument("--rounds", type=positive, default=5, help="interleaved rounds (default 5)")
    parser.add_argument("--sensed", type=int, default=9, help="sensed cells per report (default 9: a 3x3 footprint)")
    parser.add_argument("--plan", type=int, default=10, help="announced plan cells per report (default 10)")
    parser.add_argument("--seconds", type=float, default=0.5, help="time per case and round (default 0.5)")
    add_out_argument(parser, "relay.json and relay.md")
    args = parser.parse_args(argv)
    for name in ("sensed", "plan"):
        if getattr(args, name) < 0:
            parser.error(f"--{name}: must be at least 0")
    if not args.seconds > 0:
        parser.error("--seconds: must be more than 0")
    if min(args.uavs) < 2:
        parser.error("--uavs: every team needs at least 2 UAVs (a delivery carries the teammates' reports)")

    cases = {n: step_cases(n, args.sensed, args.plan) for n in args.uavs}
    samples: dict[tuple[int, str], list[float]] = {}
    sizes: dict[tuple[int, str], int] = {}
    for r in range(args.rounds):
        for n in args.uavs:
            for mode in MODES[r % len(MODES) :] + MODES[: r % len(MODES)]:
                ms, size = time_ms(cases[n][mode], args.seconds)
                samples.setdefault((n, mode), []).append(ms)
                sizes[(n, mode)] = size
        print(f"round {r + 1}/{args.rounds} done", file=sys.stderr, flush=True)

    rows = []
    for n in args.uavs:
        med = {mode: statistics.median(samples[(n, mode)]) for mode in MODES}
        rows.append(
            {
                "uavs": n,
                "objects_ms_per_step": round(med["objects"], 4),
                "spliced_ms_per_step": round(med["spliced"], 4),
                "build_ms_per_step": round(med["build"], 4),
                "speedup": round(med["objects"] / med["spliced"], 2),
                "serialization_ms_objects": round(med["objects"] - med["build"], 4),
                "serialization_ms_spliced": round(med["spliced"] - med["build"], 4),
                "uav_decode_ms_per_uav_step": round(med["UAV decode"] / n, 4),
                "uav_decode_raw_ms_per_uav_step": round(med["UAV decode raw"] / n, 4),
                "uav_decode_speedup": round(med["UAV decode"] / med["UAV decode raw"], 2),
                "bytes_per_step": sizes[(n, "spliced")],
                "same_bytes_count": sizes[(n, "spliced")] == sizes[(n, "objects")],
                "rounds_ms": {mode: [round(v, 4) for v in samples[(n, mode)]] for mode in MODES},
            }
        )
    result = {
        "machine": machine(),
        "rounds": args.rounds,
        "sensed": args.sensed,
        "plan": args.plan,
        "cases": rows,
    }
    publish(result, "relay", render, args.out)


def render(result: dict) -> str:
    lines = [
        "# Raw relay: the world's deliveries of one step",
        "",
        f"Machine: {result['machine']['cpus']} CPUs, Python {result['machine']['python']}; medians of "
        f"{result['rounds']} interleaved rounds, in one process; every UAV's report (sealed, "
        f"{result['sensed']} sensed cells, {result['plan']} plan cells) delivered to every teammate. "
        "`objects`: built and serialized by rclpy; `spliced`: what the world publishes (the reports' "
        "received bytes spliced in), each sealed over its bytes; `build` is in both, the floor; "
        "serialization and the seal are the rest. UAV decode: one UAV's tag check over the bytes, "
        "deserialize and conversion of one delivery, with rclpy objects and from the bytes "
        "(`raw_delivery`, what the agent does now).",
        "",
        "| UAVs | objects (ms/step) | spliced (ms/step) | × faster | serialization: objects → spliced (ms) "
        "| build floor (ms) | bytes/step (equal) | UAV decode: objects → raw (ms per UAV-step) | × faster |",
        "|---:|---:|---:|---:|---|---:|---:|---|---:|",
    ]
    for r in result["cases"]:
        same = "yes" if r["same_bytes_count"] else "**no**"
        lines.append(
            f"| {r['uavs']} | {r['objects_ms_per_step']:.3f} | {r['spliced_ms_per_step']:.3f} | {r['speedup']:.2f} "
            f"| {r['serialization_ms_objects']:.3f} → {r['serialization_ms_spliced']:.3f} "
            f"| {r['build_ms_per_step']:.3f} | {r['bytes_per_step']} ({same}) "
            f"| {r['uav_decode_ms_per_uav_step']:.3f} → {r['uav_decode_raw_ms_per_uav_step']:.3f} "
            f"| {r['uav_decode_speedup']:.2f} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main(sys.argv[1:])
