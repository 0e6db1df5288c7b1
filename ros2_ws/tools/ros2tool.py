"""A stand-in for the `ros2` command (the ros2 CLI has no wheel), on rclpy, with ros2cli's
verbs and output formats:

    ros2.sh node list | info NODE
    ros2.sh topic list [-t] | info TOPIC [-v] | echo TOPIC [--once] [--field F] [--no-arr]
                  | hz TOPIC | bw TOPIC | pub TOPIC TYPE [VALUES] [--once | -t N] [-r HZ]
    ros2.sh param list NODE | get NODE NAME | describe NODE NAME
    ros2.sh interface show TYPE

Every query first waits for discovery to settle: two consecutive equal snapshots of the
graph (nodes, topics, and the endpoints of the topic asked about, each named by its node)
half a second apart, or a timeout. So counts and endpoint lists are the graph's, not what
the first announcement to arrive said. Types are resolved from the graph and imported from
their packages; `echo`, `hz` and `bw` subscribe with the publishers' reliability and
durability, so latched (transient-local) topics deliver their last message. On a full
ROS 2 Jazzy install, `ros2 ...` answers the same.
"""

from __future__ import annotations

import argparse
import importlib
import itertools
import sys
import time
from collections import deque
from pathlib import Path
from typing import Any

import rclpy
import yaml
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

SNAPSHOT_GAP_S = 0.5  # two equal graph snapshots this far apart: discovery has settled
MIN_DISCOVERY_S = 1.0  # never answer before this (the first announcements take a moment)
DISCOVERY_MAX_S = 15.0  # a busy machine discovers a large graph slowly
NO_PEER_WAIT_S = 5.0  # an empty domain: answer after this long without any other node
TOPIC_WAIT_S = 10.0  # how long to wait for a named topic or node to appear
SERVICE_WAIT_S = 5.0
UNKNOWN = "_NODE_NAME_UNKNOWN_"


class ToolError(Exception):
    """A user's mistake or a missing entity: one line, exit 1."""


def message_class(type_name: str) -> Any:
    """``pkg/msg/Name`` (or ``pkg/Name``) → the generated class."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ToolError(f"{type_name!r} is not a type name (pkg/msg/Name)")
    package, kind, name = parts
    try:
        return getattr(importlib.import_module(f"{package}.{kind}"), name)
    except (ImportError, AttributeError):
        raise ToolError(f"type {type_name} cannot be imported here (is its package built and sourced?)") from None


# --- messages as YAML, and YAML into messages ---------------------------------------------------
def to_plain(msg: Any, no_arr: bool = False) -> Any:
    """A message as plain Python data, field by field (what rosidl_runtime_py would give)."""
    if hasattr(msg, "get_fields_and_field_types"):
        out = {}
        for field, kind in msg.get_fields_and_field_types().items():
            value = getattr(msg, field)
            if no_arr and ("sequence<" in kind or kind.endswith("]")):
                element = kind.split("<", 1)[-1].rstrip(">").split(",")[0] if "<" in kind else kind.split("[")[0]
                out[field] = f"<sequence type: {element}, length: {len(value)}>"
            else:
                out[field] = to_plain(value, no_arr)
        return out
    if isinstance(msg, bytes | bytearray):
        return list(msg)
    if isinstance(msg, list | tuple) or type(msg).__name__ in ("ndarray", "array"):
        return [to_plain(v, no_arr) for v in msg]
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


def field_of(data: Any, path: str) -> Any:
    """``--field a.b.c`` of a plain message."""
    for part in path.split("."):
        if isinstance(data, dict) and part in data:
            data = data[part]
        elif isinstance(data, list) and part.isdigit() and int(part) < len(data):
            data = data[int(part)]
        else:
            raise ToolError(f"--field {path}: the message has no field {part!r}")
    return data


def fill(msg: Any, values: Any, where: str = "") -> Any:
    """Set ``msg``'s fields from a YAML mapping (what `ros2 topic pub` takes)."""
    if values is None:
        return msg
    if not isinstance(values, dict):
        raise ToolError(f"{where or 'the message'}: expected a mapping of fields, got {values!r}")
    fields = msg.get_fields_and_field_types()
    for name, value in values.items():
        if name not in fields:
            raise ToolError(f"{where}{name}: {type(msg).__name__} has no such field (it has {', '.join(fields)})")
        current = getattr(msg, name)
        try:
            if hasattr(current, "get_fields_and_field_types"):
                fill(current, value, f"{where}{name}.")
            elif isinstance(value, list) and "sequence<" in fields[name] and "/" in fields[name]:
                element = message_class(fields[name].split("<", 1)[1].rstrip(">").split(",")[0])
                setattr(msg, name, [fill(element(), v, f"{where}{name}[{k}].") for k, v in enumerate(value)])
            else:
                setattr(msg, name, value)
        except (TypeError, ValueError, AssertionError) as exc:
            raise ToolError(f"{where}{name}: {exc}") from None
    return msg


