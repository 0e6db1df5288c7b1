"""Run only by tests/ros/test_workers_apart.py, as ``pytest -n 2 probe.py``: two tests, one per
pytest-xdist worker, each on the ROS domain its worker claimed (tests/ros/conftest.py).

Both publish MissionStatus on /mission_status, the topic every mission uses, with their
worker's name as the scenario, at the same time (a barrier in a shared folder), and listen.
Each must hear itself (so its graph works) and never the other (so the workers' missions
cannot hear each other). Each leaves its domain and temporary folder for the outer test.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from waiting import spin_until, wait_for

from uav_coop import protocol
from uav_coop_msgs.msg import MissionStatus
from uav_coop_ros.node_tools import qos_profile

SHARED = Path(os.environ.get("UAV_COOP_WORKERS_PROBE", "/nonexistent"))
#: How many of its own messages each worker hears while the other one publishes too.
HEARD = 40


def probe(tmp_path: Path) -> None:
    if not SHARED.is_dir():
        pytest.skip("run by tests/ros/test_workers_apart.py")
    me = os.environ.get("PYTEST_XDIST_WORKER", "main")
    (SHARED / f"{me}.domain").write_text(os.environ["ROS_DOMAIN_ID"])
    (SHARED / f"{me}.tmp").write_text(str(tmp_path))
    context = rclpy.Context()
    # The outer test's control run forces both workers onto one domain: they must hear each other.
    forced = os.environ.get("UAV_COOP_WORKERS_PROBE_DOMAIN")
    rclpy.init(context=context, domain_id=int(forced) if forced else None)
    try:
        node = rclpy.create_node(f"probe_{me}", context=context)
        heard: list[str] = []
        qos = qos_profile(protocol.LOCKSTEP)
        node.create_subscription(MissionStatus, protocol.MISSION_STATUS_TOPIC, lambda m: heard.append(m.scenario), qos)
        pub = node.create_publisher(MissionStatus, protocol.MISSION_STATUS_TOPIC, qos)
        node.create_timer(0.02, lambda: pub.publish(MissionStatus(scenario=me)))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        (SHARED / f"{me}.started").write_text("")
        # Both publish at once: wait for the other worker's probe to be up too.
        wait_for(lambda: len(list(SHARED.glob("*.started"))) >= 2, 120, "the other worker's probe")
        spin_until(executor, lambda: heard.count(me) >= HEARD, 60, f"{HEARD} of this worker's own messages")
        (SHARED / f"{me}.heard").write_text("\n".join(sorted(set(heard))))
        assert set(heard) == {me}, f"worker {me} heard {sorted(set(heard) - {me})}"
    finally:
        rclpy.try_shutdown(context=context)


def test_probe_one(tmp_path):
    probe(tmp_path)


def test_probe_two(tmp_path):
    probe(tmp_path)
