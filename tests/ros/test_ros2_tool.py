"""ros2_ws/ros2.sh (and its topic.sh alias) against a live mission on this test's domain,
and docs/ros.md's topic and parameter tables against the live graph."""

import os
import re
import subprocess
import threading
from pathlib import Path

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from waiting import wait_for

from uav_agent.agent_node import AgentNode
from uav_coop_msgs.msg import MissionStatus
from world_sim.world_node import WorldNode

pytestmark = pytest.mark.processes  # every test here starts processes (tests/conftest.py: tiers)

REPO = Path(__file__).resolve().parents[2]
WS = REPO / "ros2_ws"
N_UAVS = 4
ROS_OWN_TOPICS = {"/parameter_events", "/rosout"}


def table_topics() -> dict[str, tuple[str, str]]:
    """docs/ros.md's topic table: topic (``/uavN/...`` expanded for a 4-UAV team) -> (type,
    its publisher and subscriber columns)."""
    text = (REPO / "docs" / "ros.md").read_text()
    rows = re.findall(r"^\| `(/[^`]+)` \| `([^`]+)` \| [^|]+ \| ([^|]+ \| [^|]+) \|", text, re.M)
    out = {}
    for name, kind, publisher in rows:
        package, _, message = kind.partition("/")
        names = [name.replace("N", str(i), 1) for i in range(N_UAVS)] if "/uavN/" in name else [name]
        for n in names:
            out[n] = (f"{package}/msg/{message}", publisher)
    return out


def search_only(ends: str) -> bool:
    """Whether a table row's topic exists in a search mission without a station."""
    return "transit" not in ends and "ground station" not in ends


@pytest.fixture(scope="module")
def live_mission():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    world = WorldNode(context=ctx, parameter_overrides=[Parameter("stay_up", value=True)])
    agents = [
        AgentNode(node_name=f"uav{i}", context=ctx, parameter_overrides=[Parameter("uav_id", value=i)])
        for i in range(N_UAVS)
    ]
    executor = SingleThreadedExecutor(context=ctx)
    for node in (world, *agents):
        executor.add_node(node)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    wait_for(lambda: world.result is not None, 60, "the live mission's end")
    yield world
    stop.set()
    thread.join()
    for node in (world, *agents):
        node.destroy_node()
    rclpy.try_shutdown(context=ctx)


def ros2(*args, timeout=60, script="ros2.sh"):
    return subprocess.run(
        [str(WS / script), *args], capture_output=True, text=True, timeout=timeout, env={**os.environ}
    )


def test_the_topic_table_is_the_live_graph(live_mission):
    proc = ros2("topic", "list", "-t")
    assert proc.returncode == 0, proc.stderr
    live = {name: kind.rstrip("]") for name, kind in (line.rsplit(" [", 1) for line in proc.stdout.splitlines())}
    table = table_topics()
    unlisted = sorted(set(live) - set(table) - ROS_OWN_TOPICS)
    assert not unlisted, f"live topics missing from docs/ros.md's table: {unlisted}"
    for name, (kind, publisher) in table.items():
        if search_only(publisher):
            assert live.get(name) == kind, f"{name}: table says {kind}, live graph {live.get(name)}"
        elif name in live:
            assert live[name] == kind, f"{name}: table says {kind}, live graph {live[name]}"


def test_the_parameter_table_is_what_each_live_node_declares(live_mission):
    text = (REPO / "docs" / "ros.md").read_text()
    rows = re.findall(r"^\| `(world_sim|uavN|ground)` \| `(\w+)` \|", text, re.M)
    table = {node: {p for n, p in rows if n == node} for node in ("world_sim", "uavN")}
    for node, listed in (("/world_sim", table["world_sim"]), ("/uav2", table["uavN"])):
        proc = ros2("param", "list", node)
        assert proc.returncode == 0, proc.stderr
        live = {line.strip() for line in proc.stdout.splitlines()[1:]}
        renamed = {"algorithm", "teammate_policy"}  # declared only to refuse them by name
        ros_own = {"use_sim_time", "start_type_description_service"}  # every rclpy node's
        assert live - ros_own - renamed == listed, f"{node}: {sorted(live)} vs the table {sorted(listed)}"
    got = ros2("param", "get", "/world_sim", "stay_up")
    assert got.returncode == 0 and got.stdout.strip() == "Boolean value is: True", got.stdout + got.stderr
    described = ros2("param", "describe", "/uav1", "publish_every")
    assert "Type: integer" in described.stdout and "Min value: 0" in described.stdout, described.stdout
    assert "belief map" in described.stdout
    missing = ros2("param", "get", "/world_sim", "no_such_parameter")
    assert missing.returncode == 1 and "no parameter" in missing.stderr