# --- the graph ------------------------------------------------------------------------------
class Tool(Node):
    def __init__(self) -> None:
        super().__init__("ros2_tool", start_parameter_services=False)

    def _spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(self, timeout_sec=min(0.05, max(end - time.monotonic(), 0.0)))

    def nodes(self) -> list[tuple[str, str]]:
        """(namespace, name) of every node but this one."""
        return sorted((ns, n) for n, ns in self.get_node_names_and_namespaces() if n != self.get_name())

    def endpoints(self, topic: str) -> tuple[list[Any], list[Any]]:
        pubs = [i for i in self.get_publishers_info_by_topic(topic) if i.node_name != self.get_name()]
        subs = [i for i in self.get_subscriptions_info_by_topic(topic) if i.node_name != self.get_name()]
        return pubs, subs

    def snapshot(self, topic: str | None) -> tuple[Any, ...]:
        topics = tuple(sorted((n, tuple(t)) for n, t in self.get_topic_names_and_types()))
        if topic is None:
            return self.nodes(), topics, ()
        pubs, subs = self.endpoints(topic)
        ends = tuple(sorted((i.node_namespace, i.node_name, str(i.endpoint_type)) for i in (*pubs, *subs)))
        return self.nodes(), topics, ends

    def settle(self, topic: str | None = None, want: Any = None) -> None:
        """Until two snapshots half a second apart are equal (and, if ``want`` is given, it
        holds), no endpoint is unnamed, and some other node is known; or a timeout."""
        start = time.monotonic()
        previous = None
        while True:
            self._spin(SNAPSHOT_GAP_S)
            now = time.monotonic()
            current = self.snapshot(topic)
            named = not any(UNKNOWN in str(e) for e in current[2])
            wanted = want is None or want()
            if current == previous and named and wanted and now - start >= MIN_DISCOVERY_S and current[0]:
                return
            if now - start >= DISCOVERY_MAX_S or (not current[0] and now - start >= NO_PEER_WAIT_S):
                return
            if want is not None and not wanted and now - start >= TOPIC_WAIT_S:
                return
            previous = current

    def topic_type(self, topic: str) -> tuple[str, Any]:
        self.settle(topic, want=lambda: topic in dict(self.get_topic_names_and_types()))
        topics = dict(self.get_topic_names_and_types())
        if topic not in topics:
            raise ToolError(f"topic {topic} is not on this ROS domain; try `ros2.sh topic list`")
        return topics[topic][0], message_class(topics[topic][0])

    def qos_for(self, topic: str) -> QoSProfile:
        infos, _ = self.endpoints(topic)
        reliable = bool(infos) and all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
        latched = bool(infos) and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
        return QoSProfile(
            depth=100,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        )

    def node_named(self, name: str) -> tuple[str, str]:
        full = name if name.startswith("/") else "/" + name
        ns, _, base = full.rpartition("/")
        ns = ns or "/"
        self.settle(want=lambda: (ns, base) in self.nodes())
        if (ns, base) not in self.nodes():
            raise ToolError(f"node {full} is not on this ROS domain; try `ros2.sh node list`")
        return ns, base

    def call(self, service_type: Any, name: str, request: Any) -> Any:
        client = self.create_client(service_type, name)
        try:
            if not client.wait_for_service(timeout_sec=SERVICE_WAIT_S):
                raise ToolError(f"service {name} is not available (does the node start parameter services?)")
            future = client.call_async(request)
            rclpy.spin_until_future_complete(self, future, timeout_sec=SERVICE_WAIT_S)
            if not future.done() or future.result() is None:
                raise ToolError(f"service {name} did not answer within {SERVICE_WAIT_S:g} s")
            return future.result()
        finally:
            self.destroy_client(client)


