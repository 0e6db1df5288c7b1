"""A stand-in for `ros2 topic` (the ros2 CLI has no wheel), on rclpy.

    topic.sh list [-t]                 topics on this ROS domain (-t: with their types)
    topic.sh info TOPIC [-v]           type, publisher and subscription counts (-v: endpoints, QoS)
    topic.sh echo TOPIC [--once]       print each message as YAML, as `ros2 topic echo` does
    topic.sh hz TOPIC [--window N]     average rate over the last N messages

Types are resolved from the graph and imported from their packages; the subscription takes
the publishers' reliability and durability, so latched (transient-local) topics deliver
their last message. On a full ROS 2 Jazzy install, `ros2 topic ...` works the same.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from collections import deque
from typing import Any

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

DISCOVERY_S = 2.0  # least time to let discovery run before answering "which topics exist"
SETTLE_S = 1.0  # ... and until the topic set has not changed for this long
DISCOVERY_MAX_S = 10.0  # (a busy machine discovers a large graph slowly)
NO_PEER_WAIT_S = 5.0  # an empty domain: answer after this long without any other node
TOPIC_WAIT_S = 10.0  # how long to wait for a named topic to appear (returns as soon as it does)


def message_class(type_name: str) -> Any:
    """``pkg/msg/Name`` → the generated class."""
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def to_plain(msg: Any) -> Any:
    """A message as plain Python data, field by field (what rosidl_runtime_py would give)."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {field: to_plain(getattr(msg, field)) for field in msg.get_fields_and_field_types()}
    if isinstance(msg, bytes | bytearray):
        return list(msg)
    if isinstance(msg, list | tuple) or type(msg).__name__ in ("ndarray", "array"):
        return [to_plain(v) for v in msg]
    if hasattr(msg, "item"):  # numpy scalars
        return msg.item()
    return msg


def to_yaml(data: Any, indent: int = 0) -> str:
    pad = "  " * indent
    if isinstance(data, dict):
        lines = []
        for key, value in data.items():
            if isinstance(value, dict) and value:
                lines.append(f"{pad}{key}:\n{to_yaml(value, indent + 1)}")
            elif isinstance(value, list) and value and isinstance(value[0], dict):
                items = "\n".join(f"{pad}- " + to_yaml(v, indent + 1).lstrip() for v in value)
                lines.append(f"{pad}{key}:\n{items}")
            else:
                lines.append(f"{pad}{key}: {scalar(value)}")
        return "\n".join(lines)
    return pad + scalar(data)


