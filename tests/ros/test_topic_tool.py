"""ros2_ws/topic.sh against a live mission on this test's domain."""

import os
import subprocess
import threading
import time
from pathlib import Path

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from uav_agent.agent_node import AgentNode
from world_sim.world_node import WorldNode

WS = Path(__file__).resolve().parents[2] / "ros2_ws"

#: The README's node/topic table: every topic of a 4-UAV mission and its type.
EXPECTED = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/mission_status": "uav_coop_msgs/msg/MissionStatus",
    "/link_stats": "uav_coop_msgs/msg/LinkStats",
    "/world/markers": "visualization_msgs/msg/MarkerArray",
    **{
        f"/uav{i}/{name}": kind
        for i in range(4)
        for name, kind in (
            ("observation", "uav_coop_msgs/msg/Observation"),
            ("radio_out", "uav_coop_msgs/msg/TeamMessage"),
            ("radio_in", "uav_coop_msgs/msg/RadioDelivery"),
            ("command", "uav_coop_msgs/msg/Command"),
            ("belief", "nav_msgs/msg/OccupancyGrid"),
            ("plan", "nav_msgs/msg/Path"),
            ("teammates", "uav_coop_msgs/msg/TeammateEstimate"),
            ("teammate_markers", "visualization_msgs/msg/MarkerArray"),
        )
    },
}


@pytest.fixture(scope="module")
def live_mission():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    world = WorldNode(context=ctx, parameter_overrides=[Parameter("stay_up", value=True)])
    agents = [
        AgentNode(node_name=f"uav{i}", context=ctx, parameter_overrides=[Parameter("uav_id", value=i)])
        for i in range(4)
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
    end = time.monotonic() + 60
    while world.result is None and time.monotonic() < end:
        time.sleep(0.05)
    assert world.result is not None
    yield world
    stop.set()
    thread.join()
    for node in (world, *agents):
        node.destroy_node()
    rclpy.try_shutdown(context=ctx)


def topic(*args, timeout=60):
    return subprocess.run(
        [str(WS / "topic.sh"), *args], capture_output=True, text=True, timeout=timeout, env={**os.environ}
    )


def test_list_shows_every_topic_of_the_readme_table_with_its_type(live_mission):
    proc = topic("list", "-t")
    assert proc.returncode == 0, proc.stderr
    listed = dict(line.rsplit(" [", 1) for line in proc.stdout.splitlines())
    for name, kind in EXPECTED.items():
        assert listed.get(name, "").rstrip("]") == kind, f"{name} missing or mistyped; listed:\n{proc.stdout}"


def test_info_echo_and_hz(live_mission):
    info = topic("info", "/uav1/command", "-v")
    assert info.returncode == 0, info.stderr
    assert "Type: uav_coop_msgs/msg/Command" in info.stdout, info.stdout
    assert "Publisher count: 1" in info.stdout and "RELIABLE" in info.stdout, info.stdout
    echo = topic("echo", "/mission_status", "--once")  # latched: the final status arrives
    assert echo.returncode == 0, echo.stderr
    for expected in ("state: 1", "targets_found: 3", "scenario: default", "stamp:\n    sec:"):
        assert expected in echo.stdout, echo.stdout
    hz = topic("hz", "/world/markers", "--timeout", "2")
    assert hz.returncode == 0, hz.stderr
    missing = topic("echo", "/no/such/topic", "--once")
    assert missing.returncode == 1 and "is not on ROS domain" in missing.stderr