def full_name(ns: str, name: str) -> str:
    return f"{ns.rstrip('/')}/{name}"


# --- node ------------------------------------------------------------------------------------
def cmd_node_list(tool: Tool, args: argparse.Namespace) -> int:
    tool.settle()
    for ns, name in tool.nodes():
        print(full_name(ns, name))
    return 0


def cmd_node_info(tool: Tool, args: argparse.Namespace) -> int:
    ns, name = tool.node_named(args.node)
    print(full_name(ns, name))
    sections = [
        ("Subscribers", tool.get_subscriber_names_and_types_by_node(name, ns)),
        ("Publishers", tool.get_publisher_names_and_types_by_node(name, ns)),
        ("Service Servers", tool.get_service_names_and_types_by_node(name, ns)),
        ("Service Clients", tool.get_client_names_and_types_by_node(name, ns)),
    ]
    for title, entries in sections:
        print(f"  {title}:")
        for topic, types in sorted(entries):
            print(f"    {topic}: {', '.join(types)}")
    print("  Action Servers:\n  Action Clients:")
    return 0


# --- topic -----------------------------------------------------------------------------------
def cmd_topic_list(tool: Tool, args: argparse.Namespace) -> int:
    tool.settle()
    for name, types in sorted(tool.get_topic_names_and_types()):
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def _duration(d: Any) -> str:
    ns = d.nanoseconds
    return "Infinite" if ns >= 0x7FFFFFFFFFFFFFFF or ns in (0, 9223372036854775807) else f"{ns} nanoseconds"


def _endpoint(info: Any) -> list[str]:
    q = info.qos_profile
    history = "UNKNOWN" if q.history == HistoryPolicy.UNKNOWN else q.history.name
    depth = f" ({q.depth})" if q.history == HistoryPolicy.KEEP_LAST and q.depth else ""
    return [
        f"Node name: {info.node_name}",
        f"Node namespace: {info.node_namespace}",
        f"Topic type: {info.topic_type}",
        f"Endpoint type: {info.endpoint_type.name}",
        f"GID: {'.'.join(f'{b:02x}' for b in info.endpoint_gid)}",
        "QoS profile:",
        f"  Reliability: {q.reliability.name}",
        f"  History (Depth): {history}{depth}",
        f"  Durability: {q.durability.name}",
        f"  Lifespan: {_duration(q.lifespan)}",
        f"  Deadline: {_duration(q.deadline)}",
        f"  Liveliness: {q.liveliness.name}",
        f"  Liveliness lease duration: {_duration(q.liveliness_lease_duration)}",
    ]


def cmd_topic_info(tool: Tool, args: argparse.Namespace) -> int:
    type_name, _ = tool.topic_type(args.topic)
    pubs, subs = tool.endpoints(args.topic)
    print(f"Type: {type_name}")
    for label, infos in (("Publisher", pubs), ("Subscription", subs)):
        print(f"{'' if label == 'Publisher' or not args.verbose else chr(10)}{label} count: {len(infos)}")
        if args.verbose:
            for info in sorted(infos, key=lambda i: (i.node_namespace, i.node_name)):
                print("\n" + "\n".join(_endpoint(info)))
    return 0