def scalar(value: Any) -> str:
    if isinstance(value, str):
        return f"'{value}'" if value == "" or value[:1] in "{[&*#?|-<>=!%@`" or ":" in value else value
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(scalar(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{}"
    return str(value)


class TopicTool(Node):
    def __init__(self) -> None:
        super().__init__("topic_tool", start_parameter_services=False)

    def discover(self, topic: str | None = None, wait_s: float = DISCOVERY_S) -> dict[str, list[str]]:
        """Topic → types; waits for ``topic`` to appear (up to ``wait_s``) or, with none, for
        ``wait_s`` so that discovery completes."""
        start = time.monotonic()
        end = start + wait_s
        seen: dict[str, list[str]] = {}
        changed = start
        while True:
            topics = dict(self.get_topic_names_and_types())
            now = time.monotonic()
            if topics != seen:
                seen, changed = topics, now
            if topic is not None:
                # A named topic counts once a publisher is known: its QoS decides the subscription's.
                if (topic in topics and self.count_publishers(topic) > 0) or now >= end:
                    return topics
            else:
                # Settled: other nodes are known and their topics stopped changing. Until a
                # first peer shows up (its announcement may come a period late), keep waiting.
                peers = [n for n in self.get_node_names() if n != self.get_name()]
                if peers and now >= end and now - changed >= SETTLE_S:
                    return topics
                if (not peers and now - start >= NO_PEER_WAIT_S) or now - start >= DISCOVERY_MAX_S:
                    return topics
            rclpy.spin_once(self, timeout_sec=0.05)

    def qos_for(self, topic: str) -> QoSProfile:
        infos = self.get_publishers_info_by_topic(topic)
        reliable = bool(infos) and all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
        latched = bool(infos) and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
        return QoSProfile(
            depth=100,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        )


def resolve(tool: TopicTool, topic: str) -> tuple[str, Any]:
    topics = tool.discover(topic, wait_s=TOPIC_WAIT_S)
    if topic not in topics:
        raise LookupError(f"topic {topic} is not on ROS domain; try `topic.sh list`")
    type_name = topics[topic][0]
    try:
        return type_name, message_class(type_name)
    except (ImportError, AttributeError, ValueError):
        raise LookupError(f"topic {topic} has type {type_name}, which this environment cannot import") from None


def cmd_list(tool: TopicTool, args: argparse.Namespace) -> int:
    for name, types in sorted(tool.discover().items()):
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def cmd_info(tool: TopicTool, args: argparse.Namespace) -> int:
    type_name, _ = resolve(tool, args.topic)
    pubs = tool.get_publishers_info_by_topic(args.topic)
    subs = [s for s in tool.get_subscriptions_info_by_topic(args.topic) if s.node_name != tool.get_name()]
    print(f"Type: {type_name}")
    print(f"Publisher count: {len(pubs)}")
    print(f"Subscription count: {len(subs)}")
    if args.verbose:
        for label, infos in (("Publisher", pubs), ("Subscription", subs)):
            for i in infos:
                q = i.qos_profile
                print(f"\n{label}: node {i.node_namespace.rstrip('/')}/{i.node_name}")
                print(f"  Reliability: {q.reliability.name}  Durability: {q.durability.name}  Depth: {q.depth}")
    return 0


def cmd_echo(tool: TopicTool, args: argparse.Namespace) -> int:
    _, cls = resolve(tool, args.topic)
    count = 0

    def show(msg: Any) -> None:
        nonlocal count
        count += 1
        print(to_yaml(to_plain(msg)))
        print("---", flush=True)

    tool.create_subscription(cls, args.topic, show, tool.qos_for(args.topic))
    end = None if args.timeout is None else time.monotonic() + args.timeout
    while rclpy.ok() and not (args.once and count) and (end is None or time.monotonic() < end):
        rclpy.spin_once(tool, timeout_sec=0.1)
    return 0 if count or not args.once else 1


def cmd_hz(tool: TopicTool, args: argparse.Namespace) -> int:
    _, cls = resolve(tool, args.topic)
    stamps: deque[float] = deque(maxlen=args.window)
    tool.create_subscription(cls, args.topic, lambda _m: stamps.append(time.monotonic()), tool.qos_for(args.topic))
    last_report = time.monotonic()
    end = None if args.timeout is None else time.monotonic() + args.timeout
    while rclpy.ok() and (end is None or time.monotonic() < end):
        rclpy.spin_once(tool, timeout_sec=0.1)
        if time.monotonic() - last_report >= 1.0:
            last_report = time.monotonic()
            if len(stamps) >= 2:
                gaps = [b - a for a, b in zip(list(stamps), list(stamps)[1:], strict=False)]
                mean = sum(gaps) / len(gaps)
                print(
                    f"average rate: {1.0 / mean:.3f}\n\tmin: {min(gaps):.3f}s max: {max(gaps):.3f}s "
                    f"window: {len(stamps)}",
                    flush=True,
                )
            else:
                print("no new messages", flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="topic.sh", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("list", help="list topics")
    p.add_argument("-t", "--show-types", action="store_true")
    p.set_defaults(func=cmd_list)
    p = sub.add_parser("info", help="type and endpoints of a topic")
    p.add_argument("topic")
    p.add_argument("-v", "--verbose", action="store_true")
    p.set_defaults(func=cmd_info)
    p = sub.add_parser("echo", help="print messages as YAML")
    p.add_argument("topic")
    p.add_argument("--once", action="store_true", help="print one message and exit")
    p.add_argument("--timeout", type=float, help="stop after this many seconds")
    p.set_defaults(func=cmd_echo)
    p = sub.add_parser("hz", help="message rate")
    p.add_argument("topic")
    p.add_argument("--window", type=int, default=100)
    p.add_argument("--timeout", type=float, help="stop after this many seconds")
    p.set_defaults(func=cmd_hz)
    args = parser.parse_args(argv)
    rclpy.init()
    tool = TopicTool()
    try:
        return int(args.func(tool, args))
    except LookupError as exc:
        print(f"topic.sh: {exc.args[0]}", file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        tool.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