def test_topic_info_names_the_world_s_subscription_on_every_try(live_mission):
    for attempt in range(20):
        info = ros2("topic", "info", "/uav0/radio_out", "-v")
        assert info.returncode == 0, info.stderr
        assert "Subscription count: 1" in info.stdout, f"try {attempt}:\n{info.stdout}"
        subscription = info.stdout.split("Subscription count:")[1]
        assert "Node name: world_sim" in subscription and "Node namespace: /" in subscription, info.stdout
        assert "_NODE_NAME_UNKNOWN_" not in info.stdout and "Endpoint type: SUBSCRIPTION" in subscription
        assert "Reliability: RELIABLE" in info.stdout and "Durability: VOLATILE" in info.stdout


def test_nodes_echo_hz_bw_and_interfaces(live_mission):
    nodes = ros2("node", "list")
    assert nodes.returncode == 0, nodes.stderr
    assert {"/world_sim", *(f"/uav{i}" for i in range(N_UAVS))} <= set(nodes.stdout.split()), nodes.stdout
    info = ros2("node", "info", "/uav1")
    publishers = info.stdout.split("Publishers:")[1].split("Service Servers:")[0]
    subscribers = info.stdout.split("Subscribers:")[1].split("Publishers:")[0]
    assert "/uav1/command: uav_coop_msgs/msg/Command" in publishers, info.stdout
    assert "/uav1/observation: uav_coop_msgs/msg/Observation" in subscribers, info.stdout
    echo = ros2("topic", "echo", "/mission_status", "--once")  # latched: the final status arrives
    assert echo.returncode == 0, echo.stderr
    for expected in ("state: 1", "targets_found: 3", "scenario: default", "stamp:\n    sec:"):
        assert expected in echo.stdout, echo.stdout
    field = ros2("topic", "echo", "/mission_status", "--once", "--field", "targets_found")
    assert field.stdout.split("\n---")[0].strip() == "3", field.stdout
    short = ros2("topic", "echo", "/uav0/belief", "--once", "--no-arr")
    assert "data: '<sequence type: int8, length: 2500>'" in short.stdout, short.stdout  # as ros2 prints it
    alias = ros2("hz", "/world/markers", "--timeout", "2", script="topic.sh")
    assert alias.returncode == 0, alias.stderr
    bw = ros2("topic", "bw", "/world/markers", "--timeout", "2")
    assert bw.returncode == 0 and "Subscribed to [/world/markers]" in bw.stdout, bw.stdout + bw.stderr
    shown = ros2("interface", "show", "uav_coop_msgs/msg/Observation")
    assert shown.returncode == 0 and "uint32 step" in shown.stdout, shown.stdout + shown.stderr
    missing = ros2("topic", "echo", "/no/such/topic", "--once")
    assert missing.returncode == 1 and "is not on this ROS domain" in missing.stderr


def test_pub_reaches_a_subscriber(live_mission):
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("pub_listener", context=ctx)
    got = []
    node.create_subscription(MissionStatus, "/pub_test", got.append, QoSProfile(depth=10))
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    stop = threading.Event()
    thread = threading.Thread(target=lambda: [executor.spin_once(0.05) for _ in iter(stop.is_set, True)], daemon=True)
    thread.start()
    try:
        proc = ros2(
            "topic", "pub", "/pub_test", "uav_coop_msgs/msg/MissionStatus", "{scenario: hand, step: 7}", "-t", "3"
        )
        assert proc.returncode == 0, proc.stderr
        wait_for(lambda: got, 10, "the published message at the listener")
        assert got[0].scenario == "hand" and got[0].step == 7
        bad = ros2("topic", "pub", "/pub_test", "uav_coop_msgs/msg/MissionStatus", "{colour: red}", "--once")
        assert bad.returncode == 1 and "colour: MissionStatus has no such field" in bad.stderr
    finally:
        stop.set()
        thread.join()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