def cmd_topic_echo(tool: Tool, args: argparse.Namespace) -> int:
    _, cls = tool.topic_type(args.topic)
    count = 0

    def show(msg: Any) -> None:
        nonlocal count
        count += 1
        data = to_plain(msg, args.no_arr)
        print(to_yaml(field_of(data, args.field)) if args.field else to_yaml(data))
        print("---", flush=True)

    tool.create_subscription(cls, args.topic, show, tool.qos_for(args.topic))
    end = None if args.timeout is None else time.monotonic() + args.timeout
    while rclpy.ok() and not (args.once and count) and (end is None or time.monotonic() < end):
        rclpy.spin_once(tool, timeout_sec=0.1)
    return 0 if count or not args.once else 1


def _watch(tool: Tool, args: argparse.Namespace, raw: bool, report: Any) -> int:
    _, cls = tool.topic_type(args.topic)
    samples: deque[tuple[float, int]] = deque(maxlen=args.window)
    tool.create_subscription(
        cls,
        args.topic,
        lambda m: samples.append((time.monotonic(), len(m) if raw else 0)),
        tool.qos_for(args.topic),
        raw=raw,
    )
    if raw:
        print(f"Subscribed to [{args.topic}]", flush=True)
    last = time.monotonic()
    end = None if args.timeout is None else time.monotonic() + args.timeout
    while rclpy.ok() and (end is None or time.monotonic() < end):
        rclpy.spin_once(tool, timeout_sec=0.1)
        if time.monotonic() - last >= 1.0:
            last = time.monotonic()
            print(report(list(samples)) if len(samples) >= 2 else "no new messages", flush=True)
    return 0


def _rate(samples: list[tuple[float, int]]) -> str:
    gaps = [b[0] - a[0] for a, b in itertools.pairwise(samples)]
    mean = sum(gaps) / len(gaps)
    return (
        f"average rate: {1.0 / mean:.3f}\n\tmin: {min(gaps):.3f}s max: {max(gaps):.3f}s "
        f"std dev: {(sum((g - mean) ** 2 for g in gaps) / len(gaps)) ** 0.5:.5f}s window: {len(samples)}"
    )


def _bandwidth(samples: list[tuple[float, int]]) -> str:
    span = samples[-1][0] - samples[0][0]
    sizes = [s for _, s in samples]

    def unit(b: float) -> str:
        return f"{b:.2f} B" if b < 1000 else f"{b / 1000:.2f} KB" if b < 1e6 else f"{b / 1e6:.2f} MB"

    rate = sum(sizes[1:]) / span if span > 0 else 0.0
    return (
        f"{unit(rate)}/s from {len(samples)} messages\n\tMessage size mean: {unit(sum(sizes) / len(sizes))} "
        f"min: {unit(min(sizes))} max: {unit(max(sizes))}"
    )


def cmd_topic_pub(tool: Tool, args: argparse.Namespace) -> int:
    cls = message_class(args.type)
    try:
        values = yaml.safe_load(args.values) if args.values else None
    except yaml.YAMLError as exc:
        raise ToolError(f"VALUES is not YAML: {exc}") from None
    msg = fill(cls(), values)
    qos = QoSProfile(
        depth=10,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if args.latched else DurabilityPolicy.VOLATILE,
    )
    pub = tool.create_publisher(cls, args.topic, qos)
    times = 1 if args.once else args.times
    # Give subscribers a moment to match, as `ros2 topic pub` does, without waiting forever.
    end = time.monotonic() + 2.0
    while pub.get_subscription_count() == 0 and time.monotonic() < end:
        rclpy.spin_once(tool, timeout_sec=0.05)
    sent = 0
    print(f"publisher: beginning loop\npublishing #{sent + 1}: {to_yaml(to_plain(msg))}", flush=True)
    while rclpy.ok() and (times is None or sent < times):
        pub.publish(msg)
        sent += 1
        if times is not None and sent >= times:
            break
        tool._spin(1.0 / args.rate)
    tool._spin(0.3)  # let the last one go out before the writer is destroyed
    return 0


# --- param -----------------------------------------------------------------------------------
def _param_value(value: Any) -> str:
    from rcl_interfaces.msg import ParameterType as T

    kinds = {
        T.PARAMETER_BOOL: ("Boolean", value.bool_value),
        T.PARAMETER_INTEGER: ("Integer", value.integer_value),
        T.PARAMETER_DOUBLE: ("Double", value.double_value),
        T.PARAMETER_STRING: ("String", value.string_value),
        T.PARAMETER_BYTE_ARRAY: ("Byte array", list(value.byte_array_value)),
        T.PARAMETER_BOOL_ARRAY: ("Boolean array", list(value.bool_array_value)),
        T.PARAMETER_INTEGER_ARRAY: ("Integer array", list(value.integer_array_value)),
        T.PARAMETER_DOUBLE_ARRAY: ("Double array", list(value.double_array_value)),
        T.PARAMETER_STRING_ARRAY: ("String array", list(value.string_array_value)),
    }
    if value.type not in kinds:
        return "Parameter not set."
    kind, v = kinds[value.type]
    return f"{kind} value is: {v}"


def cmd_param_list(tool: Tool, args: argparse.Namespace) -> int:
    from rcl_interfaces.srv import ListParameters

    ns, name = tool.node_named(args.node)
    result = tool.call(ListParameters, f"{full_name(ns, name)}/list_parameters", ListParameters.Request())
    print(f"{full_name(ns, name)}:")
    for param in sorted(result.result.names):
        print(f"  {param}")
    return 0


def cmd_param_get(tool: Tool, args: argparse.Namespace) -> int:
    from rcl_interfaces.srv import GetParameters

    ns, name = tool.node_named(args.node)
    result = tool.call(GetParameters, f"{full_name(ns, name)}/get_parameters", GetParameters.Request(names=[args.name]))
    if not result.values:
        raise ToolError(f"node {full_name(ns, name)} has no parameter {args.name}")
    print(_param_value(result.values[0]))
    return 0


def cmd_param_describe(tool: Tool, args: argparse.Namespace) -> int:
    from rcl_interfaces.srv import DescribeParameters

    ns, name = tool.node_named(args.node)
    request = DescribeParameters.Request(names=[args.name])
    result = tool.call(DescribeParameters, f"{full_name(ns, name)}/describe_parameters", request)
    if not result.descriptors:
        raise ToolError(f"node {full_name(ns, name)} has no parameter {args.name}")
    d = result.descriptors[0]
    types = {
        1: "boolean",
        2: "integer",
        3: "double",
        4: "string",
        5: "byte array",
        6: "boolean array",
        7: "integer array",
        8: "double array",
        9: "string array",
    }
    print(f"Parameter name: {d.name}")
    print(f"  Type: {types.get(d.type, 'not set')}")
    if d.description:
        print(f"  Description: {d.description}")
    print("  Constraints:")
    if d.read_only:
        print("    Read only: true")
    for r in d.integer_range:
        print(f"    Min value: {r.from_value}\n    Max value: {r.to_value}\n    Step: {r.step}")
    for r in d.floating_point_range:
        print(f"    Min value: {r.from_value}\n    Max value: {r.to_value}\n    Step: {r.step}")
    return 0


# --- interface ---------------------------------------------------------------------------------
def cmd_interface_show(tool: Tool | None, args: argparse.Namespace) -> int:
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    parts = args.type.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3:
        raise ToolError(f"{args.type!r} is not an interface name (pkg/msg/Name)")
    package, kind, name = parts
    try:
        share = Path(get_package_share_directory(package))
    except PackageNotFoundError:
        raise ToolError(f"package {package} is not installed here") from None
    path = share / kind / f"{name}.{kind}"
    if not path.is_file():
        raise ToolError(f"{package} has no {kind} {name}")
    print(path.read_text().rstrip("\n"))
    return 0


# --- the command line ------------------------------------------------------------------------
def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(
        prog="ros2.sh", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    verbs = top.add_subparsers(dest="verb", required=True)

    node = verbs.add_parser("node", help="nodes on this domain").add_subparsers(dest="command", required=True)
    node.add_parser("list", help="list nodes").set_defaults(func=cmd_node_list)
    p = node.add_parser("info", help="a node's publishers, subscribers and services")
    p.add_argument("node")
    p.set_defaults(func=cmd_node_info)

    topic = verbs.add_parser("topic", help="topics on this domain").add_subparsers(dest="command", required=True)
    p = topic.add_parser("list", help="list topics")
    p.add_argument("-t", "--show-types", action="store_true", help="with their types")
    p.set_defaults(func=cmd_topic_list)
    p = topic.add_parser("info", help="type and endpoints of a topic")
    p.add_argument("topic")
    p.add_argument("-v", "--verbose", action="store_true", help="each endpoint's node, GID and QoS")
    p.set_defaults(func=cmd_topic_info)
    p = topic.add_parser("echo", help="print messages as YAML")
    p.add_argument("topic")
    p.add_argument("--once", action="store_true", help="print one message and exit")
    p.add_argument("--field", help="print only this field (a.b.c)")
    p.add_argument("--no-arr", action="store_true", help="print arrays as their type and length")
    p.add_argument("--timeout", type=positive_float, help="stop after this many seconds")
    p.set_defaults(func=cmd_topic_echo)
    for verb, help_text, raw, report in (
        ("hz", "message rate", False, _rate),
        ("bw", "bandwidth (serialized bytes)", True, _bandwidth),
    ):
        p = topic.add_parser(verb, help=help_text)
        p.add_argument("topic")
        p.add_argument("--window", "-w", type=positive_int, default=100, help="messages averaged over (default 100)")
        p.add_argument("--timeout", type=positive_float, help="stop after this many seconds")
        p.set_defaults(func=lambda tool, args, raw=raw, report=report: _watch(tool, args, raw, report))
    p = topic.add_parser("pub", help="publish a message")
    p.add_argument("topic")
    p.add_argument("type", help="its type, e.g. std_msgs/msg/String")
    p.add_argument("values", nargs="?", help='its fields as YAML, e.g. "{data: hello}"')
    p.add_argument("-1", "--once", action="store_true", help="publish once and exit")
    p.add_argument("-t", "--times", type=positive_int, help="publish this many times and exit")
    p.add_argument("-r", "--rate", type=positive_float, default=1.0, help="messages per second (default 1)")
    p.add_argument("--latched", action="store_true", help="TRANSIENT_LOCAL, for latched readers")
    p.set_defaults(func=cmd_topic_pub)

    param = verbs.add_parser("param", help="a node's parameters").add_subparsers(dest="command", required=True)
    p = param.add_parser("list", help="a node's parameter names")
    p.add_argument("node")
    p.set_defaults(func=cmd_param_list)
    for verb, func in (("get", cmd_param_get), ("describe", cmd_param_describe)):
        p = param.add_parser(verb, help=f"{verb} a parameter")
        p.add_argument("node")
        p.add_argument("name")
        p.set_defaults(func=func)

    interface = verbs.add_parser("interface", help="message definitions").add_subparsers(dest="command", required=True)
    p = interface.add_parser("show", help="a message's definition")
    p.add_argument("type", help="e.g. uav_coop_msgs/msg/Observation")
    p.set_defaults(func=cmd_interface_show, no_graph=True)
    return top


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} must be a number above 0")
    return value


def positive_int(text: str) -> int:
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer of at least 1")
    return int(text)


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if getattr(args, "no_graph", False):
        try:
            return int(args.func(None, args))
        except ToolError as exc:
            print(f"ros2.sh: {exc}", file=sys.stderr)
            return 1
    rclpy.init()
    tool = Tool()
    try:
        return int(args.func(tool, args))
    except ToolError as exc:
        print(f"ros2.sh: {exc}", file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        tool.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
